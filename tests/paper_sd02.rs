//! Sane & Dickinson 2002 (SD02, J. Exp. Biol. 205, 1087–1096): the constant-rotation trials of the
//! Robofly wing and the inversion SD02 used to measure rotational coefficients (eq. 7, eq. 12),
//! run on the model's own forces.
//!
//! The trial (SD02 Methods, "Stroke kinematics", Fig. 1B–E): the wing translates at a constant
//! tip speed U_t = 0.272 m/s and rotates at a constant angular velocity ω from α = 0; 9 axes of
//! rotation x̂0 from 0 to 0.66 "in increments of 0.083" × angular velocities "from 0 to 1.5 rad/s
//! in increments of 0.085 rad/s" (171 trials); each stroke lasts 2.94 s. We use x̂0 = k·0.0825
//! (k = 0..8, so that the last axis is exactly SD02's 0.66; 0.0825 is SD02's "0.083" rounded)
//! and ω = k·0.0846 rad/s (k = 0..18; the spacing of the ω column of SD02 Table 1,
//! (1.523 − 0.677)/10). The family `constant-rotation` starts at U_t at t = 0 (SD02's 0.05-s
//! acceleration from rest is not modelled), which is what eq. 7 assumes anyway.
//!
//! Added mass is off in every inversion: SD02 eq. 7 (F_rot = F_inst − F_trans) is written "in the
//! absence of added mass inertia or wake capture". The density is irrelevant to eq. 12 (it
//! cancels); we use 850 kg/m³ (the mineral oil of CH10; SD02 gives only the viscosity).

mod paper_common;
use paper_common as common;

use common::{linear_fit, params_for, rel, sign0};
use flapsweep::core::kinematics::{self, Fourier};
use flapsweep::core::model::{self, Consts};
use flapsweep::core::params::{Choice, Family, Params, Rotational, Slot};
use flapsweep::core::wing::{Element, Wing};
use std::f64::consts::{FRAC_PI_2, PI};

/// SD02 Methods: tip speed (m/s), stroke duration (s); Robofly R and c̄ (m).
const U_T: f64 = 0.272;
const TRIAL_S: f64 = 2.94;
const R: f64 = 0.25;
const CBAR: f64 = 0.067;
/// Oil density (kg/m³), cancels in eq. 12.
const RHO: f64 = 850.0;
/// The trial grid (see the module doc).
const AXIS_STEP: f64 = 0.0825;
const OMEGA_STEP: f64 = 0.0846;
/// Time samples over the 2.94-s trial and blade elements.
const SAMPLES: usize = 64;
const ELEMENTS: usize = 64;

/// SD02 Table 1 (the paper's numbers; [`common::SD02_TABLE1_CSV`] holds the same): ω (rad/s),
/// ω̂, slope, x̂0-intercept, C_rot-intercept and r² of the regressions of C_rot,exp on x̂0.
const TABLE1: [[f64; 6]; 11] = [
    [0.677, 0.166, -1.21, 0.57, 0.69, 0.80],
    [0.762, 0.187, -1.35, 0.56, 0.75, 0.71],
    [0.847, 0.208, -1.38, 0.65, 0.90, 0.67],
    [0.931, 0.229, -1.84, 0.62, 1.14, 0.87],
    [1.016, 0.249, -2.24, 0.62, 1.39, 0.94],
    [1.101, 0.270, -2.49, 0.64, 1.59, 0.93],
    [1.185, 0.291, -2.75, 0.64, 1.75, 0.95],
    [1.270, 0.312, -2.85, 0.68, 1.93, 0.95],
    [1.354, 0.333, -3.13, 0.68, 2.13, 0.97],
    [1.439, 0.353, -3.26, 0.70, 2.27, 0.97],
    [1.523, 0.374, -3.51, 0.69, 2.43, 0.97],
];

const ROT_THEORY: f64 = Rotational::Theory as usize as f64;
const ROT_CONSTANT: f64 = Rotational::Constant as usize as f64;
const ROT_MEASURED: f64 = Rotational::Measured as usize as f64;

