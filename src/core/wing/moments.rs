//! Moments of area of a planform (Ellington 1984; SD02 eq. 3, 4 and 12; MFI eq. 5–6):
//! [`Morphology`] from the dimensional moments `∫ c r^k dr` and `∫ c² r^k dr`, in closed form for
//! the beta planform and by exact quadrature for the others (docs/MODEL.md §3).

use super::elements::pl_nodes;
use super::planform::beta_pq;
use super::quadrature::ln_beta;
use super::{Morphology, Planform, Wing};

impl Wing {
    /// Morphological parameters. Exact (closed form) for Beta and Rectangular, exact to
    /// round-off for piecewise-linear (Gauss–Legendre, 3 nodes per segment, exact to degree 5),
    /// spectrally accurate (to round-off) for Elliptic.
    pub fn morphology(&self) -> Morphology {
        let m = self.raw_moments();
        let r = self.length_m;
        let area = m.s[0];
        let cbar = area / r;
        Morphology {
            length_m: r,
            area_m2: area,
            mean_chord_m: cbar,
            aspect_ratio: 2.0 * r * r / area,
            r1_hat: m.s[1] / (r * area),
            r2_hat: (m.s[2] / (r * r * area)).sqrt(),
            r3_hat: (m.s[3] / (r * r * r * area)).cbrt(),
            c2_hat: m.q[0] / (cbar * cbar * r),
            rc2_hat: m.q[1] / (cbar * cbar * r * r),
            second_moment_m4: m.s[2],
            centre_of_area_m: [m.s[1] / area, -0.5 * m.q[0] / area],
            root_offset_m: self.root_offset_m,
        }
    }

    /// Dimensional moments `∫ c r^k dr` (k = 0..3) and `∫ c² r^k dr` (k = 0, 1).
    pub(super) fn raw_moments(&self) -> Moments {
        match &self.planform {
            Planform::Beta { r1_hat, r2_hat } => {
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                beta_moments(p, q, self.root_hat(), self.length_m, self.mean_chord_m)
            }
            Planform::PiecewiseLinear(k) => {
                let counts = vec![3; k.len().saturating_sub(1)];
                Moments::from_nodes(&pl_nodes(k, &counts))
            }
            Planform::Rectangular => Moments::from_nodes(&self.nodes_m(4)),
            Planform::Elliptic => Moments::from_nodes(&self.nodes_m(96)),
        }
    }
}

/// Dimensional moments of a planform.
pub(super) struct Moments {
    /// `∫ c r^k dr`, k = 0..3.
    pub(super) s: [f64; 4],
    /// `∫ c² r^k dr`, k = 0, 1.
    pub(super) q: [f64; 2],
}

impl Moments {
    pub(super) fn from_nodes(nodes: &[(f64, f64, f64)]) -> Moments {
        let mut m = Moments {
            s: [0.0; 4],
            q: [0.0; 2],
        };
        for &(r, w, c) in nodes {
            let mut rk = w * c;
            for s in m.s.iter_mut() {
                *s += rk;
                rk *= r;
            }
            m.q[0] += w * c * c;
            m.q[1] += w * c * c * r;
        }
        m
    }
}

