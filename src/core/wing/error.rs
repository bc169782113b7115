//! What can go wrong building a wing: an unknown preset, a wing CSV that cannot be read or
//! parsed, or a field of the wing or its axis line out of its range.

use super::PRESETS;
use std::fmt;
use std::path::PathBuf;

/// Why a wing (or its axis line) was refused.
#[derive(Debug)]
pub enum WingError {
    /// [`Wing::preset`](super::Wing::preset) got a name outside [`PRESETS`].
    UnknownPreset { name: String },
    /// A wing CSV that cannot be read.
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A wing CSV with only comments and blank lines.
    NoHeader { path: PathBuf },
    /// A wing CSV whose first line (`line`, text `found`) is not an accepted header.
    BadHeader {
        path: PathBuf,
        line: usize,
        found: String,
    },
    /// A data row of a wing CSV that is no knot; `problem` says why.
    Row {
        path: PathBuf,
        line: usize,
        problem: String,
    },
    /// A wing CSV whose knots make no valid wing (`error` is the wing's own).
    Knots {
        path: PathBuf,
        error: Box<WingError>,
    },
    /// A field of wing `wing` out of its range: `field` names it (`knots` for the table of a
    /// piecewise-linear planform), `message` gives the field, its value and the allowed range.
    OutOfRange {
        wing: String,
        field: &'static str,
        message: String,
    },
    /// A field of an [`AxisLine`](super::AxisLine) out of its range, as [`WingError::OutOfRange`].
    Axis {
        field: &'static str,
        message: String,
    },
}

impl fmt::Display for WingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WingError::UnknownPreset { name } => write!(
                f,
                "unknown wing preset \"{name}\": valid names are {}",
                PRESETS.join(", ")
            ),
            WingError::Unreadable { path, source } => {
                write!(f, "{}: cannot read: {source}", path.display())
            }
            WingError::NoHeader { path } => write!(
                f,
                "{}: no header line `r_m,chord_m` or `r_mm,chord_mm`",
                path.display()
            ),
            WingError::BadHeader { path, line, found } => write!(
                f,
                "{}: line {line}: header must be `r_m,chord_m` or `r_mm,chord_mm`, optionally \
                 with a third column `x_le_m` (`x_le_mm`) in the same unit, found `{found}`",
                path.display()
            ),
            WingError::Row {
                path,
                line,
                problem,
            } => write!(f, "{}: line {line}: {problem}", path.display()),
            WingError::Knots { path, error } => write!(f, "{}: {error}", path.display()),
            WingError::OutOfRange { wing, message, .. } => write!(f, "wing \"{wing}\": {message}"),
            WingError::Axis { message, .. } => write!(f, "axis {message}"),
        }
    }
}

impl std::error::Error for WingError {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each variant's text, word for word (the spec layer and the CLI print them as they are).
    #[test]
    fn messages_word_for_word() {
        let path = PathBuf::from("w.csv");
        let cases = [
            (
                WingError::UnknownPreset { name: "x".into() },
                "unknown wing preset \"x\": valid names are robofly, mfi, drosophila",
            ),
            (
                WingError::NoHeader { path: path.clone() },
                "w.csv: no header line `r_m,chord_m` or `r_mm,chord_mm`",
            ),
            (
                WingError::BadHeader {
                    path: path.clone(),
                    line: 2,
                    found: "r,c".into(),
                },
                "w.csv: line 2: header must be `r_m,chord_m` or `r_mm,chord_mm`, optionally with \
                 a third column `x_le_m` (`x_le_mm`) in the same unit, found `r,c`",
            ),
            (
                WingError::Knots {
                    path,
                    error: Box::new(WingError::OutOfRange {
                        wing: "w".into(),
                        field: "knots",
                        message: "planform PiecewiseLinear area = 0 m² must be > 0".into(),
                    }),
                },
                "w.csv: wing \"w\": planform PiecewiseLinear area = 0 m² must be > 0",
            ),
            (
                WingError::Axis {
                    field: "point_m",
                    message: "point_m = [NaN, 0.0] must be finite (metres)".into(),
                },
                "axis point_m = [NaN, 0.0] must be finite (metres)",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
        }
    }
}
