//! Where a run's rows go: a [`Sink`] (the NPY/CSV writer, the Zarr store, the reductions, the
//! Sobol' sums, an in-memory table). The driver owns the loop; a sink only takes the rows.
//!
//! The calls come in this order: [`Sink::begin`] (the output is taken and checked and the
//! place to start found; nothing is made yet), the backend is prepared, [`Sink::create`],
//! then per chunk [`Sink::write`] and [`Sink::checkpoint`], and last [`Sink::finish`] — or,
//! when the run ends early, [`Sink::stopped`] or [`Sink::failed`].

use super::Error;
use crate::backend::{BackendInfo, Rows};
use crate::io::sidecar::Fallback;
use crate::io::Dtype;

/// Where a run starts ([`Sink::begin`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Resume {
    /// From the first row.
    Fresh,
    /// After `rows` rows kept by an earlier run (which had moved to the CPU after a device
    /// error, if `fallback` is set).
    At {
        rows: u64,
        fallback: Option<Fallback>,
    },
    /// The output is complete already: nothing to run.
    Complete,
}

/// One chunk of rows, in run order.
pub struct Chunk<'a> {
    /// The index of its first row: a combination index, or a point's position in the design.
    pub first: u64,
    pub rows: &'a Rows,
    /// Explicit points: the values the rows were evaluated at (`spec.axes.len()` a row).
    pub points: Option<&'a [f64]>,
}

/// How far a run is, at a checkpoint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Progress {
    /// Rows of this run's range written so far (resumed rows included).
    pub rows_done: u64,
    /// The device error after which the chunks went to the CPU, and how many did.
    pub fallback: Option<Fallback>,
}

/// What made a complete run's rows ([`Sink::finish`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    pub backend: BackendInfo,
    pub dtype: Dtype,
    pub fallback: Option<Fallback>,
}

/// A run's output.
pub trait Sink {
    /// Takes the output (locks it) and finds where to start; makes nothing.
    fn begin(&mut self) -> Result<Resume, Error>;

    /// Makes the output, once the backend is ready (so that a backend that fails to prepare
    /// leaves nothing behind).
    fn create(&mut self) -> Result<(), Error>;

    /// The most rows a chunk may hold for this sink (`u64::MAX`: no bound of its own). A sink
    /// that keeps every row (memory) bounds the chunk it copies from, so that a run holds
    /// little more than its table.
    fn chunk_cap(&self) -> u64 {
        u64::MAX
    }

    /// Takes a chunk of rows. An error is final: the sink has already kept or removed what it
    /// should, and its message says which.
    fn write(&mut self, chunk: Chunk) -> Result<(), Error>;

    /// Makes the rows so far durable, where the sink keeps partial work.
    fn checkpoint(&mut self, progress: &Progress) -> Result<(), Error> {
        let _ = progress;
        Ok(())
    }

    /// Completes the output.
    fn finish(&mut self, finished: &Finished) -> Result<(), Error>;

    /// The run was stopped: keeps what is durable, removes what is not, and returns the rows
    /// kept (of this run's range).
    fn stopped(&mut self) -> u64;

    /// The backend failed with `cause`: keeps what is durable, removes what is not, and returns
    /// the error that says so.
    fn failed(&mut self, cause: crate::backend::Error) -> Error;
}
