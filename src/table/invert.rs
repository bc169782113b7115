//! Inverse lookup: the points of a map whose interpolated quantities reach targets. The free
//! axes (continuous, not fixed) span cells; every cell whose corner values bracket each target is
//! refined by a damped Gauss–Newton (Levenberg–Marquardt) iteration on the cell's multilinear
//! interpolant, kept inside the cell; solutions are ranked by their weighted residual, and when
//! none reaches the target the nearest reachable point is reported.

use super::map::{ForceMap, Place};
use super::Error;
use rayon::prelude::*;

/// A solution of an inverse lookup.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Values of every axis (fixed ones included), in map order.
    pub point: Vec<f64>,
    /// The map's interpolated values of every column at `point`.
    pub values: Vec<f64>,
    /// Weighted residual, in units of each target quantity's range over the map.
    pub residual: f64,
}

/// The answer of an inverse lookup.
#[derive(Clone, Debug)]
pub struct Inversion {
    /// Solutions reaching the target (residual ≤ the tolerance), best first, at most `max`.
    pub solutions: Vec<Solution>,
    /// How many distinct solutions were found before truncation to `max`.
    pub found: usize,
    /// How many cells bracketed the target.
    pub bracketing_cells: usize,
    /// When no solution was found: the nearest reachable point.
    pub nearest: Option<Solution>,
}

/// Options of [`ForceMap::invert`].
#[derive(Clone, Debug)]
pub struct InvertOptions {
    /// (quantity column, target value).
    pub targets: Vec<(String, f64)>,
    /// (axis, value) held fixed (interpolated if between nodes, exact for categorical axes).
    pub fix: Vec<(String, f64)>,
    /// (quantity column, weight); default 1.
    pub weights: Vec<(String, f64)>,
    /// At most this many solutions.
    pub max: usize,
    /// A solution's weighted residual must be at most this (default 1e-9).
    pub tolerance: f64,
}

impl Default for InvertOptions {
    fn default() -> Self {
        InvertOptions {
            targets: vec![],
            fix: vec![],
            weights: vec![],
            max: 10,
            tolerance: 1e-9,
        }
    }
}

impl ForceMap {
    /// The range (max − min) of column `c` over the map, or 1 where it is constant.
    fn column_range(&self, c: usize) -> f64 {
        let w = self.width();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in self.data.chunks_exact(w) {
            lo = lo.min(r[c]);
            hi = hi.max(r[c]);
        }
        if hi > lo {
            hi - lo
        } else {
            1.0
        }
    }

