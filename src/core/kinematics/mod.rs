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
//! # Families (`kinematics.family`, an index into [`crate::core::params::FAMILIES`])
//!
//! The deviation of every flapping family ("deviation as sinusoid") is
//! θ = (Θ/2) cos(4πτ + β) + Θ0 + k_G (φ − φ0), with Θ = `deviation_amplitude_deg` (peak to
//! peak), β = `deviation_phase_deg`, Θ0 = `deviation_offset_deg`, k_G = `deviation_stroke_slope`.
//!
//! * `sinusoid` (CH10): φ = φ0 + (Φ/2) cos 2πτ, ψ = ψ_m sin(2πτ + 2πρ), with
//!   Φ = `stroke_amplitude_deg` (peak to peak), φ0 = `stroke_offset_deg`,
//!   ψ_m = `rotation_amplitude_deg`, ρ = `rotation_phase` (cycles).
//! * `berman-wang` (Berman & Wang 2007): φ = φ0 + (Φ/2) asin(K cos 2πτ) / asin K and
//!   ψ = ψ_m tanh(C sin(2πτ + 2πρ)) / tanh C, with K = `stroke_shape_k` ∈ [0, 1),
//!   C = `rotation_shape_c_eta` ≥ 0, ψ_m = 90° − `alpha_mid_deg`, ρ = `rotation_phase`
//!   (+ = advanced: the flip happens earlier). The ratios are evaluated as
//!   c·asinc(Kc)/asinc(K) and s·tanhc(Cs)/tanhc(C) with asinc(u) = asin(u)/u and
//!   tanhc(u) = tanh(u)/u replaced by their series below |u| = 10⁻⁴, so K → 0 and C → 0 give
//!   the sinusoid limit without 0/0.
//! * `sane-dickinson` (our smooth four-parameter family after Sane & Dickinson 2001: stroke
//!   amplitude, mid-stroke angle of attack, rotation timing, rotation duration): the stroke is
//!   Berman–Wang's with K = `stroke_shape_k`. The rotation is ψ = ±ψ_m (ψ_m = 90° − α_mid),
//!   held constant during each half stroke (+ψ_m on 0 < τ < 1/2, where φ decreases, −ψ_m on
//!   1/2 < τ < 1), flipping at each stroke reversal τ_rev ∈ {0, 1/2} over a window of duration
//!   d = `rotation_duration` (cycles, ≤ 1/2 so windows never overlap) centred at
//!   τ_c = τ_rev − ρ. Inside the window ψ = ψ_before + (ψ_after − ψ_before)·F(x) with
//!   x = (τ − τ_c)/d + 1/2 ∈ [0, 1] and F(x) = x − sin(2πx)/(2π): dψ/dt ∝ 1 − cos 2πx is a raised
//!   cosine, and ψ is C² (ψ̈ is continuous, the jerk is not). The window is found from the
//!   nearest reversal, k = round(2(τ + ρ)), so any τ and any ρ ∈ [−1/2, 1/2] wrap correctly;
//!   x is clamped to [0, 1], which makes the plateaus exact and branch-free.
//! * `constant-rotation` (SD02 Methods, Fig. 1): a steady tip speed U_t = `tip_speed_m_s` and a
//!   constant angular velocity ω = `angular_velocity_rad_s` from α = 0 at t = 0:
//!   φ = φ0 − (U_t/R) t (R = `wing.length_m`), θ = 0, ψ = π/2 − ω t (so α = ω t), φ̈ = ψ̈ = 0.
//!   The acceleration from rest to U_t in the first 0.05 s of the trial is not modelled: the
//!   wing moves at U_t from t = 0. Not periodic; its "period" is the trial length 1/n.
//! * `fourier` (MFI Fig. 8): each angle is its own series
//!   x(τ) = a0 + Σ_k a_k cos 2πkτ + b_k sin 2πkτ (coefficients in radians, see [`Fourier`]), and
//!   the derivatives follow by the chain rule (factor 2πkn). No slot adds to the series.
//! * `two-actuator` (MFI §III-C): two actuators driven at the flapping frequency,
//!   v1 = (V/2) cos 2πτ and v2 = (V/2) cos(2πτ − Δ), V = `voltage_pp_v`,
//!   Δ = `actuator_phase_deg` (the lagging actuator's delay). The thorax transmission is not
//!   given by MFI (their ref. 11), so it is a documented, user-set linear map:
//!   φ = φ0 + g_φ (v1 + v2)/2 and ψ = g_ψ (v2 − v1), with g_φ = `stroke_gain_deg_per_v`
//!   (MFI: ≈ 1.4°/V) and g_ψ = `rotation_gain_deg_per_v`; the deviation is the sinusoid's. At
//!   Δ = 0 the motion is pure flapping (ψ ≡ 0) with stroke peak to peak g_φ·V.
//!
//! Every family is a few small functions generic over [`Real`], with no allocation, written the
//! way the WGSL kernel writes them (`Jet` is the kernel's `vec3<f32>` of value, first and second
//! time derivative; the small-argument branches are `select`s).

