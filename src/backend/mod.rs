//! The backends: the f64 reference ([`reference`]), the CPU fast path in f32 ([`fastpath`]) and
//! the WGSL kernel through wgpu ([`gpu`]), each behind the one contract [`Backend`]; which one
//! runs is chosen in [`choice`]. [`validate`] holds the f32 paths against the reference.
//!
//! A backend is opened once and prepared once per spec ([`Backend::prepare`]: the GPU uploads
//! its buffers, the CPU paths lay out the blade elements); the prepared [`Job`] then evaluates
//! rows of one layout ([`RowLayout`]: the axis values, the quantities, `valid`) for a range of
//! combination indices, for explicit points (the values of the spec's axes, e.g. a Saltelli
//! design) or for whole parameter vectors (a validation sample). Adding a backend is its own
//! file implementing both traits and one [`choice::Kind`] that opens it.

pub mod choice;
mod error;
pub mod fastpath;
pub mod gpu;
pub mod reference;
pub mod validate;

pub use crate::io::sidecar::{AdapterSummary, BackendInfo};
pub use choice::{Kind, Opened};
pub use error::{DeviceError, Error, Fault};
pub use fastpath::FastPath;
pub use reference::{cpu_rows, row, Reference};

use crate::core::params::Params;
use crate::core::row::RowLayout;
use crate::io::{Dtype, TableWriter};
use crate::spec::Spec;

/// Where a backend computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Device {
    /// All CPU cores: a chunk is evaluated in slices, between which a stop is seen.
    Cpu,
    /// A GPU (`software`: a rasteriser such as lavapipe, on the CPU's cores): a chunk is one
    /// call, which may fail as a device does ([`DeviceError`]).
    Gpu { software: bool },
}

/// The contract of a backend.
pub trait Backend: Send + Sync {
    /// The backend as the sidecar records it (and, through [`BackendInfo::short_name`], what
    /// `--resume` compares).
    fn info(&self) -> BackendInfo;

    /// The precision of its rows.
    fn dtype(&self) -> Dtype;

    /// Where it computes.
    fn device(&self) -> Device;

    /// The most rows of `layout` one chunk may hold (device memory; at most `cap`).
    fn chunk_rows(&self, layout: RowLayout, cap: u64) -> u64;

    /// Prepares a sweep of `spec`: what every chunk of it shares.
    fn prepare<'a>(&'a self, spec: &'a Spec) -> Result<Box<dyn Job + 'a>, Error>;

    /// The short name (`cpu`, `reference`, `gpu:<adapter>`).
    fn short_name(&self) -> String {
        self.info().short_name()
    }
}

/// A backend prepared for one spec: rows of [`RowLayout`] each.
pub trait Job: Send {
    /// Combinations `start .. start + count` of the spec.
    fn range(&mut self, start: u64, count: u64) -> Result<Rows, Error>;

    /// Explicit points: the values of the spec's axes, `spec.axes.len()` a row
    /// (`Spec::params_of_point`); the GPU rounds them once to f32 on upload.
    fn points(&mut self, points: &[f64]) -> Result<Rows, Error>;

    /// Whole parameter vectors, one row each (in the backend's precision).
    fn params(&mut self, params: &[Params<f64>]) -> Result<Rows, Error>;
}

/// A chunk of output rows, in the backend's precision.
#[derive(Clone, Debug, PartialEq)]
pub enum Rows {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Rows {
    /// Values in all (rows × width).
    pub fn len(&self) -> usize {
        match self {
            Rows::F32(v) => v.len(),
            Rows::F64(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends `other`'s rows (of the same precision).
    pub fn extend(&mut self, other: Rows) {
        match (self, other) {
            (Rows::F32(a), Rows::F32(b)) => a.extend(b),
            (Rows::F64(a), Rows::F64(b)) => a.extend(b),
            _ => unreachable!("a chunk's slices come from one backend"),
        }
    }

    /// Appends a copy of `other`'s rows (of the same precision).
    pub fn extend_from(&mut self, other: &Rows) {
        match (self, other) {
            (Rows::F32(a), Rows::F32(b)) => a.extend_from_slice(b),
            (Rows::F64(a), Rows::F64(b)) => a.extend_from_slice(b),
            _ => unreachable!("a run's chunks come from one backend"),
        }
    }

    /// The rows as f64: borrowed, or widened from f32.
    pub fn as_f64(&self) -> std::borrow::Cow<'_, [f64]> {
        match self {
            Rows::F32(v) => v.iter().map(|x| f64::from(*x)).collect(),
            Rows::F64(v) => std::borrow::Cow::Borrowed(v),
        }
    }

    pub fn write(&self, w: &mut TableWriter) -> std::io::Result<()> {
        match self {
            Rows::F32(v) => w.write_f32(v),
            Rows::F64(v) => w.write_f64(v),
        }
    }
}

/// Columns of a sweep row: the axes, then `QUANTITIES`, then `valid` ([`RowLayout`]).
pub fn row_width(n_axes: usize) -> usize {
    RowLayout::new(n_axes).width()
}
