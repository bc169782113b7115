//! The local stage: sequential quadratic programming (Powell's damped BFGS of the Lagrangian's
//! Hessian, an ℓ1 merit with a backtracking line search and a second-order correction against
//! the Maratos effect) in the scaled coordinates z ∈ [0, 1]ⁿ, with the objective and each
//! constraint divided by its scale ([`Scales`]). Each step is the quadratic program of
//! [`super::qp`]; where the linearised constraints are inconsistent, a restoration step
//! minimises their violation within the box instead.
//!
//! At the end the multipliers come from the stationarity condition over the active set (least
//! squares on the gradients of the active constraints and bounds), which also gives the KKT
//! residual that is reported.

use super::qp;
use super::{BoundReport, ConstraintReport, Optimum, Point, Problem, Relation};
use crate::core::model::QUANTITIES;
use nalgebra::{DMatrix, DVector};

/// What the objective and each constraint are divided by.
#[derive(Clone, Debug, PartialEq)]
pub struct Scales {
    pub objective: f64,
    pub constraints: Vec<f64>,
}

impl Scales {
    /// The scales at a point: |objective|, and each constraint's |right side| (where it is 0,
    /// |left side|; 1 where both are 0). `typical` (the global sample's median |values|, in
    /// the same order) is used where given and the point's are 0.
    pub fn at(point: &Point, typical: Option<&Scales>) -> Scales {
        let pick = |v: f64, t: Option<f64>| {
            if v.abs() > 0.0 {
                v.abs()
            } else {
                t.filter(|t| *t > 0.0).unwrap_or(1.0)
            }
        };
        let objective = pick(point.objective, typical.map(|t| t.objective));
        let constraints = (0..point.residuals.len())
            .map(|i| {
                let t = typical.map(|t| t.constraints[i]);
                if point.rhs[i] != 0.0 {
                    point.rhs[i].abs()
                } else {
                    pick(point.lhs[i], t)
                }
            })
            .collect();
        Scales {
            objective,
            constraints: floored(constraints),
        }
    }
}

/// Each constraint's scale at least [`SCALE_FLOOR`] × the largest: a constraint that holds by
/// symmetry (a mean thrust of rounding size against a zero drag at V = 0) is measured against
/// the others (the weight), not against its own rounding.
pub fn floored(scales: Vec<f64>) -> Vec<f64> {
    let top = scales.iter().fold(0.0f64, |m, s| m.max(*s));
    scales
        .into_iter()
        .map(|s| s.max(SCALE_FLOOR * top))
        .collect()
}

/// See [`floored`].
pub const SCALE_FLOOR: f64 = 1e-6;

/// The outcome of one local solve.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// A point where the constraints hold and the KKT residual is below [`KKT_TOL`].
    pub optimum: Option<Optimum>,
    /// The last point reached (also when it is not an optimum).
    pub last: Option<Point>,
    pub evaluations: usize,
}

/// The scaled KKT residual and relative constraint violation an optimum must reach.
pub const KKT_TOL: f64 = 1e-8;
pub const FEASIBILITY_TOL: f64 = 1e-9;
/// A bound or inequality within this (scaled) is active.
const ACTIVE: f64 = 1e-9;
const MAX_ITERATIONS: usize = 200;

/// The scaled problem at one point.
struct Scaled {
    point: Point,
    f: f64,
    g: DVector<f64>,
    /// σᵢ rᵢ / sᵢ: ≥ 0 is feasible for an inequality, = 0 for an equality.
    c: Vec<f64>,
    jac: Vec<DVector<f64>>,
}

fn sign(rel: Relation) -> f64 {
    match rel {
        Relation::Le => -1.0,
        _ => 1.0,
    }
}

