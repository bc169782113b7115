//! MFI force-map paper (MFI, *Wing force map characterization and simulation for the
//! Micromechanical Flying Insect*): the wing of MFI eq. 9 through the public
//! `Wing::preset("mfi")`, the integrated blade-element forces of MFI eq. 5–7 for a wing whose
//! elements see U = φ̇_f r, and the ideal two-actuator drive of MFI §III-C.
//!
//! Air: ρ = 1.225 kg/m³ (MFI: "ρ is the density of air"; the value is not printed); resonant
//! frequency 139 Hz (MFI §II-B); stroke amplitude 115.8° (MFI §III-C at 84 V).

mod paper_common;
use paper_common as common;

use common::{params_for, rel, sign0};
use flapsweep::core::kinematics::{self, Fourier};
use flapsweep::core::model::{self, Consts};
use flapsweep::core::params::{Choice, Family, Params, Slot};
use flapsweep::core::wing::{AxisLine, Element, Wing};

const MM: f64 = 1e-3;
const RHO_AIR: f64 = 1.225;
const N_HZ: f64 = 139.0;
const SAMPLES: usize = 64;

fn mfi() -> Wing {
    Wing::preset("mfi").unwrap()
}

/// MFI eq. 9 (with the sign fix of docs/MODEL.md §14), integrated here by Simpson's rule on each
/// of its two linear segments (exact for the cubic integrands used below): ∫ f(r, c(r)) dr in m.
fn mfi_integral(f: impl Fn(f64, f64) -> f64) -> f64 {
    let chord = |r: f64| {
        if r < 8.0 * MM {
            0.4 * r + 0.8 * MM
        } else {
            -4.0 / 3.0 * r + 44.0 / 3.0 * MM
        }
    };
    let simpson = |a: f64, b: f64, c_a: f64, c_b: f64| {
        let m = 0.5 * (a + b);
        let c_m = 0.5 * (c_a + c_b);
        (b - a) / 6.0 * (f(a, c_a) + 4.0 * f(m, c_m) + f(b, c_b))
    };
    simpson(3.0 * MM, 8.0 * MM, chord(3.0 * MM), 4.0 * MM)
        + simpson(8.0 * MM, 11.0 * MM, 4.0 * MM, chord(11.0 * MM))
}

/// Pure stroke for MFI eq. 5–7: sinusoid, no deviation, no body motion, hinge at the origin,
/// so that every element moves at U = φ̇_f r. Rotation ψ = 30° sin 2πnt (α = 90° − |ψ|).
fn pure_stroke() -> Params<f64> {
    let mut p = params_for(&mfi());
    p[Slot::Family] = Family::Sinusoid.value();
    p[Slot::Frequency] = N_HZ;
    p[Slot::Density] = RHO_AIR;
    p[Slot::StrokeAmplitude] = 115.8;
    p[Slot::RotationAmplitude] = 30.0;
    p[Slot::DeviationAmplitude] = 0.0;
    p[Slot::DeviationOffset] = 0.0;
    p[Slot::DeviationSlope] = 0.0;
    p[Slot::Rotational] = 0.0; // theory, MFI eq. 4
    p[Slot::AddedMass] = 0.0; // MFI eq. 1–3 have none
    p[Slot::Wings] = 1.0;
    kinematics::validate(&p).unwrap();
    p
}

/// The translational coefficients as docs/MODEL.md §6 states them (α in degrees inside the
/// Dickinson fit): (C_L, C_D) at α in radians, for sets 0 dickinson1999, 1 whitney-wood2010,
/// 2 wang2004.
fn coefficients(set: usize, alpha: f64) -> (f64, f64) {
    let d = alpha.to_degrees();
    match set {
        0 => (
            0.225 + 1.58 * (2.13 * d - 7.2).to_radians().sin(),
            1.92 - 1.55 * (2.04 * d - 9.82).to_radians().cos(),
        ),
        1 => (
            1.8 * (2.0 * alpha).sin(),
            0.4 * alpha.cos().powi(2) + 3.4 * alpha.sin().powi(2),
        ),
        _ => (1.2 * (2.0 * alpha).sin(), 1.4 - (2.0 * alpha).cos()),
    }
}

