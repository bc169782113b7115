//! Sobol' sensitivity indices accumulated in-stream (`flapsweep sensitivity`).
//!
//! Saltelli's design: base point j gives matrices A and B from dimensions 0..D and D..2D of our
//! Sobol' sequence ([`crate::sampling::sobol`], point j + 1: the all-zero first point is
//! skipped), and for each parameter i the point AB_i (A with coordinate i from B), plus BA_i (B
//! with coordinate i from A) for second order: N(D + 2) or N(2D + 2) evaluations, in SALib's
//! order (A, AB_1..AB_D, [BA_1..BA_D,] B), so that `--evaluations` is what its
//! `sobol.analyze` reads.
//!
//! Estimators (Saltelli et al. 2010, Table 2): first order S_i = mean(f_B (f_ABi − f_A)) / V,
//! total ST_i = mean((f_A − f_ABi)²) / (2V) (Jansen 1999); second order (Saltelli 2002)
//! S_ij = mean(f_BAi f_ABj − f_A f_B) / V − S_i − S_j. V is the variance of f over A and B (1/n,
//! not 1/(n − 1)). As in SALib, f is first centred by its mean f̄ over every evaluation, which
//! makes S_i and S_ij independent of a constant added to f (ST and V are anyway): the sums are
//! kept uncentred together with Σ(f_ABi − f_A) and Σ(f_BAi + f_ABj − f_A − f_B), and centred
//! exactly at the end. Only sums are kept, per parameter and output, so memory does not grow
//! with N; they are exact ([`Sum`]), so sums of base points merged in any grouping are the same
//! bit for bit, and they are saved and loaded with serde. Confidence intervals come from batch
//! means: the N base points are split into contiguous batches, each batch gives its own indices
//! (S1, ST and S2), and the interval is the mean ± t·s/√batches.

use super::exact::Sum;
use super::summary::Moments;
use crate::sampling::sobol;
use serde::{Deserialize, Serialize};

/// The most parameters: 2D Sobol' dimensions are needed.
pub const MAX_PARAMETERS: usize = sobol::MAX_DIMS / 2;

/// The Saltelli design over D parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Design {
    pub d: usize,
    pub second_order: bool,
}

impl Design {
    /// Evaluations per base point.
    pub fn per_base(&self) -> usize {
        if self.second_order {
            2 * self.d + 2
        } else {
            self.d + 2
        }
    }

    /// The unit-cube points of base point `j`, in SALib's order A, AB_0..AB_{D−1}[, BA_0..],
    /// B: `per_base()` rows of D coordinates appended to `out`.
    pub fn points(&self, j: u64, out: &mut Vec<f64>) {
        let d = self.d;
        let a: Vec<f64> = (0..d).map(|k| sobol::point(j + 1, k, 0)).collect();
        let b: Vec<f64> = (0..d).map(|k| sobol::point(j + 1, d + k, 0)).collect();
        out.extend(&a);
        for i in 0..d {
            out.extend((0..d).map(|k| if k == i { b[k] } else { a[k] }));
        }
        if self.second_order {
            for i in 0..d {
                out.extend((0..d).map(|k| if k == i { a[k] } else { b[k] }));
            }
        }
        out.extend(&b);
    }
}

/// The sums of one output over some base points.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sums {
    d: usize,
    pub n: u64,
    /// f over A and B together (for V).
    var: Moments,
    /// Σ f over every evaluation (for the centring f̄), and how many.
    all: Sum,
    all_n: u64,
    /// Σ f_B (f_ABi − f_A) and Σ (f_ABi − f_A), per i.
    first: Vec<Sum>,
    first_shift: Vec<Sum>,
    /// Σ (f_A − f_ABi)², per i.
    total: Vec<Sum>,
    /// Σ (f_BAi f_ABj − f_A f_B) and Σ (f_BAi + f_ABj − f_A − f_B), i < j, row-major.
    second: Vec<Sum>,
    second_shift: Vec<Sum>,
}

/// Indices estimated from some sums.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Indices {
    pub first: Vec<f64>,
    pub total: Vec<f64>,
    /// S_ij for i < j, as `[i][j]` (zero on and below the diagonal), with second order.
    pub second: Option<Vec<Vec<f64>>>,
}