    /// Inverse lookup: the points of the map whose interpolated quantities equal the targets.
    pub fn invert(&self, o: &InvertOptions) -> Result<Inversion, Error> {
        if o.targets.is_empty() {
            return Err(Error::Invalid(
                "--target: give at least one quantity=value".into(),
            ));
        }
        if o.max == 0 {
            return Err(Error::Invalid("--max must be ≥ 1".into()));
        }
        let mut tcols = vec![];
        let mut tvals = vec![];
        let mut tw = vec![];
        for (name, v) in &o.targets {
            let c = self.column_index(name)?;
            if self.axes.iter().any(|a| &a.name == name) {
                return Err(Error::Invalid(format!(
                    "--target {name}: is an axis; fix it with --fix instead"
                )));
            }
            if !v.is_finite() {
                return Err(Error::Invalid(format!(
                    "--target {name}={v}: not a finite number"
                )));
            }
            let weight = o
                .weights
                .iter()
                .find(|(n, _)| n == name)
                .map(|x| x.1)
                .unwrap_or(1.0);
            if !(weight > 0.0 && weight.is_finite()) {
                return Err(Error::Invalid(format!(
                    "--weights {name}={weight}: must be > 0"
                )));
            }
            tcols.push(c);
            tvals.push(*v);
            tw.push(weight / self.column_range(c));
        }
        for (name, _) in &o.weights {
            if !o.targets.iter().any(|(n, _)| n == name) {
                return Err(Error::Invalid(format!(
                    "--weights {name}: not one of the --target quantities"
                )));
            }
        }
        // Fixed axes and free axes; categorical or single-node free axes are enumerated.
        let mut fixed: Vec<Option<Place>> = vec![None; self.axes.len()];
        for (name, v) in &o.fix {
            let k = self.axis_index(name)?;
            let place = self
                .place(k, *v, false)
                .map_err(|e| Error::Invalid(format!("--fix {e}")))?;
            fixed[k] = Some(place);
        }
        let free: Vec<usize> = (0..self.axes.len())
            .filter(|k| {
                fixed[*k].is_none() && !self.axes[*k].categorical && self.axes[*k].values.len() > 1
            })
            .collect();
        let enumerated: Vec<usize> = (0..self.axes.len())
            .filter(|k| fixed[*k].is_none() && !free.contains(k))
            .collect();
        // Cells: mixed radix over (free axes: n − 1 cells) and (enumerated axes: n nodes).
        let dims: Vec<usize> = free
            .iter()
            .map(|k| self.axes[*k].values.len() - 1)
            .chain(enumerated.iter().map(|k| self.axes[*k].values.len()))
            .collect();
        let cells: usize = dims.iter().product();
        let ctx = Ctx {
            map: self,
            fixed: &fixed,
            free: &free,
            enumerated: &enumerated,
            dims: &dims,
            tcols: &tcols,
            tvals: &tvals,
            tw: &tw,
        };
        let results: Vec<(bool, Option<Solution>)> = (0..cells)
            .into_par_iter()
            .map(|cell| {
                if !ctx.brackets(cell) {
                    return (false, None);
                }
                (true, Some(ctx.refine(cell)))
            })
            .collect();
        let bracketing_cells = results.iter().filter(|r| r.0).count();
        let mut sols: Vec<Solution> = results
            .into_iter()
            .filter_map(|r| r.1)
            .filter(|s| s.residual <= o.tolerance)
            .collect();
        sols.sort_by(|a, b| a.residual.total_cmp(&b.residual));
        // Merge duplicates (a solution on a shared cell face is found from both cells).
        let spans: Vec<f64> = self
            .axes
            .iter()
            .map(|a| (a.coord(a.hi()) - a.coord(a.lo())).max(1e-300))
            .collect();
        let mut distinct: Vec<Solution> = vec![];
        for s in sols {
            let dup = distinct.iter().any(|d| {
                d.point
                    .iter()
                    .zip(&s.point)
                    .zip(self.axes.iter().zip(&spans))
                    .all(|((a, b), (ax, sp))| ((ax.coord(*a) - ax.coord(*b)) / sp).abs() < 1e-6)
            });
            if !dup {
                distinct.push(s);
            }
        }
        let found = distinct.len();
        distinct.truncate(o.max);
        let nearest = if found == 0 {
            Some(ctx.nearest())
        } else {
            None
        };
        Ok(Inversion {
            solutions: distinct,
            found,
            bracketing_cells,
            nearest,
        })
    }
}

/// The fixed state of one inversion.
struct Ctx<'a> {
    map: &'a ForceMap,
    fixed: &'a [Option<Place>],
    free: &'a [usize],
    enumerated: &'a [usize],
    dims: &'a [usize],
    tcols: &'a [usize],
    tvals: &'a [f64],
    tw: &'a [f64],
}

