//! What can go wrong loading a force map or looking it up: its files ([`Error::Io`],
//! [`Error::NoSidecar`]), a query outside the grid ([`Error::OutOfRange`]), a point of a batch
//! ([`Error::Point`]), or a query, option or map that cannot be used ([`Error::Invalid`]). Each
//! displays as the message the command line prints.

use crate::io;
use std::fmt;
use std::path::PathBuf;

/// An error of the table layer.
#[derive(Debug)]
pub enum Error {
    /// The map's files could not be read, or are not a grid sweep's output.
    Io(io::Error),
    /// The map `map` has no readable sidecar `sidecar`.
    NoSidecar {
        map: PathBuf,
        sidecar: PathBuf,
        source: std::io::Error,
    },
    /// `value` of axis `axis` lies outside the map's `lo … hi` (pass `clamp` to use the edge);
    /// `range` is the axis as messages describe it ([`super::MapAxis::describe`]).
    OutOfRange {
        axis: String,
        value: f64,
        lo: f64,
        hi: f64,
        range: String,
    },
    /// Point `index` (1-based) of a batch failed.
    Point { index: usize, source: Box<Error> },
    /// A query, option or map that cannot be used: an unknown axis or column, a value that is not
    /// a number or not a node, a missing axis, axes that are not increasing, …
    Invalid(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => e.fmt(f),
            Error::NoSidecar {
                map,
                sidecar,
                source,
            } => write!(
                f,
                "{}: cannot read the sidecar {} ({source}); a force map is the .npy + .json pair that `flapsweep sweep` writes",
                map.display(),
                sidecar.display()
            ),
            Error::OutOfRange {
                axis, value, range, ..
            } => write!(
                f,
                "{axis}={value} is outside the map: {range}"
            ),
            Error::Point { index, source } => write!(f, "point {index}: {source}"),
            Error::Invalid(m) => f.write_str(m),
        }
    }
}

impl Error {
    /// What `table query` adds to a value outside the map: its `--clamp` (the commands without
    /// one, `table invert` and `plot`, do not suggest it).
    pub fn clamp_hint(&self) -> &'static str {
        match self {
            Error::OutOfRange { .. } => "; pass --clamp to use the nearest edge",
            Error::Point { source, .. } => source.clamp_hint(),
            _ => "",
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            Error::NoSidecar { source, .. } => Some(source),
            Error::Point { source, .. } => Some(source.as_ref()),
            Error::OutOfRange { .. } | Error::Invalid(_) => None,
        }
    }
}

impl From<io::Error> for Error {
    fn from(e: io::Error) -> Error {
        Error::Io(e)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{ForceMap, MapAxis};

    /// A value outside the grid, in a batch: the text tests/table.rs greps (`a=3.5`, `1 … 3`,
    /// `--clamp`), after the point's number.
    #[test]
    fn out_of_range_displays_as_todays_message() {
        let a = MapAxis {
            name: "a".into(),
            unit: String::new(),
            values: vec![1.0, 2.0, 3.0],
            log: false,
            choices: None,
            categorical: false,
        };
        let m = ForceMap::new(
            vec![a],
            vec![("a".into(), String::new())],
            vec![1.0, 2.0, 3.0],
        )
        .unwrap();
        let e = m.interpolate_batch(&[2.0, 3.5], false).unwrap_err();
        assert!(
            matches!(&e, super::Error::Point { index: 2, source } if matches!(**source, super::Error::OutOfRange { value: 3.5, .. })),
            "{e:?}"
        );
        assert_eq!(
            format!("{e}{}", e.clamp_hint()),
            "point 2: a=3.5 is outside the map: a (1 … 3, 3 nodes); pass --clamp to use the nearest edge"
        );
        // Without the hint for the commands that have no --clamp.
        assert!(!e.to_string().contains("--clamp"), "{e}");
    }
}
