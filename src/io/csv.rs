//! CSV tables: a header of `name [unit]` labels, then one line of numbers per row in Rust's
//! shortest round-trip form.

use std::fmt::Write as _;

/// A column's header label: `name [unit]`, or the bare name for a unitless column.
pub fn label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The header line (with its newline) of `name [unit]` labels, quoted as CSV requires.
pub fn header(names: &[String], units: &[String]) -> std::io::Result<Vec<u8>> {
    let cols: Vec<String> = names.iter().zip(units).map(|(n, u)| label(n, u)).collect();
    header_line(&cols)
}

/// A header line (with its newline) of these labels, quoted as CSV requires.
pub fn header_line(labels: &[String]) -> std::io::Result<Vec<u8>> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    w.write_record(labels).map_err(std::io::Error::other)?;
    w.into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))
}

/// One row as a CSV line (with its newline) into `line`. Numbers are written in Rust's shortest
/// round-trip form (of the f32 value when `single`), so the text is exact and deterministic.
pub fn row_line(line: &mut String, row: impl Iterator<Item = f64>, single: bool) {
    line.clear();
    push_row(line, row, single);
}

/// [`row_line`] appended to what `line` holds.
pub fn push_row(line: &mut String, row: impl Iterator<Item = f64>, single: bool) {
    for (i, v) in row.enumerate() {
        if i > 0 {
            line.push(',');
        }
        if single {
            let _ = write!(line, "{}", v as f32);
        } else {
            let _ = write!(line, "{v}");
        }
    }
    line.push('\n');
}