fn robofly() -> Wing {
    Wing::preset("robofly").unwrap()
}

/// One SD02 trial: robofly wing, one wing (the sensor carries one), constant rotation about the
/// axis `x0` at `omega`, added mass off, Dickinson et al. 1999 translational coefficients.
fn trial(x0: f64, omega: f64, rotational: f64) -> Params<f64> {
    let mut p = params_for(&robofly());
    p[Slot::Family] = Family::ConstantRotation.value();
    p[Slot::TipSpeed] = U_T;
    p[Slot::AngularVelocity] = omega;
    p[Slot::Frequency] = 1.0 / TRIAL_S;
    p[Slot::StrokeOffset] = 0.0;
    p[Slot::Density] = RHO;
    p[Slot::Viscosity] = 1.2e-4;
    p[Slot::Axis] = x0;
    p[Slot::Translational] = 0.0;
    p[Slot::Rotational] = rotational;
    p[Slot::AddedMass] = 0.0;
    p[Slot::Wings] = 1.0;
    kinematics::validate(&p).unwrap();
    p
}

/// The folded angle of attack in [0, π/2] of a signed angle α.
fn fold(alpha: f64) -> f64 {
    let m = alpha.rem_euclid(PI);
    if m <= FRAC_PI_2 {
        m
    } else {
        PI - m
    }
}

/// SD02 eq. 7 and eq. 12 on the model's forces, at every time sample of a trial with ω > 0:
/// F_rot = F_inst − F_trans (the per-term vectors of `instant`, added mass off), and
/// C_rot,exp = F_rot / (ρ U_t ω c̄² R ∫r̂ĉ² dr̂), with ∫r̂ĉ² dr̂ from the wing's morphology.
///
/// F_rot is signed along the wing normal as SD02 signs it ("the same as, or opposite to, that
/// of the circulation due to translation, depending on whether the angle of attack increases or
/// decreases"): positive when it is on the side of the translational normal force while the
/// (folded, 0…90°) angle of attack grows. The trial's α is ωt (SD02 Fig. 1: α = 0 at the start,
/// then constant ω), checked here against the wing's geometry.
fn invert(p: &Params<f64>, el: &[Element]) -> Vec<f64> {
    let k = Consts::new(p);
    let period = kinematics::period(p);
    let omega = p[Slot::AngularVelocity];
    assert!(omega > 0.0);
    let rc2 = robofly().morphology().rc2_hat;
    let denom = RHO * U_T * omega * CBAR * CBAR * R * rc2;
    (0..SAMPLES)
        .map(|i| {
            let t = model::sample_time(period, i, SAMPLES);
            let (a, w) = model::instant(p, &k, &Fourier::zero(), el, t);
            let wing = &w[0];
            let pose = model::pose(&a);
            let f_rot = wing.force - wing.trans;
            let f_rot_n = f_rot.dot(pose.normal);
            // The rotational force is normal to the wing (SD02 eq. 2 and after eq. 10).
            assert!(
                (f_rot - pose.normal * f_rot_n).length() <= 1e-12 * f_rot.length(),
                "F_rot not normal to the wing at t = {t}"
            );
            // α = ωt, from the geometry of the tip's velocity and the chord.
            let u = pose.omega.cross(pose.span) * R;
            let alpha_f = u.dot(pose.normal).abs().atan2(u.dot(pose.chord).abs());
            let alpha = omega * t;
            assert!(
                (alpha_f - fold(alpha)).abs() < 1e-12,
                "α = {alpha_f} vs ωt folded {}",
                fold(alpha)
            );
            let growing = sign0(alpha.sin() * alpha.cos());
            let side = sign0(wing.trans.dot(pose.normal));
            f_rot_n * side * growing / denom
        })
        .collect()
}

