//! Reductions of a sweep's row stream, so that a question about a design space needs no dense
//! map on disk: `--keep EXPR` (a filter, [`expr`]), `--top K --by EXPR` ([`topk`]), `--pareto`
//! ([`pareto`]) and `--summary` ([`summary`]); and Sobol' sensitivity indices accumulated
//! in-stream over Saltelli's design ([`sensitivity`]).
//!
//! A [`Reducer`] is fed chunk after chunk (`feed`, in index order or not) and holds only bounded
//! state: the K best rows, the current front, exact sums. Every part merges exactly with
//! another part of disjoint combinations ([`Reducer::merge`]), and its state can be saved and
//! loaded ([`State`]), so a sweep split into shards reduces to the same files, byte for byte
//! ([`write_merged`]). With `--keep`, the top K and the front are of the kept rows;
//! the summary describes every row. Rows never enter a front or a top K, and are never kept, when
//! their `valid` flag is 0 or their objective is not finite.

mod error;
pub mod exact;
pub mod expr;
pub mod pareto;
pub mod sensitivity;
mod state;
pub mod summary;
pub mod topk;

pub use error::Error;
pub use state::{write_merged, State};

use crate::core::model::QUANTITIES;
use crate::io;
use crate::spec::{Sampling, Spec};
use expr::{Expr, Type};
use std::cmp::Ordering;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// What a sweep is asked to reduce to: the `sweep` flags over the spec's `[output]` table.
pub use crate::spec::Output as Request;

impl Request {
    /// True when any reduction is asked for.
    pub fn any(&self) -> bool {
        self.keep.is_some() || self.top.is_some() || self.pareto.is_some() || self.summary
    }

    /// The request as recorded in `reductions.json` (and in a shard's saved state).
    pub fn describe(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("plain data")
    }
}

/// The columns a reduction sees: `index`, then the sweep's row (axes, [`QUANTITIES`], `valid`).
#[derive(Clone, Debug)]
pub struct Columns {
    pub names: Vec<String>,
    pub units: Vec<String>,
    pub n_axes: usize,
}

impl Columns {
    pub fn of(spec: &Spec) -> Columns {
        let mut names = vec!["index".to_string()];
        let mut units = vec![String::new()];
        for a in &spec.axes {
            names.push(a.name().to_string());
            units.push(a.slot.info().unit.to_string());
        }
        for q in QUANTITIES {
            names.push(q.name.to_string());
            units.push(q.unit.to_string());
        }
        names.push("valid".into());
        units.push(String::new());
        Columns {
            names,
            units,
            n_axes: spec.axes.len(),
        }
    }
    /// The names an expression may use: every column but `valid` (rows it sees are valid).
    pub fn expression_names(&self) -> &[String] {
        &self.names[..self.names.len() - 1]
    }
    /// Width of a sweep row (without `index`).
    pub fn row_width(&self) -> usize {
        self.names.len() - 1
    }
}

/// One `--pareto` objective.
#[derive(Clone, Debug)]
pub struct Objective {
    pub maximize: bool,
    pub expr: Expr,
}

/// Splits `max:a,min:b` at the commas outside parentheses.
fn split_objectives(text: &str) -> Vec<&str> {
    let (mut depth, mut from, mut out) = (0i32, 0, Vec::new());
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&text[from..i]);
                from = i + 1;
            }
            _ => {}
        }
    }
    out.push(&text[from..]);
    out
}

/// Parses `--pareto "max:lift_mean,min:power_mean[,…]"`.
pub fn objectives(text: &str, names: &[String]) -> Result<Vec<Objective>, Error> {
    let parts = split_objectives(text);
    if !(pareto::MIN_OBJECTIVES..=pareto::MAX_OBJECTIVES).contains(&parts.len()) {
        return Err(Error::ObjectiveCount {
            text: text.to_string(),
            given: parts.len(),
        });
    }
    parts
        .iter()
        .map(|p| {
            let p = p.trim();
            let (maximize, rest) = if let Some(r) = p.strip_prefix("max:") {
                (true, r)
            } else if let Some(r) = p.strip_prefix("min:") {
                (false, r)
            } else {
                return Err(Error::ObjectiveSense {
                    text: text.to_string(),
                    objective: p.to_string(),
                });
            };
            let expr = compile("--pareto", rest.trim(), names, Type::Number)?;
            Ok(Objective { maximize, expr })
        })
        .collect()
}

/// Compiles the expression `text` of `flag`.
fn compile(flag: &'static str, text: &str, names: &[String], want: Type) -> Result<Expr, Error> {
    Expr::compile(text, names, want).map_err(|error| Error::Expr { flag, error })
}

