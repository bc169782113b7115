//! `--summary`: each output's count, min, max (with the index of each, ties to the lower index),
//! mean and standard deviation over the valid rows (Welford's update in f64, parts merged by
//! Chan et al.'s formula), and for a grid, per axis value, each output's marginal mean
//! (compensated sums, which add) and max.

/// One output's running statistics.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Stats {
    pub count: u64,
    pub min: f64,
    pub index_of_min: u64,
    pub max: f64,
    pub index_of_max: u64,
    pub mean: f64,
    #[serde(skip)]
    m2: f64,
}

impl Default for Stats {
    fn default() -> Stats {
        Stats {
            count: 0,
            min: f64::INFINITY,
            index_of_min: u64::MAX,
            max: f64::NEG_INFINITY,
            index_of_max: u64::MAX,
            mean: 0.0,
            m2: 0.0,
        }
    }
}

impl Stats {
    pub fn push(&mut self, x: f64, index: u64) {
        self.count += 1;
        let d = x - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (x - self.mean);
        self.extremes(x, index, x, index);
    }

    fn extremes(&mut self, lo: f64, ilo: u64, hi: f64, ihi: u64) {
        if lo < self.min || (lo == self.min && ilo < self.index_of_min) {
            self.min = lo;
            self.index_of_min = ilo;
        }
        if hi > self.max || (hi == self.max && ihi < self.index_of_max) {
            self.max = hi;
            self.index_of_max = ihi;
        }
    }

    /// Chan, Golub & LeVeque's pairwise combination of two parts' mean and M2.
    pub fn merge(&mut self, o: &Stats) {
        if o.count == 0 {
            return;
        }
        let (na, nb) = (self.count as f64, o.count as f64);
        let n = na + nb;
        let d = o.mean - self.mean;
        self.mean += d * nb / n;
        self.m2 += o.m2 + d * d * na * nb / n;
        self.count += o.count;
        self.extremes(o.min, o.index_of_min, o.max, o.index_of_max);
    }

    /// The population standard deviation.
    pub fn std(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            (self.m2 / self.count as f64).sqrt()
        }
    }
}

/// A compensated (Neumaier) sum; two sums add.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sum {
    hi: f64,
    lo: f64,
}

impl Sum {
    pub fn add(&mut self, x: f64) {
        let t = self.hi + x;
        if self.hi.abs() >= x.abs() {
            self.lo += (self.hi - t) + x;
        } else {
            self.lo += (x - t) + self.hi;
        }
        self.hi = t;
    }
    pub fn merge(&mut self, o: &Sum) {
        self.add(o.hi);
        self.add(o.lo);
    }
    pub fn value(&self) -> f64 {
        self.hi + self.lo
    }
}

/// One output at one axis value: count, sum and max (with its index).
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub count: u64,
    pub sum: Sum,
    pub max: f64,
    pub index_of_max: u64,
}

impl Default for Cell {
    fn default() -> Cell {
        Cell {
            count: 0,
            sum: Sum::default(),
            max: f64::NEG_INFINITY,
            index_of_max: u64::MAX,
        }
    }
}

impl Cell {
    fn push_max(&mut self, x: f64, index: u64) {
        if x > self.max || (x == self.max && index < self.index_of_max) {
            self.max = x;
            self.index_of_max = index;
        }
    }
    fn merge(&mut self, o: &Cell) {
        self.count += o.count;
        self.sum.merge(&o.sum);
        self.push_max(o.max, o.index_of_max);
    }
}

/// The summary of the rows seen so far.
#[derive(Clone, Debug)]
pub struct Summary {
    pub rows: u64,
    pub invalid: u64,
    /// Per output.
    pub stats: Vec<Stats>,
    /// For a grid: the axes' sizes (last fastest) and, per axis, per value, per output, a cell.
    pub radix: Option<Vec<usize>>,
    pub cells: Vec<Vec<Vec<Cell>>>,
}

impl Summary {
    /// `outputs` quantities; `radix` the grid's axis sizes (None for random and Sobol' samples).
    pub fn new(outputs: usize, radix: Option<Vec<usize>>) -> Summary {
        let cells = radix
            .iter()
            .flatten()
            .map(|&n| vec![vec![Cell::default(); outputs]; n])
            .collect();
        Summary {
            rows: 0,
            invalid: 0,
            stats: vec![Stats::default(); outputs],
            radix,
            cells,
        }
    }

    /// One row's outputs (in [`Summary::stats`] order) at combination `index`.
    pub fn push(&mut self, index: u64, outputs: &[f64], valid: bool) {
        self.rows += 1;
        if !valid {
            self.invalid += 1;
            return;
        }
        for (s, x) in self.stats.iter_mut().zip(outputs) {
            s.push(*x, index);
        }
        if let Some(radix) = &self.radix {
            let mut rest = index;
            for (a, &n) in radix.iter().enumerate().rev() {
                let v = (rest % n as u64) as usize;
                rest /= n as u64;
                for (c, x) in self.cells[a][v].iter_mut().zip(outputs) {
                    c.count += 1;
                    c.sum.add(*x);
                    c.push_max(*x, index);
                }
            }
        }
    }

    /// Takes in another part's summary (of disjoint combinations of the same spec).
    pub fn merge(&mut self, o: &Summary) {
        self.rows += o.rows;
        self.invalid += o.invalid;
        for (s, t) in self.stats.iter_mut().zip(&o.stats) {
            s.merge(t);
        }
        for (a, b) in self.cells.iter_mut().zip(&o.cells) {
            for (va, vb) in a.iter_mut().zip(b) {
                for (ca, cb) in va.iter_mut().zip(vb) {
                    ca.merge(cb);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_parts_equal_the_whole() {
        let xs: Vec<f64> = (0..1000)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) * 1e-3 + 1e3)
            .collect();
        let mut whole = Stats::default();
        for (i, x) in xs.iter().enumerate() {
            whole.push(*x, i as u64);
        }
        let mut a = Stats::default();
        let mut b = Stats::default();
        for (i, x) in xs.iter().enumerate() {
            if i % 3 == 0 { &mut a } else { &mut b }.push(*x, i as u64);
        }
        b.merge(&a);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        for s in [&whole, &b] {
            assert!((s.mean - mean).abs() <= 1e-12 * mean.abs());
            assert!((s.std() - var.sqrt()).abs() <= 1e-9 * var.sqrt());
            assert_eq!((s.min, s.max), (1e3 - 0.05, 1e3 + 0.05));
            // Ties (the value repeats every 101): the lowest index.
            assert_eq!(
                s.index_of_min,
                xs.iter().position(|x| *x == s.min).unwrap() as u64
            );
            assert_eq!(
                s.index_of_max,
                xs.iter().position(|x| *x == s.max).unwrap() as u64
            );
        }
    }

    #[test]
    fn compensated_sum_keeps_small_terms() {
        let mut s = Sum::default();
        s.add(1e16);
        for _ in 0..1000 {
            s.add(1.0);
        }
        s.add(-1e16);
        assert_eq!(s.value(), 1000.0);
    }
}