fn elements() -> Vec<Element> {
    let el = robofly().elements(ELEMENTS, None);
    // Precondition of the round-off claims below: the blade elements integrate ∫r̂ĉ² dr̂ of the
    // Beta planform to round-off (the rule converges as n^−11.7 for ∫ĉ², see
    // src/core/wing/elements.rs).
    let q: f64 = el
        .iter()
        .map(|e| e.w_hat * e.c_hat * e.c_hat * e.r_hat)
        .sum();
    let rc2 = robofly().morphology().rc2_hat;
    assert!(rel(q, rc2) < 1e-12, "Σ w ĉ² r̂ = {q} vs ∫r̂ĉ² = {rc2}");
    el
}

fn axes() -> Vec<f64> {
    (0..9).map(|k| k as f64 * AXIS_STEP).collect()
}

/// Least-squares line of the trial-averaged C_rot,exp against x̂0 over the 9 axes (SD02 Table 1,
/// Fig. 2B), at angular velocity `omega`.
fn regression(omega: f64, el: &[Element]) -> (f64, f64, f64) {
    let xs = axes();
    let cs: Vec<f64> = xs
        .iter()
        .map(|&x0| {
            let c = invert(&trial(x0, omega, ROT_MEASURED), el);
            c.iter().sum::<f64>() / c.len() as f64
        })
        .collect();
    linear_fit(&xs, &cs)
}

/// SD02 Table 1 as data (`results/sd2002-rotational-coefficient/sd2002_table1.csv`, the table
/// `flapsweep reproduce` reads): its rows are the constants these tests use, and the columns ω̂,
/// slope and C_rot-intercept are the model's `SD02_TABLE1` (the `sd2002-measured` lines).
#[test]
fn sd02_table1_constants_match_the_paper_table() {
    let text = common::SD02_TABLE1_CSV;
    let rows = common::csv_rows(text);
    assert_eq!(rows.len(), TABLE1.len());
    assert_eq!(rows.len(), model::SD02_TABLE1.len());
    for (row, want) in rows.iter().zip(TABLE1) {
        let got: Vec<f64> = row.iter().map(|f| f.parse().unwrap()).collect();
        assert_eq!(got, want.to_vec());
    }
    let columns = ["omega_hat", "slope", "crot_intercept"].map(|c| common::csv_column(text, c));
    for (row, model_row) in rows.iter().zip(model::SD02_TABLE1) {
        let got = columns.map(|i| row[i].parse::<f64>().unwrap());
        assert_eq!(
            got, model_row,
            "model::SD02_TABLE1 against the table's row {row:?}"
        );
    }
}

