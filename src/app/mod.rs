//! The application: the command line ([`cli`]), figures ([`plot`]), benchmarks ([`bench`]) and
//! the papers reproduced ([`reproduce`]).

pub mod bench;
pub mod cli;
pub mod plot;
pub mod reproduce;
