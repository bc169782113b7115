//! `berman-wang` (Berman & Wang 2007): φ = φ0 + (Φ/2) asin(K cos 2πτ) / asin K and
//! ψ = ψ_m tanh(C sin(2πτ + 2πρ)) / tanh C, with K = `stroke_shape_k` ∈ [0, 1),
//! C = `rotation_shape_c_eta` ≥ 0, ψ_m = 90° − `alpha_mid_deg`, ρ = `rotation_phase`
//! (+ = advanced: the flip happens earlier). The ratios are evaluated as
//! c·asinc(Kc)/asinc(K) and s·tanhc(Cs)/tanhc(C) with asinc(u) = asin(u)/u and
//! tanhc(u) = tanh(u)/u replaced by their series below |u| = 10⁻⁴, so K → 0 and C → 0 give
//! the sinusoid limit without 0/0.

use super::{deviation, harmonic, psi_from_alpha_mid, Fourier, Jet, Kinematics, DEVIATION_SLOTS};
use crate::core::params::{Invalid, Params, Slot};
use crate::core::real::{asin, rad, tanh, Real};

/// asin(u)/u, with its series near 0 (no 0/0). Both are computed and one selected, so the
/// fast path's lanes have no branch.
#[inline(always)]
fn asinc<T: Real>(u: T) -> T {
    let series = T::one() + u * u / T::k(6.0);
    let ratio = asin(u) / u;
    if u.abs() < T::k(1e-4) {
        series
    } else {
        ratio
    }
}

/// [`tanh`] with its argument clamped to ±20, where tanh is 1 to below an f64 ulp (C_η goes
/// up to 1000; the f32 polynomial clamps at 10 itself).
#[inline(always)]
fn tanh_safe<T: Real>(u: T) -> T {
    tanh(u.max(T::k(-20.0)).min(T::k(20.0)))
}

/// tanh(u)/u, with its series near 0 (no 0/0); a select, like [`asinc`].
#[inline(always)]
fn tanhc<T: Real>(u: T) -> T {
    let series = T::one() - u * u / T::k(3.0);
    let ratio = tanh_safe(u) / u;
    if u.abs() < T::k(1e-4) {
        series
    } else {
        ratio
    }
}

/// Berman–Wang stroke φ − φ0 = amp·asin(K cos 2πτ)/asin K (amp = Φ/2 in rad), 0 ≤ K < 1.
#[inline(always)]
pub(super) fn stroke_berman_wang<T: Real>(amp: T, k: T, n: T, tau: T) -> Jet<T> {
    let (c, _) = harmonic(T::one(), n, tau, T::zero());
    let kc = k * c.v;
    let w = (T::one() - kc * kc).sqrt();
    // K / asin K, → 1 as K → 0.
    let g = T::one() / asinc(k);
    let v = amp * c.v * asinc(kc) * g;
    let d = amp * g * c.d / w;
    let dd = amp * g * (c.dd / w + k * k * c.v * c.d * c.d / (w * w * w));
    Jet::new(v, d, dd)
}

/// Berman–Wang rotation ψ = ψ_m tanh(C sin(2πτ + 2πρ))/tanh C, C ≥ 0.
#[inline(always)]
fn rotation_berman_wang<T: Real>(psi_m: T, c_eta: T, rho: T, n: T, tau: T) -> Jet<T> {
    let (_, s) = harmonic(T::one(), n, tau, rho);
    let u = c_eta * s.v;
    let th = tanh_safe(u);
    let sech2 = T::one() - th * th;
    // C / tanh C, → 1 as C → 0.
    let g = T::one() / tanhc(c_eta);
    let v = psi_m * s.v * tanhc(u) * g;
    let d = psi_m * g * sech2 * s.d;
    let dd = psi_m * g * sech2 * (s.dd - T::k(2.0) * c_eta * th * s.d * s.d);
    Jet::new(v, d, dd)
}

#[inline(always)]
fn family_berman_wang<T: Real>(p: &Params<T>, n: T, tau: T) -> [Jet<T>; 3] {
    let amp = rad(p[Slot::StrokeAmplitude]) * T::k(0.5);
    let stroke = stroke_berman_wang(amp, p[Slot::StrokeShapeK], n, tau);
    let theta = deviation(p, n, tau, stroke);
    let psi = rotation_berman_wang(
        psi_from_alpha_mid(p),
        p[Slot::RotationShapeCEta],
        p[Slot::RotationPhase],
        n,
        tau,
    );
    [stroke.offset(rad(p[Slot::StrokeOffset])), theta, psi]
}