/// Closed-form moments of the Beta planform on `[a, 1]` (in `r̂`), `L = 1 − a`, `s = (r̂ − a)/L`,
/// `ĉ = f(s)/L` with `f` the beta(p, q) density:
/// `∫ c r^k dr = c̄ R^(k+1) E_f[(a + L s)^k]`, and with `∫ f² s^j ds = B(2p−1, 2q−1)/B(p,q)²
/// · E_{beta(2p−1, 2q−1)}[s^j]`, `∫ c² r^k dr = c̄² R^(k+1)/L ∫ f² (a + L s)^k ds`.
fn beta_moments(p: f64, q: f64, a: f64, r: f64, cbar: f64) -> Moments {
    let l = 1.0 - a;
    // E[(a + L s)^k] for s ~ beta(p, q), k = 0..3, from the raw moments E[s^j].
    let poly = |p: f64, q: f64, k: usize| -> f64 {
        let mut es = [1.0; 4];
        for j in 1..4 {
            es[j] = es[j - 1] * (p + (j - 1) as f64) / (p + q + (j - 1) as f64);
        }
        let binom = [
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0, 0.0],
            [1.0, 2.0, 1.0, 0.0],
            [1.0, 3.0, 3.0, 1.0],
        ];
        (0..=k)
            .map(|j| binom[k][j] * a.powi((k - j) as i32) * l.powi(j as i32) * es[j])
            .sum()
    };
    let f2 = (ln_beta(2.0 * p - 1.0, 2.0 * q - 1.0) - 2.0 * ln_beta(p, q)).exp();
    let mut m = Moments {
        s: [0.0; 4],
        q: [0.0; 2],
    };
    for (k, s) in m.s.iter_mut().enumerate() {
        *s = cbar * r.powi(k as i32 + 1) * poly(p, q, k);
    }
    for (k, qk) in m.q.iter_mut().enumerate() {
        *qk = cbar * cbar * r.powi(k as i32 + 1) / l * f2 * poly(2.0 * p - 1.0, 2.0 * q - 1.0, k);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::elements::BETA_MAP_ORDER;
    use super::*;

    /// Ellington (1984) beta planform (robofly: r̂1 = 0.49, r̂2 = 0.55): the closed-form morphology
    /// returns the inputs; the elements give ∫ĉ dr̂ = 1 and r̂1, r̂2 within 1e-3 at n = 16. Printed
    /// table: errors against the closed form for plain GL and for the smoothstep-mapped GL that
    /// `elements` uses, n = 8…64, with the observed order log2(e_n / e_2n).
    #[test]
    fn beta_planform_moments_and_convergence() {
        let w = Wing::preset("robofly").unwrap();
        let m = w.morphology();
        assert!((m.r1_hat - 0.49).abs() < 1e-12 && (m.r2_hat - 0.55).abs() < 1e-12);
        assert!((m.area_m2 / (w.length_m * w.mean_chord_m) - 1.0).abs() < 1e-12);
        let (p, q) = beta_pq(0.49, 0.55);
        println!("beta planform r̂1 = 0.49, r̂2 = 0.55: p = {p:.6}, q = {q:.6}");
        println!(
            "exact: r̂3 = {:.9}, ∫ĉ² = {:.9}, ∫r̂ĉ² = {:.9}",
            m.r3_hat, m.c2_hat, m.rc2_hat
        );
        let errors = |nodes: Vec<(f64, f64, f64)>| {
            let (r, c) = (w.length_m, w.mean_chord_m);
            let mm = Moments::from_nodes(&nodes);
            [
                mm.s[0] / (r * c) - 1.0,
                mm.s[1] / (r * r * c) - m.r1_hat,
                (mm.s[2] / (r * r * r * c)).sqrt() - m.r2_hat,
                mm.q[0] / (c * c * r) - m.c2_hat,
                mm.q[1] / (c * c * r * r) - m.rc2_hat,
            ]
        };
        for (label, order) in [
            ("plain Gauss–Legendre", 1),
            ("GL in t, s = ψ3(t) (elements)", BETA_MAP_ORDER),
        ] {
            println!("{label}:");
            println!("    n    ∫ĉ−1      r̂1 err    r̂2 err    ∫ĉ² err   ∫r̂ĉ² err  order(r̂2)");
            let mut prev: Option<f64> = None;
            for n in [8, 16, 32, 64] {
                let e = errors(w.beta_nodes(n, order, p, q));
                let rate = prev
                    .map(|p| format!("{:.2}", (p / e[2].abs()).log2()))
                    .unwrap_or_default();
                println!(
                    "  {n:3} {:10.2e} {:10.2e} {:10.2e} {:10.2e} {:10.2e}   {rate}",
                    e[0], e[1], e[2], e[3], e[4]
                );
                prev = Some(e[2].abs());
            }
        }
        // What `elements` returns.
        let at = |n: usize| {
            let e = w.elements(n, None);
            let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
            let s1: f64 = e.iter().map(|e| e.w_hat * e.c_hat * e.r_hat).sum();
            let s2: f64 = e
                .iter()
                .map(|e| e.w_hat * e.c_hat * e.r_hat * e.r_hat)
                .sum();
            (s0, s1, s2.sqrt())
        };
        let (s0, r1, r2) = at(16);
        assert!((s0 - 1.0).abs() < 1e-6 && (r1 - 0.49).abs() < 1e-3 && (r2 - 0.55).abs() < 1e-3);
        let errs: Vec<f64> = [8, 16, 32, 64]
            .iter()
            .map(|&n| (at(n).2 - 0.55).abs())
            .collect();
        assert!(
            errs.windows(2).all(|e| e[1] < e[0] / 50.0 || e[1] < 1e-13),
            "{errs:?}"
        );
        assert!(errs[3] < 1e-12);
        // With a root offset the distribution lives on [root, R]: ∫ĉ dr̂ is still 1.
        let off = Wing::new(
            "b",
            Planform::Beta {
                r1_hat: 0.45,
                r2_hat: 0.5,
            },
            1.0,
            0.3,
            0.2,
        )
        .unwrap();
        let e = off.elements(64, None);
        let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
        assert!((s0 - 1.0).abs() < 1e-12);
        assert!(e.iter().all(|e| e.r_hat > 0.2 && e.r_hat < 1.0));
        let mo = off.morphology();
        assert!((mo.r1_hat - (0.2 + 0.8 * 0.45)).abs() < 1e-12);
        assert!((off.chord_m(0.1)).abs() == 0.0);
    }
}
