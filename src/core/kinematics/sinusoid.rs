//! `sinusoid` (CH10): φ = φ0 + (Φ/2) cos 2πτ, ψ = ψ_m sin(2πτ + 2πρ), with
//! Φ = `stroke_amplitude_deg` (peak to peak), φ0 = `stroke_offset_deg`,
//! ψ_m = `rotation_amplitude_deg`, ρ = `rotation_phase` (cycles).

use super::{deviation, harmonic, Fourier, Jet, Kinematics, DEVIATION_SLOTS};
use crate::core::params::{Params, Slot};
use crate::core::real::{rad, Real};

/// Sinusoidal stroke φ − φ0 = amp·cos 2πτ (amp = Φ/2 in rad).
#[inline(always)]
fn stroke_sinusoid<T: Real>(amp: T, n: T, tau: T) -> Jet<T> {
    let (c, _) = harmonic(T::one(), n, tau, T::zero());
    c.scale(amp)
}

/// Sinusoidal rotation ψ = ψ_m sin(2πτ + 2πρ) (ψ_m in rad, ρ in cycles).
#[inline(always)]
fn rotation_sinusoid<T: Real>(psi_m: T, rho: T, n: T, tau: T) -> Jet<T> {
    let (_, s) = harmonic(T::one(), n, tau, rho);
    s.scale(psi_m)
}

#[inline(always)]
fn family_sinusoid<T: Real>(p: &Params<T>, n: T, tau: T) -> [Jet<T>; 3] {
    let stroke = stroke_sinusoid(rad(p[Slot::StrokeAmplitude]) * T::k(0.5), n, tau);
    let theta = deviation(p, n, tau, stroke);
    let psi = rotation_sinusoid(
        rad(p[Slot::RotationAmplitude]),
        p[Slot::RotationPhase],
        n,
        tau,
    );
    [stroke.offset(rad(p[Slot::StrokeOffset])), theta, psi]
}

/// The `sinusoid` family (`shaders/kinematics/sinusoid.wgsl`).
pub(super) struct Sinusoid;

impl Kinematics for Sinusoid {
    const SLOTS: &'static [Slot] = &[
        Slot::StrokeAmplitude,
        Slot::StrokeOffset,
        Slot::RotationAmplitude,
        Slot::RotationPhase,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (fourier, t);
        family_sinusoid(p, n, tau)
    }
}