/// Orders finite values as numbers: unlike `total_cmp` alone, −0 and +0 tie.
fn numeric_cmp(a: f64, b: f64) -> Ordering {
    (a + 0.0).total_cmp(&(b + 0.0))
}

/// The reductions of one sweep, compiled, and their state.
#[derive(Clone, Debug)]
pub struct Reducer {
    pub columns: Columns,
    pub request: Request,
    pub keep: Option<Expr>,
    pub by: Option<Expr>,
    pub top: Option<topk::TopK>,
    pub objectives: Vec<Objective>,
    pub front: Option<pareto::Archive>,
    pub summary: Option<summary::Summary>,
    /// Rows seen, and of them invalid.
    pub rows: u64,
    pub invalid: u64,
    /// Kept rows (with their index first) not yet taken by [`Reducer::take_kept`].
    kept: Vec<f64>,
    pub kept_rows: u64,
    /// The rows are f32 values (written as such).
    pub single: bool,
    ext: Vec<f64>,
}

impl Reducer {
    /// Compiles a request for `spec`'s rows: every expression is checked here, before any row.
    pub fn new(spec: &Spec, request: &Request) -> Result<Reducer, Error> {
        let columns = Columns::of(spec);
        let names = columns.expression_names().to_vec();
        let keep = request
            .keep
            .as_deref()
            .map(|t| compile("--keep", t, &names, Type::Bool))
            .transpose()?;
        let (by, top) = match (request.top, &request.by) {
            (Some(0), Some(_)) => return Err(Error::TopOutOfRange),
            (Some(k), Some(t)) => (
                Some(compile("--by", t, &names, Type::Number)?),
                Some(topk::TopK::new(k, request.min)),
            ),
            (Some(_), None) => return Err(Error::TopNeedsBy),
            (None, Some(_)) => return Err(Error::ByNeedsTop),
            (None, None) if request.min => return Err(Error::MinNeedsTop),
            (None, None) => (None, None),
        };
        let objectives = match &request.pareto {
            Some(t) => objectives(t, &names)?,
            None => Vec::new(),
        };
        let front = request.pareto.as_ref().map(|_| pareto::Archive::default());
        let summary = request.summary.then(|| {
            let radix = matches!(spec.sampling, Sampling::Grid)
                .then(|| spec.axes.iter().map(|a| a.values.len()).collect());
            summary::Summary::new(QUANTITIES.len(), radix)
        });
        let w = columns.names.len();
        Ok(Reducer {
            columns,
            request: request.clone(),
            keep,
            by,
            top,
            objectives,
            front,
            summary,
            rows: 0,
            invalid: 0,
            kept: Vec::new(),
            kept_rows: 0,
            single: false,
            ext: vec![0.0; w],
        })
    }

    /// Reduces the rows of combinations `start ..` (whole rows of [`Columns::row_width`]).
    pub fn feed(&mut self, start: u64, rows: &[f64]) {
        let w = self.columns.row_width();
        let q0 = self.columns.n_axes;
        for (i, row) in rows.chunks_exact(w).enumerate() {
            let index = start + i as u64;
            self.rows += 1;
            let valid = row[w - 1] != 0.0;
            if let Some(s) = &mut self.summary {
                s.push(index, &row[q0..q0 + QUANTITIES.len()], valid);
            }
            if !valid {
                self.invalid += 1;
                continue;
            }
            self.ext[0] = index as f64;
            self.ext[1..].copy_from_slice(row);
            let ext = &self.ext;
            // --keep also restricts the ranking and the front to the rows it keeps.
            if let Some(k) = &self.keep {
                if !k.holds(ext) {
                    continue;
                }
                self.kept.extend_from_slice(ext);
                self.kept_rows += 1;
            }
            if let (Some(by), Some(top)) = (&self.by, &mut self.top) {
                let key = by.eval(ext);
                if top.admits(key, index) {
                    top.offer(key, index, row);
                }
            }
            if let Some(front) = &mut self.front {
                let obj: Vec<f64> = self
                    .objectives
                    .iter()
                    .map(|o| {
                        let v = o.expr.eval(ext);
                        if o.maximize {
                            -v
                        } else {
                            v
                        }
                    })
                    .collect();
                // The row is copied only if the point survives the chunk's front.
                front.offer(obj, index, &[]);
            }
        }
        if let Some(front) = &mut self.front {
            front.flush_with(|index| {
                let i = (index - start) as usize;
                Some(rows[i * w..(i + 1) * w].to_vec())
            });
        }
    }

