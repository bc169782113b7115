//! `--summary`: each output's count, min, max (with the index of each, ties to the lower index),
//! mean and standard deviation over the valid rows, and for a grid, per axis value, each output's
//! marginal mean and max.
//!
//! Every sum is exact ([`Sum`]) and every statistic a function of exact sums alone, so a summary
//! is the same, bit for bit, however its rows were chunked or split into parts and merged.
//! [`Summarize`] is the kind, written as `summary.json`.

use super::exact::Sum;
use super::state::float;
use super::{Columns, Context, Error, Folder, Key, Reducer, Reduction, Request, Row, Sees, Takes};
use crate::core::model::QUANTITIES;
use crate::spec::{Sampling, Spec};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Count, Σx and Σx² (x² exactly, as hi + lo), from which the mean and the variance follow.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Moments {
    pub count: u64,
    sum: Sum,
    squares: Sum,
}

impl Moments {
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        self.sum.add(x);
        self.squares.add_product(x, x);
    }

    pub fn merge(&mut self, o: &Moments) {
        self.count += o.count;
        self.sum.merge(&o.sum);
        self.squares.merge(&o.squares);
    }

    /// Σx / n, from Σx correctly rounded (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.sum.value() / self.count as f64
    }

    /// The population variance D / n², where D = n Σx² − (Σx)² is summed exactly from the
    /// canonical expansions of the two sums (every product split into hi + lo by an FMA) and
    /// then rounded once: no cancellation is left, and D depends on the exact sums alone. D ≥ 0
    /// (Cauchy–Schwarz); products that underflow could take it below, hence the clamp.
    pub fn variance(&self) -> f64 {
        let n = self.count as f64;
        let mut d = Sum::default();
        for q in self.squares.expansion() {
            d.add_product(q, n);
        }
        let s = self.sum.expansion();
        for a in &s {
            for b in &s {
                d.add_product(-a, *b);
            }
        }
        let d = d.value();
        // (A NaN D stays NaN.)
        if d < 0.0 {
            0.0
        } else {
            d / (n * n)
        }
    }

    /// The population standard deviation.
    pub fn std(&self) -> f64 {
        self.variance().sqrt()
    }
}

/// One output's statistics.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Stats {
    pub moments: Moments,
    #[serde(with = "float")]
    pub min: f64,
    pub index_of_min: u64,
    #[serde(with = "float")]
    pub max: f64,
    pub index_of_max: u64,
}

impl Default for Stats {
    fn default() -> Stats {
        Stats {
            moments: Moments::default(),
            min: f64::INFINITY,
            index_of_min: u64::MAX,
            max: f64::NEG_INFINITY,
            index_of_max: u64::MAX,
        }
    }
}

impl Stats {
    pub fn push(&mut self, x: f64, index: u64) {
        self.moments.push(x);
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

    pub fn merge(&mut self, o: &Stats) {
        self.moments.merge(&o.moments);
        self.extremes(o.min, o.index_of_min, o.max, o.index_of_max);
    }
}

/// One output at one axis value: count, sum and max (with its index).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Cell {
    pub count: u64,
    pub sum: Sum,
    #[serde(with = "float")]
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
    /// The marginal mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.sum.value() / self.count as f64
    }
}