impl Ctx<'_> {
    /// The places of cell `cell` at local coordinates `u` (one per free axis, in [0, 1]).
    fn cell_places(&self, cell: usize, u: &[f64]) -> Vec<Place> {
        let mut places: Vec<Place> = self
            .fixed
            .iter()
            .map(|p| p.unwrap_or(Place { index: 0, t: 0.0 }))
            .collect();
        let mut rest = cell;
        let all: Vec<usize> = self.free.iter().chain(self.enumerated).copied().collect();
        for (j, &k) in all.iter().enumerate().rev() {
            let i = rest % self.dims[j];
            rest /= self.dims[j];
            places[k] = if j < self.free.len() {
                Place { index: i, t: u[j] }
            } else {
                Place { index: i, t: 0.0 }
            };
        }
        places
    }

    fn eval(&self, places: &[Place], out: &mut [f64]) {
        // blend needs t = 0 exactly or a real fraction; t = 1 uses the next node with weight 1.
        self.map.blend(places, out);
    }

    /// Whether the cell's corner values bracket every target (fixed axes interpolated).
    fn brackets(&self, cell: usize) -> bool {
        let nf = self.free.len();
        let mut lo = vec![f64::INFINITY; self.tcols.len()];
        let mut hi = vec![f64::NEG_INFINITY; self.tcols.len()];
        let mut out = vec![0.0; self.map.width()];
        let mut u = vec![0.0; nf];
        for corner in 0..(1usize << nf) {
            for (j, uu) in u.iter_mut().enumerate() {
                *uu = (corner >> j & 1) as f64;
            }
            self.eval(&self.cell_places(cell, &u), &mut out);
            for (q, &c) in self.tcols.iter().enumerate() {
                lo[q] = lo[q].min(out[c]);
                hi[q] = hi[q].max(out[c]);
            }
        }
        self.tvals
            .iter()
            .zip(lo.iter().zip(&hi))
            .all(|(t, (l, h))| l <= t && t <= h)
    }

    /// Weighted residual vector at local coordinates `u` of `cell`, and the full row.
    fn residual(&self, cell: usize, u: &[f64], out: &mut [f64]) -> Vec<f64> {
        self.eval(&self.cell_places(cell, u), out);
        self.tcols
            .iter()
            .zip(self.tvals.iter().zip(self.tw))
            .map(|(&c, (t, w))| w * (out[c] - t))
            .collect()
    }

    /// The Jacobian of the residual in `u`: exact for the multilinear interpolant (the
    /// interpolant is linear in each u_j, so a difference across the cell is its derivative).
    fn jacobian(&self, cell: usize, u: &[f64], out: &mut [f64]) -> Vec<Vec<f64>> {
        let mut jac = vec![vec![0.0; u.len()]; self.tcols.len()];
        for j in 0..u.len() {
            let mut a = u.to_vec();
            let mut b = u.to_vec();
            a[j] = 0.0;
            b[j] = 1.0;
            let ra = self.residual(cell, &a, out);
            let rb = self.residual(cell, &b, out);
            for q in 0..self.tcols.len() {
                jac[q][j] = rb[q] - ra[q];
            }
        }
        jac
    }

    /// Levenberg–Marquardt from a few starts inside the cell, kept in [0, 1]^k.
    fn refine(&self, cell: usize) -> Solution {
        let nf = self.free.len();
        let mut out = vec![0.0; self.map.width()];
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut starts = vec![vec![0.5; nf]];
        for j in 0..nf {
            for s in [0.15, 0.85] {
                let mut u = vec![0.5; nf];
                u[j] = s;
                starts.push(u);
            }
        }
        for start in starts {
            let mut u = start;
            let mut r = self.residual(cell, &u, &mut out);
            let mut cost: f64 = r.iter().map(|x| x * x).sum();
            let mut lambda = 1e-6;
            for _ in 0..100 {
                if cost < 1e-30 || nf == 0 {
                    break;
                }
                let jac = self.jacobian(cell, &u, &mut out);
                // Normal equations (JᵀJ + λ diag) δ = −Jᵀr.
                let mut a = vec![vec![0.0; nf]; nf];
                let mut g = vec![0.0; nf];
                for q in 0..r.len() {
                    for i in 0..nf {
                        g[i] -= jac[q][i] * r[q];
                        for j in 0..nf {
                            a[i][j] += jac[q][i] * jac[q][j];
                        }
                    }
                }
                let mut improved = false;
                for _ in 0..30 {
                    let mut m = a.clone();
                    for (i, row) in m.iter_mut().enumerate() {
                        row[i] += lambda * (a[i][i].max(1e-12));
                    }
                    let Some(d) = solve(m, g.clone()) else {
                        lambda *= 10.0;
                        continue;
                    };
                    let trial: Vec<f64> = u
                        .iter()
                        .zip(&d)
                        .map(|(x, dx)| (x + dx).clamp(0.0, 1.0))
                        .collect();
                    let rt = self.residual(cell, &trial, &mut out);
                    let ct: f64 = rt.iter().map(|x| x * x).sum();
                    if ct < cost {
                        u = trial;
                        r = rt;
                        cost = ct;
                        lambda = (lambda * 0.1).max(1e-12);
                        improved = true;
                        break;
                    }
                    lambda *= 10.0;
                }
                if !improved {
                    break;
                }
            }
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, u));
            }
            if best.as_ref().unwrap().0 < 1e-30 {
                break;
            }
        }
        let (cost, u) = best.unwrap();
        self.solution(cell, &u, cost.sqrt())
    }

    fn solution(&self, cell: usize, u: &[f64], residual: f64) -> Solution {
        let places = self.cell_places(cell, u);
        let mut values = vec![0.0; self.map.width()];
        self.eval(&places, &mut values);
        let point: Vec<f64> = places
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let a = &self.map.axes[k];
                if p.t == 0.0 {
                    a.values[p.index]
                } else if p.t == 1.0 {
                    a.values[p.index + 1]
                } else {
                    let (c0, c1) = (a.coord(a.values[p.index]), a.coord(a.values[p.index + 1]));
                    let c = c0 + p.t * (c1 - c0);
                    if a.log {
                        c.exp()
                    } else {
                        c
                    }
                }
            })
            .collect();
        // The axis columns of the row are the interpolated coordinates themselves.
        for (k, a) in self.map.axes.iter().enumerate() {
            if let Some(c) = self.map.columns.iter().position(|c| c.0 == a.name) {
                values[c] = point[k];
            }
        }
        Solution {
            point,
            values,
            residual,
        }
    }

    /// The least-residual point of the map: the best node, refined in the cells around it.
    fn nearest(&self) -> Solution {
        let nf = self.free.len();
        let cells: usize = self.dims.iter().product();
        let mut out = vec![0.0; self.map.width()];
        // Best corner over all cells (corner u ∈ {0, 1}^k).
        let mut best = (f64::INFINITY, 0usize);
        for cell in 0..cells {
            for corner in 0..(1usize << nf) {
                let u: Vec<f64> = (0..nf).map(|j| (corner >> j & 1) as f64).collect();
                let r = self.residual(cell, &u, &mut out);
                let c: f64 = r.iter().map(|x| x * x).sum();
                if c < best.0 {
                    best = (c, cell);
                }
            }
        }
        // Refine in every cell sharing that node's neighbourhood: cells within ±1 index.
        let mut idx = vec![0usize; self.dims.len()];
        let mut rest = best.1;
        for j in (0..self.dims.len()).rev() {
            idx[j] = rest % self.dims[j];
            rest /= self.dims[j];
        }
        let mut candidates = vec![];
        for off in 0..3usize.pow(nf as u32) {
            let mut cell = 0;
            let mut ok = true;
            let mut o = off;
            for (j, (&ij, &dj)) in idx.iter().zip(self.dims).enumerate() {
                let mut i = ij as i64;
                if j < nf {
                    i += (o % 3) as i64 - 1;
                    o /= 3;
                }
                if i < 0 || i >= dj as i64 {
                    ok = false;
                    break;
                }
                cell = cell * dj + i as usize;
            }
            if ok {
                candidates.push(self.refine(cell));
            }
        }
        candidates
            .into_iter()
            .min_by(|a, b| a.residual.total_cmp(&b.residual))
            .unwrap()
    }
}

/// Solves a small dense system by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|i, j| a[*i][c].abs().total_cmp(&a[*j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let pivot = a[c].clone();
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
