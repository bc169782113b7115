//! `--pareto "max:a,min:b[,…]"` (2–4 objectives): the exact non-dominated set, kept as an
//! archive while chunks stream.
//!
//! Objectives are turned into minimisation (a `max:` objective is negated). Point p dominates q
//! when p ≤ q in every objective and p < q in one, or p = q in all and p's index is lower — so of
//! equal objective vectors only the lowest index stays (−0 and +0 are equal). This is a strict
//! partial order, so the front of a union is the front of the union of the parts' fronts,
//! whatever the split.
//!
//! The filter (Kung's sort-based idea): sort by the objectives lexicographically, then by index;
//! a point can be dominated only by one before it, and if by any, then by one already kept. For
//! 2 objectives that is a running minimum of the second (O(n log n)); for 3–4 each point is
//! checked against the kept ones. Each chunk's candidates are merged with the archive this way.

use super::numeric_cmp;
use super::state::floats;

/// The objectives' senses and the smallest and largest count allowed.
pub const MIN_OBJECTIVES: usize = 2;
pub const MAX_OBJECTIVES: usize = 4;

/// A point on (or offered to) the front: its objectives as minimised, index and columns.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Point {
    #[serde(with = "floats")]
    pub obj: Vec<f64>,
    pub index: u64,
    #[serde(with = "floats")]
    pub row: Vec<f64>,
}

fn dominates(p: &Point, q: &Point) -> bool {
    let mut strict = false;
    for (a, b) in p.obj.iter().zip(&q.obj) {
        if a > b {
            return false;
        }
        strict |= a < b;
    }
    strict || p.index < q.index
}

/// The non-dominated points of `pts` (each with finite objectives), sorted lexicographically.
pub fn front(mut pts: Vec<Point>) -> Vec<Point> {
    pts.sort_by(|p, q| {
        p.obj
            .iter()
            .zip(&q.obj)
            .map(|(a, b)| numeric_cmp(*a, *b))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(p.index.cmp(&q.index))
    });
    let mut kept: Vec<Point> = Vec::new();
    if pts.first().is_some_and(|p| p.obj.len() == 2) {
        let mut best = f64::INFINITY;
        for p in pts {
            if p.obj[1] < best {
                best = p.obj[1];
                kept.push(p);
            }
        }
    } else {
        for p in pts {
            if !kept.iter().any(|k| dominates(k, &p)) {
                kept.push(p);
            }
        }
    }
    kept
}

/// The archive: the front of every point offered so far.
#[derive(Clone, Debug, Default)]
pub struct Archive {
    pub points: Vec<Point>,
    pending: Vec<Point>,
}

impl Archive {
    /// Offers a point; one with a non-finite objective is never on the front.
    pub fn offer(&mut self, obj: Vec<f64>, index: u64, row: &[f64]) {
        if obj.iter().all(|v| v.is_finite()) {
            self.pending.push(Point {
                obj,
                index,
                row: row.to_vec(),
            });
        }
    }

    /// Merges the points offered since the last flush into the front (after each chunk).
    pub fn flush(&mut self) {
        self.flush_with(|_| None);
    }

    /// [`Archive::flush`], filling in the row of each point that survives the chunk's own
    /// front from `row(index)` (so that a chunk's rows are copied only for its front).
    pub fn flush_with(&mut self, row: impl Fn(u64) -> Option<Vec<f64>>) {
        if self.pending.is_empty() {
            return;
        }
        let mut chunk = front(std::mem::take(&mut self.pending));
        for p in &mut chunk {
            if let Some(r) = row(p.index) {
                p.row = r;
            }
        }
        let mut all = std::mem::take(&mut self.points);
        all.append(&mut chunk);
        self.points = front(all);
    }

    /// Takes in another part's archive (of disjoint combinations).
    pub fn merge(&mut self, mut other: Archive) {
        self.flush();
        other.flush();
        self.points.append(&mut other.points);
        self.points = front(std::mem::take(&mut self.points));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(pts: &[Point]) -> Vec<u64> {
        let mut v: Vec<u64> = pts
            .iter()
            .filter(|q| !pts.iter().any(|p| dominates(p, q)))
            .map(|p| p.index)
            .collect();
        v.sort();
        v
    }

    #[test]
    fn matches_brute_force_with_ties_in_2_3_and_4_objectives() {
        for m in 2..=4 {
            // Coarse integer objectives: many ties and duplicates.
            let pts: Vec<Point> = (0..400u64)
                .map(|i| Point {
                    obj: (0..m)
                        .map(|j| (crate::sampling::pcg::pcg((i * 7 + j) as u32) % 6) as f64)
                        .collect(),
                    index: i,
                    row: vec![],
                })
                .collect();
            let mut got: Vec<u64> = front(pts.clone()).iter().map(|p| p.index).collect();
            got.sort();
            assert_eq!(got, brute(&pts), "{m} objectives");
            // Streamed in chunks of 7 and merged in two shards: the same set.
            let mut a = Archive::default();
            let mut b = Archive::default();
            for (c, chunk) in pts.chunks(7).enumerate() {
                let arc = if c % 2 == 0 { &mut a } else { &mut b };
                for p in chunk {
                    arc.offer(p.obj.clone(), p.index, &[]);
                }
                arc.flush();
            }
            a.merge(b);
            let mut got: Vec<u64> = a.points.iter().map(|p| p.index).collect();
            got.sort();
            assert_eq!(got, brute(&pts), "{m} objectives, streamed");
        }
    }

    /// −0 and +0 are equal objectives: of points equal but for the sign of zero, only the
    /// lowest index stays, whichever comes first.
    #[test]
    fn signed_zeros_are_equal_objectives() {
        for m in 2..=4 {
            let pts: Vec<Point> = [(-0.0, 9), (0.0, 1), (-0.0, 4)]
                .iter()
                .map(|(z, index)| Point {
                    obj: vec![*z; m],
                    index: *index,
                    row: vec![],
                })
                .collect();
            assert_eq!(brute(&pts), [1]);
            let got: Vec<u64> = front(pts).iter().map(|p| p.index).collect();
            assert_eq!(got, [1], "{m} objectives");
        }
    }
}
