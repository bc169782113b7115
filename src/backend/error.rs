//! What can go wrong in a backend: no device, a device that cannot be opened, a spec it cannot
//! run, or a chunk that fails on the device (the one the driver's `--on-device-error cpu`
//! falls back from).

use std::fmt;

/// A backend's error.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// No adapter of the API (or name) asked for: `auto` may run on the CPU instead.
    NoAdapter(String),
    /// An adapter exists, but its device could not be opened or the kernel did not compile.
    Open(String),
    /// The spec cannot run on this backend (more axes than the kernel takes, …).
    Unsupported(String),
    /// A chunk failed on the device.
    Device(DeviceError),
}

/// A chunk (or a dispatch of one) that failed on the device.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceError {
    /// The chunk that failed (index of its first combination), if one did.
    pub chunk_start: Option<u64>,
    pub fault: Fault,
    pub message: String,
}

/// How a device failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The device was lost (driver reset, GPU removed).
    Lost,
    /// An allocation failed on the device.
    OutOfMemory,
    /// The device did not finish within the timeout.
    Timeout,
    /// The device rejected a dispatch or a pipeline (validation).
    Rejected,
    /// The results could not be read back.
    Readback,
    /// Injected by a test (`sweep --test-faults fail-chunk=N`).
    Injected,
}

impl DeviceError {
    /// A failure of the chunk starting at combination `start`.
    pub fn at(start: u64, fault: Fault, message: impl Into<String>) -> DeviceError {
        DeviceError {
            chunk_start: Some(start),
            fault,
            message: message.into(),
        }
    }
}

impl fmt::Display for DeviceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.chunk_start {
            Some(c) => write!(
                f,
                "GPU error in the chunk starting at combination {c}: {}",
                self.message
            ),
            None => write!(f, "GPU error: {}", self.message),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NoAdapter(m) | Error::Open(m) | Error::Unsupported(m) => f.write_str(m),
            Error::Device(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for DeviceError {}
impl std::error::Error for Error {}

impl From<DeviceError> for Error {
    fn from(e: DeviceError) -> Error {
        Error::Device(e)
    }
}
