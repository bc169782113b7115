//! Cheng et al. 2010 (CH10, J. Exp. Biol. 213, 602–612): flapping counter-torque (FCT) and the
//! damping coefficients of Table 2, with CH10's simulation set-up:
//!
//! * Drosophila wing (`Wing::preset("drosophila")`: R = 2.5 mm, c̄ = R/3.75, Beta planform
//!   r̂1 = 0.49, r̂2 = 0.55; CH10's own morphology is in Cheng et al. 2009, not among our sources);
//! * air, ρ = 1.225 kg/m³ (CH10 uses "air density" without printing it);
//! * translational force only, Dickinson et al. 1999 coefficients (CH10: "we considered the
//!   translational component … and ignored the effect of rotational lift … and wake capture"):
//!   rotational = constant with C_rot = 0, added mass off;
//! * torques from all force at a centre of pressure at 70 % of the span (CH10 Methods);
//! * both hinges at the centre of mass (the model's default; CH10's hinge positions come from the
//!   body model of Cheng et al. 2009);
//! * kinematics CH10 Table 1 A–G and H (`kinematics::ch10_preset`), n = 212 Hz; body rotation
//!   2000 deg/s about roll x_s, 1000 deg/s about pitch y_s, 2000 deg/s about yaw z_s (CH10
//!   Results), one at a time; C_i−j = −τ̄_i / ω_j (CH10 eq. 4).

#![allow(clippy::needless_range_loop)] // loops over the three axes index several tables

mod paper_common;
use paper_common as common;

use common::{linear_fit, params_for, pct};
use flapsweep::core::kinematics::{self, ch10_preset, Fourier};
use flapsweep::core::model::{self, Consts};
use flapsweep::core::params::{check, Params, Slot};
use flapsweep::core::wing::{Element, Wing};

const RHO_AIR: f64 = 1.225;
const SAMPLES: usize = 1024;
const ELEMENTS: usize = 64;
const SETS: [&str; 7] = ["A", "B", "C", "D", "E", "F", "G"];
/// Body rotation axes (roll x_s, pitch y_s, yaw z_s) and CH10's rates for Table 2 (deg/s).
const AXES: [Slot; 3] = [Slot::BodyRollRate, Slot::BodyPitchRate, Slot::BodyYawRate];
const AXIS_NAMES: [&str; 3] = ["xs", "ys", "zs"];
const RATES: [f64; 3] = [2000.0, 1000.0, 2000.0];

/// CH10 Table 2 (10⁻¹² N m s), the paper's numbers ([`common::CH10_TABLE2_CSV`] holds the
/// same), in its column order: roll rotation C_xs−xs, C_ys−xs, C_zs−xs; pitch rotation
/// C_xs−ys, C_ys−ys, C_zs−ys; yaw rotation C_xs−zs, C_ys−zs, C_zs−zs.
const TABLE2: [[f64; 9]; 7] = [
    [18.33, 0.0, 0.0, 0.0, 6.42, 0.0, 0.0, 0.0, 26.84],
    [15.41, 0.0, 0.0, 0.0, 7.74, 0.0, 0.0, 0.0, 28.93],
    [19.77, -0.06, 0.0, 0.0, 3.20, 0.0, 0.0, -0.06, 30.80],
    [19.88, -0.06, 0.0, 0.0, 4.42, 0.0, 0.0, -0.06, 28.13],
    [12.98, 0.0, 0.0, 0.0, 4.36, 0.0, 0.0, 0.0, 29.56],
    [14.21, 0.0, 0.0, 0.0, 8.08, 0.0, 0.0, 0.0, 38.02],
    [15.78, 0.0, 7.88, 0.0, 5.32, 0.0, 7.25, 0.0, 28.48],
];

fn drosophila() -> Wing {
    Wing::preset("drosophila").unwrap()
}

fn elements() -> Vec<Element> {
    drosophila().elements(ELEMENTS, None)
}

/// CH10's set-up for kinematics `set`, rotating about stroke-plane axis `axis` at `rate` deg/s.
fn ch10(set: &str, axis: usize, rate: f64) -> Params<f64> {
    let mut p = params_for(&drosophila());
    for (s, v) in ch10_preset(set).unwrap() {
        p[s] = v;
    }
    p[Slot::Density] = RHO_AIR;
    p[Slot::Translational] = 0.0;
    p[Slot::Rotational] = 1.0;
    p[Slot::RotationalCoefficient] = 0.0;
    p[Slot::AddedMass] = 0.0;
    p[Slot::Torque] = 1.0;
    p[Slot::Wings] = 2.0;
    p[AXES[axis]] = rate;
    kinematics::validate(&p).unwrap();
    p
}

