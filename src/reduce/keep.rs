//! `--keep EXPR`: a filter. The valid rows where the condition holds are kept, streamed out as
//! `kept.csv` ([`KeptWriter`]; a sharded sweep's parts each stream their own, joined in index
//! order), and only they go on to the kinds after it (the top K and the front).

use super::expr::{Expr, Type};
use super::{
    csv_row, Columns, Context, Error, Folder, Key, Reducer, Reduction, Request, Row, Sees, Takes,
};
use crate::io;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The file of the kept rows.
pub const FILE: &str = "kept.csv";

/// The filter, and the rows it kept.
#[derive(Clone, Debug)]
pub struct Keep {
    pub expr: Expr,
    /// Rows kept.
    pub rows: u64,
    /// Kept rows (with their index first) not yet taken by [`Reducer::take_kept`].
    kept: Vec<f64>,
}

impl Reduction for Keep {
    const KEYS: &'static [Key] = &[Key {
        name: "keep",
        takes: Takes::Text {
            value: "EXPR",
            words: "a string, an expression",
        },
        help:
            "Reduce as the sweep streams (no dense map; `--out` is then a folder): write only the \
rows where this condition on outputs and swept parameters holds, to kept.csv (--top and --pareto \
then rank only these rows; --summary describes all). Arithmetic, comparisons, `&& || !`, abs sqrt \
min max: \"lift_mean > 2e-5 && power_mean / lift_mean < 0.3\"",
        doc: "write only the rows where this condition holds (sweep --keep)",
    }];
    const FILES: &'static [&'static str] = &[FILE];
    const SEES: Sees = Sees::Passed;
    const UNLIKE: &'static str = "kept rows where none are asked, or none";
    /// The rows kept (the rows themselves are in the part's `kept.csv`).
    type State = u64;

    fn new(request: &Request, cx: &Context<'_>) -> Result<Option<Keep>, Error> {
        let Some(text) = &request.keep else {
            return Ok(None);
        };
        Ok(Some(Keep {
            expr: cx.compile("--keep", text, Type::Bool)?,
            rows: 0,
            kept: Vec::new(),
        }))
    }

    fn take(&mut self, row: &Row<'_>) -> bool {
        if !self.expr.holds(row.columns) {
            return false;
        }
        self.kept.extend_from_slice(row.columns);
        self.rows += 1;
        true
    }

    /// Kept rows are not merged: each part streams its own.
    fn merge(&mut self, other: Keep) {
        self.rows += other.rows;
    }

    fn state(&self) -> u64 {
        self.rows
    }

    fn load(&mut self, rows: u64, _: &Columns) -> Result<(), Error> {
        self.rows = rows;
        Ok(())
    }

    /// Nothing: `kept.csv` is streamed as the rows come ([`KeptWriter`]).
    fn write(&self, _: &Folder<'_>) -> Result<Vec<PathBuf>, Error> {
        Ok(Vec::new())
    }

    fn counts(this: Option<&Keep>) -> Vec<(&'static str, serde_json::Value)> {
        vec![("kept_rows", this.map(|k| k.rows).into())]
    }

    fn said(&self) -> Option<String> {
        Some(format!("{} kept", self.rows))
    }
}

impl Reducer {
    /// The rows kept since the last call (each `index` then the row), for streaming out.
    pub fn take_kept(&mut self) -> Vec<f64> {
        self.keep
            .as_mut()
            .map_or_else(Vec::new, |k| std::mem::take(&mut k.kept))
    }

    /// Rows kept so far (0 without `--keep`).
    pub fn kept_rows(&self) -> u64 {
        self.keep.as_ref().map_or(0, |k| k.rows)
    }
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
        let path = dir.join(FILE);
        let temp = io::temp_path(&path);
        let err = Error::write(&path);
        let f = io::create_new(&temp).map_err(err)?;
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
    /// Appends rows already written as this file's lines (another part's, after its header).
    pub fn append(&mut self, lines: &mut impl std::io::Read) -> Result<(), Error> {
        std::io::copy(lines, &mut self.out)
            .map(drop)
            .map_err(Error::write(&self.path))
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
