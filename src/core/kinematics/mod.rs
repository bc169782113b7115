//! Wing kinematics: the stroke, deviation and rotation angles of the right wing and their first
//! and second time derivatives, for every kinematics family (docs/MODEL.md §4).
//!
//! # Conventions
//!
//! Angles of the right wing relative to the stroke plane (a ZYX Euler sequence from the
//! stroke-plane frame to the wing frame, CH10 Fig. 1):
//!
//! * stroke position φ: rotation about z_s; φ > 0 is behind mid-stroke, so φ = +Φ/2 at τ = 0
//!   starts the downstroke at the back and the downstroke (φ decreasing) sweeps forward;
//! * deviation θ: the span tilts up (out of the stroke plane) for θ > 0;
//! * rotation ψ about the span: ψ = 0 has the wing plane vertical (α = 90° in pure stroke);
//!   ψ > 0 tilts the leading edge toward the direction of motion during the half-stroke in which
//!   φ decreases, so that in pure stroke the angle of attack is α = 90° − |ψ|.
//!
//! Time t is in seconds and the cycle phase is τ = n·t (n = `kinematics.frequency_hz`). All
//! outputs are in radians, rad/s and rad/s²; every input angle is in degrees and converted with
//! [`rad`]; phases are converted to cycles (degrees / 360) so that every periodic sine and cosine
//! goes through [`sin_cyc`] / [`cos_cyc`] (sin(2πx), cos(2πx) with argument reduction to [−π, π],
//! where WGSL's `sin`/`cos` are specified). All derivatives are analytic, never finite
//! differences (the added-mass force needs φ̈ and α̈).
//!
//! # Families (`kinematics.family`, a [`Family`])
//!
//! The deviation of every flapping family ("deviation as sinusoid") is
//! θ = (Θ/2) cos(4πτ + β) + Θ0 + k_G (φ − φ0), with Θ = `deviation_amplitude_deg` (peak to
//! peak), β = `deviation_phase_deg`, Θ0 = `deviation_offset_deg`, k_G = `deviation_stroke_slope`.
//!
//! Each family is one file: its angle functions, the slots it reads and its own checks, behind
//! the `Kinematics` trait; its WGSL twin is `shaders/kinematics/<file>.wgsl`:
//! [`sinusoid`], [`berman_wang`], [`sane_dickinson`], [`constant_rotation`], [`fourier`],
//! [`two_actuator`].
//!
//! Every family is a few small functions generic over [`Real`], with no allocation, written the
//! way the WGSL kernel writes them (`Jet` is the kernel's `vec3<f32>` of value, first and second
//! time derivative; the small-argument branches are `select`s).

use crate::core::params::{check, Choice, Family, Invalid, Params, Slot};
use crate::core::real::{cos_cyc, rad, sin_cyc, Real};
use std::f64::consts::TAU;
use std::fmt;

pub mod berman_wang;
pub mod constant_rotation;
pub mod fourier;
pub mod sane_dickinson;
pub mod sinusoid;
pub mod two_actuator;

pub use fourier::{
    FitError, FitReport, Fourier, RateResidual, Residual, Series, MAX_FOURIER_TERMS,
};

/// The wing angles (rad) and their first (rad/s) and second (rad/s²) time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Angles<T> {
    pub phi: T,
    pub theta: T,
    pub psi: T,
    pub dphi: T,
    pub dtheta: T,
    pub dpsi: T,
    pub ddphi: T,
    pub ddtheta: T,
    pub ddpsi: T,
}

/// One angle's value and first and second time derivatives (the kernel's `vec3<f32>`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Jet<T> {
    v: T,
    d: T,
    dd: T,
}

impl<T: Real> Jet<T> {
    #[inline(always)]
    fn new(v: T, d: T, dd: T) -> Self {
        Jet { v, d, dd }
    }
    #[inline(always)]
    fn scale(self, s: T) -> Self {
        Jet::new(self.v * s, self.d * s, self.dd * s)
    }
    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        Jet::new(self.v + o.v, self.d + o.d, self.dd + o.dd)
    }
    /// Adds a constant to the value.
    #[inline(always)]
    fn offset(self, c: T) -> Self {
        Jet::new(self.v + c, self.d, self.dd)
    }
    #[inline(always)]
    fn nan() -> Self {
        Jet::new(T::nan(), T::nan(), T::nan())
    }
}