/// The summary of the rows seen so far.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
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
            stats: vec![Stats::default(); outputs],
            radix,
            cells,
        }
    }

    /// True when `o` has the outputs and the grid of this summary (so that they merge).
    pub fn same_layout(&self, o: &Summary) -> bool {
        self.stats.len() == o.stats.len()
            && self.radix == o.radix
            && self.cells.len() == o.cells.len()
            && self.cells.iter().zip(&o.cells).all(|(a, b)| {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.len() == y.len())
            })
    }

    /// One valid row's outputs (in [`Summary::stats`] order) at combination `index`.
    pub fn push(&mut self, index: u64, outputs: &[f64]) {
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

/// The summary kind: the statistics of every output, from the column of the first.
#[derive(Clone, Debug)]
pub struct Summarize {
    /// Where a row's outputs start (after the axes).
    first: usize,
    pub summary: Summary,
}

impl Reduction for Summarize {
    const KEYS: &'static [Key] = &[Key {
        name: "summary",
        takes: Takes::Switch,
        help: "Each output's min, max (with their indices), mean and std, and per grid axis value \
the marginal mean and max (summary.json)",
        doc: "write a summary of every output (sweep --summary)",
    }];
    const FILES: &'static [&'static str] = &["summary.json"];
    /// Every valid row, also those `--keep` holds back.
    const SEES: Sees = Sees::AllValid;
    const UNLIKE: &'static str = "a summary not of this spec's outputs and grid";
    type State = Summary;

    fn new(request: &Request, cx: &Context<'_>) -> Result<Option<Summarize>, Error> {
        let spec = cx.spec;
        let radix = matches!(spec.sampling, Sampling::Grid)
            .then(|| spec.axes.iter().map(|a| a.values.len()).collect());
        Ok(request.summary.then(|| Summarize {
            first: cx.columns.n_axes,
            summary: Summary::new(QUANTITIES.len(), radix),
        }))
    }

    fn take(&mut self, row: &Row<'_>) -> bool {
        let outputs = &row.values()[self.first..self.first + QUANTITIES.len()];
        self.summary.push(row.index, outputs);
        true
    }

    fn merge(&mut self, other: Summarize) {
        self.summary.merge(&other.summary);
    }

    fn state(&self) -> Summary {
        self.summary.clone()
    }

    fn load(&mut self, saved: Summary, _: &Columns) -> Result<(), Error> {
        if !self.summary.same_layout(&saved) {
            return Err(Error::BadState(Self::UNLIKE));
        }
        self.summary = saved;
        Ok(())
    }

    fn write(&self, folder: &Folder<'_>) -> Result<Vec<PathBuf>, Error> {
        let js = self.json(folder.spec, folder.rows, folder.invalid);
        Ok(vec![folder.json("summary.json", &js)?])
    }
}

impl Summarize {
    /// The summary as JSON (`summary.json`), of `rows` rows of which `invalid` invalid.
    pub fn json(&self, spec: &Spec, rows: u64, invalid: u64) -> serde_json::Value {
        let s = &self.summary;
        let mut outputs = serde_json::Map::new();
        for (q, st) in QUANTITIES.iter().zip(&s.stats) {
            // An empty output has no extremes, mean or indices.
            let (count, empty) = (st.moments.count, st.moments.count == 0);
            let or_null = |v: serde_json::Value| if empty { serde_json::Value::Null } else { v };
            outputs.insert(
                q.name.into(),
                serde_json::json!({
                    "count": count,
                    "min": or_null(num(st.min)),
                    "index_of_min": or_null(st.index_of_min.into()),
                    "max": or_null(num(st.max)),
                    "index_of_max": or_null(st.index_of_max.into()),
                    "mean": or_null(num(st.moments.mean())),
                    "std": num(st.moments.std()),
                    "unit": q.unit,
                }),
            );
        }
        let marginals = s.radix.as_ref().map(|_| {
            let mut m = serde_json::Map::new();
            for (a, cells) in spec.axes.iter().zip(&s.cells) {
                let mut per = serde_json::Map::new();
                per.insert("values".into(), serde_json::json!(a.values));
                for (qi, q) in QUANTITIES.iter().enumerate() {
                    let mean: Vec<serde_json::Value> =
                        cells.iter().map(|c| num(c[qi].mean())).collect();
                    let max: Vec<serde_json::Value> =
                        cells.iter().map(|c| num(c[qi].max)).collect();
                    let imax: Vec<serde_json::Value> = cells
                        .iter()
                        .map(|c| match c[qi].count {
                            0 => serde_json::Value::Null,
                            _ => c[qi].index_of_max.into(),
                        })
                        .collect();
                    per.insert(
                        q.name.into(),
                        serde_json::json!({"mean": mean, "max": max, "index_of_max": imax}),
                    );
                }
                per.insert(
                    "valid_rows".into(),
                    serde_json::json!(cells
                        .iter()
                        .map(|c| c.first().map_or(0, |c| c.count))
                        .collect::<Vec<_>>()),
                );
                m.insert(a.name().into(), serde_json::Value::Object(per));
            }
            serde_json::Value::Object(m)
        });
        serde_json::json!({
            "rows": rows,
            "invalid_rows": invalid,
            "outputs": outputs,
            "marginals": marginals,
        })
    }
}

