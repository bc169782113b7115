//! The commands behind `src/main.rs`, one module each: its clap arguments and its `run`.
//!
//! `table`, `plot`, `reproduce` and `bench` keep their arguments beside their code
//! ([`crate::table`], [`crate::app::plot`], [`crate::app::reproduce`], [`crate::app::bench`]).

pub mod adapters;
pub mod params;
pub mod sensitivity;
pub mod sweep;
pub mod trace;
pub mod validate;
pub mod wing;
