//! What a sweep visits: its axes, and how they are sampled (a grid, a random sample, or a
//! scrambled Sobol' sequence). The counter-based hash ([`pcg`]) and the Sobol' generator
//! ([`sobol`]) let any backend decode a combination from its index alone.

pub mod pcg;
pub(crate) mod shard;
pub mod sobol;

pub use shard::{spec_hash, Shard, ShardArg, ShardRecord};

use crate::core::params::Slot;

/// How the combinations are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sampling {
    /// The Cartesian product of the axes, the last axis varying fastest.
    Grid,
    /// `count` points, each axis drawn independently and uniformly (log-uniformly for log axes)
    /// over its range from a counter-based hash of (seed, index, axis): decodable anywhere.
    Random { count: u64, seed: u64 },
    /// `count` points of the Sobol' sequence (Joe–Kuo direction numbers), scrambled by a
    /// random digital shift from the seed.
    Sobol { count: u64, seed: u64 },
}

/// `n` evenly spaced values from `from` to `to`, the last exactly `to` (a range's `steps`, a
/// trim's `--over`); `n = 1` gives `[from]`.
pub fn linspace(from: f64, to: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| match i {
            0 => from,
            _ if i == n - 1 => to,
            _ => from + (to - from) * (i as f64 / (n - 1) as f64),
        })
        .collect()
}

/// One swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub slot: Slot,
    /// The grid values (for list axes: the listed values; categorical: option indices).
    pub values: Vec<f64>,
    pub log: bool,
    /// True for `{ from, to, … }` axes: random and Sobol sampling draw from the range.
    pub continuous: bool,
}

impl Axis {
    pub fn name(&self) -> &'static str {
        self.slot.info().name
    }
    pub(crate) fn lo(&self) -> f64 {
        self.values[0]
    }
    pub(crate) fn hi(&self) -> f64 {
        *self.values.last().unwrap()
    }
}

impl Axis {
    /// Maps a uniform u ∈ [0, 1) onto the axis: over the range for `{from, to}` axes (in the log
    /// for log axes), else to one of the listed values.
    pub fn sample(&self, u: f64) -> f64 {
        if self.continuous {
            let (lo, hi) = (self.lo(), self.hi());
            if self.log {
                (lo.ln() + (hi.ln() - lo.ln()) * u).exp()
            } else {
                lo + (hi - lo) * u
            }
        } else {
            let i = ((u * self.values.len() as f64) as usize).min(self.values.len() - 1);
            self.values[i]
        }
    }
}