/// Stroke-averaged torque (roll, pitch, yaw) about the centre of mass, N m.
fn mean_torque(p: &Params<f64>, el: &[Element], samples: usize) -> [f64; 3] {
    let (s, _) = model::evaluate(p, &Fourier::zero(), el, samples);
    [s.roll_torque_mean, s.pitch_torque_mean, s.yaw_torque_mean]
}

/// The three damping coefficients C_i−j (i = roll, pitch, yaw) during rotation about axis j at
/// `rate` deg/s, in 10⁻¹² N m s (CH10 eq. 4).
fn coefficients(set: &str, j: usize, rate: f64, el: &[Element]) -> [f64; 3] {
    let tau = mean_torque(&ch10(set, j, rate), el, SAMPLES);
    let omega = rate.to_radians();
    tau.map(|t| -t / omega * 1e12)
}

/// CH10 Table 2 as data (`results/cheng2010-damping/cheng2010_table2_damping.csv`, the table
/// `flapsweep reproduce` reads): its rows are the constants these tests use.
#[test]
fn ch10_table2_constants_match_the_paper_table() {
    let rows = common::csv_rows(common::CH10_TABLE2_CSV);
    assert_eq!(rows.len(), TABLE2.len());
    for ((row, want), set) in rows.iter().zip(TABLE2).zip(SETS) {
        assert_eq!(row[0], set);
        let got: Vec<f64> = row[1..].iter().map(|f| f.parse().unwrap()).collect();
        assert_eq!(got, want.to_vec());
    }
}

/// CH10 Table 1 as data (`results/cheng2010-damping/cheng2010_table1_kinematics.csv`): the
/// stroke amplitude Φ, deviation amplitude Θ, timing β and offset Θ0 of sets A–G are those of
/// `kinematics::ch10_preset`. Set G leaves the deviation cells empty: its deviation is linear in
/// the stroke position, 30° at the reversals (CH10 Fig. 2G), i.e. k_G·Φ/2 = 30° with Θ = 0.
#[test]
fn ch10_table1_matches_the_presets() {
    let text = common::CH10_TABLE1_CSV;
    let rows = common::csv_rows(text);
    let columns = [
        ("stroke_amplitude_deg", Slot::StrokeAmplitude),
        ("deviation_amplitude_deg", Slot::DeviationAmplitude),
        ("deviation_phase_deg", Slot::DeviationPhase),
        ("deviation_offset_deg", Slot::DeviationOffset),
    ]
    .map(|(name, slot)| (common::csv_column(text, name), slot));
    let set_column = common::csv_column(text, "set");
    assert_eq!(rows.len(), SETS.len());
    for (row, set) in rows.iter().zip(SETS) {
        assert_eq!(row[set_column], set);
        let preset: Vec<(Slot, f64)> = ch10_preset(set).unwrap();
        let value = |slot: Slot| {
            preset
                .iter()
                .find(|(s, _)| *s == slot)
                .unwrap_or_else(|| panic!("set {set}: the preset lacks {slot:?}"))
                .1
        };
        for &(i, slot) in &columns {
            if row[i].is_empty() {
                continue;
            }
            let want: f64 = row[i].parse().unwrap();
            assert_eq!(value(slot), want, "set {set}, {slot:?}");
        }
        if row[columns[1].0].is_empty() {
            assert_eq!(value(Slot::DeviationAmplitude), 0.0, "set {set}");
            let at_reversal = value(Slot::DeviationSlope) * value(Slot::StrokeAmplitude) / 2.0;
            assert!(
                (at_reversal - 30.0).abs() < 1e-12,
                "set {set}: {at_reversal}°"
            );
        } else {
            assert_eq!(value(Slot::DeviationSlope), 0.0, "set {set}");
        }
    }
}

