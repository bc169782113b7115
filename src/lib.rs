//! flapsweep: the revised quasi-steady blade-element model of flapping wings (Sane & Dickinson
//! 2002, the MFI force-map paper, Cheng et al. 2010), evaluated in f64 on the CPU and swept over
//! millions of parameter combinations in WGSL on any wgpu backend.
//!
//! The modules are layers; each imports only from the layers above it in this list
//! (`docs/ARCHITECTURE.md`; `tests/layers.rs` checks it):
//!
//! * [`core`]: the physics — numbers, parameter slots, wings, kinematics families, forces;
//! * [`sampling`]: sweep axes and how a combination index becomes a parameter vector;
//! * [`spec`]: the TOML spec, parsed and checked;
//! * [`io`]: NPY and CSV reading and writing, atomic files;
//! * [`backend`]: the f64 reference, the CPU fast path and the GPU kernel, and their validation;
//! * [`reduce`]: reductions of the row stream — filters, top K, Pareto fronts, summaries;
//! * [`run`]: a whole run — the one chunk loop and the sinks it writes to;
//! * [`plan`]: a run resolved and checked once, between what was asked and the driver;
//! * [`table`]: force-map lookup and inversion;
//! * [`fit`]: coefficients fitted to measured forces, and the residual (wake capture);
//! * [`export`]: force maps as C for controllers (table or surrogate) and as MATLAB files;
//! * [`trim`]: the cheapest kinematics meeting constraints, globally searched and locally exact;
//! * [`app`]: the commands, plots, benchmarks and the papers reproduced (cargo feature `cli`,
//!   on by default; `--no-default-features` builds the engine alone).
//!
//! # Embedding the engine
//! A program parses a [`Spec`], asks for a run ([`SweepRequest`], [`SensitivityRequest`]),
//! resolves it into a [`Plan`] (every check made once), opens its backend and runs it with its
//! own stop token ([`Cancel`]) and progress [`Observer`]; the rows go to the plan's sink (a
//! file, a Zarr store, reductions, or memory: [`Outcome::rows`]). A custom destination is a
//! [`Sink`] handed to [`run::drive`]; a custom backend implements [`Backend`].
//!
//! ```no_run
//! use flapsweep::{BackendChoice, BackendKind, Cancel, Plan, Silent, Spec, SweepRequest};
//! let spec = Spec::load("examples/hover-map.toml".as_ref())?;
//! let request = SweepRequest {
//!     in_memory: true,
//!     ..SweepRequest::new(spec, "unused.npy".into(), BackendChoice::new(BackendKind::Cpu, None))
//! };
//! let plan = Plan::sweep(request)?;
//! let opened = plan.open()?;
//! let outcome = plan.run(&*opened.backend, &Cancel::new(), &mut Silent)?;
//! let rows = outcome.rows.expect("held in memory");
//! # Ok::<(), flapsweep::Error>(())
//! ```

#[cfg(feature = "cli")]
pub mod app;
pub mod backend;
pub mod core;
pub mod export;
pub mod fit;
pub mod io;
pub mod plan;
pub mod reduce;
pub mod run;
pub mod sampling;
pub mod spec;
pub mod table;
pub mod trim;

mod error;

pub use backend::choice::{Choice as BackendChoice, GpuSettings, Kind as BackendKind};
pub use backend::{Backend, BackendInfo, Job, Rows};
pub use core::model::{Quantity, QUANTITIES};
pub use core::row::RowLayout;
pub use error::Error;
pub use plan::{Outcome, Output, Plan, SensitivityRequest, SweepRequest};
pub use run::{Cancel, Observer, OnDeviceError, Report, Silent, Sink};
pub use spec::{Spec, SpecError};
pub use table::ForceMap;
