//! Blade elements: the quadrature nodes `r̂_i`, weights `ŵ_i` and chords `ĉ_i` of a wing's span
//! integrals, chosen per planform so that they converge fast, each with its own `x̂0(r)` when an
//! axis is given (MFI eq. 8; docs/MODEL.md §3, §9).

use super::planform::{beta_pdf, beta_pq, pl_area_between};
use super::quadrature::{gl_on, smooth_map, smooth_map_deriv};
use super::{AxisLine, LeadingEdge, Planform, Wing};

/// One blade element (a quadrature node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    /// Node position `r̂ = r/R`.
    pub r_hat: f64,
    /// Weight in `r̂`: `Σ w_hat f(r̂) ≈ ∫ f dr̂`.
    pub w_hat: f64,
    /// `ĉ = c/c̄` at the node.
    pub c_hat: f64,
    /// Per-element axis position `x̂0(r) = (y_LE − y_axis(r))/c(r)` (MFI eq. 8), `0` leading edge,
    /// `1` trailing edge. `NaN` when neither an [`AxisLine`] nor a [`LeadingEdge`] was given: the
    /// model then uses the constant `Slot::Axis`. Where the chord is exactly zero it is `0.0`
    /// (the element carries no force).
    pub x0_hat: f64,
}

/// Order of the endpoint-clustering map used for the `Beta` planform's elements (see
/// [`Wing::elements`]).
pub(super) const BETA_MAP_ORDER: usize = 3;

impl Wing {
    /// `n` blade elements (quadrature nodes) over `[root, R]`; an empty vector for `n = 0`.
    ///
    /// Rules:
    /// - `Rectangular`: Gauss–Legendre (GL) on `[root, R]`.
    /// - `Elliptic`: GL in θ with `r = r_mid − h cos θ`, θ ∈ [0, π]; then `c dr ∝ sin²θ dθ` is
    ///   smooth and the rule converges spectrally (plain GL only as `n^−3`).
    /// - `Beta`: GL in `t ∈ [0, 1]` with `s = ψ(t)`, `ψ' ∝ t²(1 − t)²` (the quintic smoothstep,
    ///   which clusters nodes as `t³` at both ends); an endpoint factor `s^a` becomes
    ///   `t^(3a+2)`, so the error falls as `n^−6p` (with `p ≤ q`) instead of `n^−2p` for plain GL
    ///   (`∫ĉ²` as `n^−6(2p−1)`). See the convergence test for the table.
    /// - `PiecewiseLinear`: the nodes are shared among the segments in proportion to their
    ///   length, at least one each, GL on every segment, so an integrand polynomial in `r` of
    ///   degree ≤ 2k − 1 on a segment with `k` nodes is exact. If `n` is smaller than the number
    ///   of segments, `n` equal strips over `[root, R]` are used instead, each a node at its
    ///   middle carrying the strip's mean chord (so the area is still exact).
    ///
    /// `Σ w_hat c_hat = S/(R c̄) = 1` to round-off for piecewise-linear, rectangular and
    /// elliptic wings. With an `axis`, each element gets `x̂0(r) = −y_axis(r)/c(r)` (MFI eq. 8).
    pub fn elements(&self, n: usize, axis: Option<&AxisLine>) -> Vec<Element> {
        match axis {
            None => self.elements_by(n, None),
            Some(a) => self.elements_by(n, Some(&|r| -a.y_m(r))),
        }
    }

    /// [`Wing::elements`] with a measured axis: each element gets `x̂0(r) = x_LE(r)/c(r)`, with
    /// `x_LE` and `c` interpolated between the same knots (a straight `x_LE(r) = −y_axis(r)` gives
    /// the elements of that [`AxisLine`]).
    pub fn elements_with_leading_edge(&self, n: usize, le: &LeadingEdge) -> Vec<Element> {
        self.elements_by(n, Some(&|r| le.x_le_m(r)))
    }