/// cos and sin of 2π(m τ + phase) as jets in time (τ = n t; `phase` in cycles).
#[inline(always)]
fn harmonic<T: Real>(m: T, n: T, tau: T, phase: T) -> (Jet<T>, Jet<T>) {
    let x = m * tau + phase;
    let c = cos_cyc(x);
    let s = sin_cyc(x);
    let w = T::k(TAU) * m * n;
    let w2 = w * w;
    (Jet::new(c, -w * s, -w2 * c), Jet::new(s, w * c, -w2 * s))
}

/// Sinusoidal deviation plus the part linear in the stroke:
/// θ = (Θ/2) cos(4πτ + β) + Θ0 + k_G (φ − φ0); `stroke` is the jet of φ − φ0.
#[inline(always)]
fn deviation<T: Real>(p: &Params<T>, n: T, tau: T, stroke: Jet<T>) -> Jet<T> {
    let amp = rad(p[Slot::DeviationAmplitude]) * T::k(0.5);
    let beta = p[Slot::DeviationPhase] / T::k(360.0);
    let (c, _) = harmonic(T::k(2.0), n, tau, beta);
    c.scale(amp)
        .plus(stroke.scale(p[Slot::DeviationSlope]))
        .offset(rad(p[Slot::DeviationOffset]))
}

/// ψ_m = 90° − α_mid, in rad.
#[inline(always)]
fn psi_from_alpha_mid<T: Real>(p: &Params<T>) -> T {
    rad(T::k(90.0) - p[Slot::AlphaMid])
}

/// One kinematics family, implemented in its own file.
trait Kinematics {
    /// The slots it reads besides `family` and `frequency_hz`: the fast path's pose cache key,
    /// so a slot missing here would reuse stale poses (a test perturbs every slot).
    const SLOTS: &'static [Slot];
    /// φ, θ, ψ as jets at time `t` (τ = n t).
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3];
    /// [`Self::jets`] at `L` instants, as (φ, θ, ψ, rates, accelerations) × lanes: a loop over
    /// the lanes, which the compiler vectorises (the functions are branch-free).
    #[inline(always)]
    fn jets_lanes<T: Real, const L: usize>(
        p: &Params<T>,
        fourier: &Fourier<T>,
        n: T,
        t: &[T; L],
        out: &mut [[T; L]; 9],
    ) {
        for l in 0..L {
            let [phi, theta, psi] = Self::jets(p, fourier, n, n * t[l], t[l]);
            let v = [
                phi.v, theta.v, psi.v, phi.d, theta.d, psi.d, phi.dd, theta.dd, psi.dd,
            ];
            for (o, x) in out.iter_mut().zip(v) {
                o[l] = x;
            }
        }
    }
    /// The conditions its slot ranges cannot express.
    fn check(_p: &Params<f64>) -> Result<(), Invalid> {
        Ok(())
    }
}

/// `$body` with `$K` the [`Kinematics`] of `$family`: the one list of the families' files.
macro_rules! with_family {
    ($family:expr, $K:ident => $body:expr) => {
        match $family {
            Family::Sinusoid => {
                type $K = sinusoid::Sinusoid;
                $body
            }
            Family::BermanWang => {
                type $K = berman_wang::BermanWang;
                $body
            }
            Family::SaneDickinson => {
                type $K = sane_dickinson::SaneDickinson;
                $body
            }
            Family::ConstantRotation => {
                type $K = constant_rotation::ConstantRotation;
                $body
            }
            Family::Fourier => {
                type $K = fourier::FourierSeries;
                $body
            }
            Family::TwoActuator => {
                type $K = two_actuator::TwoActuator;
                $body
            }
        }
    };
}

/// The angles and their first and second time derivatives — all analytic, never finite
/// differences. `fourier` is used only by the `fourier` family. An unknown family gives NaN
/// (rejected earlier by [`validate`]).
#[inline(always)]
pub fn angles<T: Real>(p: &Params<T>, fourier: &Fourier<T>, t: T) -> Angles<T> {
    let n = p[Slot::Frequency];
    let tau = n * t;
    let [phi, theta, psi] = match p.option::<Family>(Slot::Family) {
        Some(family) => with_family!(family, K => K::jets(p, fourier, n, tau, t)),
        None => [Jet::nan(); 3],
    };
    Angles {
        phi: phi.v,
        theta: theta.v,
        psi: psi.v,
        dphi: phi.d,
        dtheta: theta.d,
        dpsi: psi.d,
        ddphi: phi.dd,
        ddtheta: theta.dd,
        ddpsi: psi.dd,
    }
}

