//! Exact properties of the model that hold for any parameters (no paper numbers): mirror
//! symmetry of the two wings, the zero stroke average of the added-mass force, convergence of
//! the time and blade-element quadratures, and the scaling of forces with density, frequency
//! and the sign of the body rate.
//!
//! "Scale" below is the model's own sum of |contributions| (`Scales`: the mean over the stroke
//! of Σ|dF| over the elements and wings, and likewise for torques and power), which bounds the
//! round-off of every stroke average; tolerances are fractions of it.

mod paper_common;
use paper_common as common;

use common::params_for;
use flapsweep::core::kinematics::{self, Fourier};
use flapsweep::core::model::{self, Consts, Scales, Summary};
use flapsweep::core::params::{Choice, Family, Params, RotationRate, Slot, FAMILIES};
use flapsweep::core::wing::{Element, Wing};

const SINUSOID: usize = Family::Sinusoid as usize;
const BERMAN_WANG: usize = Family::BermanWang as usize;
const SANE_DICKINSON: usize = Family::SaneDickinson as usize;
const CONSTANT_ROTATION: usize = Family::ConstantRotation as usize;
const FOURIER: usize = Family::Fourier as usize;
const TWO_ACTUATOR: usize = Family::TwoActuator as usize;
const PERIODIC: [usize; 5] = [SINUSOID, BERMAN_WANG, SANE_DICKINSON, FOURIER, TWO_ACTUATOR];
const ALL: [usize; 6] = [
    SINUSOID,
    BERMAN_WANG,
    SANE_DICKINSON,
    CONSTANT_ROTATION,
    FOURIER,
    TWO_ACTUATOR,
];

fn robofly() -> Wing {
    Wing::preset("robofly").unwrap()
}

/// A 3-term series for the `fourier` family with even harmonics and deviation (no symmetry
/// between the half strokes), radians.
fn series() -> Fourier<f64> {
    let mut f = Fourier::zero();
    f.terms = 3;
    f.phi.a0 = 0.1;
    f.phi.a[..3].copy_from_slice(&[1.1, 0.1, -0.05]);
    f.phi.b[..3].copy_from_slice(&[0.1, -0.08, 0.02]);
    f.theta.a[..3].copy_from_slice(&[0.02, 0.15, 0.0]);
    f.theta.b[..3].copy_from_slice(&[0.0, 0.05, 0.02]);
    f.psi.a0 = 0.05;
    f.psi.a[..3].copy_from_slice(&[0.1, 0.05, 0.12]);
    f.psi.b[..3].copy_from_slice(&[0.7, 0.1, 0.1]);
    f
}

/// The robofly wing with family `fam` and kinematics that break every symmetry the family
/// allows to break (deviation with amplitude, phase, offset and a part ∝ φ; stroke offset;
/// rotation timing; two-actuator phase), a rotation axis at x̂0 = 0.3 and the right hinge away
/// from the centre of mass in all three directions (the left hinge is its mirror image).
fn base(fam: usize) -> Params<f64> {
    let mut p = params_for(&robofly());
    p[Slot::Family] = fam as f64;
    p[Slot::StrokeOffset] = 10.0;
    p[Slot::DeviationAmplitude] = 20.0;
    p[Slot::DeviationPhase] = 30.0;
    p[Slot::DeviationOffset] = 5.0;
    p[Slot::DeviationSlope] = 0.1;
    p[Slot::RotationPhase] = 0.05;
    p[Slot::StrokeShapeK] = 0.5;
    p[Slot::RotationShapeCEta] = 2.0;
    p[Slot::RotationDuration] = 0.25;
    p[Slot::ActuatorPhase] = 30.0;
    p[Slot::Axis] = 0.3;
    p[Slot::HingeX] = 0.01;
    p[Slot::HingeY] = -0.02;
    p[Slot::HingeZ] = 0.005;
    kinematics::validate(&p).unwrap();
    p
}

