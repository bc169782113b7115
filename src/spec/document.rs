//! The spec as a TOML document: the parse context ([`Ctx`]) that turns byte spans into
//! `file:line:col` errors, the check of the top-level sections, "did you mean" suggestions, and
//! the value helpers every section parser shares.

use super::{keys, SpecError};
use std::ops::Range;
use std::path::PathBuf;
use toml_edit::{ImDocument, Item, Table, TableLike, Value};

/// The spec being parsed: its name for errors, its text for line numbers, its folder for
/// relative paths.
pub(super) struct Ctx<'a> {
    pub file: &'a str,
    pub text: &'a str,
    pub dir: PathBuf,
}

impl Ctx<'_> {
    /// An error at `span` (a byte range of the text), or at no place.
    pub fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.to_string(),
            line: self.place(span),
            message: message.into(),
        }
    }

    /// The line and column where `span` starts.
    pub fn place(&self, span: Option<Range<usize>>) -> Option<(usize, usize)> {
        span.map(|s| line_col(self.text, s.start))
    }

    /// Parses the text as TOML whose top level holds only the sections of [`keys::SECTIONS`],
    /// each a table.
    pub fn document(&self) -> Result<ImDocument<String>, SpecError> {
        let doc = ImDocument::parse(self.text.to_string()).map_err(|e| {
            // toml_edit's message may span lines ("invalid table header\nexpected `.`, `]`"):
            // keep the error to one line.
            let msg: Vec<&str> = e
                .message()
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            // A character TOML keys cannot hold gets only "expected `.`, `=`": name it.
            let at = e.span().and_then(|s| self.text.get(s.start..)?.chars().next());
            let hint = match at {
                Some(c) if !c.is_ascii() => format!(
                    " (`{c}` is not ASCII: a bare key holds only A–Z, a–z, 0–9, `_` and `-`, and every spec key is one of those)"
                ),
                _ => String::new(),
            };
            self.err(e.span(), format!("malformed TOML: {}{hint}", msg.join("; ")))
        })?;
        let root = doc.as_table();
        for (key, item) in root.iter() {
            let known = keys::SECTIONS.contains(&key);
            if item.as_table_like().is_none() && known {
                return Err(self.err(
                    item.span().or(key_span(root, key)),
                    format!(
                        "`{key}` must be a table ([{key}] and its keys below), not {}",
                        show(item)
                    ),
                ));
            }
            if !known {
                return Err(self.err(
                    key_span(root, key),
                    format!(
                        "unknown section `{key}`: allowed are [{}]{}",
                        keys::SECTIONS.join("], ["),
                        suggest(key, keys::SECTIONS.iter().copied())
                    ),
                ));
            }
        }
        Ok(doc)
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The table of a top-level section, if the spec has it.
pub(super) fn section<'t>(root: &'t Table, name: &str) -> Option<&'t dyn TableLike> {
    root.get(name).and_then(|i| i.as_table_like())
}

/// The place of `key`'s name in a table.
pub(super) fn key_span(t: &dyn TableLike, key: &str) -> Option<Range<usize>> {
    t.key(key).and_then(|k| k.span())
}

/// Levenshtein distance, for "did you mean".
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(row[j]).min(cur)
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// Most edits a suggestion may be away: 3, or a third of the key's length for long keys.
fn max_edits(key: &str) -> usize {
    3.max(key.len() / 3)
}

/// The shortest typed prefix that is completed to a longer name.
const MIN_PREFIX: usize = 3;

/// ` (did you mean `x`?)` for the option nearest to `key`, or empty when none is near.
pub(super) fn suggest<'a>(key: &str, options: impl IntoIterator<Item = &'a str>) -> String {
    let options: Vec<&str> = options.into_iter().collect();
    let best = options.iter().map(|o| (distance(key, o), *o)).min();
    match best {
        Some((d, o)) if d <= max_edits(key) => return format!(" (did you mean `{o}`?)"),
        _ => {}
    }
    // A prefix of a longer name ("dickinson" → "dickinson1999").
    let lower = key.to_ascii_lowercase();
    match options
        .iter()
        .find(|o| lower.len() >= MIN_PREFIX && o.starts_with(&lower))
    {
        Some(o) => format!(" (did you mean `{o}`?)"),
        None => String::new(),
    }
}

/// `one of "a", "b", "c"`: the names a categorical key takes.
pub(super) fn one_of(names: &[&str]) -> String {
    format!("one of \"{}\"", names.join("\", \""))
}

/// `"a", "b" or "c"`: the names a string key may take, for "choose …".
pub(super) fn either(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => format!("\"{one}\""),
        [rest @ .., last] => format!("\"{}\" or \"{last}\"", rest.join("\", \"")),
    }
}

/// An item as the spec wrote it (a value), or its kind (a table).
pub(super) fn show(item: &Item) -> String {
    match item {
        Item::Value(v) => v.to_string().trim().to_string(),
        _ => item.type_name().to_string(),
    }
}

/// A string key's value.
pub(super) fn str_value(cx: &Ctx, key: &str, item: &Item) -> Result<String, SpecError> {
    item.as_str().map(str::to_string).ok_or_else(|| {
        cx.err(
            item.span(),
            format!("{key} must be a string, not {}", show(item)),
        )
    })
}

/// A number (an integer is taken as a float).
pub(super) fn num_value(cx: &Ctx, key: &str, v: &Value) -> Result<f64, SpecError> {
    match v {
        Value::Integer(i) => Ok(*i.value() as f64),
        Value::Float(f) => Ok(*f.value()),
        _ => Err(cx.err(
            v.span(),
            format!("{key} must be a number, not {}", v.to_string().trim()),
        )),
    }
}