use crate::core::params::{check, Params, Slot};
use crate::core::real::{asin, cos_cyc, rad, sin_cyc, Real};
use nalgebra::{DMatrix, SVD};
use std::f64::consts::TAU;
use std::path::Path;

/// Family index of `sinusoid` in [`crate::core::params::FAMILIES`] (the kernel's `FAMILY_SINUSOID`).
pub const FAMILY_SINUSOID: usize = 0;
/// Family index of `berman-wang`.
pub const FAMILY_BERMAN_WANG: usize = 1;
/// Family index of `sane-dickinson`.
pub const FAMILY_SANE_DICKINSON: usize = 2;
/// Family index of `constant-rotation`.
pub const FAMILY_CONSTANT_ROTATION: usize = 3;
/// Family index of `fourier`.
pub const FAMILY_FOURIER: usize = 4;
/// Family index of `two-actuator`.
pub const FAMILY_TWO_ACTUATOR: usize = 5;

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

/// Most harmonics a [`Fourier`] series holds.
pub const MAX_FOURIER_TERMS: usize = 8;

/// Fourier series of the three angles (radians): x(τ) = a0 + Σ_k a_k cos(2πkτ) + b_k sin(2πkτ),
/// k = 1..terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fourier<T> {
    /// Harmonics in use, at most [`MAX_FOURIER_TERMS`].
    pub terms: usize,
    pub phi: Series<T>,
    pub theta: Series<T>,
    pub psi: Series<T>,
}

/// One angle's series; `a[k-1]`, `b[k-1]` multiply cos 2πkτ and sin 2πkτ (radians).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Series<T> {
    pub a0: T,
    pub a: [T; MAX_FOURIER_TERMS],
    pub b: [T; MAX_FOURIER_TERMS],
}

impl<T: Real> Series<T> {
    fn cast<U: Real>(&self) -> Series<U> {
        Series {
            a0: U::k(self.a0.f64()),
            a: self.a.map(|x| U::k(x.f64())),
            b: self.b.map(|x| U::k(x.f64())),
        }
    }
}

impl<T: Real> Fourier<T> {
    /// Converts the coefficients (f64 → f32 for the kernel, or back).
    pub fn cast<U: Real>(&self) -> Fourier<U> {
        Fourier {
            terms: self.terms,
            phi: self.phi.cast(),
            theta: self.theta.cast(),
            psi: self.psi.cast(),
        }
    }
}

impl Fourier<f64> {
    /// No harmonics and all coefficients zero.
    pub fn zero() -> Self {
        Fourier {
            terms: 0,
            phi: Series::default(),
            theta: Series::default(),
            psi: Series::default(),
        }
    }

