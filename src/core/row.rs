//! The layout of a sweep row, the one every backend writes and every sink reads: the swept axes'
//! values, then the output quantities ([`crate::core::model::QUANTITIES`]), then the `valid`
//! flag (1 where every quantity is finite, else 0, with the quantities written as 0).

use crate::core::model::N_QUANTITIES;
use crate::core::real::Real;
use std::ops::Range;

/// Where each column of a row is, for a sweep of `n_axes` axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowLayout {
    pub n_axes: usize,
}

impl RowLayout {
    pub const fn new(n_axes: usize) -> RowLayout {
        RowLayout { n_axes }
    }

    /// Values in one row.
    pub const fn width(self) -> usize {
        self.n_axes + N_QUANTITIES + 1
    }

    /// The columns of the quantities.
    pub const fn quantities(self) -> Range<usize> {
        self.n_axes..self.n_axes + N_QUANTITIES
    }

    /// The column of quantity `q` (an index into `QUANTITIES`).
    pub const fn quantity(self, q: usize) -> usize {
        self.n_axes + q
    }

    /// The column of the `valid` flag (the last).
    pub const fn valid(self) -> usize {
        self.n_axes + N_QUANTITIES
    }

    /// True when `row`'s `valid` flag is set.
    pub fn is_valid<T: Copy + Into<f64>>(self, row: &[T]) -> bool {
        row[self.valid()].into() != 0.0
    }

    /// Writes one row into `out`: the axis values, then the quantities `q` — or zeros, with
    /// `valid` = 0, where any of them is not finite (as the kernel writes them).
    #[inline(always)]
    pub fn write<T: Real>(
        self,
        out: &mut [T],
        axes: impl IntoIterator<Item = T>,
        q: &[T; N_QUANTITIES],
    ) {
        for (o, a) in out.iter_mut().zip(axes) {
            *o = a;
        }
        let valid = q.iter().all(|v| v.is_finite());
        for (o, v) in out[self.quantities()].iter_mut().zip(q) {
            *o = if valid { *v } else { T::zero() };
        }
        out[self.valid()] = if valid { T::one() } else { T::zero() };
    }

    /// Whole rows in `len` values.
    pub const fn rows_in(self, len: usize) -> usize {
        len / self.width()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_tile_the_row() {
        for n in [0, 1, 5] {
            let l = RowLayout::new(n);
            assert_eq!(l.quantities().start, n);
            assert_eq!(l.quantities().end, l.valid());
            assert_eq!(l.valid() + 1, l.width());
            assert_eq!(l.quantity(0), n);
            assert_eq!(l.rows_in(3 * l.width() + 1), 3);
        }
    }
}