/// CH10 Results, first paragraph, and Fig. 2H: the wings fixed at mid-stroke at α = 90°, the
/// body yawing at 2000 deg/s: counter-torque 3.62×10⁻¹¹ N m. Without flapping the wing speed
/// comes from the rotation alone, so the torque is ∝ ω² (CH10: "we expect the corresponding
/// counter-torque to be proportional to the turning velocity squared"): exact here,
/// τ(4000 deg/s) = 4 τ(2000 deg/s) to round-off (1e-12).
///
/// Tolerance 25 % (ours −21 %): CH10's 3.62e-11 depends on its body and hinge geometry (Cheng et
/// al. 2009, not in our sources) far more than the flapping FCT does. With the hinges at the
/// centre of mass an element at span r moves at ω r; with hinges a distance h lateral of the
/// centre of mass it moves at ω (h + r) and the torque grows as ∫c (h + r)² (h + r_cp) dr, while
/// the flapping FCT (∝ the product of flapping and body speeds) grows only as ∫c r (h + r)…
/// Our ratio H/A is 0.029 against CH10's 3.62/93.7 = 0.039; hinges about 0.3 mm (0.12 R)
/// lateral of the centre of mass bring the ratio to 0.038 (printed below, not asserted; both
/// torques then exceed CH10's by about a third, so CH10's wing must also differ from our preset).
/// The −21 % is the missing geometry rather than the aerodynamics, and 25 % is the bound we can
/// justify with the hinges at the centre of mass.
#[test]
fn ch10_set_h_fixed_wings_counter_torque() {
    let el = elements();
    let tau = -mean_torque(&ch10("H", 2, 2000.0), &el, SAMPLES)[2];
    let tau2 = -mean_torque(&ch10("H", 2, 4000.0), &el, SAMPLES)[2];
    let flapping = -mean_torque(&ch10("A", 2, 2000.0), &el, SAMPLES)[2];
    println!("CH10 set H (wings fixed, α = 90°), yaw 2000 deg/s");
    println!(
        "  counter-torque: CH10 3.62e-11 N m, ours {tau:.4e} N m ({:+.1} %)",
        pct(tau, 3.62e-11)
    );
    println!("  ω² scaling: τ(4000)/τ(2000) = {:.15}", tau2 / tau);
    println!(
        "  flapping (A) / fixed (H): CH10 {:.1}-fold, ours {:.1}-fold",
        9.37e-10 / 3.62e-11,
        flapping / tau
    );
    for h in [0.1e-3, 0.2e-3, 0.3e-3] {
        let mut ph = ch10("H", 2, 2000.0);
        let mut pa = ch10("A", 2, 2000.0);
        ph[Slot::HingeY] = -h;
        pa[Slot::HingeY] = -h;
        let (th, ta) = (
            -mean_torque(&ph, &el, SAMPLES)[2],
            -mean_torque(&pa, &el, SAMPLES)[2],
        );
        println!(
            "  illustration, hinges {:.1} mm lateral of the CoM: H {th:.3e} ({:+.1} %), A {ta:.3e} ({:+.1} %), H/A {:.4} (CH10 {:.4})",
            h * 1e3,
            pct(th, 3.62e-11),
            pct(ta, 9.37e-10),
            th / ta,
            3.62e-11 / 9.37e-10
        );
    }
    assert!(tau > 0.0, "a counter-torque opposes the rotation");
    assert!(pct(tau, 3.62e-11).abs() <= 25.0);
    assert!((tau2 / tau - 4.0).abs() < 1e-12);
}

/// CH10 Results: kinematics A (U-shaped, Fig. 2A) yawing at 2000 deg/s: stroke-averaged FCT
/// 9.37×10⁻¹⁰ N m, opposing the rotation, and C_zs−zs = 26.84×10⁻¹² N m s (Table 2, eq. 4).
/// Tolerance 10 % (ours ≈ +6 %): the morphology (R, c̄, r̂2 of Cheng et al. 2009) is not in our
/// sources; CH10 eq. 2 makes the FCT ∝ R⁴ c̄ r̂2² r̂_cp, so a few percent in R alone moves it by
/// 4× as much.
#[test]
fn ch10_set_a_yaw_counter_torque_and_damping() {
    let el = elements();
    let tau = mean_torque(&ch10("A", 2, 2000.0), &el, SAMPLES)[2];
    let c = -tau / 2000f64.to_radians() * 1e12;
    println!("CH10 set A, yaw 2000 deg/s        CH10        ours        diff %");
    println!(
        "  mean FCT (N m)             {:>10.3e} {:>11.4e} {:+9.1}",
        -9.37e-10,
        tau,
        pct(tau, -9.37e-10)
    );
    println!(
        "  C_zs-zs (1e-12 N m s)      {:>10.2} {c:>11.3} {:+9.1}",
        26.84,
        pct(c, 26.84)
    );
    assert!(
        tau < 0.0,
        "FCT acts against the rotation (CH10: counter-torque)"
    );
    assert!(pct(tau, -9.37e-10).abs() <= 10.0);
    assert!(pct(c, 26.84).abs() <= 10.0);
}