    /// Least-squares fit (nalgebra SVD) of `terms` harmonics to sampled angles: CSV with header
    /// `t,phi_deg,theta_deg,psi_deg` where t is the fraction of the cycle in [0,1) (theta column
    /// optional; without it θ ≡ 0). Like MFI did with 4 terms (MFI Fig. 8). Lines starting with
    /// `#` are comments. Errors name file, line, column; need at least 2*terms+1 samples.
    pub fn fit_csv(path: &Path, terms: usize) -> Result<Self, String> {
        let file = path.display();
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| format!("{file}: {e}"))?;
        let header = rdr.headers().map_err(|e| format!("{file}: {e}"))?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        let column = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| {
            column(name).ok_or_else(|| {
                format!(
                    "{file}: line {header_line}: no column `{name}` in the header \
                     (expected t,phi_deg,theta_deg,psi_deg; theta_deg is optional)"
                )
            })
        };
        let (ct, cphi, cpsi) = (need("t")?, need("phi_deg")?, need("psi_deg")?);
        let ctheta = column("theta_deg");

        let mut samples = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| format!("{file}: {e}"))?;
            let line = rec.position().map_or(0, |p| p.line());
            let get = |c: usize| -> Result<f64, String> {
                let name = &header[c];
                let col = c + 1;
                let field = rec.get(c).ok_or_else(|| {
                    format!("{file}: line {line}, column {col} (`{name}`): missing value")
                })?;
                let v: f64 = field.parse().map_err(|_| {
                    format!(
                        "{file}: line {line}, column {col} (`{name}`): `{field}` is not a number"
                    )
                })?;
                if !v.is_finite() {
                    return Err(format!(
                        "{file}: line {line}, column {col} (`{name}`): `{field}` is not finite"
                    ));
                }
                Ok(v)
            };
            let t = get(ct)?;
            if !(0.0..1.0).contains(&t) {
                return Err(format!(
                    "{file}: line {line}, column {} (`t`): t = {t} is out of range: \
                     must be the fraction of the cycle, in [0, 1)",
                    ct + 1
                ));
            }
            let theta = match ctheta {
                Some(c) => get(c)?,
                None => 0.0,
            };
            samples.push((t, [get(cphi)?, theta, get(cpsi)?]));
        }
        Self::fit(&samples, terms).map_err(|e| format!("{file}: {e}"))
    }

    /// Least-squares fit of `terms` harmonics to samples (τ, [φ, θ, ψ] in degrees); τ in cycles.
    pub fn fit(samples: &[(f64, [f64; 3])], terms: usize) -> Result<Self, String> {
        if terms > MAX_FOURIER_TERMS {
            return Err(format!(
                "{terms} Fourier terms requested: at most {MAX_FOURIER_TERMS} are supported"
            ));
        }
        let cols = 2 * terms + 1;
        if samples.len() < cols {
            return Err(format!(
                "{} samples cannot determine {terms} harmonics: need at least {cols}",
                samples.len()
            ));
        }
        if let Some((i, _)) = samples
            .iter()
            .enumerate()
            .find(|(_, (t, x))| !t.is_finite() || x.iter().any(|v| !v.is_finite()))
        {
            return Err(format!("sample {} is not finite", i + 1));
        }
        let basis = |tau: f64, j: usize| -> f64 {
            if j == 0 {
                1.0
            } else {
                let k = j.div_ceil(2) as f64;
                if j % 2 == 1 {
                    cos_cyc(k * tau)
                } else {
                    sin_cyc(k * tau)
                }
            }
        };
        let a = DMatrix::from_fn(samples.len(), cols, |i, j| basis(samples[i].0, j));
        let y = DMatrix::from_fn(samples.len(), 3, |i, j| rad(samples[i].1[j]));
        let svd = SVD::new(a, true, true);
        let smax = svd.singular_values.max();
        let tol = 1e-10 * smax.max(f64::MIN_POSITIVE);
        let rank = svd.rank(tol);
        if rank < cols {
            return Err(format!(
                "the sample times cannot separate {terms} harmonics (rank {rank} < {cols}): \
                 spread the samples over the cycle"
            ));
        }
        let x = svd.solve(&y, tol)?;
        let series = |c: usize| {
            let mut s = Series {
                a0: x[(0, c)],
                ..Series::default()
            };
            for k in 0..terms {
                s.a[k] = x[(2 * k + 1, c)];
                s.b[k] = x[(2 * k + 2, c)];
            }
            s
        };
        Ok(Fourier {
            terms,
            phi: series(0),
            theta: series(1),
            psi: series(2),
        })
    }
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

