//! What can go wrong exporting a force map: the map itself ([`Error::Map`]), writing the files
//! ([`Error::Io`]), or a request that cannot be met ([`Error::Invalid`], naming the option and
//! what is allowed). Each displays as the message the command line prints.

use crate::{io, table};
use std::fmt;

/// An error of the export layer.
#[derive(Debug)]
pub enum Error {
    /// The map could not be read or looked up.
    Map(table::Error),
    /// An output file could not be written.
    Io(io::Error),
    /// An option that cannot be met: an unknown quantity, a degree the nodes cannot support, an
    /// output name that is not a C identifier, …
    Invalid(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Map(e) => e.fmt(f),
            Error::Io(e) => e.fmt(f),
            Error::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Map(e) => Some(e),
            Error::Io(e) => Some(e),
            Error::Invalid(_) => None,
        }
    }
}

impl From<table::Error> for Error {
    fn from(e: table::Error) -> Error {
        Error::Map(e)
    }
}

impl From<io::Error> for Error {
    fn from(e: io::Error) -> Error {
        Error::Io(e)
    }
}