/// Every model option: translational set × rotational model × added mass × torque model ×
/// rotation rate.
fn options() -> Vec<[f64; 5]> {
    let mut v = Vec::new();
    for tr in 0..3 {
        for rot in 0..3 {
            for am in 0..2 {
                for tq in 0..2 {
                    for rate in 0..2 {
                        v.push([tr as f64, rot as f64, am as f64, tq as f64, rate as f64]);
                    }
                }
            }
        }
    }
    v
}

fn with_options(mut p: Params<f64>, o: [f64; 5]) -> Params<f64> {
    p[Slot::Translational] = o[0];
    p[Slot::Rotational] = o[1];
    p[Slot::AddedMass] = o[2];
    p[Slot::Torque] = o[3];
    p[Slot::RotationRate] = o[4];
    p
}

fn run(p: &Params<f64>, el: &[Element], samples: usize) -> (Summary<f64>, Scales) {
    model::evaluate(p, &series(), el, samples)
}

/// The stroke averages that are forces, torques and power, each with its round-off scale.
fn scaled(s: &Summary<f64>, sc: &Scales) -> [(f64, f64); 9] {
    [
        (s.lift_mean, sc.force),
        (s.thrust_mean, sc.force),
        (s.lateral_mean, sc.force),
        (s.force_xb_mean, sc.force),
        (s.force_zb_mean, sc.force),
        (s.roll_torque_mean, sc.torque),
        (s.pitch_torque_mean, sc.torque),
        (s.yaw_torque_mean, sc.torque),
        (s.power_mean, sc.power),
    ]
}

/// Mirror symmetry (model.rs conventions: the left wing is the mirror image of the right through
/// the x_s–z_s plane): with no body motion the two wings are mirror images at every instant, so
/// the mean lateral force and the mean roll and yaw torques vanish (CH10 eq. 3 for hovering).
/// Every family, every model option (72 combinations), hinges off the centre of mass;
/// tolerance 1e-12 of the force and torque scales.
#[test]
fn mirror_symmetry_without_body_motion() {
    let el = robofly().elements(16, None);
    let mut worst = 0.0f64;
    for fam in ALL {
        for o in options() {
            let p = with_options(base(fam), o);
            let (s, sc) = run(&p, &el, 64);
            for (v, scale) in [
                (s.lateral_mean, sc.force),
                (s.roll_torque_mean, sc.torque),
                (s.yaw_torque_mean, sc.torque),
            ] {
                worst = worst.max(v.abs() / scale);
                assert!(
                    v.abs() <= 1e-12 * scale,
                    "{} {o:?}: {v} (scale {scale})",
                    FAMILIES[fam]
                );
            }
        }
    }
    println!("mirror symmetry, no body motion: max |lateral|, |roll|, |yaw| / scale = {worst:.1e}");
}

/// The same mirror symmetry with body motion that the mirror leaves unchanged: a velocity in
/// the x_s–z_s plane and a pitch rate (a pseudovector along y_s). Same tolerance.
#[test]
fn mirror_symmetry_with_symmetric_body_motion() {
    let el = robofly().elements(16, None);
    let mut worst = 0.0f64;
    for fam in ALL {
        for o in options() {
            let mut p = with_options(base(fam), o);
            p[Slot::BodyVelocityX] = 0.05;
            p[Slot::BodyVelocityZ] = -0.02;
            p[Slot::BodyPitchRate] = 30.0;
            let (s, sc) = run(&p, &el, 64);
            for (v, scale) in [
                (s.lateral_mean, sc.force),
                (s.roll_torque_mean, sc.torque),
                (s.yaw_torque_mean, sc.torque),
            ] {
                worst = worst.max(v.abs() / scale);
                assert!(
                    v.abs() <= 1e-12 * scale,
                    "{} {o:?}: {v} (scale {scale})",
                    FAMILIES[fam]
                );
            }
        }
    }
    println!("mirror symmetry, symmetric body motion: max ratio = {worst:.1e}");
}