/// K < 1: the slot range admits 1, where the stroke is a triangle wave (also the stroke of
/// `sane-dickinson`).
pub(super) fn check_stroke_shape_k(p: &Params<f64>) -> Result<(), Invalid> {
    let k = p[Slot::StrokeShapeK];
    if k >= 1.0 {
        let info = Slot::StrokeShapeK.info();
        return Err(Invalid {
            slot: Slot::StrokeShapeK,
            message: format!(
                "{}.{} = {k} is out of range: must be < 1 (K = 1 is a triangle wave whose \
                 stroke acceleration is infinite)",
                info.section, info.name
            ),
        });
    }
    Ok(())
}

/// The `berman-wang` family (`shaders/kinematics/berman_wang.wgsl`).
pub(super) struct BermanWang;

impl Kinematics for BermanWang {
    const SLOTS: &'static [Slot] = &[
        Slot::StrokeAmplitude,
        Slot::StrokeOffset,
        Slot::StrokeShapeK,
        Slot::AlphaMid,
        Slot::RotationShapeCEta,
        Slot::RotationPhase,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (fourier, t);
        family_berman_wang(p, n, tau)
    }
    fn check(p: &Params<f64>) -> Result<(), Invalid> {
        check_stroke_shape_k(p)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::{angles, period, validate};
    use super::*;
    use crate::core::params::{Choice, Family};

    #[test]
    fn berman_wang_small_k_and_c_is_sinusoid() {
        let mut g = Lcg(99);
        let f = Fourier::zero();
        for _ in 0..20 {
            let mut bw = random_params(Family::BermanWang, &mut g);
            let mut sin = bw;
            sin[Slot::Family] = Family::Sinusoid.value();
            sin[Slot::RotationAmplitude] = 90.0 - bw[Slot::AlphaMid];
            let sc = scales(&sin, &f);
            for (k, c, tol) in [(0.0, 0.0, 1e-14), (1e-6, 1e-6, 1e-11), (1e-5, 0.0, 1e-9)] {
                bw[Slot::StrokeShapeK] = k;
                bw[Slot::RotationShapeCEta] = c;
                for _ in 0..20 {
                    let t = g.range(-1.0, 2.0) * period(&bw);
                    let (a, b) = (angles(&bw, &f, t), angles(&sin, &f, t));
                    for (i, (x, y)) in all9(&a).iter().zip(all9(&b)).enumerate() {
                        assert!(
                            (x - y).abs() <= tol * sc[i].max(1e-300),
                            "K = {k}, C = {c}: component {i}: {x} vs {y}"
                        );
                    }
                }
            }
            // No jump at the series switch-over.
            for (k0, k1, c0, c1) in [
                (0.99999e-4, 1.00001e-4, 0.0, 0.0),
                (0.0, 0.0, 0.99999e-4, 1.00001e-4),
            ] {
                let (mut lo, mut hi) = (bw, bw);
                lo[Slot::StrokeShapeK] = k0;
                hi[Slot::StrokeShapeK] = k1;
                lo[Slot::RotationShapeCEta] = c0;
                hi[Slot::RotationShapeCEta] = c1;
                let t = g.range(0.0, 1.0) * period(&bw);
                let (a, b) = (angles(&lo, &f, t), angles(&hi, &f, t));
                for (i, (x, y)) in all9(&a).iter().zip(all9(&b)).enumerate() {
                    assert!(
                        (x - y).abs() <= 1e-12 * sc[i].max(1e-300),
                        "component {i}: {x} vs {y}"
                    );
                }
            }
        }
    }

    #[test]
    fn berman_wang_large_c_is_a_finite_square_wave() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = Family::BermanWang.value();
        p[Slot::RotationShapeCEta] = 1000.0;
        p[Slot::StrokeShapeK] = 0.99;
        validate(&p).unwrap();
        let f = Fourier::zero();
        let psi_m = rad(90.0 - p[Slot::AlphaMid]);
        for i in 0..1000 {
            let t = period(&p) * i as f64 / 1000.0;
            let a = angles(&p, &f, t);
            let a32 = angles(&p.cast::<f32>(), &f.cast::<f32>(), t as f32);
            assert!(all9(&a).iter().all(|x| x.is_finite()), "{a:?}");
            assert!(a.psi.abs() <= psi_m * (1.0 + 1e-15));
            assert!(a32.psi.is_finite() && a32.dpsi.is_finite() && a32.ddpsi.is_finite());
        }
        assert!((angles(&p, &f, 0.25 * period(&p)).psi - psi_m).abs() < 1e-15);
    }
}