/// MFI eq. 9 and the text after Fig. 6, through the public API: area S = 21 mm², centre of area
/// (6.70, −1.49) mm, I = ∫c r² dr = 1020 mm⁴ (each within 0.5 %, the rounding of the printed
/// numbers is < 0.4 %), R = 11 mm with the root at 3 mm; and the blade elements integrate S and I
/// exactly (to 1e-12: Gauss–Legendre on each linear segment is exact for c r²).
#[test]
fn mfi_eq9_wing_morphology() {
    let w = mfi();
    let m = w.morphology();
    let s = m.area_m2 / MM.powi(2);
    let [xc, yc] = m.centre_of_area_m.map(|v| v / MM);
    let i = m.second_moment_m4 / MM.powi(4);
    println!("MFI wing (eq. 9)      paper    ours       diff %");
    for (name, paper, ours) in [
        ("area S (mm²)", 21.0, s),
        ("centre x_ca (mm)", 6.70, xc),
        ("centre y_ca (mm)", -1.49, yc),
        ("I (mm⁴)", 1020.0, i),
    ] {
        println!(
            "  {name:18} {paper:8.2} {ours:10.4} {:8.3}",
            common::pct(ours, paper)
        );
        assert!(rel(ours, paper) < 0.005, "{name}: {ours} vs {paper}");
    }
    assert!(rel(m.length_m, 11.0 * MM) < 1e-15 && rel(m.root_offset_m, 3.0 * MM) < 1e-15);
    // Independent integrals of eq. 9 (Simpson per segment, exact): S and I.
    assert!(rel(m.area_m2, mfi_integral(|_, c| c)) < 1e-12);
    assert!(rel(m.second_moment_m4, mfi_integral(|r, c| c * r * r)) < 1e-12);
    for n in [4, 8, 16] {
        let el = w.elements(n, None);
        let (r, cbar) = (w.length_m, w.mean_chord_m);
        let area: f64 = el.iter().map(|e| e.w_hat * e.c_hat).sum::<f64>() * r * cbar;
        let second: f64 = el
            .iter()
            .map(|e| e.w_hat * e.c_hat * e.r_hat * e.r_hat)
            .sum::<f64>()
            * r.powi(3)
            * cbar;
        assert!(rel(area, m.area_m2) < 1e-12 && rel(second, m.second_moment_m4) < 1e-12);
    }
}

/// MFI eq. 5 and eq. 6: for U = φ̇_f r the translational normal and tangential forces summed over
/// the elements are ρ C_N φ̇_f² I / 2 and ρ C_T φ̇_f² I / 2, with C_N = C_L cos α + C_D sin α and
/// |C_T| = |C_D cos α − C_L sin α| (MFI eq. 1–2 resolved on the wing), α = 90° − |ψ| the angle of
/// attack of pure stroke, I from eq. 9. For all three coefficient sets, at 64 instants, with 8
/// and 16 elements. The normal force opposes the wing's normal velocity (drag), and the force
/// vector of `instant` is ĉ·F_T + n̂·F_N. Tolerance 1e-12 relative: the element sum of c r² is
/// exact (see `mfi_eq9_wing_morphology`), so only round-off remains.
#[test]
fn mfi_eq5_eq6_translational_forces() {
    let w = mfi();
    let big_i = w.morphology().second_moment_m4;
    let mut worst = [0.0f64; 2];
    for set in 0..3 {
        for n in [8, 16] {
            let el = w.elements(n, None);
            let mut p = pure_stroke();
            p[Slot::Translational] = set as f64;
            let k = Consts::new(&p);
            for i in 0..SAMPLES {
                let t = model::sample_time(kinematics::period(&p), i, SAMPLES);
                let (a, wi) = model::instant(&p, &k, &Fourier::zero(), &el, t);
                let alpha = std::f64::consts::FRAC_PI_2 - a.psi.abs();
                let (cl, cd) = coefficients(set, alpha);
                let c_n = cl * alpha.cos() + cd * alpha.sin();
                let c_t = cd * alpha.cos() - cl * alpha.sin();
                let q = 0.5 * RHO_AIR * a.dphi * a.dphi * big_i;
                let s = &wi[0].sums;
                let e_n = rel(s.trans_n.abs(), c_n * q);
                let e_t = (s.trans_c.abs() - c_t.abs() * q).abs() / (c_n * q);
                worst = [worst[0].max(e_n), worst[1].max(e_t)];
                assert!(
                    e_n < 1e-12,
                    "set {set}, n {n}, t {t}: F_N {} vs {}",
                    s.trans_n,
                    c_n * q
                );
                assert!(
                    e_t < 1e-12,
                    "set {set}, n {n}, t {t}: F_T {} vs {}",
                    s.trans_c,
                    c_t * q
                );
                let pose = model::pose(&a);
                let u_n = pose.omega.cross(pose.span).dot(pose.normal);
                assert!(s.trans_n * u_n < 0.0, "normal force must oppose the motion");
                let v = pose.chord * s.trans_c + pose.normal * s.trans_n;
                assert!((wi[0].trans - v).length() <= 1e-12 * v.length());
            }
        }
    }
    println!(
        "MFI eq. 5/6: max relative error of F_tr,N {:.1e}, of F_tr,T {:.1e} (of F_N)",
        worst[0], worst[1]
    );
}