/// Mean of the scalar added-mass normal force (`added_normal`) of each wing over `n` midpoint
/// samples of one period, relative to its peak |value|.
fn added_mass_mean(p: &Params<f64>, el: &[Element], n: usize) -> [f64; 2] {
    let k = Consts::new(p);
    let period = kinematics::period(p);
    let mut sum = [0.0f64; 2];
    let mut peak = [0.0f64; 2];
    for i in 0..n {
        let t = model::sample_time(period, i, n);
        let (_, w) = model::instant(p, &k, &series(), el, t);
        for j in 0..2 {
            sum[j] += w[j].added_normal;
            peak[j] = peak[j].max(w[j].added_normal.abs());
        }
    }
    [0, 1].map(|j| sum[j] / n as f64 / peak[j])
}

/// SD02 eq. 3 as the model writes it (model.rs: "written as d(−u·n̂)/dt so that its stroke
/// average is exactly zero"): the added-mass normal force of each wing is a time derivative of a
/// periodic function, so its stroke average vanishes. For smooth kinematics the midpoint rule
/// gets that zero to round-off: sinusoid, berman-wang (K = 0.5, C_η = 2), fourier and
/// two-actuator (30° phase), all with deviation and a stroke offset (no half-stroke symmetry to
/// help), without and with body motion (yaw 500 deg/s, a velocity): |mean| ≤ 1e-12 × peak for
/// N = 64, 128, 256.
///
/// sane-dickinson is only C² by construction (kinematics.rs: ψ̈ is continuous, the jerk jumps
/// at the ends of each flip), so the sampled mean of its derivative converges algebraically:
/// asserted, at least 4× smaller per doubling of N from 64 to 1024 (the O(N⁻²) bound of the
/// midpoint rule for a kinked integrand; observed ≈ N⁻³) and ≤ 1e-6 at N = 512. It does not
/// reach 1e-12 at N = 64 (3e-6 to 6e-5 there).
#[test]
fn added_mass_normal_force_has_zero_stroke_average() {
    let el = robofly().elements(16, None);
    println!("stroke average of added_normal / peak (right wing, left wing)");
    for moving in [false, true] {
        for fam in [SINUSOID, BERMAN_WANG, FOURIER, TWO_ACTUATOR, SANE_DICKINSON] {
            let mut p = base(fam);
            if moving {
                p[Slot::BodyYawRate] = 500.0;
                p[Slot::BodyVelocityX] = 0.05;
                p[Slot::BodyVelocityY] = 0.02;
            }
            let ns: Vec<usize> = if fam == SANE_DICKINSON {
                vec![64, 128, 256, 512, 1024]
            } else {
                vec![64, 128, 256]
            };
            let means: Vec<[f64; 2]> = ns.iter().map(|&n| added_mass_mean(&p, &el, n)).collect();
            let mut line = format!(
                "  {:16} {:5}",
                FAMILIES[fam],
                if moving { "body" } else { "hover" }
            );
            for (n, m) in ns.iter().zip(&means) {
                line += &format!("  N={n}: {:8.1e} {:8.1e}", m[0], m[1]);
            }
            println!("{line}");
            if fam == SANE_DICKINSON {
                for j in 0..2 {
                    for w in means.windows(2) {
                        assert!(w[1][j].abs() <= w[0][j].abs() / 4.0, "{means:?}");
                    }
                    assert!(means[3][j].abs() <= 1e-6, "{means:?}");
                }
            } else {
                for m in &means {
                    assert!(
                        m[0].abs() <= 1e-12 && m[1].abs() <= 1e-12,
                        "{}: {m:?}",
                        FAMILIES[fam]
                    );
                }
            }
        }
    }
}