impl Sums {
    pub fn new(design: &Design) -> Sums {
        let d = design.d;
        let pairs = if design.second_order { d * d } else { 0 };
        Sums {
            d,
            n: 0,
            var: Moments::default(),
            all: Sum::default(),
            all_n: 0,
            first: vec![Sum::default(); d],
            first_shift: vec![Sum::default(); d],
            total: vec![Sum::default(); d],
            second: vec![Sum::default(); pairs],
            second_shift: vec![Sum::default(); pairs],
        }
    }

    /// One base point's values of this output, in [`Design::points`] order.
    pub fn push(&mut self, f: &[f64]) {
        let d = self.d;
        let (fa, fb) = (f[0], f[f.len() - 1]);
        self.n += 1;
        self.var.push(fa);
        self.var.push(fb);
        for &x in f {
            self.all.add(x);
        }
        self.all_n += f.len() as u64;
        for i in 0..d {
            let fab = f[1 + i];
            self.first[i].add(fb * (fab - fa));
            self.first_shift[i].add(fab - fa);
            self.total[i].add((fa - fab) * (fa - fab));
        }
        if !self.second.is_empty() {
            for i in 0..d {
                for j in i + 1..d {
                    let (fba, fab) = (f[1 + d + i], f[1 + j]);
                    self.second[i * d + j].add(fba * fab - fa * fb);
                    self.second_shift[i * d + j].add(fba + fab - fa - fb);
                }
            }
        }
    }

    /// Takes in the sums of other base points.
    pub fn merge(&mut self, o: &Sums) {
        self.n += o.n;
        self.var.merge(&o.var);
        self.all.merge(&o.all);
        self.all_n += o.all_n;
        for (mine, theirs) in [
            (&mut self.first, &o.first),
            (&mut self.first_shift, &o.first_shift),
            (&mut self.total, &o.total),
            (&mut self.second, &o.second),
            (&mut self.second_shift, &o.second_shift),
        ] {
            for (a, b) in mine.iter_mut().zip(theirs) {
                a.merge(b);
            }
        }
    }

    /// The variance of the output over A and B.
    pub fn variance(&self) -> f64 {
        self.var.variance()
    }

    /// The mean f̄ of the output over every evaluation (the centring).
    pub fn mean(&self) -> f64 {
        self.all.value() / self.all_n as f64
    }