    /// The elements, with `x̂0 = x_le(r)/c` where `x_le` (the leading edge ahead of the axis) is
    /// given, else `NaN`.
    fn elements_by(&self, n: usize, x_le: Option<&dyn Fn(f64) -> f64>) -> Vec<Element> {
        let (r, cbar) = (self.length_m, self.mean_chord_m);
        self.nodes_m(n)
            .into_iter()
            .map(|(rm, wm, cm)| Element {
                r_hat: rm / r,
                w_hat: wm / r,
                c_hat: cm / cbar,
                x0_hat: match x_le {
                    None => f64::NAN,
                    Some(_) if cm == 0.0 => 0.0,
                    Some(f) => f(rm) / cm,
                },
            })
            .collect()
    }

    /// Quadrature nodes `(r, weight, chord)` in metres (see [`Wing::elements`] for the rules).
    pub(super) fn nodes_m(&self, n: usize) -> Vec<(f64, f64, f64)> {
        if n == 0 {
            return Vec::new();
        }
        let (r, root) = (self.length_m, self.root_offset_m);
        let span = r - root;
        match &self.planform {
            Planform::Rectangular => {
                let c = self.chord_m(0.5 * (root + r));
                gl_on(n, root, r)
                    .into_iter()
                    .map(|(x, w)| (x, w, c))
                    .collect()
            }
            Planform::Elliptic => {
                let (h, mid, cmax) = (0.5 * span, 0.5 * (root + r), self.elliptic_max_chord());
                gl_on(n, 0.0, std::f64::consts::PI)
                    .into_iter()
                    .map(|(th, w)| (mid - h * th.cos(), w * h * th.sin(), cmax * th.sin()))
                    .collect()
            }
            Planform::Beta { r1_hat, r2_hat } => {
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                self.beta_nodes(n, BETA_MAP_ORDER, p, q)
            }
            Planform::PiecewiseLinear(k) => {
                let segs: Vec<f64> = k.windows(2).map(|w| (w[1][0] - w[0][0]).max(0.0)).collect();
                let live = segs.iter().filter(|&&l| l > 0.0).count();
                if live == 0 {
                    return Vec::new();
                }
                if n < live {
                    let (a, b) = (k[0][0], k[k.len() - 1][0]);
                    let h = (b - a) / n as f64;
                    return (0..n)
                        .map(|i| {
                            let x0 = a + i as f64 * h;
                            (x0 + 0.5 * h, h, pl_area_between(k, x0, x0 + h) / h)
                        })
                        .collect();
                }
                pl_nodes(k, &share_nodes(&segs, n))
            }
        }
    }

    /// Beta-planform nodes: GL in `t`, `s = ψ_m(t)` (see [`smooth_map`]), `m = 1` is plain GL.
    pub(super) fn beta_nodes(&self, n: usize, m: usize, p: f64, q: f64) -> Vec<(f64, f64, f64)> {
        let (root, span) = (self.root_offset_m, self.length_m - self.root_offset_m);
        let scale = self.mean_chord_m * self.length_m / span; // c = c̄ f(s) / (1 − root_hat)
        gl_on(n, 0.0, 1.0)
            .into_iter()
            .map(|(t, w)| {
                let (s, s1) = (smooth_map(t, m), smooth_map(1.0 - t, m));
                let ds = smooth_map_deriv(t, m) * w;
                (root + span * s, span * ds, scale * beta_pdf(s, s1, p, q))
            })
            .collect()
    }
}

/// GL nodes on each segment of the knots, `counts[j]` on segment `j` (skipping zero counts).
pub(super) fn pl_nodes(k: &[[f64; 2]], counts: &[usize]) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(counts.iter().sum());
    for (w, &cnt) in k.windows(2).zip(counts) {
        let ([r0, c0], [r1, c1]) = (w[0], w[1]);
        if cnt == 0 || r1 <= r0 {
            continue;
        }
        for (x, wt) in gl_on(cnt, r0, r1) {
            let u = (x - r0) / (r1 - r0);
            out.push((x, wt, c0 + (c1 - c0) * u));
        }
    }
    out
}