/// Worst relative error over the force, torque and power averages of `s` against `r`, each
/// relative to its scale.
fn error(s: &(Summary<f64>, Scales), r: &(Summary<f64>, Scales)) -> f64 {
    scaled(&s.0, &s.1)
        .iter()
        .zip(scaled(&r.0, &r.1))
        .map(|((a, sc), (b, _))| (a - b).abs() / sc)
        .fold(0.0, f64::max)
}

/// The convergence cases: (name, parameters, asserted).
fn convergence_cases() -> Vec<(&'static str, Params<f64>, bool)> {
    let pure = |fam: usize| {
        let mut p = params_for(&robofly());
        p[Slot::Family] = fam as f64;
        p[Slot::StrokeShapeK] = 0.5;
        p
    };
    let mut smooth = pure(SINUSOID);
    smooth[Slot::DeviationAmplitude] = 20.0;
    smooth[Slot::DeviationPhase] = 30.0;
    smooth[Slot::Translational] = 1.0;
    smooth[Slot::Rotational] = 1.0;
    smooth[Slot::RotationalCoefficient] = 0.0;
    smooth[Slot::AddedMass] = 0.0;
    let mut bw = pure(BERMAN_WANG);
    bw[Slot::Translational] = 2.0;
    bw[Slot::Rotational] = 0.0;
    let mut dev = pure(SINUSOID);
    dev[Slot::DeviationAmplitude] = 20.0;
    dev[Slot::DeviationPhase] = 30.0;
    vec![
        ("sinusoid, pure stroke, all terms", pure(SINUSOID), true),
        (
            "sinusoid + deviation, whitney-wood, trans only",
            smooth,
            true,
        ),
        ("berman-wang K 0.5, wang2004, all terms", bw, true),
        ("sane-dickinson, all terms", pure(SANE_DICKINSON), false),
        ("sinusoid + deviation, dickinson1999, all terms", dev, false),
    ]
}

/// Time quadrature (`model::sample_time`, the midpoint rule over one period): stroke averages
/// at 16 … 256 samples against 2048, worst error over forces, torques and power relative to
/// their scales. Printed with the observed rate log2(e_N / e_2N).
///
/// The midpoint rule is spectral only for a smooth periodic integrand, and the model's is
/// smooth only where the flow never stops and the coefficients are smooth across the fold of α:
/// with deviation the section speed never vanishes, and whitney-wood2010 (C_L ∝ sin 2α) is
/// smooth through α = 0° and 90°: that case converges spectrally (to round-off by N = 128–256).
/// In pure stroke the speed vanishes at each reversal, where the force has a kink of the kind
/// |φ̇|·φ̇·g(|ψ|): algebraic, observed N⁻⁴. Asserted for these three cases: monotone decrease
/// (errors below 1e-13 count as converged) to below 1e-6 at N = 256.
///
/// Printed only: sane-dickinson (C² rotation; irregular, on average ≈ N⁻², 1.3e-5 at 256) and
/// dickinson1999 with deviation, which converges only about as O(1/N) and not monotonically
/// (5e-3 from N = 32 to 128, then 6e-5 at 256): the Dickinson fit's C_L(0°) = 0.027 and C_L(90°) = 0.101 are not 0, so the folded
/// lift jumps when α crosses 0° or 90° at nonzero speed, as does the rotational force (it
/// changes side with sign(B) while α̇ ≠ 0) — a discontinuous integrand in time.
#[test]
fn stroke_averages_converge_in_time_samples() {
    let el = robofly().elements(16, None);
    let ns = [16, 32, 64, 128, 256];
    println!("time samples: worst |Δ| / scale against N = 2048 (observed rate log2 e_N/e_2N)");
    println!(
        "  {:48} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "case", 16, 32, 64, 128, 256
    );
    for (name, p, asserted) in convergence_cases() {
        let reference = run(&p, &el, 2048);
        let e: Vec<f64> = ns
            .iter()
            .map(|&n| error(&run(&p, &el, n), &reference))
            .collect();
        let rates: Vec<String> = e
            .windows(2)
            .map(|w| format!("{:.1}", (w[0] / w[1].max(1e-300)).log2()))
            .collect();
        println!(
            "  {name:48} {}   rates {}",
            e.iter()
                .map(|v| format!("{v:9.1e}"))
                .collect::<Vec<_>>()
                .join(" "),
            rates.join(" ")
        );
        if asserted {
            assert!(
                e.windows(2).all(|w| w[1] < w[0] || w[1] < 1e-13),
                "{name}: {e:?}"
            );
            assert!(e[4] < 1e-6, "{name}: {e:?}");
        }
    }
}