impl Scaled {
    fn new(problem: &Problem, scales: &Scales, point: Point) -> Scaled {
        let n = point.z.len();
        let f = point.objective / scales.objective;
        let g =
            DVector::from_iterator(n, point.objective_grad.iter().map(|x| x / scales.objective));
        let mut c = Vec::new();
        let mut jac = Vec::new();
        for (i, con) in problem.constraints.iter().enumerate() {
            let k = sign(con.rel) / scales.constraints[i];
            c.push(point.residuals[i] * k);
            jac.push(DVector::from_iterator(
                n,
                point.residual_grads[i].iter().map(|x| x * k),
            ));
        }
        Scaled {
            point,
            f,
            g,
            c,
            jac,
        }
    }
    /// The ℓ1 violation of the constraints.
    fn violation(&self, problem: &Problem) -> f64 {
        problem
            .constraints
            .iter()
            .zip(&self.c)
            .map(|(con, c)| match con.rel {
                Relation::Eq => c.abs(),
                _ => (-c).max(0.0),
            })
            .sum()
    }
    /// The largest violation.
    fn worst(&self, problem: &Problem) -> f64 {
        problem
            .constraints
            .iter()
            .zip(&self.c)
            .map(|(con, c)| match con.rel {
                Relation::Eq => c.abs(),
                _ => (-c).max(0.0),
            })
            .fold(0.0, f64::max)
    }
    fn lagrangian_grad(&self, lambda: &[f64]) -> DVector<f64> {
        let mut r = self.g.clone();
        for (j, l) in self.jac.iter().zip(lambda) {
            r -= j * *l;
        }
        r
    }
}

/// Multipliers from stationarity over the active set, and the scaled KKT residual.
struct Kkt {
    /// Per constraint (0 where inactive).
    lambda: Vec<f64>,
    /// Per bound: (free parameter, upper?, multiplier).
    bounds: Vec<(usize, bool, f64)>,
    residual: f64,
}

fn kkt(problem: &Problem, s: &Scaled) -> Kkt {
    let n = s.g.len();
    let m = s.c.len();
    let mut act: Vec<usize> = (0..m)
        .filter(|&i| problem.constraints[i].rel == Relation::Eq || s.c[i] <= ACTIVE)
        .collect();
    let mut bounds: Vec<(usize, bool)> = Vec::new();
    for (j, &z) in s.point.z.iter().enumerate() {
        if z <= ACTIVE {
            bounds.push((j, false));
        } else if z >= 1.0 - ACTIVE {
            bounds.push((j, true));
        }
    }
    loop {
        let k = act.len() + bounds.len();
        let mut a = DMatrix::zeros(n, k);
        for (col, &i) in act.iter().enumerate() {
            a.set_column(col, &s.jac[i]);
        }
        for (col, &(j, upper)) in bounds.iter().enumerate() {
            a[(j, act.len() + col)] = if upper { -1.0 } else { 1.0 };
        }
        let mult = if k > 0 {
            a.clone()
                .svd(true, true)
                .solve(&s.g, 1e-14)
                .unwrap_or_else(|_| DVector::zeros(k))
        } else {
            DVector::zeros(0)
        };
        // An inequality or bound whose multiplier has the wrong sign is not active: release
        // the worst and solve again.
        let wrong = (0..k)
            .filter(|&col| col >= act.len() || problem.constraints[act[col]].rel != Relation::Eq)
            .filter(|&col| mult[col] < -KKT_TOL)
            .min_by(|&p, &q| mult[p].total_cmp(&mult[q]));
        if let Some(col) = wrong {
            if col < act.len() {
                act.remove(col);
            } else {
                bounds.remove(col - act.len());
            }
            continue;
        }
        let r = &s.g - &a * &mult;
        let mut lambda = vec![0.0; m];
        for (col, &i) in act.iter().enumerate() {
            lambda[i] = mult[col];
        }
        return Kkt {
            lambda,
            bounds: bounds
                .iter()
                .enumerate()
                .map(|(col, &(j, u))| (j, u, mult[act.len() + col]))
                .collect(),
            residual: r.amax() / s.g.amax().max(1.0),
        };
    }
}

