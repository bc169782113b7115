//! The chord `c(r)` of each planform (docs/MODEL.md §3): rectangular, half-elliptic, Ellington's
//! (1984) beta distribution and piecewise-linear knots (MFI eq. 9), with the closed forms they
//! rest on (the beta exponents and density, the knots' trapezoid areas).

use super::quadrature::ln_beta;
use super::{Planform, Wing};

impl Wing {
    /// Chord `c(r)` in metres, 0 outside `[root, R]`. For a Beta planform with `p < 1` (or
    /// `q < 1`) the chord is infinite at the root (tip) itself, though integrable.
    pub fn chord_m(&self, r_m: f64) -> f64 {
        let (r, root) = (self.length_m, self.root_offset_m);
        if let Planform::PiecewiseLinear(k) = &self.planform {
            return pl_chord(k, r_m);
        }
        if !(r_m >= root && r_m <= r) {
            return 0.0;
        }
        let span = r - root;
        match &self.planform {
            Planform::Rectangular => self.mean_chord_m * r / span,
            Planform::Elliptic => {
                let u = (2.0 * (r_m - root) / span - 1.0).clamp(-1.0, 1.0);
                self.elliptic_max_chord() * (1.0 - u * u).sqrt()
            }
            Planform::Beta { r1_hat, r2_hat } => {
                let s = ((r_m - root) / span).clamp(0.0, 1.0);
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                self.mean_chord_m * beta_pdf(s, 1.0 - s, p, q) / (1.0 - self.root_hat())
            }
            Planform::PiecewiseLinear(_) => unreachable!(),
        }
    }

    /// Maximum chord of the elliptic planform: `S = c_max π (R − root)/4`.
    pub(super) fn elliptic_max_chord(&self) -> f64 {
        4.0 * self.mean_chord_m * self.length_m
            / (std::f64::consts::PI * (self.length_m - self.root_offset_m))
    }
}

/// Ellington (1984) beta exponents from the first two moments:
/// `p = r̂1 [r̂1(1−r̂1)/(r̂2²−r̂1²) − 1]`, `q = p (1 − r̂1)/r̂1`.
pub(super) fn beta_pq(r1: f64, r2: f64) -> (f64, f64) {
    let p = r1 * (r1 * (1.0 - r1) / (r2 * r2 - r1 * r1) - 1.0);
    (p, p * (1.0 - r1) / r1)
}

/// Beta density `s^(p−1) (1−s)^(q−1) / B(p, q)`, given `s` and `1 − s` separately for accuracy.
pub(super) fn beta_pdf(s: f64, s1: f64, p: f64, q: f64) -> f64 {
    let pow = |x: f64, e: f64| if e == 0.0 { 1.0 } else { x.powf(e) };
    pow(s, p - 1.0) * pow(s1, q - 1.0) * (-ln_beta(p, q)).exp()
}

/// Area under the knots (trapezoids); NaN-free for any input length.
pub(super) fn pl_area(k: &[[f64; 2]]) -> f64 {
    k.windows(2)
        .map(|w| 0.5 * (w[1][0] - w[0][0]) * (w[0][1] + w[1][1]))
        .sum()
}

/// `∫ c dr` of the knots over `[u, v]` (exact: trapezoids of the clipped segments).
pub(super) fn pl_area_between(k: &[[f64; 2]], u: f64, v: f64) -> f64 {
    k.windows(2)
        .map(|w| {
            let (a, b) = (w[0][0].max(u), w[1][0].min(v));
            if b > a {
                0.5 * (b - a) * (pl_chord(k, a) + pl_chord(k, b))
            } else {
                0.0
            }
        })
        .sum()
}

/// Linear interpolation of the knots, 0 outside them.
pub(super) fn pl_chord(k: &[[f64; 2]], r: f64) -> f64 {
    let (Some(first), Some(last)) = (k.first(), k.last()) else {
        return 0.0;
    };
    if !(r >= first[0] && r <= last[0]) {
        return 0.0;
    }
    let i = k.partition_point(|kn| kn[0] <= r).clamp(1, k.len() - 1);
    let ([r0, c0], [r1, c1]) = (k[i - 1], k[i]);
    if r1 <= r0 {
        return c1;
    }
    c0 + (c1 - c0) * (r - r0) / (r1 - r0)
}

#[cfg(test)]
mod tests {
    use super::super::testing::rel;
    use super::super::AxisLine;
    use super::*;

    /// Closed forms for the other planforms: rectangular (exact GL) and elliptic (θ-mapped GL,
    /// spectral): ∫ĉ = 1, r̂1 = (1 + a)/2, elliptic ∫ĉ² dr̂ = 32/(3π² L), L = 1 − a.
    #[test]
    fn rectangular_and_elliptic() {
        let a = 0.1;
        let l = 1.0 - a;
        let rect = Wing::new("r", Planform::Rectangular, 2.0, 0.5, 2.0 * a).unwrap();
        let ell = Wing::new("e", Planform::Elliptic, 2.0, 0.5, 2.0 * a).unwrap();
        let mr = rect.morphology();
        assert!(rel(mr.area_m2, 1.0) < 1e-14 && rel(mr.r1_hat, (1.0 + a) / 2.0) < 1e-14);
        assert!(rel(mr.r2_hat.powi(2), (1.0 - a.powi(3)) / (3.0 * l)) < 1e-14);
        assert!(rel(mr.c2_hat, 1.0 / l) < 1e-14);
        let me = ell.morphology();
        assert!(rel(me.area_m2, 1.0) < 1e-13 && rel(me.r1_hat, (1.0 + a) / 2.0) < 1e-13);
        let c2 = 32.0 / (3.0 * std::f64::consts::PI.powi(2) * l);
        assert!(rel(me.c2_hat, c2) < 1e-13);
        for n in [16, 40] {
            let s: f64 = ell
                .elements(n, None)
                .iter()
                .map(|e| e.w_hat * e.c_hat)
                .sum();
            assert!((s - 1.0).abs() < 1e-12, "elliptic n = {n}: {s}");
            let s: f64 = rect
                .elements(n, None)
                .iter()
                .map(|e| e.w_hat * e.c_hat)
                .sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
        // A constant axis line at y = −0.3 c gives x̂0 = 0.3 on every element; none gives NaN.
        let c = rect.chord_m(1.0);
        let axis = AxisLine::new(0.0, [0.0, -0.3 * c]);
        assert!(rect
            .elements(8, Some(&axis))
            .iter()
            .all(|e| (e.x0_hat - 0.3).abs() < 1e-14));
        assert!(rect.elements(8, None).iter().all(|e| e.x0_hat.is_nan()));
    }
}
