//! What can end a run with an error.

use crate::{backend, io, reduce};
use std::fmt;

/// A run's error. Every message names the output and says what of it was kept.
#[derive(Debug)]
pub enum Error {
    /// The backend could not run the spec (before any row was made).
    Backend(backend::Error),
    /// The device failed mid-run; `kept` ends the message with what was kept and how to go on
    /// ("; no rows were saved", ". 1024 of 4096 rows are saved; `--resume` continues from there").
    Interrupted { cause: backend::Error, kept: String },
    /// The output cannot be used as asked: it exists (no `--force`), another run holds it,
    /// `--resume` finds another spec's rows, the output is of the wrong kind.
    Refused(String),
    /// Reading or writing the output failed (the message names the file and what is kept).
    Output(String),
    /// The output could not be taken or read (locked by another run, exists, not a sweep's).
    Io(io::Error),
    /// The reductions could not be written.
    Reduce(reduce::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Backend(e) => e.fmt(f),
            Error::Interrupted { cause, kept } => write!(f, "{cause}{kept}"),
            Error::Refused(m) | Error::Output(m) => f.write_str(m),
            Error::Io(e) => e.fmt(f),
            Error::Reduce(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Backend(e) | Error::Interrupted { cause: e, .. } => Some(e),
            Error::Io(e) => Some(e),
            Error::Reduce(e) => Some(e),
            Error::Refused(_) | Error::Output(_) => None,
        }
    }
}

impl From<backend::Error> for Error {
    fn from(e: backend::Error) -> Error {
        Error::Backend(e)
    }
}

impl From<io::Error> for Error {
    fn from(e: io::Error) -> Error {
        Error::Io(e)
    }
}

impl From<reduce::Error> for Error {
    fn from(e: reduce::Error) -> Error {
        Error::Reduce(e)
    }
}
