//! Quadrature rules and special functions for the span integrals: Gauss–Legendre, the
//! endpoint-clustering map `ψ_m` of the beta planform's elements, and `ln Γ`, `ln B` for the
//! beta distribution's normalisation (Ellington 1984; docs/MODEL.md §3).

/// `ln B(a, b)` via [`ln_gamma`].
pub(super) fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// `ln Γ(x)` for `x > 0`: Lanczos approximation (g = 7, 9 terms), relative error ~1e-15.
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// Gauss–Legendre nodes and weights on `[-1, 1]`, ascending; Newton iteration on the
/// three-term recurrence.
pub(super) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0); n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out[i] = (-x, w);
        out[n - 1 - i] = (x, w);
    }
    if n % 2 == 1 {
        out[n / 2].0 = 0.0;
    }
    out
}

/// Gauss–Legendre rule mapped to `[a, b]`.
pub(super) fn gl_on(n: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
    let (h, m) = (0.5 * (b - a), 0.5 * (a + b));
    gauss_legendre(n)
        .into_iter()
        .map(|(x, w)| (m + h * x, h * w))
        .collect()
}

/// `ψ_m(t) = I_t(m, m)`, the regularised incomplete beta function with integer `m`, a map of
/// `[0, 1]` onto itself with `ψ ~ t^m` at both ends:
/// `ψ_m(t) = Σ_{j=m}^{2m−1} C(2m−1, j) t^j (1−t)^(2m−1−j)`.
pub(super) fn smooth_map(t: f64, m: usize) -> f64 {
    let n = 2 * m - 1;
    let mut binom = 1.0; // C(n, j), starting at j = 0
    let mut sum = 0.0;
    for j in 0..=n {
        if j >= m {
            sum += binom * t.powi(j as i32) * (1.0 - t).powi((n - j) as i32);
        }
        binom = binom * (n - j) as f64 / (j + 1) as f64;
    }
    sum
}

/// `ψ_m'(t) = t^(m−1) (1−t)^(m−1) / B(m, m)`, `1/B(m, m) = (2m−1)! / ((m−1)!)²`.
pub(super) fn smooth_map_deriv(t: f64, m: usize) -> f64 {
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    let inv_b = fact(2 * m - 1) / (fact(m - 1) * fact(m - 1));
    inv_b * (t * (1.0 - t)).powi(m as i32 - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss–Legendre rule sanity: exact for degree 2n − 1, weights sum to 2.
    #[test]
    fn gauss_legendre_rule() {
        for n in [1, 2, 3, 7, 20, 101] {
            let g = gauss_legendre(n);
            assert!((g.iter().map(|x| x.1).sum::<f64>() - 2.0).abs() < 1e-13);
            let d = 2 * n - 2; // even degree ≤ 2n − 1
            let s: f64 = g.iter().map(|&(x, w)| w * x.powi(d as i32)).sum();
            assert!((s - 2.0 / (d as f64 + 1.0)).abs() < 1e-13, "n = {n}");
            assert!(g.windows(2).all(|p| p[0].0 < p[1].0));
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-13);
    }
}