/// Shares `n ≥ #live` nodes among segments of lengths `segs` (zero-length segments get none):
/// one each, the rest in proportion to length by largest remainder.
fn share_nodes(segs: &[f64], n: usize) -> Vec<usize> {
    let live = segs.iter().filter(|&&l| l > 0.0).count();
    let total: f64 = segs.iter().sum();
    let extra = n - live;
    let mut counts: Vec<usize> = segs.iter().map(|&l| usize::from(l > 0.0)).collect();
    let ideal: Vec<f64> = segs.iter().map(|&l| extra as f64 * l / total).collect();
    for (c, x) in counts.iter_mut().zip(&ideal) {
        *c += x.floor() as usize;
    }
    let mut left = n.saturating_sub(counts.iter().sum::<usize>());
    let mut order: Vec<usize> = (0..segs.len()).filter(|&j| segs[j] > 0.0).collect();
    order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
    for &j in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[j] += 1;
        left -= 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::super::testing::{rel, MM};
    use super::*;

    /// `∫ (α + β r) r^k dr` over `[a, b]` for the linear chord through `(a, ca)`, `(b, cb)`.
    fn lin_moment(a: f64, ca: f64, b: f64, cb: f64, k: i32) -> f64 {
        let beta = (cb - ca) / (b - a);
        let alpha = ca - beta * a;
        let p = |e: i32| (b.powi(e) - a.powi(e)) / e as f64;
        alpha * p(k + 1) + beta * p(k + 2)
    }

    /// Quadrature exactness for the piecewise-linear MFI wing (MFI eq. 9): with ≥ 2 GL nodes per
    /// segment, Σ w ĉ = 1 and Σ w ĉ r̂² = I/(c̄R³), Σ w ĉ² r̂ match the closed forms to 1e-12.
    #[test]
    fn mfi_quadrature_is_exact() {
        let w = Wing::preset("mfi").unwrap();
        let (r, cbar) = (w.length_m, w.mean_chord_m);
        let segs = [
            (3.0 * MM, 2.0 * MM, 8.0 * MM, 4.0 * MM),
            (8.0 * MM, 4.0 * MM, 11.0 * MM, 0.0),
        ];
        let i_exact: f64 = segs
            .iter()
            .map(|&(a, ca, b, cb)| lin_moment(a, ca, b, cb, 2))
            .sum();
        // ∫c² r dr: 281⅔ mm⁴ on [3, 8] and (16/9)·∫₀³u²(11 − u)du = 140 mm⁴ on [8, 11].
        let rc2_exact = (281.0 + 2.0 / 3.0 + 140.0) * MM.powi(4);
        assert!(rel(i_exact, 1_019.833_333_333_333 * MM.powi(4)) < 1e-14);
        for n in [4, 5, 6, 9, 16, 33, 100] {
            let e = w.elements(n, None);
            assert_eq!(e.len(), n);
            let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
            let i2: f64 = e.iter().map(|e| e.w_hat * e.c_hat * e.r_hat.powi(2)).sum();
            let q1: f64 = e.iter().map(|e| e.w_hat * e.c_hat.powi(2) * e.r_hat).sum();
            assert!((s0 - 1.0).abs() < 1e-12, "n = {n}: Σ w ĉ = {s0}");
            assert!(rel(i2 * cbar * r.powi(3), i_exact) < 1e-12, "n = {n}");
            assert!(rel(q1 * cbar * cbar * r * r, rc2_exact) < 1e-12, "n = {n}");
        }
        assert!(rel(w.morphology().second_moment_m4, i_exact) < 1e-12);
        // Fewer nodes than segments: one strip carrying the mean chord, area still exact.
        let e = w.elements(1, None);
        assert_eq!(e.len(), 1);
        assert!((e[0].w_hat * e[0].c_hat - 1.0).abs() < 1e-14);
        let k3 = vec![[0.0, 1.0], [1.0, 2.0], [2.0, 0.5], [3.0, 0.0]];
        let w3 = Wing::piecewise_linear("three", k3).unwrap();
        let s: f64 = w3.elements(2, None).iter().map(|e| e.w_hat * e.c_hat).sum();
        assert!((s - 1.0).abs() < 1e-14);
        assert!(w.elements(0, None).is_empty());
    }
}
