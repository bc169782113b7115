//! A whole run: the one chunk loop ([`driver`]) that evaluates a spec's combinations (or a
//! design of explicit points) on a backend and hands the rows to a [`Sink`] ([`sinks`]: a table,
//! a Zarr store, the reductions, the Sobol' sums, memory).
//!
//! The driver owns everything a run needs beside the rows' destination: stopping ([`Cancel`],
//! which the caller sets), falling back to the CPU after a device error, chunks sized by time
//! ([`chunks`]), the tests' injected faults ([`faults`]), checkpoints, and progress for an
//! [`Observer`]. `--resume` reads the manifest a table or store keeps beside a partial output
//! ([`manifest`]); [`merge`] joins the shards of a sharded sweep.

mod cancel;
mod chunks;
pub(crate) mod driver;
mod error;
mod faults;
pub(crate) mod manifest;
pub mod merge;
mod observe;
mod sink;
pub mod sinks;

pub use cancel::Cancel;
pub use driver::{drive, fallback_notice, Control, OnDeviceError, Points, Report, Work};
pub use error::Error;
pub use faults::FaultPlan;
pub use observe::{Observer, Silent};
pub use sink::{Chunk, Finished, Progress, Resume, Sink};
