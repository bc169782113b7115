//! One error for a program that embeds the engine: each layer's error, kept as it is (its
//! message word for word), so a caller may match the layer it cares about.

use crate::{backend, plan, run, spec};
use std::fmt;

/// Any error of the engine.
#[derive(Debug)]
pub enum Error {
    /// The spec is not valid (file, line, key, what is allowed).
    Spec(spec::SpecError),
    /// The run cannot be planned as asked (an option out of range, an output that exists).
    Plan(plan::Error),
    /// The backend could not be opened or could not run the spec.
    Backend(backend::Error),
    /// The run failed (the device mid-run, or the output), saying what was kept.
    Run(run::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Spec(e) => e.fmt(f),
            Error::Plan(e) => e.fmt(f),
            Error::Backend(e) => e.fmt(f),
            Error::Run(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Spec(e) => Some(e),
            Error::Plan(e) => Some(e),
            Error::Backend(e) => Some(e),
            Error::Run(e) => Some(e),
        }
    }
}

impl From<spec::SpecError> for Error {
    fn from(e: spec::SpecError) -> Error {
        Error::Spec(e)
    }
}

impl From<plan::Error> for Error {
    fn from(e: plan::Error) -> Error {
        Error::Plan(e)
    }
}

impl From<backend::Error> for Error {
    fn from(e: backend::Error) -> Error {
        Error::Backend(e)
    }
}

impl From<run::Error> for Error {
    fn from(e: run::Error) -> Error {
        Error::Run(e)
    }
}