/// SD02 eq. 1 and Table 1: ω̂ = ω c̄ / U_t gives the Table's 0.166 at ω = 0.677 rad/s and 0.374
/// at 1.523 rad/s (and every row between). The model's reported ω̂ (`omega_hat_peak`) and its
/// tip-section α̇ and U equal ω c̄/U_t, ω and U_t exactly (to round-off: α̇ = ω exactly in this
/// trial, SD02's "ω = α̇"). The grid ω = k·0.0846 reproduces the Table's ω column.
///
/// Tolerances: the grid against the ω column ≤ 0.0015 rad/s (the column's spacing varies
/// between 0.084 and 0.085, measured values; SD02's text says "increments of 0.085"); ω̂ against
/// the Table within the rounding of the numbers it is computed from, propagated:
/// ω̂ (δc̄/c̄ + δU_t/U_t + δω/ω) + δω̂ with δ = half a unit of the last digit printed
/// (c̄ = 0.067 m is given to two figures, ±0.75 %). SD02's ω̂ column implies c̄/U_t = 0.2456 s/m,
/// 0.3 % below 0.067/0.272 = 0.2463 s/m.
#[test]
fn sd02_eq1_omega_hat_of_table1() {
    let el = elements();
    println!("SD02 eq. 1, ω̂ = ω c̄/U_t (c̄ = {CBAR} m, U_t = {U_T} m/s)");
    println!("   ω table   k·0.0846   ω̂ table   ω̂ ours    diff %   allowed");
    let mut implied = Vec::new();
    for (i, row) in TABLE1.iter().enumerate() {
        let (w_tab, wh_tab) = (row[0], row[1]);
        let grid = (i + 8) as f64 * OMEGA_STEP;
        assert!((grid - w_tab).abs() <= 0.0015, "grid {grid} vs ω {w_tab}");
        let wh = w_tab * CBAR / U_T;
        let tol = wh * (0.0005 / CBAR + 0.0005 / U_T + 0.0005 / w_tab) + 0.0005;
        println!(
            "  {w_tab:8.3} {grid:10.4} {wh_tab:9.3} {wh:9.4} {:8.2} {:9.4}",
            common::pct(wh, wh_tab),
            tol
        );
        assert!((wh - wh_tab).abs() <= tol, "ω̂ {wh} vs Table 1 {wh_tab}");
        implied.push(wh_tab / w_tab);

        // The model's own ω̂, α̇ and U at the tip, at the Table's ω.
        let p = trial(0.25, w_tab, ROT_THEORY);
        let (s, _) = model::evaluate(&p, &Fourier::zero(), &el, SAMPLES);
        assert!(
            rel(s.omega_hat_peak, wh) < 1e-12,
            "{} vs {wh}",
            s.omega_hat_peak
        );
        let k = Consts::new(&p);
        for j in 0..SAMPLES {
            let t = model::sample_time(kinematics::period(&p), j, SAMPLES);
            let (_, w) = model::instant(&p, &k, &Fourier::zero(), &el, t);
            assert!(rel(w[0].alpha_rate_tip.abs(), w_tab) < 1e-12);
            assert!(rel(w[0].u_tip, U_T) < 1e-12);
        }
    }
    let mean = implied.iter().sum::<f64>() / implied.len() as f64;
    println!(
        "  Table 1 implies c̄/U_t = {mean:.4} s/m; 0.067/0.272 = {:.4} s/m ({:+.2} %)",
        CBAR / U_T,
        common::pct(mean, CBAR / U_T)
    );
    let top = 18.0 * OMEGA_STEP * CBAR / U_T;
    println!(
        "  grid top ω = {:.4} rad/s: ω̂ = {top:.4} (SD02: range 0–0.374)",
        18.0 * OMEGA_STEP
    );
}

/// SD02 eq. 7, eq. 9 and eq. 12: with rotational = theory, inverting the model's forces gives
/// back C_rot,theo = π(0.75 − x̂0) at every time sample of every trial with ω > 0 (9 axes × 18
/// angular velocities × 64 samples over the 2.94-s stroke, through α = 90° and 180°).
///
/// Tolerance 1e-9 relative: eq. 12 is exactly the blade-element sum when every element sees
/// U = U_t r̂ and α̇ = ω (pure stroke, no body motion), up to the quadrature of ∫r̂ĉ² dr̂ (checked
/// to 1e-12 in `elements`) and round-off.
#[test]
fn sd02_eq7_eq12_inversion_returns_theory() {
    let el = elements();
    println!("SD02 eq. 7/12 inversion, rotational = theory (18 ω × {SAMPLES} samples per axis)");
    println!("    x̂0     π(0.75−x̂0)   min C_rot,exp   max C_rot,exp   max rel err");
    for x0 in axes() {
        let want = PI * (0.75 - x0);
        let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for k in 1..=18 {
            let omega = k as f64 * OMEGA_STEP;
            for c in invert(&trial(x0, omega, ROT_THEORY), &el) {
                lo = lo.min(c);
                hi = hi.max(c);
                worst = worst.max(rel(c, want));
            }
        }
        println!("  {x0:7.4} {want:12.6} {lo:15.10} {hi:15.10} {worst:12.2e}");
        assert!(worst < 1e-9, "x̂0 = {x0}: relative error {worst}");
    }
}