/// MFI eq. 7 and eq. 8: with C_rot = π(¾ − x̂0(r)) (MFI eq. 4, rotational = theory) and a
/// rotation axis that is a line in the wing plane (`AxisLine`, per-element x̂0(r)), the
/// rotational normal force summed over the elements is ρ π φ̇_r φ̇_f Ĩ, with the pseudo area
/// moment Ĩ = ∫(¾ − x̂0(r)) c² r dr (eq. 8, computed here independently by Simpson's rule on
/// eq. 9, and by `Wing::pseudo_area_moment_m4`). Signed as SD02 and the model sign it: on the
/// side of the translational normal force while α grows (Ĩ > 0). For the axis through the pivot
/// and the centre of area (MFI §III-B: Ĩ = 94.9 mm⁴) and a 26° axis through the distal corner
/// (8, −4) mm (MFI's axis B, Ĩ = −140 mm⁴; its geometry is incomplete in the text — the values
/// are printed, not asserted, see src/core/wing/axis.rs `mfi_eq8_pseudo_area_moment`). Tolerance 1e-12
/// relative: the integrand (¾ − x̂0) c² r = ¾ c² r + y_axis(r) c r is cubic on each segment, so
/// the Gauss elements are exact.
#[test]
fn mfi_eq7_rotational_force_pseudo_moment() {
    let w = mfi();
    let [xc, yc] = w.morphology().centre_of_area_m;
    let axes = [
        (
            "pivot – centre of area",
            AxisLine::through([0.0, 0.0], [xc, yc]),
            94.9,
        ),
        (
            "26° through (8, −4) mm",
            AxisLine::new(26.0, [8.0 * MM, -4.0 * MM]),
            -140.0,
        ),
    ];
    println!("MFI eq. 8 pseudo area moment Ĩ (mm⁴)   MFI     engine    Simpson(eq. 9)");
    for (name, axis, paper) in axes {
        let i_tilde = w.pseudo_area_moment_m4(&axis);
        let simpson = mfi_integral(|r, c| 0.75 * c * c * r + axis.y_m(r) * c * r);
        println!(
            "  {name:34} {paper:7.1} {:9.3} {:9.3}",
            i_tilde / MM.powi(4),
            simpson / MM.powi(4)
        );
        assert!(rel(i_tilde, simpson) < 1e-12);
        for n in [8, 16] {
            let el: Vec<Element> = w.elements(n, Some(&axis));
            let p = pure_stroke();
            let k = Consts::new(&p);
            for i in 0..SAMPLES {
                let t = model::sample_time(kinematics::period(&p), i, SAMPLES);
                let (a, wi) = model::instant(&p, &k, &Fourier::zero(), &el, t);
                let s = &wi[0].sums;
                let eq7 = RHO_AIR * std::f64::consts::PI * a.dpsi * a.dphi * simpson;
                assert!(
                    rel(s.rot_n.abs(), eq7.abs()) < 1e-12,
                    "{} vs {eq7}",
                    s.rot_n
                );
                // d|α|/dt = −sign(ψ) ψ̇ in pure stroke (α = 90° − |ψ|).
                let grows = -sign0(a.psi) * a.dpsi;
                let signed = s.rot_n * sign0(s.trans_n);
                let want = RHO_AIR * std::f64::consts::PI * simpson * a.dphi.abs() * grows;
                assert!(rel(signed, want) < 1e-12, "sign: {signed} vs {want}");
            }
        }
    }
}