/// CH10 Table 2, all nine coefficients for A–G, printed beside the paper's; asserted: the yaw
/// damping C_zs−zs of every set within 10 % (ours within ≈ 7 %; see
/// `ch10_set_a_yaw_counter_torque_and_damping` for the tolerance). Roll and pitch damping are
/// printed only: with the hinges at the centre of mass every roll coefficient is below CH10's
/// (−25 … −74 %; a wing's roll moment arm about x_s grows with the lateral hinge offset of
/// Cheng et al. 2009's body, which we do not have), pitch is below for the U-shaped and flat
/// sets and above for the figure-of-8 sets C, D. The off-diagonal entries are asserted in
/// `ch10_table2_cross_coupling_symmetry`. Also printed: the discretisation (256 against 4096
/// time samples, far below the tolerance), and C, D with their figure of 8 traversed the other
/// way (β → −β).
#[test]
fn ch10_table2_damping_coefficients() {
    let el = elements();
    println!("CH10 Table 2, damping coefficients (1e-12 N m s); paper / ours / diff %");
    let mut header = String::from("  set");
    for j in 0..3 {
        for i in 0..3 {
            header += &format!(" {:>22}", format!("C_{}-{}", AXIS_NAMES[i], AXIS_NAMES[j]));
        }
    }
    println!("{header}");
    for (s, set) in SETS.iter().enumerate() {
        let mut line = format!("  {set}  ");
        for j in 0..3 {
            let c = coefficients(set, j, RATES[j], &el);
            for i in 0..3 {
                let paper = TABLE2[s][3 * j + i];
                let diff = if paper != 0.0 {
                    format!("{:+6.1}%", pct(c[i], paper))
                } else {
                    "     -".to_string()
                };
                line += &format!(" {paper:6.2}/{:7.3}/{diff}", c[i]);
            }
            if j == 2 {
                assert!(
                    pct(c[2], TABLE2[s][8]).abs() <= 10.0,
                    "{set}: C_zs-zs {} vs {}",
                    c[2],
                    TABLE2[s][8]
                );
            }
        }
        println!("{line}");
    }
    let coarse = -mean_torque(&ch10("A", 2, 2000.0), &el, 256)[2];
    let fine = -mean_torque(&ch10("A", 2, 2000.0), &el, 4096)[2];
    println!(
        "  time samples: A yaw torque at 256 vs 4096 samples differs by {:.1e} (relative)",
        (coarse - fine).abs() / fine
    );
    // C and D with the figure of 8 traversed the other way (β → −β, i.e. time reversed),
    // printed. CH10's Fig. 2 (the drawing that fixes the 8's orientation relative to the stroke)
    // is not in the seed text. The model's conventions (φ > 0 behind mid-stroke so the downstroke
    // sweeps forward, θ > 0 above the stroke plane so set A is U-shaped) put G's tilt the way
    // CH10's positive G cross-coupling implies; for C and D it is this reversed traversal that
    // reproduces CH10's ranking of figure-of-8 against U-shaped kinematics ("stronger roll and
    // yaw damping, but less pitch damping"), which the rows above do not.
    println!("  with the figure of 8 traversed the other way, β → −β:");
    for set in ["C", "D"] {
        let s = SETS.iter().position(|x| *x == set).unwrap();
        let mut line = format!("  {set}− ");
        for j in 0..3 {
            let mut p = ch10(set, j, RATES[j]);
            p[Slot::DeviationPhase] = -p[Slot::DeviationPhase];
            let tau = mean_torque(&p, &el, SAMPLES);
            let omega = RATES[j].to_radians();
            for i in 0..3 {
                let c = -tau[i] / omega * 1e12;
                let paper = TABLE2[s][3 * j + i];
                let diff = if paper != 0.0 {
                    format!("{:+6.1}%", pct(c, paper))
                } else {
                    "     -".to_string()
                };
                line += &format!(" {paper:6.2}/{c:7.3}/{diff}");
            }
        }
        println!("{line}");
    }
}

