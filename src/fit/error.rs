//! What can go wrong in a fit: the forces file ([`Error::Io`], [`Error::Forces`]), coefficients
//! the data cannot tell apart ([`Error::Inseparable`]), a coefficient the force is not linear in
//! ([`Error::NotLinear`]), or a spec or option that cannot be used ([`Error::Invalid`]). Each
//! displays as the message the command line prints.

use super::HEADER;
use crate::core::params::Slot;
use crate::io;
use std::fmt;

/// An error of the fit layer.
#[derive(Debug)]
pub enum Error {
    /// The forces file could not be read.
    Io(io::Error),
    /// The forces CSV `file` is malformed at `line` (1-based; `None`: the file as a whole), in
    /// `column` (1-based, of [`HEADER`]) where one is to blame.
    Forces {
        file: String,
        line: Option<usize>,
        column: Option<usize>,
        message: String,
    },
    /// The data cannot determine the free coefficients: a coefficient without effect, a rank
    /// deficient design (free fewer, or regularise with a ridge), a singular ridge system.
    Inseparable(String),
    /// The model is not linear in the free coefficients: F(β̂) differs from F(0) + X β̂ by
    /// `linearity_error` of the force scale.
    NotLinear {
        free: Vec<Slot>,
        linearity_error: f64,
    },
    /// A spec or option that cannot be used: a swept spec, an unknown or unused `--free` key, a
    /// window outside the data, too few samples, a negative ridge.
    Invalid(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => e.fmt(f),
            Error::Forces {
                file,
                line,
                column,
                message,
            } => {
                f.write_str(file)?;
                if let Some(line) = line {
                    write!(f, ":{line}")?;
                }
                if let Some(c) = column {
                    write!(f, ": column {c} ({})", HEADER[c - 1])?;
                }
                write!(f, ": {message}")
            }
            Error::NotLinear {
                free,
                linearity_error,
            } => write!(
                f,
                "the model is not linear in the free coefficients ({}): F(β̂) differs from F(0) + X β̂ by {linearity_error:.2e} of the force scale; this fit needs coefficients the force is linear in",
                super::names(free)
            ),
            Error::Inseparable(m) | Error::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            _ => None,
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
    use super::super::parse_forces;
    use super::*;

    /// A bad cell names the file, the line and the column, as tests/fit.rs greps.
    #[test]
    fn a_bad_cell_displays_as_todays_message() {
        let e = parse_forces("t_s,fx_N,fy_N,fz_N\n0.0,1,2,3\n0.5,1,x,3\n", "f.csv").unwrap_err();
        assert!(
            matches!(
                e,
                Error::Forces {
                    line: Some(3),
                    column: Some(3),
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "f.csv:3: column 3 (fy_N): `x` is not a number"
        );
        let e = parse_forces("", "f.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.csv: empty; expected the header `t_s,fx_N,fy_N,fz_N` and one line per sample"
        );
    }
}
