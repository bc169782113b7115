//! Why a run cannot be planned. Opening the backend and running are not planning: their errors
//! stay `backend::Error` and `run::Error` (gathered in `crate::Error`), never wrapped here.

use crate::{io, reduce};
use std::fmt;

/// A request that cannot run as asked.
#[derive(Debug)]
pub enum Error {
    /// An argument out of range, a combination of options that does not go together, an output
    /// of the wrong kind: the message names the option and what is allowed.
    Invalid(String),
    /// The output is there and may not be replaced (no `--force`), or is not writable.
    Refused(String),
    /// The reductions asked for do not compile against the spec's columns.
    Reduce(reduce::Error),
    /// The output or an input could not be used (it exists, it is of the wrong kind).
    Io(io::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid(m) | Error::Refused(m) => f.write_str(m),
            Error::Reduce(e) => e.fmt(f),
            Error::Io(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            Error::Reduce(e) => Some(e),
            Error::Invalid(_) | Error::Refused(_) => None,
        }
    }
}
