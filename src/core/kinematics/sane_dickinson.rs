//! `sane-dickinson` (our smooth four-parameter family after Sane & Dickinson 2001: stroke
//! amplitude, mid-stroke angle of attack, rotation timing, rotation duration): the stroke is
//! Berman–Wang's with K = `stroke_shape_k`. The rotation is ψ = ±ψ_m (ψ_m = 90° − α_mid),
//! held constant during each half stroke (+ψ_m on 0 < τ < 1/2, where φ decreases, −ψ_m on
//! 1/2 < τ < 1), flipping at each stroke reversal τ_rev ∈ {0, 1/2} over a window of duration
//! d = `rotation_duration` (cycles, ≤ 1/2 so windows never overlap) centred at
//! τ_c = τ_rev − ρ. Inside the window ψ = ψ_before + (ψ_after − ψ_before)·F(x) with
//! x = (τ − τ_c)/d + 1/2 ∈ [0, 1] and F(x) = x − sin(2πx)/(2π): dψ/dt ∝ 1 − cos 2πx is a raised
//! cosine, and ψ is C² (ψ̈ is continuous, the jerk is not). The window is found from the
//! nearest reversal, k = round(2(τ + ρ)), so any τ and any ρ ∈ [−1/2, 1/2] wrap correctly;
//! x is clamped to [0, 1], which makes the plateaus exact and branch-free.

use super::berman_wang::{check_stroke_shape_k, stroke_berman_wang};
use super::{deviation, psi_from_alpha_mid, Fourier, Jet, Kinematics, DEVIATION_SLOTS};
use crate::core::params::{Invalid, Params, Slot};
use crate::core::real::{cos_cyc, floor, rad, sin_cyc, Real};
use std::f64::consts::TAU;

/// Sane–Dickinson rotation: ±ψ_m plateaus, raised-cosine flips of duration `dur` (cycles)
/// centred at τ_rev − ρ, τ_rev ∈ {0, 1/2}.
#[inline(always)]
fn rotation_sane_dickinson<T: Real>(psi_m: T, dur: T, rho: T, n: T, tau: T) -> Jet<T> {
    let two = T::k(2.0);
    let half = T::k(0.5);
    // Half cycles since τ = −ρ; the nearest reversal is number k, r half cycles away.
    let q = two * (tau + rho);
    let k = q.round();
    let r = q - k;
    // Even reversals (τ_rev = 0) flip −ψ_m → +ψ_m, odd ones (τ_rev = 1/2) +ψ_m → −ψ_m.
    let parity = k - two * floor(k * half);
    let sigma = T::one() - two * parity;
    let x = (r * half / dur + half).max(T::zero()).min(T::one());
    let f = x - sin_cyc(x) / T::k(TAU);
    let f1 = T::one() - cos_cyc(x);
    let f2 = T::k(TAU) * sin_cyc(x);
    let xd = n / dur;
    let a = sigma * psi_m;
    Jet::new(
        a * (two * f - T::one()),
        a * two * f1 * xd,
        a * two * f2 * xd * xd,
    )
}

#[inline(always)]
fn family_sane_dickinson<T: Real>(p: &Params<T>, n: T, tau: T) -> [Jet<T>; 3] {
    let amp = rad(p[Slot::StrokeAmplitude]) * T::k(0.5);
    let stroke = stroke_berman_wang(amp, p[Slot::StrokeShapeK], n, tau);
    let theta = deviation(p, n, tau, stroke);
    let psi = rotation_sane_dickinson(
        psi_from_alpha_mid(p),
        p[Slot::RotationDuration],
        p[Slot::RotationPhase],
        n,
        tau,
    );
    [stroke.offset(rad(p[Slot::StrokeOffset])), theta, psi]
}

/// The `sane-dickinson` family (`shaders/kinematics/sane_dickinson.wgsl`).
pub(super) struct SaneDickinson;

