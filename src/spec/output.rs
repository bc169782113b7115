//! The spec's `[output]` table: the reductions of a sweep, as written. Its keys are the
//! reductions' own (`crate::reduce`, a later layer, checks them against its registry of kinds);
//! the spec keeps each key with its value and their places in the file, so that the reductions'
//! errors name `file:line:col` as every spec error does ([`Output::unknown`], [`Output::wrong`]).

use super::document::{key_span, show, suggest, Ctx};
use super::SpecError;
use toml_edit::{Item, TableLike};

/// The `[output]` table (empty without one).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Output {
    /// The spec's name, for errors.
    file: String,
    /// The keys in the order the spec gives them.
    pub keys: Vec<Entry>,
}

/// One key of `[output]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub key: String,
    pub value: Value,
    /// The value as the spec wrote it (a table by its kind).
    pub shown: String,
    /// Line and column of the key, and of the value.
    key_at: Option<(usize, usize)>,
    value_at: Option<(usize, usize)>,
}

/// A value of `[output]`, as far as the reductions read one.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    String(String),
    Integer(i64),
    Bool(bool),
    /// A float, a date, an array or a table.
    Other,
}

impl Output {
    /// `unknown key `output.KEY` (did you mean …); allowed are …`, at the key.
    pub fn unknown(&self, entry: &Entry, allowed: &[&str]) -> SpecError {
        let key = &entry.key;
        self.error(
            entry.key_at,
            format!(
                "unknown key `output.{key}`{}; allowed are {}",
                suggest(key, allowed.iter().copied()),
                allowed.join(", ")
            ),
        )
    }

    /// `output.KEY must be WANTS, not VALUE`, at the value.
    pub fn wrong(&self, entry: &Entry, wants: &str) -> SpecError {
        self.error(
            entry.value_at,
            format!("output.{} must be {wants}, not {}", entry.key, entry.shown),
        )
    }

    fn error(&self, line: Option<(usize, usize)>, message: String) -> SpecError {
        SpecError {
            file: self.file.clone(),
            line,
            message,
        }
    }
}

/// `[output]`, or an empty table without it.
pub(super) fn parse(cx: &Ctx, t: Option<&dyn TableLike>) -> Output {
    let keys = t.map_or_else(Vec::new, |t| {
        t.iter()
            .map(|(key, item)| Entry {
                key: key.to_string(),
                value: value(item),
                shown: show(item),
                key_at: cx.place(key_span(t, key)),
                value_at: cx.place(item.span().or(key_span(t, key))),
            })
            .collect()
    });
    Output {
        file: cx.file.to_string(),
        keys,
    }
}

fn value(item: &Item) -> Value {
    if let Some(s) = item.as_str() {
        Value::String(s.to_string())
    } else if let Some(i) = item.as_integer() {
        Value::Integer(i)
    } else if let Some(b) = item.as_bool() {
        Value::Bool(b)
    } else {
        Value::Other
    }
}