    /// [`Reducer::feed`] for f32 rows, converted a slice at a time (no f64 copy of the chunk).
    pub fn feed_f32(&mut self, start: u64, rows: &[f32]) {
        const SLICE: usize = 4096;
        let w = self.columns.row_width();
        let mut v = Vec::with_capacity(SLICE * w);
        for (k, part) in rows.chunks(SLICE * w).enumerate() {
            v.clear();
            v.extend(part.iter().map(|x| *x as f64));
            self.feed(start + (k * SLICE) as u64, &v);
        }
    }

    /// The rows kept since the last call (each `index` then the row), for streaming out.
    pub fn take_kept(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.kept)
    }

    /// Takes in another part's reductions (same spec and request, disjoint combinations).
    /// Kept rows are not merged: each part streams its own. Rows are written as f32 only when
    /// both parts' are.
    pub fn merge(&mut self, o: Reducer) {
        self.single &= o.single;
        self.rows += o.rows;
        self.invalid += o.invalid;
        self.kept_rows += o.kept_rows;
        if let (Some(a), Some(b)) = (&mut self.top, o.top) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (&mut self.front, o.front) {
            a.merge(b);
        }
        if let (Some(a), Some(b)) = (&mut self.summary, &o.summary) {
            a.merge(b);
        }
    }

    /// The Pareto front's points, sorted by index.
    pub fn front_points(&self) -> Vec<&pareto::Point> {
        let mut v: Vec<&pareto::Point> = self.front.iter().flat_map(|f| &f.points).collect();
        v.sort_by_key(|p| p.index);
        v
    }

    /// The summary as JSON (`summary.json`).
    pub fn summary_json(&self, spec: &Spec) -> Option<serde_json::Value> {
        let s = self.summary.as_ref()?;
        let mut outputs = serde_json::Map::new();
        for (q, st) in QUANTITIES.iter().zip(&s.stats) {
            // An empty output has no extremes, mean or indices.
            let (count, empty) = (st.moments.count, st.moments.count == 0);
            let or_null = |v: serde_json::Value| if empty { serde_json::Value::Null } else { v };
            outputs.insert(
                q.name.into(),
                serde_json::json!({
                    "count": count,
                    "min": or_null(num(st.min)),
                    "index_of_min": or_null(st.index_of_min.into()),
                    "max": or_null(num(st.max)),
                    "index_of_max": or_null(st.index_of_max.into()),
                    "mean": or_null(num(st.moments.mean())),
                    "std": num(st.moments.std()),
                    "unit": q.unit,
                }),
            );
        }
        let marginals = s.radix.as_ref().map(|_| {
            let mut m = serde_json::Map::new();
            for (a, cells) in spec.axes.iter().zip(&s.cells) {
                let mut per = serde_json::Map::new();
                per.insert("values".into(), serde_json::json!(a.values));
                for (qi, q) in QUANTITIES.iter().enumerate() {
                    let mean: Vec<serde_json::Value> =
                        cells.iter().map(|c| num(c[qi].mean())).collect();
                    let max: Vec<serde_json::Value> =
                        cells.iter().map(|c| num(c[qi].max)).collect();
                    let imax: Vec<serde_json::Value> = cells
                        .iter()
                        .map(|c| match c[qi].count {
                            0 => serde_json::Value::Null,
                            _ => c[qi].index_of_max.into(),
                        })
                        .collect();
                    per.insert(
                        q.name.into(),
                        serde_json::json!({"mean": mean, "max": max, "index_of_max": imax}),
                    );
                }
                per.insert(
                    "valid_rows".into(),
                    serde_json::json!(cells
                        .iter()
                        .map(|c| c.first().map_or(0, |c| c.count))
                        .collect::<Vec<_>>()),
                );
                m.insert(a.name().into(), serde_json::Value::Object(per));
            }
            serde_json::Value::Object(m)
        });
        Some(serde_json::json!({
            "rows": s.rows,
            "invalid_rows": s.invalid,
            "outputs": outputs,
            "marginals": marginals,
        }))
    }

    /// Writes the finished reductions into `dir` (`top.csv`, `pareto.csv`, `summary.json`, and
    /// `reductions.json` describing the run), each file atomically; returns the files written.
    pub fn write(
        &self,
        spec: &Spec,
        dir: &Path,
        record: serde_json::Value,
    ) -> Result<Vec<PathBuf>, Error> {
        let mut files = Vec::new();
        let row_labels = || {
            self.columns.names[1..]
                .iter()
                .zip(&self.columns.units[1..])
                .map(|(n, u)| io::csv::label(n, u))
                .collect::<Vec<_>>()
        };
        if let (Some(top), Some(by)) = (&self.top, &self.by) {
            let mut head = vec![
                "rank".to_string(),
                "index".to_string(),
                format!("{} {}", if top.minimize { "min" } else { "max" }, by.text),
            ];
            head.extend(row_labels());
            let mut text = csv_line(&head);
            let mut line = String::new();
            for (r, t) in top.sorted().iter().enumerate() {
                csv_row(
                    &mut line,
                    &[(r + 1) as u64, t.index],
                    &[t.key],
                    &t.row,
                    self.single,
                );
                text.push_str(&line);
            }
            let p = dir.join("top.csv");
            io::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))?;
            files.push(p);
        }
        if self.front.is_some() {
            let mut head = vec!["index".to_string()];
            for o in &self.objectives {
                head.push(format!(
                    "{}:{}",
                    if o.maximize { "max" } else { "min" },
                    o.expr.text
                ));
            }
            head.extend(row_labels());
            let mut text = csv_line(&head);
            let mut line = String::new();
            for p in self.front_points() {
                let obj: Vec<f64> = p
                    .obj
                    .iter()
                    .zip(&self.objectives)
                    .map(|(v, o)| if o.maximize { -v } else { *v })
                    .collect();
                csv_row(&mut line, &[p.index], &obj, &p.row, self.single);
                text.push_str(&line);
            }
            let p = dir.join("pareto.csv");
            io::write_atomic(&p, text.as_bytes()).map_err(Error::write(&p))?;
            files.push(p);
        }
        if let Some(js) = self.summary_json(spec) {
            let p = dir.join("summary.json");
            io::write_atomic(&p, io::json_pretty(&js).as_bytes()).map_err(Error::write(&p))?;
            files.push(p);
        }
        let p = dir.join("reductions.json");
        let js = serde_json::json!({
            "spec_source": spec.source,
            "spec": spec.text,
            "request": self.request.describe(),
            "rows": self.rows,
            "invalid_rows": self.invalid,
            "kept_rows": self.keep.as_ref().map(|_| self.kept_rows),
            "pareto_points": self.front.as_ref().map(|f| f.points.len()),
            "run": record,
        });
        io::write_atomic(&p, io::json_pretty(&js).as_bytes()).map_err(Error::write(&p))?;
        files.push(p);
        Ok(files)
    }
}

