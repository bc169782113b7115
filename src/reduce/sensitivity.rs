//! Sobol' sensitivity indices accumulated in-stream (`flapsweep sensitivity`).
//!
//! Saltelli's design: base point j gives matrices A and B from dimensions 0..D and D..2D of our
//! Sobol' sequence ([`crate::sampling::sobol`], point j + 1: the all-zero first point is
//! skipped), and for each parameter i the point AB_i (A with coordinate i from B), plus BA_i (B
//! with coordinate i from A) for second order: N(D + 2) or N(2D + 2) evaluations.
//!
//! Estimators (Saltelli et al. 2010, Table 2): first order S_i = mean(f_B (f_ABi − f_A)) / V,
//! total ST_i = mean((f_A − f_ABi)²) / (2V) (Jansen 1999); second order (Saltelli 2002)
//! S_ij = mean(f_BAi f_ABj − f_A f_B) / V − S_i − S_j. V is the variance of f over A and B.
//! Only sums are kept, per parameter and output, so memory does not grow with N. Confidence
//! intervals come from batch means: the N base points are split into contiguous batches, each
//! batch gives its own indices, and the interval is the mean ± t·s/√batches.

use super::summary::Stats;
use crate::sampling::sobol;

/// The most parameters: 2D Sobol' dimensions are needed.
pub const MAX_PARAMETERS: usize = sobol::MAX_DIMS / 2;

/// The Saltelli design over D parameters.
#[derive(Clone, Copy, Debug)]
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

    /// The unit-cube points of base point `j`, in the order A, B, AB_0..AB_{D−1}[, BA_0..]:
    /// `per_base()` rows of D coordinates appended to `out`.
    pub fn points(&self, j: u64, out: &mut Vec<f64>) {
        let d = self.d;
        let a: Vec<f64> = (0..d).map(|k| sobol::point(j + 1, k, 0)).collect();
        let b: Vec<f64> = (0..d).map(|k| sobol::point(j + 1, d + k, 0)).collect();
        out.extend(&a);
        out.extend(&b);
        for i in 0..d {
            out.extend((0..d).map(|k| if k == i { b[k] } else { a[k] }));
        }
        if self.second_order {
            for i in 0..d {
                out.extend((0..d).map(|k| if k == i { a[k] } else { b[k] }));
            }
        }
    }
}

