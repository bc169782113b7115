//! What a kind of reduction is ([`Reduction`]): its request keys ([`Key`]), its files, the rows it
//! sees, and how it builds itself, takes rows, merges, saves its state and writes its files. Each
//! kind is one file of this module and one line of the registry ([`super::KINDS`]), from which
//! the `[output]` keys, the flags, the folder's files and the sentences naming the reductions
//! are all derived.

use super::expr::{Expr, Type};
use super::{csv_row, Columns, Error, Request, Value};
use crate::io;
use crate::spec::{self, keys, Spec};
use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// One request key of a kind: the `[output]` key `name` and the flag `--name`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub name: &'static str,
    pub takes: Takes,
    /// The flag's help (`sweep --help`, `slurm --help`).
    pub help: &'static str,
    /// What the `[output]` key does (`flapsweep params`).
    pub doc: &'static str,
}

/// What a key takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Takes {
    /// A string (an expression): `value` names the flag's value, `words` say what it is in
    /// `flapsweep params`.
    Text {
        value: &'static str,
        words: &'static str,
    },
    /// A whole number ≥ 1: `value` names the flag's value, `what` says what it counts.
    Count {
        value: &'static str,
        what: &'static str,
    },
    /// `true` or `false`: a flag without a value.
    Switch,
}

impl Takes {
    /// An `[output]` value as this key's (`None`: of another kind).
    pub(super) fn read(&self, v: &spec::output::Value) -> Option<Value> {
        use spec::output::Value as Toml;
        match (self, v) {
            (Takes::Text { .. }, Toml::String(s)) => Some(Value::Text(s.clone())),
            (Takes::Count { .. }, Toml::Integer(k)) if *k >= 1 => Some(Value::Count(*k as usize)),
            (Takes::Switch, Toml::Bool(b)) => Some(Value::Switch(*b)),
            _ => None,
        }
    }

    /// What a value must be, as the spec's error says it: `a string (an expression)`.
    pub(super) fn wants(&self) -> String {
        match self {
            Takes::Text { .. } => "a string (an expression)".into(),
            Takes::Count { what, .. } => format!("a whole number ≥ 1 ({what})"),
            Takes::Switch => "true or false".into(),
        }
    }
}

impl Key {
    /// The key as the spec's key table lists it (`flapsweep params`).
    pub fn spec_key(&self) -> keys::Key {
        let (takes, default) = match self.takes {
            Takes::Text { words, .. } => (keys::Takes::Words(words), keys::DefaultValue::None),
            Takes::Count { .. } => (
                keys::Takes::Whole {
                    min: 1,
                    max: keys::NO_MAX,
                },
                keys::DefaultValue::None,
            ),
            Takes::Switch => (keys::Takes::Bool, keys::DefaultValue::Toml("false")),
        };
        keys::Key {
            table: "output",
            name: self.name,
            takes,
            default,
            doc: self.doc,
        }
    }
}

/// A kind of reduction, as the registry lists it.
#[derive(Clone, Copy, Debug)]
pub struct Kind {
    /// Its request keys: the first names it.
    pub keys: &'static [Key],
    /// The files it writes into the reduced folder.
    pub files: &'static [&'static str],
}

impl Kind {
    /// The registry's entry of `R`.
    pub const fn of<R: Reduction>() -> Kind {
        Kind {
            keys: R::KEYS,
            files: R::FILES,
        }
    }

    /// Its name: its first key.
    pub fn name(&self) -> &'static str {
        self.keys[0].name
    }
}

/// The rows a kind takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sees {
    /// Every valid row, whatever the filters before it hold back.
    AllValid,
    /// The valid rows that the kinds before it in the registry pass on: a filter
    /// ([`Reduction::take`] returning false) holds a row back from the kinds after it.
    Passed,
}