/// CH10 Table 2 and eq. 3, 5, 6 (cross-coupling). With kinematics symmetric between the wings
/// (our left wing is the mirror image of the right through the x_s–z_s plane, exactly) the
/// couplings that symmetry forbids vanish exactly; Table 2 gives them as 0 except −0.06 for
/// C_ys−xs and C_ys−zs in C and D, which a symmetric quasi-steady model cannot produce (0.3 %
/// of the diagonal; presumably numerical in CH10). What must vanish, and why:
///
/// * every set, pitch rotation: the body rate (0, ω_y, 0) is unchanged by the left–right mirror,
///   so the two wings are mirror images at every instant and the roll and yaw torques cancel at
///   every instant (CH10: "zero resultant roll and yaw torques are expected"): C_xs−ys = C_zs−ys
///   = 0;
/// * every set, roll or yaw rotation: the mirror maps ω → −ω and the pitch torque to itself, so
///   the pitch torque is even in ω and its part linear in ω vanishes:
///   τ̄_y(ω) − τ̄_y(−ω) = 0;
/// * sets A–F and H (sinusoids with φ0 = 0 and deviation of period T/2): the wing at t + T/2 is
///   the fore–aft (x_s) mirror image of the wing at t; that mirror keeps a roll rate and flips
///   pitch and yaw rates, so during roll C_ys−xs = C_zs−xs = 0 and during yaw (combined with the
///   left–right mirror) C_xs−zs = C_ys−zs = 0. Set G (deviation ∝ φ) lacks this symmetry: its
///   C_zs−xs and C_xs−zs are not 0 (Table 2: 7.88, 7.25).
///
/// Tolerance: |C| ≤ 1e-9 × the largest diagonal coefficient of the set (round-off of a stroke
/// average whose instantaneous torques are ~10× the mean); instantaneous pitch-rotation checks
/// to 1e-12 of the wings' torques.
#[test]
fn ch10_table2_cross_coupling_symmetry() {
    let el = elements();
    println!(
        "CH10 Table 2 cross-coupling (1e-12 N m s) that symmetry makes exactly 0: CH10 / ours"
    );
    for set in SETS.iter().copied().chain(["H"]) {
        let plus: Vec<[f64; 3]> = (0..3)
            .map(|j| coefficients(set, j, RATES[j], &el))
            .collect();
        let minus: Vec<[f64; 3]> = (0..3)
            .map(|j| coefficients(set, j, -RATES[j], &el))
            .collect();
        let scale = (0..3).map(|j| plus[j][j].abs()).fold(0.0, f64::max);
        let tol = 1e-9 * scale;
        let paper = |i: usize, j: usize| match SETS.iter().position(|s| *s == set) {
            Some(s) => format!("{:5.2}", TABLE2[s][3 * j + i]),
            None => "  -  ".to_string(),
        };
        let mut zero: Vec<(usize, usize, f64)> = vec![
            (0, 1, plus[1][0]),
            (2, 1, plus[1][2]),
            // odd parts of the pitch torque during roll and yaw (C(ω) and C(−ω) are −τ/ω)
            (1, 0, 0.5 * (plus[0][1] + minus[0][1])),
            (1, 2, 0.5 * (plus[2][1] + minus[2][1])),
        ];
        if set != "G" {
            zero.extend([
                (1, 0, plus[0][1]),
                (2, 0, plus[0][2]),
                (0, 2, plus[2][0]),
                (1, 2, plus[2][1]),
            ]);
        }
        let mut line = format!("  {set}: diag max {scale:6.3};");
        for &(i, j, c) in &zero {
            line += &format!(
                " C_{}-{} {}/{:.1e}",
                AXIS_NAMES[i],
                AXIS_NAMES[j],
                paper(i, j),
                c
            );
            assert!(
                c.abs() <= tol,
                "{set}: C_{}-{} = {c}",
                AXIS_NAMES[i],
                AXIS_NAMES[j]
            );
        }
        println!("{line}");
        if set == "G" {
            println!(
                "     G (no fore–aft symmetry): C_zs-xs CH10 7.88 / ours {:.3}, C_xs-zs CH10 7.25 / ours {:.3}, C_ys-xs {:.1e}, C_ys-zs {:.1e}",
                plus[0][2], plus[2][0], plus[0][1], plus[2][1]
            );
            // CH10 Table 2: the tilted stroke of G couples yaw into roll and roll into yaw with
            // positive coefficients (7.88, 7.25); ours must have the same signs (the stroke and
            // deviation conventions of model::pose decide them).
            assert!(
                plus[0][2] > 0.0 && plus[2][0] > 0.0,
                "G cross-coupling signs: {:?}",
                plus
            );
        }
        // Pitch rotation: roll and yaw torques cancel between the wings at every instant.
        let p = ch10(set, 1, RATES[1]);
        let k = Consts::new(&p);
        for i in 0..64 {
            let t = model::sample_time(kinematics::period(&p), i, 64);
            let (_, w) = model::instant(&p, &k, &Fourier::zero(), &el, t);
            let sum = w[0].torque + w[1].torque;
            let size = w[0].torque.length() + w[1].torque.length();
            assert!(sum.x.abs() <= 1e-12 * size && sum.z.abs() <= 1e-12 * size);
        }
    }
}