/// [`angles`] at `L` instants `t` (the fast path's lanes), as (φ, θ, ψ, their rates, their
/// accelerations) × lanes: the family is picked once and its functions run in a loop over the
/// lanes with no branch (the polynomials of `real` and selects), which the compiler vectorises
/// (`fourier`: harmonics outside, lanes inside). Bit for bit [`angles`].
#[inline(always)]
pub fn angles_lanes<T: Real, const L: usize>(
    p: &Params<T>,
    fourier: &Fourier<T>,
    t: &[T; L],
    out: &mut [[T; L]; 9],
) {
    let n = p[Slot::Frequency];
    match p.option::<Family>(Slot::Family) {
        Some(family) => with_family!(family, K => K::jets_lanes(p, fourier, n, t, out)),
        None => *out = [[T::nan(); L]; 9],
    }
}

/// Period of one wingbeat (for constant-rotation: the trial length) = 1 / frequency.
pub fn period<T: Real>(p: &Params<T>) -> T {
    T::one() / p[Slot::Frequency]
}

/// The deviation's slots, read by every flapping family.
const DEVIATION_SLOTS: [Slot; 4] = [
    Slot::DeviationAmplitude,
    Slot::DeviationPhase,
    Slot::DeviationOffset,
    Slot::DeviationSlope,
];

/// The slots a family reads (besides `family` and `frequency_hz`), by slot value; empty for an
/// unknown family.
pub fn family_slots(family: usize) -> &'static [Slot] {
    match Family::from_index(family) {
        Some(family) => with_family!(family, K => K::SLOTS),
        None => &[],
    }
}

/// Family-specific checks of a parameter vector; the [`Invalid`] names the key (e.g.
/// "kinematics.stroke_shape_k = 1 is out of range: must be < 1 (K = 1 is a triangle wave whose
/// stroke acceleration is infinite)"). Checks the family and frequency, the range of every slot
/// the family reads, and the conditions the slot ranges cannot express.
pub fn validate(p: &Params<f64>) -> Result<(), Invalid> {
    check(Slot::Family, p[Slot::Family])?;
    check(Slot::Frequency, p[Slot::Frequency])?;
    let family = p
        .option::<Family>(Slot::Family)
        .expect("checked against the family names");
    with_family!(family, K => {
        for &s in K::SLOTS {
            check(s, p[s])?;
        }
        K::check(p)
    })
}

/// CH10 Table 1 sets "A".."G" and "H" (wing fixed at mid-stroke, α = 90°): the (slot, value)
/// pairs that define them with family sinusoid, n = 212 Hz, ψ = 45° sin 2πτ. G: deviation linear
/// in stroke position, 30° at the reversals → deviation_stroke_slope = 30/70, deviation
/// amplitude 0. H: stroke amplitude 0, rotation amplitude 0. Every kinematics slot the sinusoid
/// family reads is set. Names are case-insensitive.
pub fn ch10_preset(name: &str) -> Result<Vec<(Slot, f64)>, UnknownSet> {
    // (Φ, Θ, β, Θ0, k_G, ψ_m)
    let (phi, theta, beta, theta0, slope, psi_m) = match name.trim().to_ascii_uppercase().as_str() {
        "A" => (140.0, 30.0, 0.0, 15.0, 0.0, 45.0),
        "B" => (140.0, 30.0, 0.0, 0.0, 0.0, 45.0),
        "C" => (140.0, 30.0, 90.0, 0.0, 0.0, 45.0),
        "D" => (140.0, 30.0, 90.0, 15.0, 0.0, 45.0),
        "E" => (140.0, 0.0, 0.0, 0.0, 0.0, 45.0),
        "F" => (180.0, 0.0, 0.0, 0.0, 0.0, 45.0),
        "G" => (140.0, 0.0, 0.0, 0.0, 30.0 / 70.0, 45.0),
        "H" => (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        _ => return Err(UnknownSet(name.to_string())),
    };
    Ok(vec![
        (Slot::Family, Family::Sinusoid.value()),
        (Slot::Frequency, 212.0),
        (Slot::StrokeAmplitude, phi),
        (Slot::StrokeOffset, 0.0),
        (Slot::RotationAmplitude, psi_m),
        (Slot::RotationPhase, 0.0),
        (Slot::DeviationAmplitude, theta),
        (Slot::DeviationPhase, beta),
        (Slot::DeviationOffset, theta0),
        (Slot::DeviationSlope, slope),
    ])
}

/// A name [`ch10_preset`] does not know (the CH10 sets are A–H).
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownSet(pub String);

impl fmt::Display for UnknownSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no CH10 kinematics set `{}`: the sets are A, B, C, D, E, F, G and H",
            self.0
        )
    }
}