/// SD02 eq. 12 at ω = 0 (the first trial of every axis): there is no rotation, so the rotational
/// force vanishes (F_inst = F_trans); SD02 notes C_rot,exp itself is undefined there ("tends
/// towards infinity" for ω̂ < 0.123). Tolerance: round-off of the pitch rate, which is exactly
/// zero (|F_rot| ≤ 1e-12 |F_trans|).
#[test]
fn sd02_zero_angular_velocity_has_no_rotational_force() {
    let el = elements();
    for rotational in [ROT_THEORY, ROT_CONSTANT, ROT_MEASURED] {
        for x0 in axes() {
            let p = trial(x0, 0.0, rotational);
            let k = Consts::new(&p);
            for i in 0..SAMPLES {
                let t = model::sample_time(kinematics::period(&p), i, SAMPLES);
                let (_, w) = model::instant(&p, &k, &Fourier::zero(), &el, t);
                let f_rot = w[0].force - w[0].trans;
                assert!(f_rot.length() <= 1e-12 * w[0].trans.length());
            }
        }
    }
}

/// SD02 Table 1 (Fig. 2B, C): with rotational = sd2002-measured, at each row's ω̂ the inverted
/// C_rot,exp over the 9 axes is a line in x̂0 whose least-squares slope and C_rot-intercept are
/// the row's (to round-off, 1e-9 absolute on numbers of order 1), with r² = 1 (SD02's r² of
/// 0.67–0.97 is the scatter of their measurements; the model has none). Its x̂0-intercept
/// −intercept/slope matches the Table's x̂0-intercept column within the rounding of the three
/// printed numbers, propagated.
///
/// Each row is run at ω = ω̂_row U_t / c̄, so that the model's ω̂ is the row's: the Table's own ω
/// column maps to ω̂ 0.3 % above its ω̂ column (see `sd02_eq1_omega_hat_of_table1`), and the
/// regression there is checked in `sd02_table1_between_rows_at_grid_omegas`.
#[test]
fn sd02_table1_regressions_reproduced() {
    let el = elements();
    println!("SD02 Table 1 reproduced by inverting the sd2002-measured model");
    println!(
        "   ω̂     ω used   slope tab  ours        C-int tab  ours       x̂0-int tab ours    r² tab ours"
    );
    for row in TABLE1 {
        let [_, wh, slope, x_int, c_int, r2_tab] = row;
        let omega = wh * U_T / CBAR;
        let (m, b, r2) = regression(omega, &el);
        let x_ours = -b / m;
        println!(
            "  {wh:.3} {omega:8.4} {slope:9.2} {m:11.7} {c_int:9.2} {b:11.7} {x_int:9.2} {x_ours:8.4} {r2_tab:6.2} {r2:.12}",
        );
        assert!((m - slope).abs() < 1e-9, "ω̂ {wh}: slope {m} vs {slope}");
        assert!((b - c_int).abs() < 1e-9, "ω̂ {wh}: intercept {b} vs {c_int}");
        assert!((r2 - 1.0).abs() < 1e-12);
        let tol = x_ours * (0.005 / slope.abs() + 0.005 / c_int) + 0.005;
        assert!(
            (x_ours - x_int).abs() <= tol,
            "ω̂ {wh}: x̂0-intercept {x_ours} vs {x_int} (±{tol})"
        );
    }
}

/// SD02 Table 1 between its rows: at the grid's ω = k·0.0846 rad/s (k = 8..18, the Table's ω
/// column within 0.0015 rad/s) the model's ω̂ = ω c̄/U_t lies just above row k − 8 (by 0.3 %), and
/// the regression's slope and intercept lie between that row and the next (the model
/// interpolates Table 1 linearly in ω̂); at k = 18, ω̂ = 0.3751 > 0.374, the last row's line is
/// held. Tolerance 1e-9 outside the bracket (round-off).
#[test]
fn sd02_table1_between_rows_at_grid_omegas() {
    let el = elements();
    println!("SD02 Table 1 at the grid ω = k·0.0846 (model ω̂ = ω c̄/U_t)");
    println!("   k    ω       ω̂       slope      (rows)           C-int     (rows)");
    for k in 8..=18 {
        let omega = k as f64 * OMEGA_STEP;
        let wh = omega * CBAR / U_T;
        let (m, b, _) = regression(omega, &el);
        let i = k - 8;
        let j = (i + 1).min(TABLE1.len() - 1);
        let within = |v: f64, a: f64, c: f64| v >= a.min(c) - 1e-9 && v <= a.max(c) + 1e-9;
        println!(
            "  {k:2} {omega:7.4} {wh:7.4} {m:9.5} ({:5.2}…{:5.2}) {b:9.5} ({:4.2}…{:4.2})",
            TABLE1[i][2], TABLE1[j][2], TABLE1[i][4], TABLE1[j][4]
        );
        assert!(wh >= TABLE1[i][1] && (j == i || wh < TABLE1[j][1]));
        assert!(within(m, TABLE1[i][2], TABLE1[j][2]), "k = {k}: slope {m}");
        assert!(
            within(b, TABLE1[i][4], TABLE1[j][4]),
            "k = {k}: intercept {b}"
        );
    }
}