/// CH10 Fig. 7A: the stroke-averaged torque about each rotation axis is linear in the body
/// angular velocity, −3000 … 3000 deg/s (13 points), kinematics A: r² ≥ 0.999 of a least-squares
/// line (CH10: "the resultant FCTs linearly increase with the angular velocities"). The
/// slopes are −C (printed beside the coefficients at CH10's rates). Also the other six sets (CH10:
/// "the above linearity is also true for the other six sets of wing kinematics").
#[test]
fn ch10_fig7_torque_linear_in_angular_velocity() {
    let el = elements();
    let rates: Vec<f64> = (0..13).map(|k| -3000.0 + 500.0 * k as f64).collect();
    println!("CH10 Fig. 7A: mean torque vs body rate −3000…3000 deg/s (13 points)");
    println!("  set axis  −slope (1e-12 N m s)   C at Table-2 rate   r²");
    for set in SETS {
        for j in 0..3 {
            let omegas: Vec<f64> = rates.iter().map(|r| r.to_radians()).collect();
            let tau: Vec<f64> = rates
                .iter()
                .map(|&r| mean_torque(&ch10(set, j, r), &el, SAMPLES)[j])
                .collect();
            let (slope, _, r2) = linear_fit(&omegas, &tau);
            let c = coefficients(set, j, RATES[j], &el)[j];
            println!(
                "  {set}   {}    {:12.4}        {c:12.4}       {r2:.6}",
                AXIS_NAMES[j],
                -slope * 1e12
            );
            assert!(r2 >= 0.999, "{set} {}: r² = {r2}", AXIS_NAMES[j]);
        }
    }
}

/// CH10 Fig. 7B and eq. 2: at a body rate of 2000 deg/s about each axis the stroke-averaged
/// torque is linear in the flapping frequency n, from 10 to 318 Hz (12 points; n = 0 is not a
/// valid input: the period is 1/n, and `kinematics.frequency_hz` must be > 0): r² ≥ 0.999 of a
/// least-squares line through the data; CH10 eq. 2 puts the line through the origin, so its
/// intercept is printed relative to the torque at 212 Hz (the departure at small n is where the
/// body's speed ω r stops being small against the flapping speed 2Φnr).
#[test]
fn ch10_fig7_torque_linear_in_frequency() {
    assert!(
        check(Slot::Frequency, 0.0).is_err(),
        "n = 0 must be rejected"
    );
    let el = elements();
    let freqs: Vec<f64> = (0..12).map(|k| 10.0 + 28.0 * k as f64).collect();
    println!("CH10 Fig. 7B: mean torque vs flapping frequency 10…318 Hz at 2000 deg/s (set A)");
    println!("  axis   slope (N m / Hz)   intercept / τ(212 Hz)   r²");
    for j in 0..3 {
        let tau: Vec<f64> = freqs
            .iter()
            .map(|&n| {
                let mut p = ch10("A", j, 2000.0);
                p[Slot::Frequency] = n;
                mean_torque(&p, &el, SAMPLES)[j]
            })
            .collect();
        let (slope, intercept, r2) = linear_fit(&freqs, &tau);
        let at212 = mean_torque(&ch10("A", j, 2000.0), &el, SAMPLES)[j];
        println!(
            "  {}     {slope:12.4e}       {:+10.4}          {r2:.6}",
            AXIS_NAMES[j],
            intercept / at212
        );
        assert!(r2 >= 0.999, "{}: r² = {r2}", AXIS_NAMES[j]);
    }
}