impl Reducer {
    /// The summary as JSON (`summary.json`; none without `--summary`).
    pub fn summary_json(&self, spec: &Spec) -> Option<serde_json::Value> {
        let (rows, invalid) = (self.rows, self.invalid);
        self.summary.as_ref().map(|s| s.json(spec, rows, invalid))
    }
}

/// A finite number as JSON, else null.
fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        x.into()
    } else {
        serde_json::Value::Null
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_match_two_pass_statistics_and_merge_exactly() {
        let xs: Vec<f64> = (0..1000)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) * 1e-3 + 1e3)
            .collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        let mut whole = Moments::default();
        xs.iter().for_each(|x| whole.push(*x));
        let mut a = Moments::default();
        let mut b = Moments::default();
        for (i, x) in xs.iter().enumerate() {
            if i % 3 == 0 { &mut a } else { &mut b }.push(*x);
        }
        b.merge(&a);
        assert!((whole.mean() - mean).abs() <= 1e-15 * mean);
        // Huge mean, small spread: no cancellation is left in D.
        assert!((whole.std() - var.sqrt()).abs() <= 1e-12 * var.sqrt());
        assert_eq!(whole.mean().to_bits(), b.mean().to_bits());
        assert_eq!(whole.std().to_bits(), b.std().to_bits());
        let empty = Moments::default();
        assert!(empty.mean().is_nan() && empty.std().is_nan());
    }

    /// A stream of rows split at random points into parts, each fed in random chunks, merged in
    /// any order: the same summary, stored byte for byte.
    #[test]
    fn a_summary_does_not_depend_on_the_split() {
        let radix = vec![3, 5, 4, 7];
        let n: u64 = 420;
        let rng = |k: u64| crate::sampling::pcg::pcg(k as u32) as u64;
        let rows: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let u = rng(i) as f64 / u32::MAX as f64;
                [(u - 0.3) * 1e-5, 1e3 + u * 1e-9]
            })
            .collect();
        let feed = |s: &mut Summary, from: u64, to: u64| {
            for i in (from..to).filter(|i| i % 11 != 4) {
                s.push(i, &rows[i as usize]);
            }
        };
        let mut whole = Summary::new(2, Some(radix.clone()));
        feed(&mut whole, 0, n);
        let want = serde_json::to_string(&whole).unwrap();
        // Stored, each sum is 1–3 numbers.
        let longest = whole
            .stats
            .iter()
            .flat_map(|s| [&s.moments.sum, &s.moments.squares])
            .map(|s| s.expansion().len())
            .max();
        assert!(longest <= Some(3), "expansions of {longest:?} numbers");
        for trial in 0..20u64 {
            let mut cuts: Vec<u64> = (0..1 + trial % 4).map(|k| rng(trial * 7 + k) % n).collect();
            cuts.extend([0, n]);
            cuts.sort();
            let mut parts: Vec<Summary> = cuts
                .windows(2)
                .map(|w| {
                    let mut s = Summary::new(2, Some(radix.clone()));
                    let mut at = w[0];
                    while at < w[1] {
                        let to = (at + 1 + rng(at + trial) % 9).min(w[1]);
                        feed(&mut s, at, to);
                        at = to;
                    }
                    s
                })
                .collect();
            if trial % 2 == 1 {
                parts.reverse();
            }
            let mut merged = parts.remove(0);
            parts.iter().for_each(|p| merged.merge(p));
            assert_eq!(
                serde_json::to_string(&merged).unwrap(),
                want,
                "cuts {cuts:?}"
            );
            let back: Summary = serde_json::from_str(&want).unwrap();
            assert_eq!(serde_json::to_string(&back).unwrap(), want);
        }
    }
}
