//! SD02 Fig. 2B–C and Table 1: the rotational coefficient C_rot,exp (SD02 eq. 7, 12) measured
//! from the model's own forces in 171 constant-rotation trials.

use super::common::{linear_fit, num, paper_table, pct, ramp, BLUE, GREEN, RED};
use super::Out;
use crate::app::plot::{self, Lines};
use crate::spec::Spec;
use std::fmt::Write as _;

const SD02_TABLE1: &str =
    include_str!("../../../results/sd2002-rotational-coefficient/sd2002_table1.csv");

/// Trial length (s): the wing turns through α = ω·T, at most 1.52 rad (87°) at the fastest ω,
/// so α stays inside the 0–90° range the coefficient fits were measured for.
const SD02_TRIAL_S: f64 = 1.0;

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    let omegas: Vec<f64> = (0..19).map(|k| k as f64 * 0.0846).collect();
    let axes: Vec<f64> = (0..9).map(|k| k as f64 * 0.0825).collect();
    let list = |v: &[f64]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
    let spec = format!(
        r#"# SD02 constant-rotation trials (SD02 Methods, Fig. 1): 9 axes x̂0 = k·0.0825 × 19 angular
# velocities ω = k·0.0846 rad/s, robofly wing in mineral oil, tip speed U_t = 0.272 m/s, one wing,
# added mass off (SD02 eq. 7 isolates F_rot = F_inst − F_trans); trial length {SD02_TRIAL_S} s.
# `rotational` is swept: theory (SD02 eq. 9) and sd2002-measured (the Table 1 lines). Regenerate: flapsweep reproduce sd2002-rotational-coefficient
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "constant-rotation"
frequency_hz = {freq}
tip_speed_m_s = 0.272
angular_velocity_rad_s = [{om}]
[model]
translational = "dickinson1999"
rotational = ["theory", "sd2002-measured"]
axis = [{ax}]
added_mass = false
wings = 1
[resolution]
time_samples = 64
blade_elements = 32
"#,
        freq = num(1.0 / SD02_TRIAL_S),
        om = list(&omegas),
        ax = list(&axes),
    );
    // The sweep gives the trial-mean forces (`trials.npy`); C_rot,exp needs the instantaneous
    // forces, which `trace` computes for each combination of the same spec.
    out.sweep("trials", &spec)?;
    let parsed = Spec::parse(&spec, "trials.toml", &out.dir)?;
    let wing = crate::core::wing::Wing::preset("robofly")?;
    let m = wing.morphology();
    let (rho, ut, cbar, r) = (880.0, 0.272, m.mean_chord_m, m.length_m);
    let col = |n: &str| {
        crate::core::trace::TRACE_COLUMNS
            .iter()
            .position(|c| c.0 == n)
            .unwrap()
    };
    let (fx, tx, ax_) = (col("force_x"), col("trans_x"), col("added_x"));
    // C_rot,exp (SD02 eq. 7 and 12) of trial (ω, x̂0, model): at every instant
    // F_rot = F_inst − F_trans − F_a (added mass is off, F_a = 0), its magnitude divided by
    // ρ U_t ω c̄² R ∫r̂ĉ² dr̂, signed + when it lies on the side of the translational force (α
    // grows from 0, SD02 eq. 9 sign convention); averaged over the trial (SD02 averages over the
    // shaded part of the trial; the model's coefficient is constant in time, so any part gives
    // the same).
    let crot_exp = |om: f64, x0: f64, model: f64| -> Result<f64, String> {
        let idx = (0..parsed.combinations())
            .find(|i| {
                let p = parsed.params(*i);
                p[crate::core::params::Slot::AngularVelocity] == om
                    && p[crate::core::params::Slot::Axis] == x0
                    && p[crate::core::params::Slot::Rotational] == model
            })
            .ok_or("internal: trial not in the spec")?;
        let rows = crate::backend::reference::trace(&parsed, idx);
        let k = rho * ut * om * cbar * cbar * r * m.rc2_hat;
        let mut sum = 0.0;
        for row in &rows {
            let f: Vec<f64> = (0..3)
                .map(|c| row[fx + c] - row[tx + c] - row[ax_ + c])
                .collect();
            let dot: f64 = (0..3).map(|c| f[c] * row[tx + c]).sum();
            let mag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            sum += if dot >= 0.0 { mag } else { -mag } / k;
        }
        Ok(sum / rows.len() as f64)
    };
    let mut rows = vec![];
    let mut fits = vec![];
    let (_, table1) = paper_table(SD02_TABLE1);
    for (k, om) in omegas.iter().enumerate().skip(1) {
        let what = om * cbar / ut;
        let mut th = vec![];
        let mut me = vec![];
        for x0 in &axes {
            let (a, b) = (crot_exp(*om, *x0, 0.0)?, crot_exp(*om, *x0, 2.0)?);
            rows.push(vec![num(*om), num(what), num(*x0), num(a), num(b)]);
            th.push(a);
            me.push(b);
        }
        let (ts, ti, tr) = linear_fit(&axes, &th);
        let (ms, mi, mr) = linear_fit(&axes, &me);
        fits.push((k, *om, what, (ts, ti, tr), (ms, mi, mr)));
    }
    out.csv(
        "crot_exp.csv",
        &[
            "omega_rad_s",
            "omega_hat",
            "x0_hat",
            "crot_exp_theory",
            "crot_exp_sd2002_measured",
        ],
        &rows,
    )?;
    let fit_rows: Vec<Vec<String>> = fits
        .iter()
        .map(|(_, om, wh, t, m)| {
            vec![
                num(*om),
                num(*wh),
                num(t.0),
                num(-t.1 / t.0),
                num(t.1),
                num(t.2),
                num(m.0),
                num(-m.1 / m.0),
                num(m.1),
                num(m.2),
            ]
        })
        .collect();
    out.csv(
        "regressions.csv",
        &[
            "omega_rad_s",
            "omega_hat",
            "theory_slope",
            "theory_x0_intercept",
            "theory_crot_intercept",
            "theory_r2",
            "measured_slope",
            "measured_x0_intercept",
            "measured_crot_intercept",
            "measured_r2",
        ],
        &fit_rows,
    )?;
    // Fig. 2B: C_rot against x̂0 at ω̂ = 0.166 and 0.374 (k = 8 and 18), model sd2002-measured.
    let mut series = vec![];
    for (k, mark) in [(8usize, BLUE), (18usize, GREEN)] {
        let f = fits.iter().find(|f| f.0 == k).unwrap();
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r[0] == num(omegas[k]))
            .map(|r| (r[2].parse().unwrap(), r[4].parse().unwrap()))
            .collect();
        series.push((format!("ω̂ = {:.3}: C_rot,exp", f.2), pts, mark, false, true));
        let (s, i, _) = f.4;
        series.push((
            format!("ω̂ = {:.3}: regression", f.2),
            vec![(0.0, i), (0.75, s * 0.75 + i)],
            mark,
            false,
            false,
        ));
    }
    series.push((
        "theory π(0.75 − x̂0), SD02 eq. 9".into(),
        vec![(0.0, 0.75 * std::f64::consts::PI), (0.75, 0.0)],
        RED,
        false,
        false,
    ));
    plot::lines(
        &Lines {
            title: "SD02 Fig. 2B: C_{rot} against the axis of rotation",
            x_label: "axis of rotation x̂_{0} (chord)",
            y_label: "C_{rot,exp}",
            series,
        },
        &out.path("fig2b.png"),
    )?;
    // Fig. 2C: the regression lines for each ω̂ of Table 1, ours (solid) and the paper's
    // (dashed), with the theory.
    let mut series = vec![];
    for (i, row) in table1.iter().enumerate() {
        let (slope, inter): (f64, f64) = (row[2].parse().unwrap(), row[4].parse().unwrap());
        let c = ramp(i as f64 / (table1.len() - 1) as f64);
        let ours = fits.iter().find(|f| f.0 == 8 + i).unwrap().4;
        series.push((
            if i == 0 || i == table1.len() - 1 {
                format!("ours, ω̂ = {}", row[1])
            } else {
                String::new()
            },
            vec![(0.0, ours.1), (0.75, ours.0 * 0.75 + ours.1)],
            c,
            false,
            false,
        ));
        series.push((
            if i == 0 || i == table1.len() - 1 {
                format!("SD02 Table 1, ω̂ = {}", row[1])
            } else {
                String::new()
            },
            vec![(0.0, inter), (0.75, slope * 0.75 + inter)],
            c,
            true,
            false,
        ));
    }
    let th = fits.last().unwrap().3;
    series.push((
        "ours with rotational = theory".into(),
        vec![(0.0, th.1), (0.75, th.0 * 0.75 + th.1)],
        RED,
        false,
        false,
    ));
    plot::lines(
        &Lines {
            title: "SD02 Fig. 2C: regression lines of C_{rot,exp} against x̂_{0}",
            x_label: "axis of rotation x̂_{0} (chord)",
            y_label: "C_{rot,exp}",
            series,
        },
        &out.path("fig2c.png"),
    )?;

    // README.
    let mut t = String::new();
    let _ = writeln!(t, "| ω̂ | slope: SD02 | ours | difference | x̂0-intercept: SD02 | ours | difference | C_rot-intercept: SD02 | ours | difference |");
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|");
    for (i, row) in table1.iter().enumerate() {
        let p: Vec<f64> = row.iter().map(|x| x.parse().unwrap()).collect();
        let f = fits.iter().find(|f| f.0 == 8 + i).unwrap();
        let (s, ic) = (f.4 .0, f.4 .1);
        let x0 = -ic / s;
        let _ = writeln!(
            t,
            "| {:.3} (paper {}) | {} | {s:.3} | {} | {} | {x0:.3} | {} | {} | {ic:.3} | {} |",
            f.2,
            p[1],
            p[2],
            pct(s, p[2]),
            p[3],
            pct(x0, p[3]),
            p[4],
            pct(ic, p[4])
        );
    }
    let th_all: Vec<&(f64, f64, f64)> = fits.iter().map(|f| &f.3).collect();
    let worst_slope = th_all
        .iter()
        .map(|f| (f.0 + std::f64::consts::PI).abs())
        .fold(0.0, f64::max);
    let worst_x0 = th_all
        .iter()
        .map(|f| (-f.1 / f.0 - 0.75).abs())
        .fold(0.0, f64::max);
    let readme = format!(
        r#"# SD02 rotational coefficient: 171 constant-rotation trials (Fig. 2B–C, Table 1)

Regenerate with `flapsweep reproduce sd2002-rotational-coefficient` (writes this folder).

**What ran.** `trials.toml`: SD02's 171 trials (Methods, Fig. 1) — 9 axes of rotation
x̂0 = k·0.0825 (0 … 0.66) × 19 angular velocities ω = k·0.0846 rad/s (0 … 1.52 rad/s), robofly wing
(R = {r} m, c̄ = {cbar:.4} m) in mineral oil (ρ = 880 kg/m³), steady tip speed U_t = 0.272 m/s,
one wing, no added mass — swept twice over `rotational`: `theory` (SD02 eq. 9) and
`sd2002-measured` (the Table 1 lines, interpolated in ω̂). The sweep runs on the f64 reference
(`trials.npy` + `.json`: the trial-mean forces); the instantaneous forces of the same
combinations come from the trace computation (`flapsweep trace trials.toml --index K`).

**How C_rot,exp is measured.** As SD02 did with the robofly's forces: at every instant of the
{SD02_TRIAL_S} s trial (α = ωt runs from 0 to at most 87°), F_rot = F_inst − F_trans (eq. 7; F_a = 0 with
added mass off), and eq. 12 gives C_rot,exp = |F_rot| / (ρ U_t ω c̄² R ∫r̂ĉ² dr̂), with
∫r̂ĉ² dr̂ = {rc2:.4} from the planform, signed + when F_rot lies on the side of the translational
force; the values are averaged over the trial. The ω = 0 trials have no rotational force and are
left out (SD02 ignores ω̂ < 0.123 too).
`crot_exp.csv` lists every trial, `regressions.csv` the line fitted against x̂0 for each ω.

**Result.** With `rotational = "theory"` the inversion gives back eq. 9 exactly: slope −π and
x̂0-intercept 0.75 for every ω (largest deviation over all 18 ω: slope {worst_slope:.1e},
intercept {worst_x0:.1e}) — the model's decomposition and SD02's inversion agree. With
`rotational = "sd2002-measured"` the regressions at the Table 1 angular velocities:

{t}
**Differences.** The model has no physics of its own for the ω̂ dependence that SD02 measured
(three-dimensional flow, tip vortex, axial flow — SD02 Discussion); `sd2002-measured` carries the
measured lines as data, so agreement here is the round trip of eq. 7/12 through the blade-element
sums, not a prediction. Our ω̂ values are k·0.0846·c̄/U_t, which differ from the paper's rounded ω̂
in the third decimal (e.g. 0.1667 against 0.166); the Table 1 lines are interpolated linearly in
ω̂ between rows, so the reproduced slope and intercept differ from the printed ones by that much.
The x̂0-intercept of the paper is its own regression's, printed to two decimals, and our value is
−(C_rot-intercept)/slope of the printed line: the differences in the third decimal there are
rounding of the paper's slopes and intercepts. The measured r² of the paper (0.67–0.97) reflect scatter in the
experiment; ours are 1 because the model is exactly linear in x̂0.

Figures: `fig2b.png` (C_rot,exp against x̂0 at ω̂ = 0.166 and 0.374 with regressions and the
theory, SD02 Fig. 2B) and `fig2c.png` (our regression lines, the paper's Table 1 lines dashed, and
the theory, SD02 Fig. 2C).
"#,
        r = r,
        cbar = cbar,
        rc2 = m.rc2_hat,
    );
    out.text("README.md", &readme)?;
    out.text("sd2002_table1.csv", SD02_TABLE1)?;
    Ok(())
}