    pub fn indices(&self) -> Indices {
        let (n, v, d, m) = (self.n as f64, self.variance(), self.d, self.mean());
        // Σ (f_B − f̄)(f_ABi − f_A) = Σ f_B (f_ABi − f_A) − f̄ Σ (f_ABi − f_A).
        let first: Vec<f64> = (0..d)
            .map(|i| (self.first[i].value() - m * self.first_shift[i].value()) / n / v)
            .collect();
        let total = self
            .total
            .iter()
            .map(|s| s.value() / (2.0 * n) / v)
            .collect();
        let second = (!self.second.is_empty()).then(|| {
            (0..d)
                .map(|i| {
                    (0..d)
                        .map(|j| {
                            let k = i * d + j;
                            if j > i {
                                (self.second[k].value() - m * self.second_shift[k].value()) / n / v
                                    - first[i]
                                    - first[j]
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect()
        });
        Indices {
            first,
            total,
            second,
        }
    }
}

/// Sums per batch of base points and per output.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Accumulator {
    pub design: Design,
    /// Base points in all.
    pub n: u64,
    /// `[batch][output]`.
    pub batches: Vec<Vec<Sums>>,
    /// Base points skipped because one of their evaluations was invalid.
    pub skipped: u64,
}

/// Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom (then 1.96).
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// An index with its 95 % interval (from the batch means).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// The indices of one output with their intervals ([`Accumulator::estimates`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Estimates {
    pub first: Vec<Estimate>,
    pub total: Vec<Estimate>,
    /// With second order: S_ij as `[i][j]` for i < j, `None` on and below the diagonal.
    pub second: Option<Vec<Vec<Option<Estimate>>>>,
}

impl Accumulator {
    /// `n` base points in `batches` contiguous batches, for `outputs` outputs.
    pub fn new(design: Design, n: u64, batches: usize, outputs: usize) -> Accumulator {
        Accumulator {
            design,
            n,
            batches: vec![vec![Sums::new(&design); outputs]; batches],
            skipped: 0,
        }
    }

    /// Base point `j`'s values: `f[output]` holds that output in [`Design::points`] order;
    /// `None` when an evaluation was invalid (the base point is skipped).
    pub fn push(&mut self, j: u64, f: Option<&[Vec<f64>]>) {
        let Some(f) = f else {
            self.skipped += 1;
            return;
        };
        let b = ((j as u128 * self.batches.len() as u128) / self.n as u128) as usize;
        for (s, fo) in self.batches[b].iter_mut().zip(f) {
            s.push(fo);
        }
    }

    /// Takes in another part's sums (other base points of the same design, `n` and batches):
    /// exact, so the parts of a split design give the whole's indices bit for bit.
    pub fn merge(&mut self, o: &Accumulator) {
        self.skipped += o.skipped;
        for (a, b) in self.batches.iter_mut().zip(&o.batches) {
            for (x, y) in a.iter_mut().zip(b) {
                x.merge(y);
            }
        }
    }

    /// The sums over every batch, per output.
    pub fn whole(&self) -> Vec<Sums> {
        let mut w = self.batches[0].clone();
        for b in &self.batches[1..] {
            for (a, s) in w.iter_mut().zip(b) {
                a.merge(s);
            }
        }
        w
    }

    /// First-, total- and (when the design has it) second-order indices of output `o`, each
    /// with its interval from the batches.
    pub fn estimates(&self, o: usize) -> Estimates {
        let whole = self.whole()[o].indices();
        let per: Vec<Indices> = self.batches.iter().map(|b| b[o].indices()).collect();
        let r = per.len();
        let t = if r >= 2 {
            T975.get(r - 2).copied().unwrap_or(1.96)
        } else {
            f64::NAN
        };
        let ci = |value: f64, xs: Vec<f64>| {
            let m = xs.iter().sum::<f64>() / r as f64;
            let s = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (r as f64 - 1.0)).sqrt();
            let h = t * s / (r as f64).sqrt();
            Estimate {
                value,
                low: value - h,
                high: value + h,
            }
        };
        let d = self.design.d;
        let first = (0..d)
            .map(|i| ci(whole.first[i], per.iter().map(|p| p.first[i]).collect()))
            .collect();
        let total = (0..d)
            .map(|i| ci(whole.total[i], per.iter().map(|p| p.total[i]).collect()))
            .collect();
        let second = whole.second.as_ref().map(|s2| {
            (0..d)
                .map(|i| {
                    (0..d)
                        .map(|j| {
                            (j > i).then(|| {
                                let xs = per
                                    .iter()
                                    .map(|p| p.second.as_ref().map_or(f64::NAN, |b| b[i][j]))
                                    .collect();
                                ci(s2[i][j], xs)
                            })
                        })
                        .collect()
                })
                .collect()
        });
        Estimates {
            first,
            total,
            second,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Ishigami's function (a = 7, b = 0.1) on [−π, π]³ and its analytic indices.
    #[test]
    fn ishigami_indices_match_the_analytic_values() {
        let (a, b) = (7.0, 0.1);
        let f = |x: &[f64]| {
            let x: Vec<f64> = x.iter().map(|u| -PI + 2.0 * PI * u).collect();
            x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
        };
        let v = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
        let s1 = [v1 / v, v2 / v, 0.0];
        let st = [(v1 + v13) / v, v2 / v, v13 / v];
        let design = Design {
            d: 3,
            second_order: true,
        };
        let n = 1u64 << 14;
        let mut acc = Accumulator::new(design, n, 16, 1);
        let mut pts = Vec::new();
        for j in 0..n {
            pts.clear();
            design.points(j, &mut pts);
            let y: Vec<f64> = pts.chunks_exact(3).map(f).collect();
            acc.push(j, Some(&[y]));
        }
        let Estimates {
            first,
            total,
            second,
        } = acc.estimates(0);
        for i in 0..3 {
            assert!(
                (first[i].value - s1[i]).abs() < 0.02,
                "S{}: {:?} vs {}",
                i + 1,
                first[i],
                s1[i]
            );
            assert!(
                (total[i].value - st[i]).abs() < 0.02,
                "ST{}: {:?} vs {}",
                i + 1,
                total[i],
                st[i]
            );
            // The intervals are honest: they contain the truth, and are narrow.
            assert!(
                first[i].low - 0.01 <= s1[i] && s1[i] <= first[i].high + 0.01,
                "{:?}",
                first[i]
            );
            assert!(first[i].high - first[i].low < 0.1);
        }
        let s2 = second.unwrap();
        let s = |i: usize, j: usize| s2[i][j].clone().unwrap();
        assert!(
            (s(0, 2).value - v13 / v).abs() < 0.03,
            "S13 = {:?}",
            s(0, 2)
        );
        assert!(
            s(0, 1).value.abs() < 0.03 && s(1, 2).value.abs() < 0.03,
            "{s2:?}"
        );
        // S2 has intervals too, containing the truth, and none on or below the diagonal.
        for (i, j, truth) in [(0, 1, 0.0), (0, 2, v13 / v), (1, 2, 0.0)] {
            let e = s(i, j);
            assert!(e.low < e.high && e.high - e.low < 0.1, "S{i}{j}: {e:?}");
            assert!(
                e.low - 0.01 <= truth && truth <= e.high + 0.01,
                "S{i}{j}: {e:?} vs {truth}"
            );
        }
        assert!(s2[1][0].is_none() && s2[1][1].is_none());
    }

    /// Base points split into parts at any point (within a batch too), each part's sums saved
    /// as JSON, loaded and merged: the same sums, stored byte for byte, and the same estimates.
    #[test]
    fn parts_saved_and_merged_give_the_whole() {
        let design = Design {
            d: 2,
            second_order: true,
        };
        let n = 200u64;
        let f = |x: &[f64]| (3.0 * x[0]).sin() + 1e3 * x[1] * x[1] + x[0] * x[1];
        let mut pts = Vec::new();
        let mut feed = |acc: &mut Accumulator, js: std::ops::Range<u64>| {
            for j in js {
                pts.clear();
                design.points(j, &mut pts);
                let y: Vec<f64> = pts.chunks_exact(2).map(f).collect();
                acc.push(j, (j % 37 != 5).then_some(&[y][..]));
            }
        };
        let mut whole = Accumulator::new(design, n, 8, 1);
        feed(&mut whole, 0..n);
        let want = serde_json::to_string(&whole).unwrap();
        for cuts in [[0, 101], [13, 14], [77, 190]] {
            let bounds = [0, cuts[0], cuts[1], n];
            let mut merged = Accumulator::new(design, n, 8, 1);
            for w in bounds.windows(2) {
                let mut part = Accumulator::new(design, n, 8, 1);
                feed(&mut part, w[0]..w[1]);
                let saved = serde_json::to_string(&part).unwrap();
                merged.merge(&serde_json::from_str(&saved).unwrap());
            }
            assert_eq!(serde_json::to_string(&merged).unwrap(), want, "{cuts:?}");
            assert_eq!(merged.estimates(0), whole.estimates(0), "{cuts:?}");
        }
    }

    /// Centred by the mean of every evaluation (as SALib), S1 and S2 do not move when a constant
    /// is added to the output (ST and V never do); uncentred, S1 would move by about
    /// c·mean(f_ABi − f_A)/V.
    #[test]
    fn a_constant_added_to_the_output_changes_no_index() {
        let design = Design {
            d: 3,
            second_order: true,
        };
        let n = 1u64 << 10;
        let f = |x: &[f64]| (7.0 * x[0]).sin() + x[1] * x[1] * (1.0 + x[2]);
        let mut plain = Accumulator::new(design, n, 8, 1);
        let mut shifted = Accumulator::new(design, n, 8, 1);
        let mut pts = Vec::new();
        for j in 0..n {
            pts.clear();
            design.points(j, &mut pts);
            let y: Vec<f64> = pts.chunks_exact(3).map(f).collect();
            plain.push(j, Some(std::slice::from_ref(&y)));
            shifted.push(j, Some(&[y.iter().map(|v| v + 100.0).collect()]));
        }
        let (a, b) = (plain.estimates(0), shifted.estimates(0));
        let near = |x: &Estimate, y: &Estimate| {
            (x.value - y.value).abs() < 1e-9
                && (x.low - y.low).abs() < 1e-9
                && (x.high - y.high).abs() < 1e-9
        };
        for i in 0..3 {
            assert!(
                near(&a.first[i], &b.first[i]),
                "{:?} {:?}",
                a.first[i],
                b.first[i]
            );
            assert!(near(&a.total[i], &b.total[i]));
        }
        let (s2a, s2b) = (a.second.unwrap(), b.second.unwrap());
        for i in 0..3 {
            for j in i + 1..3 {
                let (x, y) = (s2a[i][j].as_ref().unwrap(), s2b[i][j].as_ref().unwrap());
                assert!(near(x, y), "S{i}{j}: {x:?} {y:?}");
            }
        }
    }
}