/// A finite number as JSON, else null.
fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        x.into()
    } else {
        serde_json::Value::Null
    }
}

/// One CSV line: integers, then numbers in full, then a row's numbers (as f32 when `single`:
/// the shortest text that reads back to the value the backend computed).
fn csv_row(line: &mut String, ints: &[u64], full: &[f64], row: &[f64], single: bool) {
    use std::fmt::Write as _;
    let mut tail = String::new();
    io::csv::row_line(&mut tail, row.iter().copied(), single);
    line.clear();
    for i in ints {
        let _ = write!(line, "{i},");
    }
    for v in full {
        let _ = write!(line, "{v},");
    }
    line.push_str(&tail);
}

/// A CSV header line.
fn csv_line(cols: &[String]) -> String {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(cols);
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The kept rows' file (`kept.csv`), streamed to a temporary name and renamed when complete.
pub struct KeptWriter {
    path: PathBuf,
    temp: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
    line: String,
    width: usize,
    single: bool,
}

impl KeptWriter {
    pub fn create(dir: &Path, columns: &Columns, single: bool) -> Result<KeptWriter, Error> {
        let path = dir.join("kept.csv");
        let temp = io::temp_path(&path);
        let err = Error::write(&path);
        let f = std::fs::File::create(&temp).map_err(err)?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, f);
        let head = io::csv::header(&columns.names, &columns.units).map_err(err)?;
        out.write_all(&head).map_err(err)?;
        Ok(KeptWriter {
            path,
            temp,
            out,
            line: String::new(),
            width: columns.names.len(),
            single,
        })
    }
    /// Appends kept rows (`index` first, as [`Reducer::take_kept`] gives them).
    pub fn write(&mut self, rows: &[f64]) -> Result<(), Error> {
        for r in rows.chunks_exact(self.width) {
            csv_row(&mut self.line, &[r[0] as u64], &[], &r[1..], self.single);
            self.out
                .write_all(self.line.as_bytes())
                .map_err(Error::write(&self.path))?;
        }
        Ok(())
    }
    /// Syncs and renames into place.
    pub fn finish(mut self) -> Result<PathBuf, Error> {
        let err = Error::write(&self.path);
        self.out.flush().map_err(err)?;
        self.out.get_ref().sync_all().map_err(err)?;
        std::fs::rename(&self.temp, &self.path).map_err(err)?;
        Ok(self.path)
    }
    /// Gives up: removes the temporary file.
    pub fn abandon(self) {
        let _ = std::fs::remove_file(&self.temp);
    }
}