/// A kind of reduction: one file of this module, one line of the registry.
pub trait Reduction: Clone + std::fmt::Debug + Sized {
    /// Its request keys (fields of [`Request`] of the same names): the first names the kind,
    /// and giving it asks for the kind ([`Request::any`]); the others qualify it.
    const KEYS: &'static [Key];
    /// The files it writes into the reduced folder.
    const FILES: &'static [&'static str];
    /// The rows it takes.
    const SEES: Sees;
    /// How a saved state is damaged that holds this kind where the request asks for none, or
    /// none where it asks for one ([`Error::BadState`]).
    const UNLIKE: &'static str;
    /// What it saves ([`super::State`]), to be loaded and merged exactly.
    type State: Clone + std::fmt::Debug + Serialize + DeserializeOwned;

    /// The kind as `request` asks for it over `cx`'s rows (`None`: not asked for), its
    /// expressions compiled; refuses a value, or keys that do not go together.
    fn new(request: &Request, cx: &Context<'_>) -> Result<Option<Self>, Error>;
    /// Takes a valid row; false holds it back from the kinds after it ([`Sees::Passed`]).
    fn take(&mut self, row: &Row<'_>) -> bool;
    /// After the rows of `chunk`, for work a kind defers to the end of each chunk.
    fn end_chunk(&mut self, _chunk: &Chunk<'_>) {}
    /// Takes in another part's (same request, disjoint combinations), exactly.
    fn merge(&mut self, other: Self);
    /// Its state so far.
    fn state(&self) -> Self::State;
    /// Loads a saved state into a kind just made; refused when it does not fit.
    fn load(&mut self, state: Self::State, columns: &Columns) -> Result<(), Error>;
    /// Writes its files into `folder`, returning them (a file streamed as rows come, as
    /// `kept.csv`, is not written here).
    fn write(&self, folder: &Folder<'_>) -> Result<Vec<PathBuf>, Error>;
    /// Its counts in `reductions.json` (null where `this`, the kind asked for, is `None`).
    fn counts(_this: Option<&Self>) -> Vec<(&'static str, serde_json::Value)> {
        Vec::new()
    }
    /// What it says of its result when the sweep ends (`372 kept`).
    fn said(&self) -> Option<String> {
        None
    }
}

/// What a kind is made for: the spec and its rows' columns.
pub struct Context<'a> {
    pub spec: &'a Spec,
    pub columns: &'a Columns,
}

impl Context<'_> {
    /// Compiles the expression `text` of `flag` over the columns ([`Columns::expression_names`]).
    pub fn compile(&self, flag: &'static str, text: &str, want: Type) -> Result<Expr, Error> {
        Expr::compile(text, self.columns.expression_names(), want)
            .map_err(|error| Error::Expr { flag, error })
    }
}

/// One valid row as a kind takes it.
pub struct Row<'a> {
    /// Its combination.
    pub index: u64,
    /// `index`, then the sweep's row (axes, quantities, `valid`): what an expression reads.
    pub columns: &'a [f64],
}

impl<'a> Row<'a> {
    /// The sweep's row (without `index`).
    pub fn values(&self) -> &'a [f64] {
        &self.columns[1..]
    }
}

/// The rows of combinations `start ..` just taken, `width` values each.
pub struct Chunk<'a> {
    pub start: u64,
    pub rows: &'a [f64],
    pub width: usize,
}

impl<'a> Chunk<'a> {
    /// The row of combination `index` (of this chunk).
    pub fn row(&self, index: u64) -> &'a [f64] {
        let i = (index - self.start) as usize;
        &self.rows[i * self.width..(i + 1) * self.width]
    }
}

/// The folder a kind writes its files into, and how.
pub struct Folder<'a> {
    pub dir: &'a Path,
    pub spec: &'a Spec,
    pub columns: &'a Columns,
    /// The rows are f32 values (written as such).
    pub single: bool,
    /// Rows seen, and of them invalid.
    pub rows: u64,
    pub invalid: u64,
}

impl Folder<'_> {
    /// The CSV labels (`name [unit]`) of a row's columns, to follow a kind's own in a header.
    pub fn row_labels(&self) -> Vec<String> {
        let c = self.columns;
        c.names[1..]
            .iter()
            .zip(&c.units[1..])
            .map(|(n, u)| io::csv::label(n, u))
            .collect()
    }

    /// One CSV line into `line`: integers, then numbers in full, then a row's numbers.
    pub fn line(&self, line: &mut String, ints: &[u64], full: &[f64], row: &[f64]) {
        csv_row(line, ints, full, row, self.single);
    }

    /// Writes the CSV file `name`: the header `head`, then `lines`, atomically.
    pub fn csv(&self, name: &str, head: &[String], lines: &str) -> Result<PathBuf, Error> {
        let p = self.dir.join(name);
        let mut bytes = io::csv::header_line(head).map_err(Error::write(&p))?;
        bytes.extend_from_slice(lines.as_bytes());
        self.file(name, &bytes)
    }

    /// Writes the JSON file `name`, atomically.
    pub fn json(&self, name: &str, js: &serde_json::Value) -> Result<PathBuf, Error> {
        self.file(name, io::json_pretty(js).as_bytes())
    }

    fn file(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, Error> {
        let p = self.dir.join(name);
        io::write_atomic(&p, bytes).map_err(Error::write(&p))?;
        Ok(p)
    }
}
