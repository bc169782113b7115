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
//! * [`run`]: a whole sweep — chunks, manifest, resume, sidecar;
//! * [`table`]: force-map lookup and inversion;
//! * [`fit`]: coefficients fitted to measured forces, and the residual (wake capture);
//! * [`app`]: the commands, plots, benchmarks and the papers reproduced.

pub mod app;
pub mod backend;
pub mod core;
pub mod fit;
pub mod io;
pub mod reduce;
pub mod run;
pub mod sampling;
pub mod spec;
pub mod table;
