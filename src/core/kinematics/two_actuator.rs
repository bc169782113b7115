//! `two-actuator` (MFI §III-C): two actuators driven at the flapping frequency,
//! v1 = (V/2) cos 2πτ and v2 = (V/2) cos(2πτ − Δ), V = `voltage_pp_v`,
//! Δ = `actuator_phase_deg` (the lagging actuator's delay). The thorax transmission is not
//! given by MFI (their ref. 11), so it is a documented, user-set linear map:
//! φ = φ0 + g_φ (v1 + v2)/2 and ψ = g_ψ (v2 − v1), with g_φ = `stroke_gain_deg_per_v`
//! (MFI: ≈ 1.4°/V) and g_ψ = `rotation_gain_deg_per_v`; the deviation is the sinusoid's. At
//! Δ = 0 the motion is pure flapping (ψ ≡ 0) with stroke peak to peak g_φ·V.

use super::{deviation, harmonic, Fourier, Jet, Kinematics, DEVIATION_SLOTS};
use crate::core::params::{Params, Slot};
use crate::core::real::{rad, Real};

#[inline(always)]
fn family_two_actuator<T: Real>(p: &Params<T>, n: T, tau: T) -> [Jet<T>; 3] {
    let half_v = p[Slot::VoltagePP] * T::k(0.5);
    let lag = p[Slot::ActuatorPhase] / T::k(360.0);
    let (c1, _) = harmonic(T::one(), n, tau, T::zero());
    let (c2, _) = harmonic(T::one(), n, tau, -lag);
    let v1 = c1.scale(half_v);
    let v2 = c2.scale(half_v);
    let stroke = v1.plus(v2).scale(rad(p[Slot::StrokeGain]) * T::k(0.5));
    let psi = v2
        .plus(v1.scale(-T::one()))
        .scale(rad(p[Slot::RotationGain]));
    let theta = deviation(p, n, tau, stroke);
    [stroke.offset(rad(p[Slot::StrokeOffset])), theta, psi]
}

/// The `two-actuator` family (`shaders/kinematics/two_actuator.wgsl`).
pub(super) struct TwoActuator;

impl Kinematics for TwoActuator {
    const SLOTS: &'static [Slot] = &[
        Slot::VoltagePP,
        Slot::ActuatorPhase,
        Slot::StrokeGain,
        Slot::RotationGain,
        Slot::StrokeOffset,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (fourier, t);
        family_two_actuator(p, n, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::super::{angles, period, Fourier};
    use crate::core::params::{Family, Slot};
    use crate::core::real::rad;

    #[test]
    fn two_actuator_in_phase_is_pure_flapping() {
        let mut g = Lcg(3);
        let f = Fourier::zero();
        for _ in 0..20 {
            let mut p = random_params(Family::TwoActuator, &mut g);
            p[Slot::ActuatorPhase] = 0.0;
            p[Slot::StrokeGain] = 1.4;
            let volts = p[Slot::VoltagePP];
            let per = period(&p);
            for i in 0..100 {
                let a = angles(&p, &f, per * i as f64 / 100.0);
                assert_eq!((a.psi, a.dpsi, a.ddpsi), (0.0, 0.0, 0.0));
            }
            let pp = angles(&p, &f, 0.0).phi - angles(&p, &f, 0.5 * per).phi;
            assert!(
                (pp - rad(1.4 * volts)).abs() < 1e-12,
                "{pp} vs {}",
                rad(1.4 * volts)
            );
        }
        // Out of phase: rotation appears, the stroke shrinks by cos(Δ/2).
        let mut p = random_params(Family::TwoActuator, &mut g);
        p[Slot::ActuatorPhase] = 60.0;
        let per = period(&p);
        let sc = scales(&p, &f);
        assert!(sc[2] > 0.0);
        let expect =
            rad(p[Slot::StrokeGain] * p[Slot::VoltagePP]) * (std::f64::consts::PI / 6.0).cos();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in 0..36000 {
            let phi = angles(&p, &f, per * i as f64 / 36000.0).phi;
            lo = lo.min(phi);
            hi = hi.max(phi);
        }
        assert!((hi - lo - expect).abs() < 1e-6 * expect);
    }
}