/// The QP of one step at `s` with the Hessian estimate `b`, the step at most `radius` in each
/// coordinate: (rows, right sides, equalities), the equalities first; the bound rows last.
fn step_rows(
    problem: &Problem,
    s: &Scaled,
    radius: f64,
    with_constraints: bool,
) -> (Vec<DVector<f64>>, Vec<f64>, usize, Vec<usize>) {
    let n = s.g.len();
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    // Which constraint each row is (usize::MAX: a bound).
    let mut which = Vec::new();
    if with_constraints {
        for pass in [true, false] {
            for (i, con) in problem.constraints.iter().enumerate() {
                if (con.rel == Relation::Eq) == pass {
                    rows.push(s.jac[i].clone());
                    rhs.push(-s.c[i]);
                    which.push(i);
                }
            }
        }
    }
    let equalities = if with_constraints {
        problem
            .constraints
            .iter()
            .filter(|c| c.rel == Relation::Eq)
            .count()
    } else {
        0
    };
    for j in 0..n {
        let z = s.point.z[j];
        let mut e = DVector::zeros(n);
        e[j] = 1.0;
        rows.push(e.clone());
        rhs.push((-z).max(-radius));
        which.push(usize::MAX);
        rows.push(-e);
        rhs.push(-(1.0 - z).min(radius));
        which.push(usize::MAX);
    }
    (rows, rhs, equalities, which)
}

/// Minimises from the scaled start `z0`.
pub fn minimize(problem: &Problem, scales: &Scales, z0: &[f64]) -> Outcome {
    let n = z0.len();
    let mut evaluations = 0usize;
    let mut eval = |z: &[f64]| {
        evaluations += 1;
        problem.evaluate(z).map(|p| Scaled::new(problem, scales, p))
    };
    let z0: Vec<f64> = z0.iter().map(|z| z.clamp(0.0, 1.0)).collect();
    let Some(mut s) = eval(&z0) else {
        return Outcome {
            optimum: None,
            last: None,
            evaluations,
        };
    };
    let mut b = DMatrix::<f64>::identity(n, n);
    let mut mu = 1.0f64;
    let mut lambda = vec![0.0; s.c.len()];
    let radius = 0.5;
    let mut iterations = 0;
    let mut first = true;
    for it in 0..MAX_ITERATIONS {
        iterations = it;
        let k = kkt(problem, &s);
        if s.worst(problem) <= FEASIBILITY_TOL && k.residual <= 1e-3 * KKT_TOL {
            break;
        }
        let (rows, rhs, eq, which) = step_rows(problem, &s, radius, true);
        let (d, restoring) = match qp::solve(&b, &s.g, &rows, &rhs, eq) {
            Ok(sol) => {
                for (r, l) in which.iter().zip(&sol.lambda) {
                    if *r != usize::MAX {
                        lambda[*r] = *l;
                    }
                }
                (sol.d, false)
            }
            Err(qp::Inconsistent) => {
                // Restoration: min ½‖c + J d‖² over the violated constraints, within the box.
                let mut h = DMatrix::identity(n, n) * 1e-8;
                let mut a = DVector::zeros(n);
                for (i, con) in problem.constraints.iter().enumerate() {
                    let c = s.c[i];
                    if con.rel == Relation::Eq || c < 0.0 {
                        h += &s.jac[i] * s.jac[i].transpose();
                        a += &s.jac[i] * c;
                    }
                }
                let (rows, rhs, _, _) = step_rows(problem, &s, radius, false);
                match qp::solve(&h, &a, &rows, &rhs, 0) {
                    Ok(sol) => (sol.d, true),
                    Err(_) => break,
                }
            }
        };
        if d.amax() < 1e-15 {
            break;
        }
        let lmax = lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        if mu < 1.5 * lmax {
            mu = 2.0 * lmax;
        }
        let weight = if restoring { 0.0 } else { 1.0 };
        let merit = |t: &Scaled| weight * t.f + mu * t.violation(problem);
        let phi = merit(&s);
        let slope = weight * s.g.dot(&d) - mu * s.violation(problem);
        let slope = slope.min(-1e-16);
        let mut alpha = 1.0;
        let mut next = None;
        while alpha > 1e-10 {
            let z: Vec<f64> = (0..n)
                .map(|j| (s.point.z[j] + alpha * d[j]).clamp(0.0, 1.0))
                .collect();
            if let Some(t) = eval(&z) {
                // Near the solution the predicted decrease falls below the merit's rounding:
                // the full step is taken (the KKT test decides when to stop).
                let tiny = -slope <= 1e-13 * (1.0 + phi.abs());
                if merit(&t) <= phi + 1e-4 * alpha * slope || (tiny && alpha == 1.0) {
                    next = Some(t);
                    break;
                }
                if alpha == 1.0 && !restoring {
                    // Second-order correction: the least-norm step back onto the linearised
                    // equalities and violated inequalities at the trial point.
                    let act: Vec<usize> = (0..t.c.len())
                        .filter(|&i| problem.constraints[i].rel == Relation::Eq || t.c[i] < 0.0)
                        .collect();
                    if !act.is_empty() {
                        let mut jm = DMatrix::zeros(act.len(), n);
                        for (r, &i) in act.iter().enumerate() {
                            jm.set_row(r, &s.jac[i].transpose());
                        }
                        let cv = DVector::from_iterator(act.len(), act.iter().map(|&i| t.c[i]));
                        let jjt = &jm * jm.transpose();
                        if let Some(w) = jjt.lu().solve(&cv) {
                            let corr = -(jm.transpose() * w);
                            let z2: Vec<f64> =
                                (0..n).map(|j| (z[j] + corr[j]).clamp(0.0, 1.0)).collect();
                            if let Some(t2) = eval(&z2) {
                                if merit(&t2) <= phi + 1e-4 * slope {
                                    next = Some(t2);
                                    break;
                                }
                            }
                        }
                    }
                }
            }
            alpha *= 0.5;
        }
        let Some(t) = next else {
            break;
        };
        // Damped BFGS update of the Lagrangian's Hessian (Powell 1978).
        let sv = DVector::from_iterator(n, (0..n).map(|j| t.point.z[j] - s.point.z[j]));
        let mut y = t.lagrangian_grad(&lambda) - s.lagrangian_grad(&lambda);
        let sy = sv.dot(&y);
        if alpha < 1e-3 {
            // A short step says the model of the curvature is poor: start it again.
            b = DMatrix::identity(n, n);
        } else {
            if first && sy > 0.0 {
                // Shanno–Phua: the first estimate scaled to the curvature along the step.
                b = DMatrix::identity(n, n) * (y.dot(&y) / sy);
                first = false;
            }
            let bs = &b * &sv;
            let sbs = sv.dot(&bs);
            if sbs > 1e-300 {
                if sy < 0.2 * sbs {
                    let theta = 0.8 * sbs / (sbs - sy);
                    y = &y * theta + &bs * (1.0 - theta);
                }
                let sy = sv.dot(&y);
                b = &b - &bs * bs.transpose() / sbs + &y * y.transpose() / sy;
                b = (&b + b.transpose()) * 0.5;
            }
        }
        s = t;
    }
    let k = kkt(problem, &s);
    let worst = s.worst(problem);
    let optimum = (worst <= FEASIBILITY_TOL && k.residual <= KKT_TOL)
        .then(|| report(problem, scales, &s, &k, iterations + 1, evaluations));
    Outcome {
        optimum,
        last: Some(s.point),
        evaluations,
    }
}

