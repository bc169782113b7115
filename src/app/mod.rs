//! The application: the command line ([`cli`], with its progress bar [`progress`] and its stop
//! signals [`signals`]), figures ([`plot`]), benchmarks ([`bench`]) and the papers reproduced
//! ([`reproduce`]).

pub mod bench;
pub mod cli;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod signals;