impl std::error::Error for UnknownSet {}

#[cfg(test)]
mod testing {
    use super::*;

    /// A small fixed-seed generator (PCG-style LCG).
    pub(super) struct Lcg(pub(super) u64);
    impl Lcg {
        pub(super) fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        pub(super) fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.next()
        }
    }

    pub(super) fn random_params(family: Family, g: &mut Lcg) -> Params<f64> {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = family.value();
        p[Slot::Frequency] = g.range(0.1, 250.0);
        p[Slot::StrokeAmplitude] = g.range(60.0, 180.0);
        p[Slot::StrokeOffset] = g.range(-20.0, 20.0);
        p[Slot::RotationAmplitude] = g.range(-60.0, 60.0);
        p[Slot::DeviationAmplitude] = g.range(-40.0, 40.0);
        p[Slot::DeviationPhase] = g.range(-180.0, 180.0);
        p[Slot::DeviationOffset] = g.range(-20.0, 20.0);
        p[Slot::DeviationSlope] = g.range(-0.5, 0.5);
        p[Slot::AlphaMid] = g.range(10.0, 80.0);
        p[Slot::RotationPhase] = g.range(-0.5, 0.5);
        p[Slot::StrokeShapeK] = g.range(0.01, 0.95);
        p[Slot::RotationShapeCEta] = g.range(0.1, 5.0);
        p[Slot::RotationDuration] = g.range(0.1, 0.5);
        p[Slot::TipSpeed] = g.range(0.1, 0.5);
        p[Slot::AngularVelocity] = g.range(-1.5, 1.5);
        p[Slot::WingLength] = g.range(0.05, 0.3);
        p[Slot::VoltagePP] = g.range(12.0, 84.0);
        p[Slot::ActuatorPhase] = g.range(-60.0, 60.0);
        p[Slot::StrokeGain] = g.range(0.5, 3.0);
        p[Slot::RotationGain] = g.range(0.5, 3.0);
        p
    }

    pub(super) fn random_fourier(g: &mut Lcg) -> Fourier<f64> {
        let mut f = Fourier::zero();
        f.terms = 1 + (g.next() * MAX_FOURIER_TERMS as f64) as usize % MAX_FOURIER_TERMS;
        for s in [&mut f.phi, &mut f.theta, &mut f.psi] {
            s.a0 = g.range(-0.3, 0.3);
            for k in 0..MAX_FOURIER_TERMS {
                let w = 1.0 / ((k + 1) * (k + 1)) as f64;
                s.a[k] = w * g.range(-1.0, 1.0);
                s.b[k] = w * g.range(-1.0, 1.0);
            }
        }
        f
    }

    pub(super) fn v(a: &Angles<f64>) -> [f64; 3] {
        [a.phi, a.theta, a.psi]
    }
    pub(super) fn d(a: &Angles<f64>) -> [f64; 3] {
        [a.dphi, a.dtheta, a.dpsi]
    }
    pub(super) fn dd(a: &Angles<f64>) -> [f64; 3] {
        [a.ddphi, a.ddtheta, a.ddpsi]
    }
    pub(super) fn all9(a: &Angles<f64>) -> [f64; 9] {
        [
            a.phi, a.theta, a.psi, a.dphi, a.dtheta, a.dpsi, a.ddphi, a.ddtheta, a.ddpsi,
        ]
    }

    /// Per-component maxima of |value| over one period (or trial), for tolerances.
    pub(super) fn scales(p: &Params<f64>, f: &Fourier<f64>) -> [f64; 9] {
        let mut m = [0.0f64; 9];
        let per = period(p);
        for i in 0..1000 {
            let a = angles(p, f, per * i as f64 / 1000.0);
            for (mi, x) in m.iter_mut().zip(all9(&a)) {
                *mi = mi.max(x.abs());
            }
        }
        if p[Slot::Family] == Family::TwoActuator.value::<f64>() {
            // ψ = g_ψ (v2 − v1) cancels for a small actuator phase: its rounding is relative
            // to the operands |v1|, |v2| ≤ V/2 (and their rates, ×2πn per derivative), not to ψ.
            let w = std::f64::consts::TAU / per;
            let op = rad(p[Slot::RotationGain]).abs() * p[Slot::VoltagePP] / 2.0;
            for (k, i) in [2, 5, 8].into_iter().enumerate() {
                m[i] = m[i].max(op * w.powi(k as i32));
            }
        }
        m
    }

    /// First and second derivatives at t against central differences of the value and of the
    /// analytic first derivative, with step h (s). The tolerance is 1e-6 of the derivative's
    /// scale plus the rounding bound of the difference quotient (≈ ε·(|x| + |t|·|ẋ|)/h).
    pub(super) fn check_fd(
        p: &Params<f64>,
        f: &Fourier<f64>,
        t: f64,
        h: f64,
        sc: &[f64; 9],
        what: &str,
    ) {
        let a = angles(p, f, t);
        let ap = angles(p, f, t + h);
        let am = angles(p, f, t - h);
        let step = ((t + h) - (t - h)) / 2.0;
        for i in 0..3 {
            let fd1 = (v(&ap)[i] - v(&am)[i]) / (2.0 * step);
            let fd2 = (d(&ap)[i] - d(&am)[i]) / (2.0 * step);
            let e1 = (fd1 - d(&a)[i]).abs();
            let e2 = (fd2 - dd(&a)[i]).abs();
            let tol1 = 1e-6 * sc[3 + i] + 1e-14 * (sc[i] + t.abs() * sc[3 + i]) / h;
            let tol2 = 1e-6 * sc[6 + i] + 1e-14 * (sc[3 + i] + t.abs() * sc[6 + i]) / h;
            assert!(
                e1 <= tol1,
                "{what}: angle {i} first derivative {} vs FD {fd1} (err {e1:e}, tol {tol1:e}) at t = {t}",
                d(&a)[i],
            );
            assert!(
                e2 <= tol2,
                "{what}: angle {i} second derivative {} vs FD {fd2} (err {e2:e}, tol {tol2:e}) at t = {t}",
                dd(&a)[i],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;
    use crate::core::params::Kind;

    #[test]
    fn family_names_are_the_spec_names() {
        assert_eq!(Family::Sinusoid.name(), "sinusoid");
        assert_eq!(Family::BermanWang.name(), "berman-wang");
        assert_eq!(Family::SaneDickinson.name(), "sane-dickinson");
        assert_eq!(Family::ConstantRotation.name(), "constant-rotation");
        assert_eq!(Family::Fourier.name(), "fourier");
        assert_eq!(Family::TwoActuator.name(), "two-actuator");
        assert_eq!(crate::core::params::FAMILIES.len(), Family::ALL.len());
        for (i, &f) in Family::ALL.iter().enumerate() {
            assert_eq!(f.index(), i);
            assert_eq!(Family::from_index(i), Some(f));
        }
        assert_eq!(Family::from_index(Family::ALL.len()), None);
    }

    /// A valid value of `slot` other than `x`.
    fn perturbed(slot: Slot, x: f64) -> f64 {
        match slot.info().kind {
            Kind::Real { min, max } => {
                let step = 0.1 * x.abs().max(0.1);
                let up = x + step;
                // K < 1 and the window ≤ 1/2 are checked by the family, not by the range.
                let max = if slot == Slot::StrokeShapeK {
                    max.min(0.99)
                } else {
                    max
                };
                if up <= max {
                    up
                } else {
                    (x - step).max(min)
                }
            }
            Kind::Choice(names) => ((x as usize + 1) % names.len()) as f64,
            Kind::Bool => 1.0 - x,
        }
    }

    /// `family_slots` keys the fast path's pose cache: a slot a family reads but does not list
    /// would reuse stale poses. Every slot not listed leaves the angles bit for bit unchanged,
    /// and every listed slot changes them at some time of the cycle.
    #[test]
    fn family_slots_are_exactly_the_slots_read() {
        let mut g = Lcg(0x510c);
        for &fam in Family::ALL {
            let listed = family_slots(fam.index());
            for _ in 0..5 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                validate(&p).unwrap();
                let per = period(&p);
                let times: Vec<f64> = (0..64).map(|i| (i as f64 + 0.37) / 64.0 * per).collect();
                let base: Vec<[f64; 9]> = times.iter().map(|&t| all9(&angles(&p, &f, t))).collect();
                for &s in Slot::ALL {
                    if s == Slot::Family || s == Slot::Frequency {
                        continue;
                    }
                    let mut q = p;
                    q[s] = perturbed(s, p[s]);
                    assert_ne!(q[s], p[s], "{s:?}");
                    assert!(
                        validate(&q).is_ok(),
                        "{}: {s:?} = {} is valid",
                        fam.name(),
                        q[s]
                    );
                    let changed = times
                        .iter()
                        .zip(&base)
                        .any(|(&t, b)| all9(&angles(&q, &f, t)) != *b);
                    assert_eq!(
                        changed,
                        listed.contains(&s),
                        "{}: {s:?} {} the angles but is {}in family_slots",
                        fam.name(),
                        if changed {
                            "changes"
                        } else {
                            "does not change"
                        },
                        if listed.contains(&s) { "" } else { "not " }
                    );
                }
            }
        }
        // An unknown family reads nothing.
        assert!(family_slots(Family::ALL.len()).is_empty());
    }

    /// The lanes compute what [`angles`] computes, bit for bit, in f32 and f64.
    #[test]
    fn angles_lanes_are_angles() {
        let mut g = Lcg(0x1a7e5);
        for &fam in Family::ALL {
            for _ in 0..10 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                let (p32, f32s) = (p.cast::<f32>(), f.cast::<f32>());
                let t: [f64; 8] = std::array::from_fn(|_| g.range(-1.0, 2.0) * period(&p));
                let t32 = t.map(|x| x as f32);
                let (mut a, mut a32) = ([[0.0; 8]; 9], [[0.0f32; 8]; 9]);
                angles_lanes(&p, &f, &t, &mut a);
                angles_lanes(&p32, &f32s, &t32, &mut a32);
                for l in 0..8 {
                    let want = all9(&angles(&p, &f, t[l]));
                    let b = angles(&p32, &f32s, t32[l]);
                    let want32 = [
                        b.phi, b.theta, b.psi, b.dphi, b.dtheta, b.dpsi, b.ddphi, b.ddtheta,
                        b.ddpsi,
                    ];
                    for i in 0..9 {
                        assert_eq!(a[i][l].to_bits(), want[i].to_bits(), "{}", fam.name());
                        assert_eq!(a32[i][l].to_bits(), want32[i].to_bits(), "{}", fam.name());
                    }
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut g = Lcg(0x5eed_1234);
        for &fam in Family::ALL {
            for _ in 0..20 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                let sc = scales(&p, &f);
                let per = period(&p);
                for _ in 0..50 {
                    let t = g.range(-2.0, 3.0) * per;
                    check_fd(&p, &f, t, 1e-6 * per, &sc, fam.name());
                }
            }
        }
    }

    /// The raised-cosine flips of sane-dickinson: derivatives across the window edges and

    #[test]
    fn periodic_families_repeat() {
        let mut g = Lcg(7);
        for &fam in Family::ALL {
            if fam == Family::ConstantRotation {
                continue;
            }
            for _ in 0..20 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                let sc = scales(&p, &f);
                let per = period(&p);
                for _ in 0..20 {
                    let t = g.range(-1.0, 2.0) * per;
                    let (a, b) = (angles(&p, &f, t), angles(&p, &f, t + per));
                    for (i, (x, y)) in all9(&a).iter().zip(all9(&b)).enumerate() {
                        assert!(
                            (x - y).abs() <= 1e-12 * sc[i].max(1e-300),
                            "{}: component {i} not periodic: {x} vs {y}",
                            fam.name()
                        );
                    }
                }
            }
        }
    }

    fn with_preset(name: &str) -> Params<f64> {
        let mut p = Params::<f64>::defaults();
        for (s, x) in ch10_preset(name).unwrap() {
            p[s] = x;
        }
        validate(&p).unwrap();
        p
    }

    #[test]
    fn ch10_sets() {
        let f = Fourier::zero();
        let p = with_preset("A");
        let n = 212.0;
        assert_eq!(p[Slot::Frequency], n);
        let a = angles(&p, &f, 0.0);
        assert!((a.phi - rad(70.0)).abs() < 1e-14);
        assert!((a.theta - rad(30.0)).abs() < 1e-14);
        assert!((angles(&p, &f, 0.25 / n).psi - rad(45.0)).abs() < 1e-14);
        // B, C: offsets and phase.
        let a = angles(&with_preset("B"), &f, 0.0);
        assert!((a.theta - rad(15.0)).abs() < 1e-14);
        let a = angles(&with_preset("c"), &f, 0.0);
        assert!(a.theta.abs() < 1e-14 && (a.dtheta + rad(15.0) * 2.0 * TAU * n).abs() < 1e-9);
        let a = angles(&with_preset("F"), &f, 0.0);
        assert!((a.phi - rad(90.0)).abs() < 1e-14);
        // G: 30° at the reversals, linear in φ.
        let p = with_preset("G");
        assert!((angles(&p, &f, 0.0).theta - rad(30.0)).abs() < 1e-14);
        assert!((angles(&p, &f, 0.5 / n).theta + rad(30.0)).abs() < 1e-14);
        assert!(angles(&p, &f, 0.25 / n).theta.abs() < 1e-14);
        // H: fixed at mid-stroke, α = 90°.
        let p = with_preset("H");
        for i in 0..10 {
            let a = angles(&p, &f, i as f64 / (10.0 * n));
            assert!(all9(&a).iter().all(|x| *x == 0.0), "{a:?}");
        }
        assert!(ch10_preset("Z")
            .unwrap_err()
            .to_string()
            .contains("A, B, C"));
    }

    #[test]
    fn validate_rejects_bad_values() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = Family::BermanWang.value();
        validate(&p).unwrap();
        p[Slot::StrokeShapeK] = 1.0;
        let e = validate(&p).unwrap_err();
        assert_eq!(e.slot, Slot::StrokeShapeK);
        assert_eq!(
            e.message,
            "kinematics.stroke_shape_k = 1 is out of range: must be < 1 (K = 1 is a triangle \
             wave whose stroke acceleration is infinite)"
        );
        p[Slot::Family] = Family::SaneDickinson.value();
        assert!(validate(&p).unwrap_err().message.contains("stroke_shape_k"));
        p[Slot::StrokeShapeK] = 0.5;
        p[Slot::RotationDuration] = 0.7;
        assert!(validate(&p)
            .unwrap_err()
            .message
            .contains("rotation_duration"));
        // Slots a family does not read are not checked.
        p[Slot::Family] = Family::Sinusoid.value();
        validate(&p).unwrap();
        p[Slot::Family] = 9.0;
        assert!(validate(&p)
            .unwrap_err()
            .message
            .contains("kinematics.family"));
        p[Slot::Family] = Family::ConstantRotation.value();
        p[Slot::WingLength] = 0.0;
        assert!(validate(&p).unwrap_err().message.contains("wing.length_m"));
    }

    #[test]
    fn f32_matches_f64() {
        let mut g = Lcg(2024);
        for &fam in Family::ALL {
            for _ in 0..20 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                let (p32, f32s) = (p.cast::<f32>(), f.cast::<f32>());
                let sc = scales(&p, &f);
                let per = period(&p);
                for _ in 0..50 {
                    let t32 = (g.range(0.0, 1.0) * per) as f32;
                    let a32 = angles(&p32, &f32s, t32);
                    let a64 = angles(&p32.cast::<f64>(), &f32s.cast::<f64>(), t32 as f64);
                    let a32 = [
                        a32.phi,
                        a32.theta,
                        a32.psi,
                        a32.dphi,
                        a32.dtheta,
                        a32.dpsi,
                        a32.ddphi,
                        a32.ddtheta,
                        a32.ddpsi,
                    ];
                    for (i, (x, y)) in a32.iter().zip(all9(&a64)).enumerate() {
                        let x = *x as f64;
                        // Offsets (φ0, Θ0, a0) count in the value's scale.
                        assert!(
                            (x - y).abs() <= 1e-5 * sc[i].max(1e-30),
                            "{}: component {i}: f32 {x} vs f64 {y} (scale {:e})",
                            fam.name(),
                            sc[i]
                        );
                    }
                }
            }
        }
    }
}