/// SD02 revised model (Results, "Rotational coefficients", and docs/MODEL.md §7): the constant
/// C_rot = 1.55 is Table 1's line at ω̂ = 0.374 evaluated at x̂0 = 0.25,
/// −3.51·0.25 + 2.43 = 1.5525, which SD02 prints as 1.55. The sd2002-measured model inverted at
/// that trial gives 1.5525 to round-off (1e-9), and rotational = constant (1.55) gives 1.55.
#[test]
fn sd02_revised_model_constant_1_55() {
    let el = elements();
    let omega = 0.374 * U_T / CBAR;
    let measured = invert(&trial(0.25, omega, ROT_MEASURED), &el);
    let mut p = trial(0.25, omega, ROT_CONSTANT);
    p[Slot::RotationalCoefficient] = 1.55;
    let constant = invert(&p, &el);
    let want: f64 = -3.51 * 0.25 + 2.43;
    println!(
        "SD02 C_rot at x̂0 = 0.25, ω̂ = 0.374: paper 1.55, Table 1 line {want:.4}, \
         measured model {:.10}, constant model {:.10}",
        measured[0], constant[0]
    );
    assert!((want - 1.55).abs() <= 0.005, "1.5525 rounds to 1.55");
    for (m, c) in measured.iter().zip(&constant) {
        assert!((m - want).abs() < 1e-9, "{m}");
        assert!((c - 1.55).abs() < 1e-9, "{c}");
    }
}

/// SD02 Table 1 outside its range (docs/MODEL.md §7): below ω̂ = 0.166 (ω < 0.677 rad/s; SD02
/// ignores ω̂ < 0.123, where C_rot,exp "tends towards infinity") and above ω̂ = 0.374 the model
/// holds the first and the last row's line: the inverted coefficients at every axis equal that row's slope·x̂0 + intercept to round-off
/// (1e-9). Checked at the grid's ω below the Table (k = 1..7, ω̂ = 0.021…0.146), at k = 18
/// (ω̂ = 0.3751) and at ω = 2 and 3 rad/s (ω̂ = 0.49, 0.74).
#[test]
fn sd02_table1_held_outside_range() {
    let el = elements();
    let first = TABLE1[0];
    let last = TABLE1[TABLE1.len() - 1];
    let mut omegas: Vec<(f64, [f64; 6])> =
        (1..=7).map(|k| (k as f64 * OMEGA_STEP, first)).collect();
    omegas.extend([(18.0 * OMEGA_STEP, last), (2.0, last), (3.0, last)]);
    println!("SD02 Table 1 outside 0.166 ≤ ω̂ ≤ 0.374 (held rows)");
    println!("    ω       ω̂      held row ω̂   max |C_rot,exp − row line|");
    for (omega, row) in omegas {
        let mut worst = 0.0f64;
        for x0 in axes() {
            let want = row[2] * x0 + row[4];
            for c in invert(&trial(x0, omega, ROT_MEASURED), &el) {
                worst = worst.max((c - want).abs());
            }
        }
        println!(
            "  {omega:6.4} {:7.4} {:9.3} {worst:16.2e}",
            omega * CBAR / U_T,
            row[1]
        );
        assert!(worst < 1e-9, "ω = {omega}: {worst}");
    }
}
