//! The application: the command line ([`cli`], with its progress bar [`progress`], its stop
//! signals [`signals`] and `auto`'s remembered adapters [`adapter_cache`]), figures ([`plot`]), benchmarks ([`bench`]) and the papers reproduced
//! ([`reproduce`]).

pub mod adapter_cache;
pub mod bench;
pub mod cli;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod signals;
