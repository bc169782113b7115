//! The sinks a run's rows go to, one file each: a table ([`table`]: NPY or CSV), a Zarr store
//! ([`zarr`]), the reductions ([`reduce`]), the Sobol' sums ([`sobol`]) and memory
//! ([`memory`]).

pub mod memory;
pub mod reduce;
pub mod sobol;
pub mod table;
pub mod zarr;

pub use memory::MemorySink;
pub use reduce::ReduceSink;
pub use sobol::{Evaluations, Saltelli, SobolSink};
pub use table::TableSink;
pub use zarr::ZarrSink;