/// The sums of one output over some base points.
#[derive(Clone, Debug)]
pub struct Sums {
    d: usize,
    pub n: u64,
    /// f over A and B together (for V).
    var: Stats,
    /// Σ f_B (f_ABi − f_A), per i.
    first: Vec<f64>,
    /// Σ (f_A − f_ABi)², per i.
    total: Vec<f64>,
    /// Σ (f_BAi f_ABj − f_A f_B), i < j, row-major.
    second: Vec<f64>,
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
        Sums {
            d,
            n: 0,
            var: Stats::default(),
            first: vec![0.0; d],
            total: vec![0.0; d],
            second: if design.second_order {
                vec![0.0; d * d]
            } else {
                Vec::new()
            },
        }
    }

    /// One base point's values of this output, in [`Design::points`] order.
    pub fn push(&mut self, f: &[f64]) {
        let d = self.d;
        let (fa, fb) = (f[0], f[1]);
        self.n += 1;
        self.var.push(fa, 0);
        self.var.push(fb, 0);
        for i in 0..d {
            let fab = f[2 + i];
            self.first[i] += fb * (fab - fa);
            self.total[i] += (fa - fab) * (fa - fab);
        }
        if !self.second.is_empty() {
            for i in 0..d {
                for j in i + 1..d {
                    self.second[i * d + j] += f[2 + d + i] * f[2 + j] - fa * fb;
                }
            }
        }
    }

    /// Takes in the sums of other base points.
    pub fn merge(&mut self, o: &Sums) {
        self.n += o.n;
        self.var.merge(&o.var);
        for (a, b) in self.first.iter_mut().zip(&o.first) {
            *a += b;
        }
        for (a, b) in self.total.iter_mut().zip(&o.total) {
            *a += b;
        }
        for (a, b) in self.second.iter_mut().zip(&o.second) {
            *a += b;
        }
    }

    /// The variance of the output over A and B.
    pub fn variance(&self) -> f64 {
        let s = self.var.std();
        s * s
    }

    pub fn indices(&self) -> Indices {
        let (n, v, d) = (self.n as f64, self.variance(), self.d);
        let first: Vec<f64> = self.first.iter().map(|s| s / n / v).collect();
        let total = self.total.iter().map(|s| s / (2.0 * n) / v).collect();
        let second = (!self.second.is_empty()).then(|| {
            (0..d)
                .map(|i| {
                    (0..d)
                        .map(|j| {
                            if j > i {
                                self.second[i * d + j] / n / v - first[i] - first[j]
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
#[derive(Clone, Debug)]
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

    /// First- and total-order indices of output `o` with their intervals, and second order
    /// (point estimates) when the design has it.
    pub fn estimates(&self, o: usize) -> (Vec<Estimate>, Vec<Estimate>, Option<Vec<Vec<f64>>>) {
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
        (first, total, whole.second)
    }
}

/// Base points evaluated together (one parallel batch of rows).
const BASE_PER_CHUNK: u64 = 2048;

/// Runs the design of `spec`'s swept parameters (each over its range, uniform, in the log for
/// log axes; list axes pick a listed value) on a CPU backend and accumulates outputs `outputs`
/// (indices into `QUANTITIES`). The GPU kernel decodes grid, random and Sobol' indices only, so
/// a GPU engine is refused.
pub fn run(
    spec: &crate::spec::Spec,
    engine: &crate::backend::Engine,
    outputs: &[usize],
    n: u64,
    second_order: bool,
    batches: usize,
) -> Result<Accumulator, String> {
    use crate::backend::{row, row_width, Engine};
    use rayon::prelude::*;
    let d = spec.axes.len();
    if d == 0 || d > MAX_PARAMETERS {
        return Err(format!(
            "{}: sensitivity needs 1 to {MAX_PARAMETERS} swept parameters (2D Sobol' dimensions), and the spec sweeps {d}",
            spec.source
        ));
    }
    let single = match engine {
        Engine::Cpu => true,
        Engine::Reference => false,
        Engine::Gpu(_) => {
            return Err(
                "sensitivity runs on --backend cpu or --backend reference: the GPU kernel \
                        decodes only grid, random and Sobol' indices, not Saltelli's design"
                    .into(),
            )
        }
    };
    let design = Design { d, second_order };
    let per = design.per_base();
    let mut acc = Accumulator::new(design, n, batches, outputs.len());
    let elements = spec.elements();
    let width = row_width(d);
    let q0 = d;
    let mut start = 0;
    while start < n {
        let m = BASE_PER_CHUNK.min(n - start);
        // Each base point: its rows of outputs, or None if one is invalid.
        let vals: Vec<Option<Vec<Vec<f64>>>> = (start..start + m)
            .into_par_iter()
            .map(|j| {
                let mut pts = Vec::with_capacity(per * d);
                design.points(j, &mut pts);
                let mut f = vec![vec![0.0; per]; outputs.len()];
                let mut r64 = vec![0.0f64; width];
                let mut r32 = vec![0.0f32; width];
                for (k, u) in pts.chunks_exact(d).enumerate() {
                    let mut p = spec.base;
                    for (a, x) in spec.axes.iter().zip(u) {
                        p[a.slot] = a.sample(*x);
                    }
                    if single {
                        row::<f32>(spec, &p, &elements, &mut r32);
                        r64.iter_mut().zip(&r32).for_each(|(a, b)| *a = *b as f64);
                    } else {
                        row::<f64>(spec, &p, &elements, &mut r64);
                    }
                    if r64[width - 1] == 0.0 {
                        return None;
                    }
                    for (fo, &o) in f.iter_mut().zip(outputs) {
                        fo[k] = r64[q0 + o];
                    }
                }
                Some(f)
            })
            .collect();
        for (i, v) in vals.iter().enumerate() {
            acc.push(start + i as u64, v.as_deref());
        }
        start += m;
    }
    Ok(acc)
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
        let (first, total, second) = acc.estimates(0);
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
        assert!((s2[0][2] - v13 / v).abs() < 0.03, "S13 = {}", s2[0][2]);
        assert!(s2[0][1].abs() < 0.03 && s2[1][2].abs() < 0.03, "{s2:?}");
    }
}
