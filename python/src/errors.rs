//! The exceptions, in one place: each layer's error becomes one class, with its message as the
//! command line prints it (the text after `error: `).
//!
//! ```text
//! FlapsweepError
//! ├── SpecError      a spec that does not parse or check (.path, .line, .column, .key)
//! ├── RequestError   an argument out of range, options that do not go together
//! ├── OutputError    an output that exists, is locked, or is not a sweep's; writing failed
//! ├── DeviceError    no adapter, a device that cannot open or failed mid-run
//! ├── FitError       forces that cannot be read or fitted (.path, .line, .column)
//! └── MapError       a force map that cannot be read, queried or inverted
//! ```

use flapsweep::{backend, fit, plan, reduce, run, spec, table};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _flapsweep,
    FlapsweepError,
    PyException,
    "Any error of the engine."
);
create_exception!(
    _flapsweep,
    SpecError,
    FlapsweepError,
    "The spec is not valid."
);
create_exception!(
    _flapsweep,
    RequestError,
    FlapsweepError,
    "The run cannot go as asked."
);
create_exception!(
    _flapsweep,
    OutputError,
    FlapsweepError,
    "The output cannot be used or written."
);
create_exception!(
    _flapsweep,
    DeviceError,
    FlapsweepError,
    "The backend could not be opened or failed."
);
create_exception!(_flapsweep, FitError, FlapsweepError, "A fit failed.");
create_exception!(_flapsweep, MapError, FlapsweepError, "A force map failed.");

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FlapsweepError", py.get_type::<FlapsweepError>())?;
    m.add("SpecError", py.get_type::<SpecError>())?;
    m.add("RequestError", py.get_type::<RequestError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add("DeviceError", py.get_type::<DeviceError>())?;
    m.add("FitError", py.get_type::<FitError>())?;
    m.add("MapError", py.get_type::<MapError>())?;
    Ok(())
}

/// An exception of class `E` with `message` and the attributes `attrs`.
fn with_attrs<E: pyo3::PyTypeInfo>(
    message: String,
    attrs: Vec<(&str, Option<Py<PyAny>>)>,
) -> PyErr {
    Python::attach(|py| {
        let err = PyErr::from_type(py.get_type::<E>(), (message,));
        let value = err.value(py);
        for (name, v) in attrs {
            let _ = value.setattr(name, v);
        }
        err
    })
}

/// A request that cannot go as asked (the binding's own checks, in the command line's words).
pub fn invalid(message: String) -> PyErr {
    RequestError::new_err(message)
}

/// The spec key a spec error names: the first `section.key` of its message.
fn key_of(message: &str) -> Option<String> {
    message
        .split(|c: char| c.is_whitespace() || c == '`' || c == ',' || c == ':' || c == '(')
        .find(|w| {
            w.split_once('.').is_some_and(|(section, rest)| {
                !rest.is_empty() && spec::keys::SECTIONS.contains(&section)
            })
        })
        .map(|w| w.trim_end_matches(['.', ';', ')']).to_string())
}

pub fn spec_error(e: spec::SpecError) -> PyErr {
    let message = e.to_string();
    let key = key_of(&e.message);
    Python::attach(|py| {
        with_attrs::<SpecError>(
            message,
            vec![
                (
                    "path",
                    Some(
                        e.file
                            .clone()
                            .into_pyobject(py)
                            .unwrap()
                            .into_any()
                            .unbind(),
                    ),
                ),
                (
                    "line",
                    e.line
                        .map(|l| l.0.into_pyobject(py).unwrap().into_any().unbind()),
                ),
                (
                    "column",
                    e.line
                        .map(|l| l.1.into_pyobject(py).unwrap().into_any().unbind()),
                ),
                (
                    "key",
                    key.map(|k| k.into_pyobject(py).unwrap().into_any().unbind()),
                ),
            ],
        )
    })
}

pub fn backend_error(e: backend::Error) -> PyErr {
    DeviceError::new_err(e.to_string())
}

fn reduce_error(e: reduce::Error) -> PyErr {
    RequestError::new_err(e.to_string())
}

pub fn plan_error(e: plan::Error) -> PyErr {
    match e {
        plan::Error::Invalid(m) => RequestError::new_err(m),
        plan::Error::Refused(m) => OutputError::new_err(m),
        plan::Error::Reduce(e) => reduce_error(e),
        plan::Error::Io(e) => OutputError::new_err(e.to_string()),
    }
}

pub fn run_error(e: run::Error) -> PyErr {
    match e {
        run::Error::Backend(_) | run::Error::Interrupted { .. } => {
            DeviceError::new_err(e.to_string())
        }
        run::Error::Reduce(_) => RequestError::new_err(e.to_string()),
        run::Error::Refused(_) | run::Error::Output(_) | run::Error::Io(_) => {
            OutputError::new_err(e.to_string())
        }
    }
}

pub fn fit_error(e: fit::Error) -> PyErr {
    let message = e.to_string();
    Python::attach(|py| match &e {
        fit::Error::Forces {
            file, line, column, ..
        } => with_attrs::<FitError>(
            message,
            vec![
                (
                    "path",
                    Some(file.clone().into_pyobject(py).unwrap().into_any().unbind()),
                ),
                (
                    "line",
                    line.map(|l| l.into_pyobject(py).unwrap().into_any().unbind()),
                ),
                (
                    "column",
                    column.map(|c| c.into_pyobject(py).unwrap().into_any().unbind()),
                ),
            ],
        ),
        _ => FitError::new_err(message),
    })
}

pub fn fit_invalid(message: String) -> PyErr {
    FitError::new_err(message)
}

pub fn table_error(e: table::Error) -> PyErr {
    MapError::new_err(e.to_string())
}

pub fn io_error(e: flapsweep::io::Error) -> PyErr {
    OutputError::new_err(e.to_string())
}
