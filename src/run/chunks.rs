//! Chunks sized by time as well as by memory: about [`TARGET`] of work each on the path that
//! runs them, so that a SIGKILL loses seconds of work. The first chunk is small; its measured
//! rate sizes the next, and each chunk's rate the one after it. A CPU chunk is evaluated in
//! slices of about [`SLICE`], between which a stop request is seen. Every row depends only on
//! its combination index, so chunk and slice boundaries never change the output's bytes.

use std::time::Duration;

/// The work in one chunk.
pub const TARGET: Duration = Duration::from_secs(2);
/// The work in one slice of a CPU chunk (how soon a CPU chunk sees a stop request).
pub const SLICE: Duration = Duration::from_millis(100);
/// The first chunk (and slice) before any rate is measured.
const FIRST_ROWS: u64 = 256;
/// The most a chunk grows over the one before, so that one noisy timing cannot jump far.
const GROWTH: u64 = 8;

/// The sizes of the next chunk and slice.
#[derive(Clone, Debug)]
pub struct Sizer {
    /// The memory cap (or the fixed size `--chunk-rows` asked for).
    cap: u64,
    fixed: bool,
    /// Rows per second of the last chunk.
    rate: Option<f64>,
    last: u64,
}

impl Sizer {
    /// Chunks of at most `cap` rows, all of `fixed` rows if given (`--chunk-rows`; still capped).
    pub fn new(cap: u64, fixed: Option<u64>) -> Sizer {
        let cap = fixed.map_or(cap, |f| f.min(cap)).max(1);
        Sizer {
            cap,
            fixed: fixed.is_some(),
            rate: None,
            last: 0,
        }
    }

    /// Rows in `d` at the measured rate, within `1..=cap`.
    fn rows_in(&self, d: Duration) -> Option<u64> {
        self.rate
            .map(|r| ((r * d.as_secs_f64()) as u64).clamp(1, self.cap))
    }

    /// The rows of the next chunk.
    pub fn next(&self) -> u64 {
        if self.fixed {
            return self.cap;
        }
        match self.rows_in(TARGET) {
            None => FIRST_ROWS.min(self.cap),
            Some(n) => n.min(self.last.saturating_mul(GROWTH).max(1)),
        }
    }

    /// The rows of the next slice of a CPU chunk.
    pub fn slice(&self) -> u64 {
        self.rows_in(SLICE).unwrap_or(FIRST_ROWS.min(self.cap))
    }

    /// A chunk of `rows` took `took` (evaluation, writing and syncing).
    pub fn observe(&mut self, rows: u64, took: Duration) {
        self.last = rows;
        self.rate = Some(rows as f64 / took.as_secs_f64().max(1e-6));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_follow_the_rate_within_the_cap_and_growth() {
        let mut s = Sizer::new(1 << 20, None);
        assert_eq!(s.next(), FIRST_ROWS);
        // 256 rows in 1 ms: 2 s would be 512 000 rows, but growth is bounded.
        s.observe(FIRST_ROWS, Duration::from_millis(1));
        assert_eq!(s.next(), FIRST_ROWS * GROWTH);
        // 10 000 rows/s: 2 s of it.
        s.observe(100_000, Duration::from_secs(10));
        assert_eq!(s.next(), (10_000.0 * TARGET.as_secs_f64()) as u64);
        assert_eq!(s.slice(), (10_000.0 * SLICE.as_secs_f64()) as u64);
        // A slow path: never below one row.
        s.observe(1, Duration::from_secs(60));
        assert_eq!(s.next(), 1);
        // The memory cap holds, and --chunk-rows fixes the size.
        let mut c = Sizer::new(1000, None);
        c.observe(1000, Duration::from_micros(1));
        assert_eq!(c.next(), 1000);
        let mut f = Sizer::new(1 << 20, Some(64));
        f.observe(64, Duration::from_secs(100));
        assert_eq!(f.next(), 64);
        assert_eq!(Sizer::new(100, Some(500)).next(), 100);
    }
}
