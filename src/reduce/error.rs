//! What can go wrong in a reduction: a request that does not compile, a file that cannot be
//! written, a saved state that is not of this request, and (`flapsweep sensitivity`) a spec
//! without the parameters a Saltelli design needs or an engine that fails.

use super::{expr, pareto};
use std::fmt;
use std::path::PathBuf;

/// A reduction's error.
#[derive(Debug)]
pub enum Error {
    /// An expression of `--keep`, `--by` or `--pareto` (the flag) that does not compile.
    Expr {
        flag: &'static str,
        error: expr::Error,
    },
    /// `--pareto` with fewer or more objectives than allowed.
    ObjectiveCount { text: String, given: usize },
    /// A `--pareto` objective that starts with neither `max:` nor `min:`.
    ObjectiveSense { text: String, objective: String },
    /// `--top 0`.
    TopOutOfRange,
    /// `--top` without `--by`.
    TopNeedsBy,
    /// `--by` without `--top`.
    ByNeedsTop,
    /// `--min` without `--top`.
    MinNeedsTop,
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
            Error::Expr { flag, error } => write!(f, "{flag}: {error}"),
            Error::ObjectiveCount { text, given } => write!(
                f,
                "--pareto \"{text}\": {given} objective{} given, {}–{} allowed (as \"max:lift_mean,min:power_mean\")",
                if *given == 1 { "" } else { "s" },
                pareto::MIN_OBJECTIVES,
                pareto::MAX_OBJECTIVES
            ),
            Error::ObjectiveSense { text, objective } => write!(
                f,
                "--pareto \"{text}\": objective \"{objective}\" must start with `max:` or `min:`"
            ),
            Error::TopOutOfRange => f.write_str("--top 0 is out of range: must be ≥ 1"),
            Error::TopNeedsBy => f.write_str(
                "--top needs --by EXPR, the objective to rank by (as --by \"lift_mean / power_mean\")",
            ),
            Error::ByNeedsTop => f.write_str("--by ranks rows for --top K: give --top too"),
            Error::MinNeedsTop => f.write_str("--min applies to --top: give --top K --by EXPR"),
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