/// asin(u)/u, with its series near 0 (no 0/0).
#[inline(always)]
fn asinc<T: Real>(u: T) -> T {
    if u.abs() < T::k(1e-4) {
        T::one() + u * u / T::k(6.0)
    } else {
        asin(u) / u
    }
}

/// tanh with its argument clamped to ±20, where tanh is 1 to below an f64 ulp: WGSL's `tanh`
/// may overflow (sinh/cosh) for large arguments, and C_η goes up to 1000.
#[inline(always)]
fn tanh_safe<T: Real>(u: T) -> T {
    u.max(T::k(-20.0)).min(T::k(20.0)).tanh()
}

/// tanh(u)/u, with its series near 0 (no 0/0).
#[inline(always)]
fn tanhc<T: Real>(u: T) -> T {
    if u.abs() < T::k(1e-4) {
        T::one() - u * u / T::k(3.0)
    } else {
        tanh_safe(u) / u
    }
}

/// Sinusoidal stroke φ − φ0 = amp·cos 2πτ (amp = Φ/2 in rad).
#[inline(always)]
fn stroke_sinusoid<T: Real>(amp: T, n: T, tau: T) -> Jet<T> {
    let (c, _) = harmonic(T::one(), n, tau, T::zero());
    c.scale(amp)
}

