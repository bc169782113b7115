//! A small dense convex quadratic program, min ½ dᵀG d + aᵀd subject to nᵢᵀd = bᵢ (the first
//! `equalities` rows) and nᵢᵀd ≥ bᵢ (the rest), G symmetric positive definite: the dual
//! active-set method of Goldfarb & Idnani (1983, Math. Programming 27), which starts from the
//! unconstrained minimum and adds the most violated constraint at a time, staying dual
//! feasible, so it ends with the multipliers or a proof that the constraints are inconsistent.
//! Written for the few variables and constraints of a trim's SQP step (the matrices are
//! refactored at each step rather than updated).

use nalgebra::{DMatrix, DVector};

/// The solution: the step and a multiplier per constraint (0 where inactive; ≥ 0 for
/// inequalities), so that G d + a = Σ λᵢ nᵢ.
#[derive(Clone, Debug)]
pub struct Solution {
    pub d: DVector<f64>,
    pub lambda: Vec<f64>,
}

/// The constraints cannot all hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Inconsistent;

/// Solves the QP; `rows` are the nᵢ, `b` the right sides.
pub fn solve(
    g: &DMatrix<f64>,
    a: &DVector<f64>,
    rows: &[DVector<f64>],
    b: &[f64],
    equalities: usize,
) -> Result<Solution, Inconsistent> {
    let n = a.len();
    // A Hessian estimate that has lost definiteness (a constraint scaled by a rounding-level
    // value) is refused as a QP without a solution, not a panic.
    let Some(chol) = g.clone().cholesky() else {
        return Err(Inconsistent);
    };
    let ginv = chol.inverse();
    let mut x = -(&ginv * a);
    // The active set: (constraint, sign applied to its row, multiplier).
    let mut active: Vec<(usize, f64, f64)> = Vec::new();
    let slack = |x: &DVector<f64>, i: usize| rows[i].dot(x) - b[i];
    // The rows are of scaled constraints (order 1): a slack within `tol` is met.
    let tol = 1e-13;
    for _ in 0..(10 * (n + rows.len()) + 20) {
        // The next constraint: an equality not yet active, else the most violated inequality.
        let next = (0..equalities)
            .find(|i| !active.iter().any(|a| a.0 == *i))
            .or_else(|| {
                (equalities..rows.len())
                    .filter(|i| !active.iter().any(|a| a.0 == *i))
                    .map(|i| (i, slack(&x, i)))
                    .filter(|(_, s)| *s < -tol)
                    .min_by(|p, q| p.1.total_cmp(&q.1))
                    .map(|(i, _)| i)
            });
        let Some(p) = next else {
            let mut lambda = vec![0.0; rows.len()];
            for (i, sign, u) in &active {
                lambda[*i] = sign * u;
            }
            return Ok(Solution { d: x, lambda });
        };
        // An equality is approached from the side it is violated on.
        let sign = if p < equalities && slack(&x, p) > 0.0 {
            -1.0
        } else {
            1.0
        };
        let np = &rows[p] * sign;
        let bp = b[p] * sign;
        let mut up = 0.0;
        loop {
            let s = np.dot(&x) - bp;
            if p < equalities && s.abs() <= tol * (1.0 + bp.abs()) || p >= equalities && s >= 0.0 {
                // Reached: active with its multiplier.
                active.push((p, sign, up));
                break;
            }
            let k = active.len();
            let mut nmat = DMatrix::zeros(n, k);
            for (j, (i, sg, _)) in active.iter().enumerate() {
                nmat.set_column(j, &(&rows[*i] * *sg));
            }
            let gn = &ginv * &nmat;
            let m = nmat.transpose() * &gn;
            let gnp = &ginv * &np;
            let r = if k > 0 {
                m.clone()
                    .lu()
                    .solve(&(nmat.transpose() * &gnp))
                    .unwrap_or_else(|| DVector::zeros(k))
            } else {
                DVector::zeros(0)
            };
            let z = &gnp - &gn * &r;
            // Partial step: the largest keeping every active inequality's multiplier ≥ 0.
            let mut t1 = f64::INFINITY;
            let mut drop = None;
            for (j, (i, _, u)) in active.iter().enumerate() {
                if *i >= equalities && r[j] > 0.0 && u / r[j] < t1 {
                    t1 = u / r[j];
                    drop = Some(j);
                }
            }
            let zn = z.dot(&np);
            let t2 = if zn > 1e-14 * np.norm_squared() * ginv.amax() {
                -s / zn
            } else {
                f64::INFINITY
            };
            if t1.is_infinite() && t2.is_infinite() {
                return Err(Inconsistent);
            }
            let t = t1.min(t2);
            if t2.is_finite() {
                x += &z * t;
            }
            for (j, a) in active.iter_mut().enumerate() {
                a.2 -= t * r[j];
            }
            up += t;
            if t2 <= t1 {
                active.push((p, sign, up));
                break;
            }
            active.remove(drop.expect("a partial step drops a constraint"));
        }
    }
    Err(Inconsistent)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(x)
    }

    /// min (x−2)² + (y−1)² s.t. x + y = 1, x ≥ 0, y ≥ 0.4: the optimum (0.6, 0.4), by hand.
    #[test]
    fn a_small_qp_by_hand() {
        let g = DMatrix::from_diagonal(&v(&[2.0, 2.0]));
        let a = v(&[-4.0, -2.0]);
        let rows = [v(&[1.0, 1.0]), v(&[1.0, 0.0]), v(&[0.0, 1.0])];
        let s = solve(&g, &a, &rows, &[1.0, 0.0, 0.4], 1).unwrap();
        assert!(
            (s.d[0] - 0.6).abs() < 1e-12 && (s.d[1] - 0.4).abs() < 1e-12,
            "{}",
            s.d
        );
        // Stationarity: G d + a = Σ λ n.
        let grad = &g * &s.d + &a;
        let sum = &rows[0] * s.lambda[0] + &rows[1] * s.lambda[1] + &rows[2] * s.lambda[2];
        assert!((grad - sum).amax() < 1e-12);
        assert!(s.lambda[1] == 0.0 && s.lambda[2] > 0.0);
        // x ≥ 2 and x ≤ 1 cannot both hold.
        let rows = [v(&[1.0, 0.0]), v(&[-1.0, 0.0])];
        assert_eq!(
            solve(&g, &a, &rows, &[2.0, -1.0], 0).unwrap_err(),
            Inconsistent
        );
    }
}
