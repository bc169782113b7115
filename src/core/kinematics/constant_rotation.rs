//! `constant-rotation` (SD02 Methods, Fig. 1): a steady tip speed U_t = `tip_speed_m_s` and a
//! constant angular velocity ω = `angular_velocity_rad_s` from α = 0 at t = 0:
//! φ = φ0 − (U_t/R) t (R = `wing.length_m`), θ = 0, ψ = π/2 − ω t (so α = ω t), φ̈ = ψ̈ = 0.
//! The acceleration from rest to U_t in the first 0.05 s of the trial is not modelled: the
//! wing moves at U_t from t = 0. Not periodic; its "period" is the trial length 1/n.

use super::{Fourier, Jet, Kinematics};
use crate::core::params::{Params, Slot};
use crate::core::real::{rad, Real};

#[inline(always)]
fn family_constant_rotation<T: Real>(p: &Params<T>, t: T) -> [Jet<T>; 3] {
    let rate = p[Slot::TipSpeed] / p[Slot::WingLength];
    let omega = p[Slot::AngularVelocity];
    let z = T::zero();
    let phi = Jet::new(rad(p[Slot::StrokeOffset]) - rate * t, -rate, z);
    let psi = Jet::new(T::k(0.5 * std::f64::consts::PI) - omega * t, -omega, z);
    [phi, Jet::new(z, z, z), psi]
}

/// The `constant-rotation` family (`shaders/kinematics/constant_rotation.wgsl`).
pub(super) struct ConstantRotation;

impl Kinematics for ConstantRotation {
    const SLOTS: &'static [Slot] = &[
        Slot::StrokeOffset,
        Slot::TipSpeed,
        Slot::AngularVelocity,
        Slot::WingLength,
    ];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (fourier, n, tau);
        family_constant_rotation(p, t)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{angles, period, validate, Fourier};
    use crate::core::params::{Choice, Family, Params, Slot};

    #[test]
    fn constant_rotation_is_sd02_trial() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = Family::ConstantRotation.value();
        validate(&p).unwrap();
        let f = Fourier::zero();
        let a0 = angles(&p, &f, 0.0);
        assert!((a0.psi - std::f64::consts::FRAC_PI_2).abs() < 1e-15); // α = 0
        let t = 2.0;
        let a = angles(&p, &f, t);
        let omega = p[Slot::AngularVelocity];
        assert!((std::f64::consts::FRAC_PI_2 - a.psi - omega * t).abs() < 1e-14);
        assert!((a.dphi + 0.272 / 0.25).abs() < 1e-14);
        assert_eq!((a.theta, a.ddphi, a.ddpsi), (0.0, 0.0, 0.0));
        assert!((period(&p) - 1.0 / 0.168).abs() < 1e-12);
    }
}