/// Berman–Wang stroke φ − φ0 = amp·asin(K cos 2πτ)/asin K (amp = Φ/2 in rad), 0 ≤ K < 1.
#[inline(always)]
fn stroke_berman_wang<T: Real>(amp: T, k: T, n: T, tau: T) -> Jet<T> {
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

/// Sinusoidal rotation ψ = ψ_m sin(2πτ + 2πρ) (ψ_m in rad, ρ in cycles).
#[inline(always)]
fn rotation_sinusoid<T: Real>(psi_m: T, rho: T, n: T, tau: T) -> Jet<T> {
    let (_, s) = harmonic(T::one(), n, tau, rho);
    s.scale(psi_m)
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
    let parity = k - two * (k * half).floor();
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

/// One Fourier series as a jet in time.
#[inline(always)]
fn fourier_series<T: Real>(s: &Series<T>, terms: usize, n: T, tau: T) -> Jet<T> {
    let mut j = Jet::new(s.a0, T::zero(), T::zero());
    for k in 0..terms.min(MAX_FOURIER_TERMS) {
        let (c, sn) = harmonic(T::k((k + 1) as f64), n, tau, T::zero());
        j = j.plus(c.scale(s.a[k])).plus(sn.scale(s.b[k]));
    }
    j
}

/// ψ_m = 90° − α_mid, in rad.
#[inline(always)]
fn psi_from_alpha_mid<T: Real>(p: &Params<T>) -> T {
    rad(T::k(90.0) - p[Slot::AlphaMid])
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

#[inline(always)]
fn family_constant_rotation<T: Real>(p: &Params<T>, t: T) -> [Jet<T>; 3] {
    let rate = p[Slot::TipSpeed] / p[Slot::WingLength];
    let omega = p[Slot::AngularVelocity];
    let z = T::zero();
    let phi = Jet::new(rad(p[Slot::StrokeOffset]) - rate * t, -rate, z);
    let psi = Jet::new(T::k(0.5 * std::f64::consts::PI) - omega * t, -omega, z);
    [phi, Jet::new(z, z, z), psi]
}

#[inline(always)]
fn family_fourier<T: Real>(f: &Fourier<T>, n: T, tau: T) -> [Jet<T>; 3] {
    [
        fourier_series(&f.phi, f.terms, n, tau),
        fourier_series(&f.theta, f.terms, n, tau),
        fourier_series(&f.psi, f.terms, n, tau),
    ]
}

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

/// The angles and their first and second time derivatives — all analytic, never finite
/// differences. `fourier` is used only by the `fourier` family. An unknown family gives NaN
/// (rejected earlier by [`validate`]).
#[inline(always)]
pub fn angles<T: Real>(p: &Params<T>, fourier: &Fourier<T>, t: T) -> Angles<T> {
    let n = p[Slot::Frequency];
    let tau = n * t;
    let [phi, theta, psi] = match p.choice(Slot::Family) {
        FAMILY_SINUSOID => family_sinusoid(p, n, tau),
        FAMILY_BERMAN_WANG => family_berman_wang(p, n, tau),
        FAMILY_SANE_DICKINSON => family_sane_dickinson(p, n, tau),
        FAMILY_CONSTANT_ROTATION => family_constant_rotation(p, t),
        FAMILY_FOURIER => family_fourier(fourier, n, tau),
        FAMILY_TWO_ACTUATOR => family_two_actuator(p, n, tau),
        _ => [Jet::nan(); 3],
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

/// Period of one wingbeat (for constant-rotation: the trial length) = 1 / frequency.
pub fn period<T: Real>(p: &Params<T>) -> T {
    T::one() / p[Slot::Frequency]
}

const DEVIATION_SLOTS: [Slot; 4] = [
    Slot::DeviationAmplitude,
    Slot::DeviationPhase,
    Slot::DeviationOffset,
    Slot::DeviationSlope,
];

/// The slots a family reads (besides `family` and `frequency_hz`); empty for an unknown family.
pub fn family_slots(family: usize) -> &'static [Slot] {
    use Slot::*;
    const SIN: &[Slot] = &[
        StrokeAmplitude,
        StrokeOffset,
        RotationAmplitude,
        RotationPhase,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    const BW: &[Slot] = &[
        StrokeAmplitude,
        StrokeOffset,
        StrokeShapeK,
        AlphaMid,
        RotationShapeCEta,
        RotationPhase,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    const SD: &[Slot] = &[
        StrokeAmplitude,
        StrokeOffset,
        StrokeShapeK,
        AlphaMid,
        RotationPhase,
        RotationDuration,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    const CR: &[Slot] = &[StrokeOffset, TipSpeed, AngularVelocity, WingLength];
    const TA: &[Slot] = &[
        VoltagePP,
        ActuatorPhase,
        StrokeGain,
        RotationGain,
        StrokeOffset,
        DEVIATION_SLOTS[0],
        DEVIATION_SLOTS[1],
        DEVIATION_SLOTS[2],
        DEVIATION_SLOTS[3],
    ];
    match family {
        FAMILY_SINUSOID => SIN,
        FAMILY_BERMAN_WANG => BW,
        FAMILY_SANE_DICKINSON => SD,
        FAMILY_CONSTANT_ROTATION => CR,
        FAMILY_TWO_ACTUATOR => TA,
        _ => &[],
    }
}

/// Family-specific checks of a parameter vector; message names the key (e.g.
/// "kinematics.stroke_shape_k = 1 is out of range: must be < 1 (K = 1 is a triangle wave whose
/// stroke acceleration is infinite)"). Checks the family and frequency, the range of every slot
/// the family reads, and the conditions the slot ranges cannot express.
pub fn validate(p: &Params<f64>) -> Result<(), String> {
    check(Slot::Family, p[Slot::Family])?;
    check(Slot::Frequency, p[Slot::Frequency])?;
    let family = p.choice(Slot::Family);
    for &s in family_slots(family) {
        check(s, p[s])?;
    }
    if family == FAMILY_BERMAN_WANG || family == FAMILY_SANE_DICKINSON {
        let k = p[Slot::StrokeShapeK];
        if k >= 1.0 {
            let info = Slot::StrokeShapeK.info();
            return Err(format!(
                "{}.{} = {k} is out of range: must be < 1 (K = 1 is a triangle wave whose \
                 stroke acceleration is infinite)",
                info.section, info.name
            ));
        }
    }
    Ok(())
}

/// CH10 Table 1 sets "A".."G" and "H" (wing fixed at mid-stroke, α = 90°): the (slot, value)
/// pairs that define them with family sinusoid, n = 212 Hz, ψ = 45° sin 2πτ. G: deviation linear
/// in stroke position, 30° at the reversals → deviation_stroke_slope = 30/70, deviation
/// amplitude 0. H: stroke amplitude 0, rotation amplitude 0. Every kinematics slot the sinusoid
/// family reads is set. Names are case-insensitive.
pub fn ch10_preset(name: &str) -> Result<Vec<(Slot, f64)>, String> {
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
        _ => {
            return Err(format!(
                "no CH10 kinematics set `{name}`: the sets are A, B, C, D, E, F, G and H"
            ))
        }
    };
    Ok(vec![
        (Slot::Family, FAMILY_SINUSOID as f64),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::params::FAMILIES;

    /// A small fixed-seed generator (PCG-style LCG).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.next()
        }
    }

    const ALL_FAMILIES: [usize; 6] = [
        FAMILY_SINUSOID,
        FAMILY_BERMAN_WANG,
        FAMILY_SANE_DICKINSON,
        FAMILY_CONSTANT_ROTATION,
        FAMILY_FOURIER,
        FAMILY_TWO_ACTUATOR,
    ];

    fn random_params(family: usize, g: &mut Lcg) -> Params<f64> {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = family as f64;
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

    fn random_fourier(g: &mut Lcg) -> Fourier<f64> {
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

    fn v(a: &Angles<f64>) -> [f64; 3] {
        [a.phi, a.theta, a.psi]
    }
    fn d(a: &Angles<f64>) -> [f64; 3] {
        [a.dphi, a.dtheta, a.dpsi]
    }
    fn dd(a: &Angles<f64>) -> [f64; 3] {
        [a.ddphi, a.ddtheta, a.ddpsi]
    }
    fn all9(a: &Angles<f64>) -> [f64; 9] {
        [
            a.phi, a.theta, a.psi, a.dphi, a.dtheta, a.dpsi, a.ddphi, a.ddtheta, a.ddpsi,
        ]
    }

    /// Per-component maxima of |value| over one period (or trial), for tolerances.
    fn scales(p: &Params<f64>, f: &Fourier<f64>) -> [f64; 9] {
        let mut m = [0.0f64; 9];
        let per = period(p);
        for i in 0..1000 {
            let a = angles(p, f, per * i as f64 / 1000.0);
            for (mi, x) in m.iter_mut().zip(all9(&a)) {
                *mi = mi.max(x.abs());
            }
        }
        m
    }

    /// First and second derivatives at t against central differences of the value and of the
    /// analytic first derivative, with step h (s). The tolerance is 1e-6 of the derivative's
    /// scale plus the rounding bound of the difference quotient (≈ ε·(|x| + |t|·|ẋ|)/h).
    fn check_fd(p: &Params<f64>, f: &Fourier<f64>, t: f64, h: f64, sc: &[f64; 9], what: &str) {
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

    #[test]
    fn family_indices_match_params() {
        assert_eq!(FAMILIES[FAMILY_SINUSOID], "sinusoid");
        assert_eq!(FAMILIES[FAMILY_BERMAN_WANG], "berman-wang");
        assert_eq!(FAMILIES[FAMILY_SANE_DICKINSON], "sane-dickinson");
        assert_eq!(FAMILIES[FAMILY_CONSTANT_ROTATION], "constant-rotation");
        assert_eq!(FAMILIES[FAMILY_FOURIER], "fourier");
        assert_eq!(FAMILIES[FAMILY_TWO_ACTUATOR], "two-actuator");
        assert_eq!(FAMILIES.len(), 6);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut g = Lcg(0x5eed_1234);
        for &fam in &ALL_FAMILIES {
            for _ in 0..20 {
                let p = random_params(fam, &mut g);
                let f = random_fourier(&mut g);
                let sc = scales(&p, &f);
                let per = period(&p);
                for _ in 0..50 {
                    let t = g.range(-2.0, 3.0) * per;
                    check_fd(&p, &f, t, 1e-6 * per, &sc, FAMILIES[fam]);
                }
            }
        }
    }

    /// The raised-cosine flips of sane-dickinson: derivatives across the window edges and
    /// centres, continuity (C²) at the edges, and the plateaus, for phases that wrap.
    #[test]
    fn sane_dickinson_window_edges() {
        let mut g = Lcg(42);
        let f = Fourier::zero();
        for case in 0..40 {
            let mut p = random_params(FAMILY_SANE_DICKINSON, &mut g);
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
        p[Slot::Family] = FAMILY_SANE_DICKINSON as f64;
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

    #[test]
    fn periodic_families_repeat() {
        let mut g = Lcg(7);
        for &fam in &ALL_FAMILIES {
            if fam == FAMILY_CONSTANT_ROTATION {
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
                            FAMILIES[fam]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn berman_wang_small_k_and_c_is_sinusoid() {
        let mut g = Lcg(99);
        let f = Fourier::zero();
        for _ in 0..20 {
            let mut bw = random_params(FAMILY_BERMAN_WANG, &mut g);
            let mut sin = bw;
            sin[Slot::Family] = FAMILY_SINUSOID as f64;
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
        p[Slot::Family] = FAMILY_BERMAN_WANG as f64;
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

    #[test]
    fn two_actuator_in_phase_is_pure_flapping() {
        let mut g = Lcg(3);
        let f = Fourier::zero();
        for _ in 0..20 {
            let mut p = random_params(FAMILY_TWO_ACTUATOR, &mut g);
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
        let mut p = random_params(FAMILY_TWO_ACTUATOR, &mut g);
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
        assert!(ch10_preset("Z").unwrap_err().contains("A, B, C"));
    }

    #[test]
    fn constant_rotation_is_sd02_trial() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = FAMILY_CONSTANT_ROTATION as f64;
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

    #[test]
    fn validate_rejects_bad_values() {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = FAMILY_BERMAN_WANG as f64;
        validate(&p).unwrap();
        p[Slot::StrokeShapeK] = 1.0;
        let e = validate(&p).unwrap_err();
        assert_eq!(
            e,
            "kinematics.stroke_shape_k = 1 is out of range: must be < 1 (K = 1 is a triangle \
             wave whose stroke acceleration is infinite)"
        );
        p[Slot::Family] = FAMILY_SANE_DICKINSON as f64;
        assert!(validate(&p).unwrap_err().contains("stroke_shape_k"));
        p[Slot::StrokeShapeK] = 0.5;
        p[Slot::RotationDuration] = 0.7;
        assert!(validate(&p).unwrap_err().contains("rotation_duration"));
        // Slots a family does not read are not checked.
        p[Slot::Family] = FAMILY_SINUSOID as f64;
        validate(&p).unwrap();
        p[Slot::Family] = 9.0;
        assert!(validate(&p).unwrap_err().contains("kinematics.family"));
        p[Slot::Family] = FAMILY_CONSTANT_ROTATION as f64;
        p[Slot::WingLength] = 0.0;
        assert!(validate(&p).unwrap_err().contains("wing.length_m"));
    }

    fn known_fourier() -> Fourier<f64> {
        let mut f = Fourier::zero();
        f.terms = 4;
        f.phi.a0 = 0.1;
        f.phi.a[..4].copy_from_slice(&[1.1, 0.05, -0.08, 0.02]);
        f.phi.b[..4].copy_from_slice(&[0.2, -0.1, 0.03, 0.01]);
        f.theta.a0 = -0.05;
        f.theta.a[..4].copy_from_slice(&[0.02, 0.15, 0.0, -0.01]);
        f.theta.b[..4].copy_from_slice(&[0.0, 0.05, 0.02, 0.0]);
        f.psi.a0 = 0.02;
        f.psi.a[..4].copy_from_slice(&[0.1, 0.0, 0.12, 0.0]);
        f.psi.b[..4].copy_from_slice(&[0.7, 0.02, 0.1, -0.03]);
        f
    }

    /// Samples (τ, degrees) of a series at 18 points of the cycle (as MFI).
    fn sample(f: &Fourier<f64>, taus: &[f64]) -> Vec<(f64, [f64; 3])> {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = FAMILY_FOURIER as f64;
        p[Slot::Frequency] = 1.0;
        taus.iter()
            .map(|&tau| {
                let a = angles(&p, f, tau);
                (tau, v(&a).map(f64::to_degrees))
            })
            .collect()
    }

    fn assert_series_close(a: &Series<f64>, b: &Series<f64>, tol: f64) {
        assert!((a.a0 - b.a0).abs() < tol, "{a:?} vs {b:?}");
        for k in 0..MAX_FOURIER_TERMS {
            assert!((a.a[k] - b.a[k]).abs() < tol, "a{}: {a:?} vs {b:?}", k + 1);
            assert!((a.b[k] - b.b[k]).abs() < tol, "b{}: {a:?} vs {b:?}", k + 1);
        }
    }

    #[test]
    fn fourier_fit_recovers_coefficients() {
        let known = known_fourier();
        let even: Vec<f64> = (0..18).map(|i| i as f64 / 18.0).collect();
        let mut g = Lcg(11);
        let mut uneven: Vec<f64> = (0..18).map(|_| g.next()).collect();
        uneven.sort_by(f64::total_cmp);
        for taus in [even, uneven] {
            let fit = Fourier::fit(&sample(&known, &taus), 4).unwrap();
            assert_eq!(fit.terms, 4);
            assert_series_close(&fit.phi, &known.phi, 1e-10);
            assert_series_close(&fit.theta, &known.theta, 1e-10);
            assert_series_close(&fit.psi, &known.psi, 1e-10);
        }
        // Too few samples, too many terms, and degenerate times.
        let s = sample(&known, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        assert!(Fourier::fit(&s, 4).unwrap_err().contains("need at least 9"));
        assert!(Fourier::fit(&s, 9).unwrap_err().contains("at most 8"));
        let s = sample(&known, &[0.25; 9]);
        assert!(Fourier::fit(&s, 4).unwrap_err().contains("rank"));
    }

    fn temp_csv(name: &str, text: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!(
            "flapsweep_kinematics_{}_{name}.csv",
            std::process::id()
        ));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn fourier_fit_csv() {
        let known = known_fourier();
        let taus: Vec<f64> = (0..18).map(|i| i as f64 / 18.0).collect();
        let s = sample(&known, &taus);
        let mut text = String::from("# sampled MFI-like angles\nt,phi_deg,theta_deg,psi_deg\n");
        let mut no_theta = String::from("t, psi_deg, phi_deg\n");
        for (tau, [phi, theta, psi]) in &s {
            text += &format!("{tau:.17},{phi:.17},{theta:.17},{psi:.17}\n");
            no_theta += &format!("{tau:.17}, {psi:.17}, {phi:.17}\n");
        }
        let path = temp_csv("full", &text);
        let fit = Fourier::fit_csv(&path, 4).unwrap();
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &known.theta, 1e-10);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("no_theta", &no_theta);
        let fit = Fourier::fit_csv(&path, 4).unwrap();
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &Series::default(), 1e-15);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("bad", "t,phi_deg,psi_deg\n0,1,2\n0.5,x,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains("line 3, column 2 (`phi_deg`)"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("range", "t,phi_deg,psi_deg\n0,1,2\n1.0,2,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(
            e.contains("line 3, column 1 (`t`)") && e.contains("[0, 1)"),
            "{e}"
        );
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("header", "t,phi,psi_deg\n0,1,2\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(e.contains("line 1") && e.contains("`phi_deg`"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("few", "t,phi_deg,psi_deg\n0,1,2\n0.5,2,3\n");
        let e = Fourier::fit_csv(&path, 1).unwrap_err();
        assert!(e.contains("need at least 3"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let e = Fourier::fit_csv(Path::new("/nonexistent/angles.csv"), 4).unwrap_err();
        assert!(e.contains("/nonexistent/angles.csv"), "{e}");
    }

    #[test]
    fn f32_matches_f64() {
        let mut g = Lcg(2024);
        for &fam in &ALL_FAMILIES {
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
                            FAMILIES[fam],
                            sc[i]
                        );
                    }
                }
            }
        }
    }
}
