//! Grid force maps: lookup by multilinear interpolation ([`map`]), inverse lookup ([`invert`]),
//! (the `flapsweep table` command is `app::cli::table`).
//!
//! A [`ForceMap`] is the NPY + JSON sidecar that `flapsweep sweep` writes for a grid spec: one
//! row per combination in C order over the sidecar's `axes` (last axis fastest), the columns
//! named in the sidecar's `columns` (the axis values first, then the quantities, then `valid`).
//!
//! * **Lookup** ([`ForceMap::query`]): every axis with more than one value is either given a
//!   value or is an error; continuous axes are interpolated multilinearly (in ln x for axes the
//!   sweep spaced logarithmically), categorical axes (coefficient sets, families, booleans) take
//!   exact node values only. A query exactly at a node returns the stored row bit for bit (only
//!   corners with a non-zero weight are summed). Outside the grid is an error naming the axis and
//!   its range, unless `clamp` is set.
//! * **Inverse lookup** ([`ForceMap::invert`]): the free axes (continuous, not fixed) span cells;
//!   every cell whose corner values bracket each target quantity is refined by a damped
//!   Gauss–Newton (Levenberg–Marquardt) iteration on the cell's multilinear interpolant, kept
//!   inside the cell; solutions are ranked by their weighted residual. When no cell reaches the
//!   target, the nearest reachable point (least weighted residual) is reported instead.
//!
//! Residuals are measured in units of each quantity's range over the map (max − min), times its
//! weight, so quantities of different size count alike.

mod error;
mod invert;
mod map;

pub use error::Error;
pub use invert::{Inversion, InvertOptions, Solution};
pub use map::{parse_assignments, ForceMap, MapAxis};
