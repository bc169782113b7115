//! What can go wrong in a reduction: a spec's `[output]` table that is not of the registry's
//! keys, a request that does not compile or that a kind refuses, a file that cannot be
//! written, a saved state that is not of this request, and (`flapsweep sensitivity`) a spec
//! without the parameters a Saltelli design needs or an engine that fails.

use super::expr;
use crate::spec::SpecError;
use std::fmt;
use std::path::PathBuf;

/// A reduction's error.
#[derive(Debug)]
pub enum Error {
    /// A key of the spec's `[output]` table that is none of the registry's, or a value of
    /// another kind than its key takes: at its place in the spec.
    Spec(SpecError),
    /// An expression of `--keep`, `--by` or `--pareto` (the flag) that does not compile.
    Expr {
        flag: &'static str,
        error: expr::Error,
    },
    /// A value, or keys that do not go together, that a kind refuses: its own error
    /// (`topk::Refused`, `pareto::Refused`).
    Refused(Box<dyn std::error::Error + Send + Sync>),
    /// A file of the reductions that could not be written.
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A saved state of another request or other columns (`what`), with both descriptions.
    OtherState {
        what: &'static str,
        saved: String,
        here: String,
    },
    /// A saved state whose content does not fit its own request (as said).
    BadState(&'static str),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Spec(e) => e.fmt(f),
            Error::Expr { flag, error } => write!(f, "{flag}: {error}"),
            Error::Refused(e) => e.fmt(f),
            Error::Write { path, error } => write!(f, "writing {}: {error}", path.display()),
            Error::OtherState { what, saved, here } => write!(
                f,
                "the saved reductions are of another {what} ({saved}), not this run's ({here})"
            ),
            Error::BadState(what) => write!(f, "the saved reductions are damaged: {what}"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// A failure writing `path` (for `map_err`).
    pub(super) fn write(path: &std::path::Path) -> impl Fn(std::io::Error) -> Error + Copy + '_ {
        move |error| Error::Write {
            path: path.to_path_buf(),
            error,
        }
    }
}