impl Kinematics for SaneDickinson {
    const SLOTS: &'static [Slot] = &[
        Slot::StrokeAmplitude,
        Slot::StrokeOffset,
        Slot::StrokeShapeK,
        Slot::AlphaMid,
        Slot::RotationPhase,
        Slot::RotationDuration,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (fourier, t);
        family_sane_dickinson(p, n, tau)
    }
    fn check(p: &Params<f64>) -> Result<(), Invalid> {
        check_stroke_shape_k(p)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::{angles, Fourier};
    use crate::core::params::{Choice, Family, Params, Slot};
    use crate::core::real::rad;

    #[test]
    fn sane_dickinson_window_edges() {
        let mut g = Lcg(42);
        let f = Fourier::zero();
        for case in 0..40 {
            let mut p = random_params(Family::SaneDickinson, &mut g);
            // Include the extreme phases and durations.
            match case {
                0 => p[Slot::RotationPhase] = 0.5,
                1 => p[Slot::RotationPhase] = -0.5,
                2 => p[Slot::RotationDuration] = 0.5,
                3 => p[Slot::RotationDuration] = 1e-3,
                _ => {}
            }
            let (rho, dur) = (p[Slot::RotationPhase], p[Slot::RotationDuration]);
            let n = p[Slot::Frequency];
            let psi_m = rad(90.0 - p[Slot::AlphaMid]);
            let sc = scales(&p, &f);
            let at = |tau: f64| angles(&p, &f, tau / n);
            for cycle in [-1.0, 0.0, 1.0] {
                for rev in [0.0, 0.5] {
                    let centre = cycle + rev - rho;
                    for edge in [centre - dur / 2.0, centre + dur / 2.0, centre] {
                        for off in [-1e-6, -1e-7, 0.0, 1e-7, 1e-6] {
                            let tau = edge + off * dur;
                            // A step small against the window, so the jerk's jump at the edge
                            // stays inside the tolerance.
                            check_fd(&p, &f, tau / n, 2e-7 * dur / n, &sc, "sane-dickinson edge");
                        }
                        let (l, r) = (at(edge - 1e-9 * dur), at(edge + 1e-9 * dur));
                        for (i, (x, y)) in all9(&l).iter().zip(all9(&r)).enumerate() {
                            assert!(
                                (x - y).abs() <= 1e-6 * sc[i].max(1e-300),
                                "component {i} jumps at τ = {edge}: {x} vs {y}"
                            );
                        }
                    }
                    // Plateau after this reversal and the flip's midpoint.
                    let sign = if rev == 0.0 { 1.0 } else { -1.0 };
                    if dur < 0.5 {
                        let a = at(centre + 0.25);
                        assert!((a.psi - sign * psi_m).abs() < 1e-12);
                        assert_eq!((a.dpsi, a.ddpsi), (0.0, 0.0));
                    }
                    assert!(at(centre).psi.abs() < 1e-12 * psi_m.max(1.0));
                }
            }
        }
    }

    #[test]
    fn sane_dickinson_signs() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = Family::SaneDickinson.value();
        p[Slot::RotationPhase] = 0.0;
        p[Slot::RotationDuration] = 0.2;
        p[Slot::AlphaMid] = 40.0;
        let f = Fourier::zero();
        let n = p[Slot::Frequency];
        // ψ = +ψ_m while φ decreases (0 < τ < 1/2), α = α_mid.
        let a = angles(&p, &f, 0.25 / n);
        assert!((a.psi - rad(50.0)).abs() < 1e-14);
        assert!(a.dphi < 0.0);
        let a = angles(&p, &f, 0.75 / n);
        assert!((a.psi + rad(50.0)).abs() < 1e-14);
        assert!(a.dphi > 0.0);
        // Advanced rotation (ρ > 0): the flip is centred before the reversal.
        p[Slot::RotationPhase] = 0.1;
        let a = angles(&p, &f, -0.1 / n);
        assert!(a.psi.abs() < 1e-14 && a.dpsi > 0.0);
    }
}