/// The optimum in the problem's units.
fn report(
    problem: &Problem,
    scales: &Scales,
    s: &Scaled,
    k: &Kkt,
    iterations: usize,
    evaluations: usize,
) -> Optimum {
    let p = &s.point;
    let constraints = problem
        .constraints
        .iter()
        .enumerate()
        .map(|(i, con)| ConstraintReport {
            text: con.text.clone(),
            relation: con.rel,
            lhs: p.lhs[i],
            rhs: p.rhs[i],
            residual: p.residuals[i],
            relative: p.residuals[i].abs() / scales.constraints[i],
            active: con.rel == Relation::Eq || k.lambda[i] != 0.0,
            multiplier: scales.objective * k.lambda[i] * sign(con.rel) / scales.constraints[i],
        })
        .collect();
    let bounds = k
        .bounds
        .iter()
        .map(|&(j, upper, nu)| {
            let f = &problem.free[j];
            let per = scales.objective * nu / (f.hi - f.lo);
            BoundReport {
                parameter: f.name().to_string(),
                side: if upper { "upper" } else { "lower" },
                value: if upper { f.hi } else { f.lo },
                multiplier: if upper { -per } else { per },
            }
        })
        .collect();
    Optimum {
        parameters: problem.values(&p.z),
        z: p.z.clone(),
        objective: p.objective,
        outputs: QUANTITIES
            .iter()
            .zip(&p.outputs)
            .map(|(q, v)| (q.name.to_string(), *v))
            .collect(),
        constraints,
        bounds,
        kkt_residual: k.residual,
        max_violation: s.worst(problem),
        iterations,
        evaluations,
        starts: 1,
    }
}
