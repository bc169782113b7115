//! Reductions of a sweep's row stream, so that a question about a design space needs no dense
//! map on disk: `--keep EXPR` (a filter, [`keep`]), `--top K --by EXPR` ([`topk`]), `--pareto`
//! ([`pareto`]) and `--summary` ([`summary`]); and Sobol' sensitivity indices accumulated
//! in-stream over Saltelli's design ([`sensitivity`]).
//!
//! Each kind of reduction is a file of this module implementing [`Reduction`] and one line of
//! the registry below ([`KINDS`]); the request's keys (the spec's `[output]` keys and the
//! `sweep` flags), the files of a reduced folder ([`files`]) and the sentences naming the
//! reductions ([`kind_flags`]) all follow from it.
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
pub mod keep;
mod kind;
pub mod pareto;
#[macro_use]
mod registry;
mod request;
pub mod sensitivity;
mod state;
pub mod summary;
pub mod topk;

pub use error::Error;
pub use keep::KeptWriter;
pub use kind::{Chunk, Context, Folder, Key, Kind, Reduction, Row, Sees, Takes};
use request::Field;
pub use request::Value;
pub use state::write_merged;

use crate::io;
use crate::spec::{keys::key_line, Spec};
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

// The registry: every kind of reduction, one line each: its file's [`Reduction`], and its request
// keys (its `Reduction::KEYS`, the first naming the kind) with the types that hold them
// (`Option<String>` for text, `Option<usize>` for a count, `bool` for a switch). A new kind is its
// file and a line here. The kinds take each row in this order: `keep` first, so that the kinds
// after it see only the rows it keeps.
reductions! {
    keep::Keep { keep: Option<String> },
    topk::Top { top: Option<usize>, by: Option<String>, min: bool },
    pareto::Front { pareto: Option<String> },
    summary::Summarize { summary: bool },
}

/// The file recording a reduced sweep: its spec, request, run and counts.
pub const RECORD: &str = "reductions.json";

/// Every request key, kind by kind.
pub fn keys() -> impl Iterator<Item = &'static Key> {
    KINDS.iter().flat_map(|k| k.keys)
}

/// The files a reduced sweep may write: the kinds', then [`RECORD`].
pub fn files() -> impl Iterator<Item = &'static str> {
    KINDS.iter().flat_map(|k| k.files).copied().chain([RECORD])
}

/// The flags asking for a reduction, as sentences name them: `--keep, --top, --pareto or
/// --summary`.
pub fn kind_flags() -> String {
    let flags: Vec<String> = KINDS.iter().map(|k| format!("--{}", k.name())).collect();
    match flags.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// The kinds' files, as sentences list them: `kept.csv, top.csv, pareto.csv, summary.json`.
pub fn kind_files() -> String {
    let files: Vec<&str> = KINDS.iter().flat_map(|k| k.files).copied().collect();
    files.join(", ")
}

/// The `[output]` keys in the format of the spec's other keys, for `flapsweep params`
/// ([`crate::spec::key_reference`]).
pub fn key_reference() -> String {
    keys().map(|k| key_line(&k.spec_key())).collect()
}

/// The columns a reduction sees: `index`, then the sweep's row (axes, [`QUANTITIES`](crate::core::model::QUANTITIES), `valid`).
#[derive(Clone, Debug)]
pub struct Columns {
    pub names: Vec<String>,
    pub units: Vec<String>,
    pub n_axes: usize,
}

impl Columns {
    /// `index`, then the sweep's columns ([`io::sidecar::columns`]).
    pub fn of(spec: &Spec) -> Columns {
        let (row_names, row_units) = io::sidecar::columns(spec);
        let names = std::iter::once("index".to_string())
            .chain(row_names)
            .collect();
        let units = std::iter::once(String::new()).chain(row_units).collect();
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

/// Orders finite values as numbers: unlike `total_cmp` alone, −0 and +0 tie.
fn numeric_cmp(a: f64, b: f64) -> Ordering {
    (a + 0.0).total_cmp(&(b + 0.0))
}

impl Reducer {
    /// Reduces the rows of combinations `start ..` (whole rows of [`Columns::row_width`]).
    pub fn feed(&mut self, start: u64, rows: &[f64]) {
        let width = self.columns.row_width();
        let mut ext = std::mem::take(&mut self.ext);
        for (i, row) in rows.chunks_exact(width).enumerate() {
            let index = start + i as u64;
            let valid = row[width - 1] != 0.0;
            self.rows += 1;
            if !valid {
                self.invalid += 1;
                continue;
            }
            ext[0] = index as f64;
            ext[1..].copy_from_slice(row);
            self.take(&Row {
                index,
                columns: &ext,
            });
        }
        self.ext = ext;
        self.end_chunk(&Chunk { start, rows, width });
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

    /// Takes in another part's reductions (same spec and request, disjoint combinations).
    /// Kept rows are not merged: each part streams its own. Rows are written as f32 only when
    /// both parts' are.
    pub fn merge(&mut self, o: Reducer) {
        self.single &= o.single;
        self.rows += o.rows;
        self.invalid += o.invalid;
        self.merge_kinds(o);
    }

    /// Writes the finished reductions into `dir` (each kind's files, then [`RECORD`] describing
    /// the run), each file atomically; returns the files written.
    pub fn write(
        &self,
        spec: &Spec,
        dir: &Path,
        record: serde_json::Value,
    ) -> Result<Vec<PathBuf>, Error> {
        let folder = Folder {
            dir,
            spec,
            columns: &self.columns,
            single: self.single,
            rows: self.rows,
            invalid: self.invalid,
        };
        let mut files = self.write_kinds(&folder)?;
        let mut js = serde_json::json!({
            "spec_source": spec.source,
            "spec": spec.text,
            "request": self.request.describe(),
            "rows": self.rows,
            "invalid_rows": self.invalid,
            "run": record,
        });
        for (name, count) in self.counts() {
            js[name] = count;
        }
        files.push(folder.json(RECORD, &js)?);
        Ok(files)
    }
}

/// One CSV line: integers, then numbers in full, then a row's numbers (as f32 when `single`:
/// the shortest text that reads back to the value the backend computed).
fn csv_row(line: &mut String, ints: &[u64], full: &[f64], row: &[f64], single: bool) {
    use std::fmt::Write as _;
    line.clear();
    for i in ints {
        let _ = write!(line, "{i},");
    }
    for v in full {
        let _ = write!(line, "{v},");
    }
    io::csv::push_row(line, row.iter().copied(), single);
}