/// MFI §III-C: "With a phase difference of 0°, the wing motion is purely flapping so, as
/// expected, … the net thrust force is also zero (the thrust during the upstroke will
/// completely cancel out the thrust during the downstroke)". The two-actuator family at 0°
/// phase (84 V, 1.4°/V, 139 Hz) gives zero mean thrust for every coefficient set, rotational
/// model, with and without added mass, one wing and two. Tolerance 1e-12 of the force scale
/// (the mean of |contributions|): the cancellation is exact by the half-period symmetry
/// φ(t + T/2) = −φ(t), up to round-off.
#[test]
fn mfi_two_actuator_zero_phase_zero_mean_thrust() {
    let w = mfi();
    let el = w.elements(16, None);
    let mut worst = 0.0f64;
    for (set, rot, added, wings) in options() {
        let p = two_actuator_zero_phase(&w, set, rot, added, wings);
        let (s, sc) = model::evaluate(&p, &Fourier::zero(), &el, 256);
        worst = worst.max(s.thrust_mean.abs() / sc.force);
        assert!(
            s.thrust_mean.abs() <= 1e-12 * sc.force,
            "set {set} rot {rot} added mass {added} wings {wings}: thrust {}",
            s.thrust_mean
        );
    }
    println!("MFI §III-C, 0° phase: max |mean thrust| / force scale = {worst:.1e}");
}

/// MFI §III-C: "With a phase difference of 0°, the wing motion is purely flapping so, as
/// expected, the lift force is zero". Pure flapping keeps the wing vertical (ψ ≡ 0, α = 90°
/// exactly): the relative velocity is along the wing normal (B = u·ĉ = 0 exactly), so a vertical
/// force can only come from the lift term, whose direction is undetermined there. For
/// whitney-wood2010 and wang2004 C_L(90°) = 0; for dickinson1999 (SD02 eq. 5)
/// C_L(90°) = 0.225 + 1.58 sin(2.13·90 − 7.2) = 0.101 ≠ 0, and the lift vanishes only because
/// the model gives lift the sign 0 at B = 0 (`model::sgn`). Every coefficient set, rotational
/// model, with and without added mass, one wing and two; tolerance 1e-12 of the force scale.
#[test]
fn mfi_two_actuator_zero_phase_zero_mean_lift() {
    let w = mfi();
    let el = w.elements(16, None);
    let mut worst = 0.0f64;
    for (set, rot, added, wings) in options() {
        let p = two_actuator_zero_phase(&w, set, rot, added, wings);
        let (s, sc) = model::evaluate(&p, &Fourier::zero(), &el, 256);
        worst = worst.max(s.lift_mean.abs() / sc.force);
        assert!(
            s.lift_mean.abs() <= 1e-12 * sc.force,
            "set {set} rot {rot} added mass {added} wings {wings}: lift {} N = {:.2e} of the force scale",
            s.lift_mean,
            s.lift_mean / sc.force
        );
    }
    println!("MFI §III-C, 0° phase: max |mean lift| / force scale = {worst:.1e}");
}

/// (coefficient set, rotational model, added mass, wings) for the two-actuator tests.
fn options() -> impl Iterator<Item = (usize, usize, bool, usize)> {
    (0..3).flat_map(|set| {
        (0..3).flat_map(move |rot| {
            [false, true]
                .into_iter()
                .flat_map(move |am| [1, 2].into_iter().map(move |wings| (set, rot, am, wings)))
        })
    })
}

fn two_actuator_zero_phase(
    w: &Wing,
    set: usize,
    rot: usize,
    added: bool,
    wings: usize,
) -> Params<f64> {
    let mut p = params_for(w);
    p[Slot::Family] = Family::TwoActuator.value();
    p[Slot::Frequency] = N_HZ;
    p[Slot::Density] = RHO_AIR;
    p[Slot::VoltagePP] = 84.0;
    p[Slot::ActuatorPhase] = 0.0;
    p[Slot::StrokeGain] = 1.4;
    p[Slot::StrokeOffset] = 0.0;
    p[Slot::DeviationAmplitude] = 0.0;
    p[Slot::DeviationOffset] = 0.0;
    p[Slot::DeviationSlope] = 0.0;
    p[Slot::Translational] = set as f64;
    p[Slot::Rotational] = rot as f64;
    p[Slot::AddedMass] = if added { 1.0 } else { 0.0 };
    p[Slot::Wings] = wings as f64;
    kinematics::validate(&p).unwrap();
    p
}