/// Blade-element quadrature (`Wing::elements`): stroke averages at 4, 8, 16, 32 elements against
/// 256 (256 time samples), worst error relative to the scales. The robofly Beta planform
/// (r̂1 = 0.49, r̂2 = 0.55, exponents p = 1.47, q = 1.53) uses Gauss–Legendre after an endpoint-
/// clustering map; src/core/wing/elements.rs states the error falls as n^−6p ≈ n^−8.8 for the
/// ∫ĉ r̂^k moments and as n^−6(2p−1) ≈ n^−11.7 for ∫ĉ² (rotational force, added mass); observed ≈ n^−9 … n^−11 until
/// round-off. Asserted for every case: monotone decrease (below 1e-13 counts as converged) to
/// below 1e-6 at n = 32. The MFI wing (piecewise linear, segments of 5 and 3 mm): the integrands
/// of pure stroke are polynomials in r on each segment, of degree 3 for the forces (c r², c² r)
/// and 4 for the torque moments and the power (c r³, c² r²: force × arm or speed ∝ r), so three
/// Gauss nodes per segment (n ≥ 8) are exact; n = 4 (two per segment) is exact for the forces
/// only (its 4e-4 is the power). Asserted ≤ 1e-13 for n ≥ 8.
#[test]
fn stroke_averages_converge_in_blade_elements() {
    let w = robofly();
    let (r1, r2): (f64, f64) = (0.49, 0.55);
    let p_exp = r1 * (r1 * (1.0 - r1) / (r2 * r2 - r1 * r1) - 1.0);
    println!(
        "blade elements: worst |Δ| / scale against n = 256 (Beta p = {p_exp:.3}: n^−{:.1}, n^−{:.1})",
        6.0 * p_exp,
        6.0 * (2.0 * p_exp - 1.0)
    );
    let ns = [4, 8, 16, 32];
    println!("  {:48} {:>9} {:>9} {:>9} {:>9}", "case", 4, 8, 16, 32);
    let reference_el = w.elements(256, None);
    for (name, p, _) in convergence_cases() {
        let reference = run(&p, &reference_el, 256);
        let e: Vec<f64> = ns
            .iter()
            .map(|&n| error(&run(&p, &w.elements(n, None), 256), &reference))
            .collect();
        let rates: Vec<String> = e
            .windows(2)
            .map(|v| format!("{:.1}", (v[0] / v[1].max(1e-300)).log2()))
            .collect();
        println!(
            "  {name:48} {}   rates {}",
            e.iter()
                .map(|v| format!("{v:9.1e}"))
                .collect::<Vec<_>>()
                .join(" "),
            rates.join(" ")
        );
        assert!(
            e.windows(2).all(|v| v[1] < v[0] || v[1] < 1e-13),
            "{name}: {e:?}"
        );
        assert!(e[3] < 1e-6, "{name}: {e:?}");
    }
    let mfi = Wing::preset("mfi").unwrap();
    let mut p = params_for(&mfi);
    p[Slot::Frequency] = 139.0;
    let reference = run(&p, &mfi.elements(256, None), 256);
    let e: Vec<f64> = ns
        .iter()
        .map(|&n| error(&run(&p, &mfi.elements(n, None), 256), &reference))
        .collect();
    println!(
        "  {:48} {}",
        "mfi wing, sinusoid pure stroke, all terms",
        e.iter()
            .map(|v| format!("{v:9.1e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    assert!(e[1..].iter().all(|v| *v <= 1e-13), "{e:?}");
}

/// Every force is ∝ ρ (SD02 eq. 3, 4, 12 and the element forms): F(2ρ) = 2F(ρ) — exact in
/// binary floating point (a factor 2 commutes with every rounding), asserted to 1e-15 of the
/// scale — and F(0.37ρ) = 0.37 F(ρ) to 1e-13 of the scale. Every family and model option,
/// with body motion.
#[test]
fn forces_linear_in_density() {
    let el = robofly().elements(16, None);
    let mut worst = [0.0f64; 2];
    for fam in ALL {
        for o in options() {
            let mut p = with_options(base(fam), o);
            p[Slot::BodyYawRate] = 300.0;
            p[Slot::BodyVelocityX] = 0.03;
            let (s1, sc) = run(&p, &el, 32);
            for (m, tol, slot) in [(2.0, 1e-15, 0), (0.37, 1e-13, 1)] {
                let mut q = p;
                q[Slot::Density] *= m;
                let (s2, _) = run(&q, &el, 32);
                for ((a, scale), (b, _)) in scaled(&s1, &sc).iter().zip(scaled(&s2, &sc)) {
                    let e = (b - m * a).abs() / (m * scale);
                    worst[slot] = worst[slot].max(e);
                    assert!(e <= tol, "{} {o:?} ×{m}: {b} vs {}", FAMILIES[fam], m * a);
                }
                assert_eq!(s2.reynolds, s1.reynolds);
                assert_eq!(s2.omega_hat_peak, s1.omega_hat_peak);
            }
        }
    }
    println!(
        "density: max error ×2 {:.1e}, ×0.37 {:.1e} (of the scale)",
        worst[0], worst[1]
    );
}

/// Frequency scaling at fixed angles (the periodic families are functions of τ = n t): every
/// velocity is ∝ n and every acceleration ∝ n², so the translational (∝ U²), rotational
/// (∝ α̇ U, with ω̂ = α̇ c̄ / U unchanged, so even the sd2002-measured C_rot is the same) and
/// added-mass (∝ accelerations) forces are all ∝ n²: forces and torques × 9 and power × 27 for
/// n → 3n, ω̂ unchanged, Re × 3. Exact up to round-off (1e-12 of the scale). No body motion
/// (body rates do not scale with n); constant-rotation is excluded (its angles are functions of
/// t, its "frequency" is only the trial length).
#[test]
fn forces_scale_as_frequency_squared() {
    let el = robofly().elements(16, None);
    let mut worst = 0.0f64;
    for fam in PERIODIC {
        for rot in 0..3 {
            for tr in 0..3 {
                let p = with_options(base(fam), [tr as f64, rot as f64, 1.0, 0.0, 0.0]);
                let mut q = p;
                q[Slot::Frequency] *= 3.0;
                let (s1, sc) = run(&p, &el, 64);
                let (s3, _) = run(&q, &el, 64);
                for (k, ((a, scale), (b, _))) in
                    scaled(&s1, &sc).iter().zip(scaled(&s3, &sc)).enumerate()
                {
                    let m = if k == 8 { 27.0 } else { 9.0 };
                    let e = (b - m * a).abs() / (m * scale);
                    worst = worst.max(e);
                    assert!(
                        e <= 1e-12,
                        "{} rot {rot} tr {tr}, quantity {k}: {b} vs {}",
                        FAMILIES[fam],
                        m * a
                    );
                }
                assert!((s3.omega_hat_peak - s1.omega_hat_peak).abs() <= 1e-12 * s1.omega_hat_peak);
                assert!((s3.reynolds - 3.0 * s1.reynolds).abs() <= 1e-12 * s3.reynolds);
            }
        }
    }
    println!("frequency ×3: forces, torques ×9, power ×27 to {worst:.1e} of the scale");
}

/// Reversing the body's yaw (or roll) rate is the left–right mirror image of the flight: the
/// mirror maps Ω = (0, 0, ω_z) to (0, 0, −ω_z) (a pseudovector) and swaps the wings, so the mean
/// yaw torque (and the roll torque and lateral force) change sign while lift, thrust, pitch
/// torque and power do not (CH10: the FCT opposes the rotation in both directions). Every
/// family and model option, with hinges off the centre of mass and a mirror-symmetric body
/// velocity (x_s, z_s); 1e-12 of the scale.
#[test]
fn body_rate_sign_mirrors_the_torque() {
    let el = robofly().elements(16, None);
    let mut worst = 0.0f64;
    for fam in ALL {
        for o in options() {
            for slot in [Slot::BodyYawRate, Slot::BodyRollRate] {
                let mut p = with_options(base(fam), o);
                p[Slot::BodyVelocityX] = 0.04;
                p[Slot::BodyVelocityZ] = 0.01;
                p[slot] = 400.0;
                let mut q = p;
                q[slot] = -400.0;
                let (a, sc) = run(&p, &el, 32);
                let (b, _) = run(&q, &el, 32);
                let odd = [2, 5, 7]; // lateral force, roll and yaw torque
                for (k, ((x, scale), (y, _))) in
                    scaled(&a, &sc).iter().zip(scaled(&b, &sc)).enumerate()
                {
                    let e = if odd.contains(&k) {
                        (x + y).abs()
                    } else {
                        (x - y).abs()
                    } / scale;
                    worst = worst.max(e);
                    assert!(
                        e <= 1e-12,
                        "{} {o:?} {slot:?}, quantity {k}: {x} vs {y}",
                        FAMILIES[fam]
                    );
                }
            }
        }
    }
    println!("body rate sign: mirrored to {worst:.1e} of the scale");
}

/// `model.rotation_rate` defaults to `spanwise` (docs/MODEL.md §7), in the slot table and in a
/// spec that does not name it.
#[test]
fn rotation_rate_defaults_to_spanwise() {
    let spanwise = RotationRate::Spanwise.value::<f64>();
    assert_eq!(Params::<f64>::defaults()[Slot::RotationRate], spanwise);
    let spec = flapsweep::spec::Spec::parse(
        "[kinematics]\nfamily = \"sinusoid\"\n",
        "default.toml",
        std::path::Path::new("."),
    )
    .unwrap();
    assert_eq!(spec.base[Slot::RotationRate], spanwise);
}

/// The two rotation rates of docs/MODEL.md §7 coincide without deviation (θ ≡ 0) and without
/// body rotation, for any body velocity in the stroke plane (hover included): the span then
/// lies in the stroke plane, the section plane normal to it holds ẑ and the in-plane direction
/// ê_⊥ = ẑ × ê_s, and every element's velocity projects onto ê_⊥ alone (the stroke velocity
/// r φ̇ ê_⊥ plus the in-plane part of v_b). The inflow direction in the section is fixed, the
/// chord turns only about the span, and α̇ = (Ȧ B − A Ḃ)/U² equals the spanwise angular
/// velocity ω_w·ê_s = −ψ̇ exactly. The two paths compute α̇ U by different operations (a
/// difference of products over U against a product), so they agree to f64 round-off, not bit
/// for bit: a few roundings of each contribution, far below 1e-12 of the scale (the `Scales`
/// sums bound it). Every family (the `fourier` series without its θ part), every model option,
/// both span integrations, hinges off the centre of mass.
#[test]
fn rotation_rates_coincide_without_deviation_or_body_motion() {
    let el = robofly().elements(16, None);
    let mut f = series();
    f.theta = Default::default();
    let mut worst = 0.0f64;
    for fam in ALL {
        for o in options().into_iter().filter(|o| o[4] == 0.0) {
            let mut p = with_options(base(fam), o);
            for s in [
                Slot::DeviationAmplitude,
                Slot::DeviationOffset,
                Slot::DeviationSlope,
            ] {
                p[s] = 0.0;
            }
            let mut moving = p;
            moving[Slot::BodyVelocityX] = 0.05;
            moving[Slot::BodyVelocityY] = -0.02;
            for (p, how) in [
                (p, model::Integration::Auto),
                (p, model::Integration::Elements),
                (moving, model::Integration::Auto),
            ] {
                let mut q = p;
                q[Slot::RotationRate] = RotationRate::Spanwise.value();
                let (a, sc) = model::evaluate_with(&p, &f, &el, 64, how);
                let (b, _) = model::evaluate_with(&q, &f, &el, 64, how);
                for (k, ((x, scale), (y, _))) in
                    scaled(&a, &sc).iter().zip(scaled(&b, &sc)).enumerate()
                {
                    let e = (x - y).abs() / scale;
                    worst = worst.max(e);
                    assert!(
                        e <= 1e-12,
                        "{} {o:?} {how:?}, quantity {k}: alpha-dot {x} vs spanwise {y}",
                        FAMILIES[fam]
                    );
                }
                assert_eq!(a.omega_hat_peak, b.omega_hat_peak);
            }
        }
    }
    println!("rotation rates without deviation: equal to {worst:.1e} of the scale");
}

/// With deviation, or in forward flight with the stroke plane tilted against the flight path,
/// the two rates differ (docs/MODEL.md §7): the spanwise rate holds φ̇ sin θ, and α̇ holds the
/// turning of the inflow in the section (a body velocity across the stroke plane turns it
/// fastest around the reversals). The mean lift of the sinusoid with deviation, and of the
/// sinusoid without deviation at an advance ratio of 0.3 with a stroke plane tilted 28° (the
/// bumblebee case of docs/MODEL.md §7), moves between the two by more than 1e-3 of the force scale (5e-2 and
/// 6e-3 here; 16 % and 1.6 % of the lift), where round-off would be 1e-16.
#[test]
fn rotation_rates_differ_with_deviation_or_forward_flight() {
    let el = robofly().elements(16, None);
    let mut deviating = base(SINUSOID);
    deviating[Slot::HingeX] = 0.0;
    let mut forward = deviating;
    for s in [
        Slot::DeviationAmplitude,
        Slot::DeviationOffset,
        Slot::DeviationSlope,
    ] {
        forward[s] = 0.0;
    }
    // Advance ratio J = v / (2 Φ R n) = 0.3, the stroke plane tilted 28° from the flight path.
    let v = 0.3
        * 2.0
        * forward[Slot::StrokeAmplitude].to_radians()
        * forward[Slot::WingLength]
        * forward[Slot::Frequency];
    let tilt = 28f64.to_radians();
    forward[Slot::BodyVelocityX] = v * tilt.cos();
    forward[Slot::BodyVelocityZ] = -v * tilt.sin();
    for (name, p) in [("deviation", deviating), ("forward flight", forward)] {
        let mut p = p;
        p[Slot::RotationRate] = RotationRate::AlphaDot.value();
        let mut q = p;
        q[Slot::RotationRate] = RotationRate::Spanwise.value();
        let (a, sc) = run(&p, &el, 128);
        let (b, _) = run(&q, &el, 128);
        let d = (a.lift_mean - b.lift_mean).abs() / sc.force;
        println!(
            "{name}: lift alpha-dot {:.6e} N, spanwise {:.6e} N ({d:.2e} of the scale)",
            a.lift_mean, b.lift_mean
        );
        assert!(d > 1e-3, "{name}: {} vs {}", a.lift_mean, b.lift_mean);
    }
}
