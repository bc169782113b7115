//! CH10 Table 2 and Fig. 7: the flapping counter-torque damping coefficients for kinematics A–G
//! and their linearity in body rate and flapping frequency.

use super::common::{linear_fit, num, paper_table, pct, BLUE, GREEN, RED};
use super::Out;
use crate::app::plot::{self, Lines};
use std::fmt::Write as _;

const CH10_TABLE1: &str =
    include_str!("../../../results/cheng2010-damping/cheng2010_table1_kinematics.csv");
const CH10_TABLE2: &str =
    include_str!("../../../results/cheng2010-damping/cheng2010_table2_damping.csv");

/// CH10's body rotation rates (deg/s) about roll, pitch and yaw (Table 2 caption).
const CH10_RATES: [f64; 3] = [2000.0, 1000.0, 2000.0];
const RATE_KEYS: [&str; 3] = [
    "body_roll_rate_deg_s",
    "body_pitch_rate_deg_s",
    "body_yaw_rate_deg_s",
];
const TORQUE_KEYS: [&str; 3] = ["roll_torque_mean", "pitch_torque_mean", "yaw_torque_mean"];

/// The kinematics lines of a CH10 set (Table 1; G: deviation ∝ stroke, 30° at the reversals).
fn ch10_kinematics(set: &[String]) -> String {
    if set[0] == "G" {
        let phi: f64 = set[1].parse().unwrap();
        format!(
            "stroke_amplitude_deg = {}\ndeviation_amplitude_deg = 0\ndeviation_stroke_slope = {}\n",
            set[1],
            num(30.0 / (phi / 2.0))
        )
    } else {
        format!(
            "stroke_amplitude_deg = {}\ndeviation_amplitude_deg = {}\ndeviation_phase_deg = {}\ndeviation_offset_deg = {}\n",
            set[1], set[2], set[3], set[4]
        )
    }
}

fn ch10_spec(set: &str, kin: &str, sweep: &str, frequency: &str) -> String {
    format!(
        r#"# CH10 set {set}: Drosophila wing in air, both wings, sinusoidal kinematics (CH10 Table 1, ψ = 45° sin 2πnt),
# translational force only (rotational "constant" with C_rot = 0, no added mass), torque with the
# force at CH10's 70 % centre of pressure, wing hinges at the centre of mass, stroke plane horizontal.
# Regenerate: flapsweep reproduce cheng2010-damping
[wing]
preset = "drosophila"
[fluid]
density_kg_m3 = 1.225
kinematic_viscosity_m2_s = 1.5e-5
[kinematics]
family = "sinusoid"
frequency_hz = {frequency}
rotation_amplitude_deg = 45
{kin}[body]
{sweep}[model]
translational = "dickinson1999"
rotational = "constant"
rotational_coefficient = 0.0
added_mass = false
torque = "centre-of-pressure"
[resolution]
time_samples = 256
blade_elements = 24
"#
    )
}

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    let (_, sets) = paper_table(CH10_TABLE1);
    let (_, paper) = paper_table(CH10_TABLE2);
    // For each set: a sweep over {0, ω_j} for each axis j (8 combinations); C_i−j = −(τ̄_i(ω_j)
    // − τ̄_i(0)) / ω_j in N m s (ω in rad/s).
    let mut rows = vec![];
    let mut readme_rows = String::new();
    let names = ["xs", "ys", "zs"];
    let mut worst_cross = 0.0f64;
    let mut diag_dev: [Vec<f64>; 3] = [vec![], vec![], vec![]];
    for set in &sets {
        let s = &set[0];
        let sweep_lines: String = (0..3)
            .map(|j| format!("{} = [0, {}]\n", RATE_KEYS[j], num(CH10_RATES[j])))
            .collect();
        let spec = ch10_spec(s, &ch10_kinematics(set), &sweep_lines, "212");
        let map = out.sweep(&format!("set-{s}"), &spec)?;
        let tq: Vec<usize> = TORQUE_KEYS
            .iter()
            .map(|k| map.column_index(k).unwrap())
            .collect();
        let at = |rates: [f64; 3]| {
            map.query(
                &(0..3)
                    .map(|j| (RATE_KEYS[j].to_string(), rates[j]))
                    .collect::<Vec<_>>(),
                false,
            )
        };
        let base = at([0.0; 3])?;
        let mut c = [[0.0; 3]; 3]; // c[i][j]
        for j in 0..3 {
            let mut r = [0.0; 3];
            r[j] = CH10_RATES[j];
            let row = at(r)?;
            let w = CH10_RATES[j].to_radians();
            for i in 0..3 {
                c[i][j] = -(row[tq[i]] - base[tq[i]]) / w;
            }
        }
        let p = paper.iter().find(|r| &r[0] == s).unwrap();
        let mut row = vec![s.clone()];
        // Paper column order: C_xs_xs, C_ys_xs, C_zs_xs, C_xs_ys, …: torque axis i, rotation j.
        let mut k = 1;
        for j in 0..3 {
            for i in 0..3 {
                let ours = c[i][j] * 1e12;
                let pv: f64 = p[k].parse().unwrap();
                row.push(num(ours));
                if i != j && pv == 0.0 {
                    worst_cross = worst_cross.max(ours.abs());
                }
                if i == j {
                    diag_dev[i].push(100.0 * (ours - pv) / pv);
                }
                if i == j || pv != 0.0 {
                    let _ = writeln!(
                        readme_rows,
                        "| {s} | C_{}−{} | {pv} | {ours:.2} | {} |",
                        names[i],
                        names[j],
                        pct(ours, pv)
                    );
                }
                k += 1;
            }
        }
        rows.push(row);
    }
    let header: Vec<String> = std::iter::once("set".to_string())
        .chain(
            (0..3)
                .flat_map(|j| (0..3).map(move |i| format!("C_{}_{}_1e-12Nms", names[i], names[j]))),
        )
        .collect();
    let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
    out.csv("damping.csv", &header_refs, &rows)?;

    // Set A: the torque of CH10's two reference cases.
    let set_a = &sets[0];
    let yaw_a = out.sweep(
        "set-A-yaw-2000",
        &ch10_spec(
            "A",
            &ch10_kinematics(set_a),
            "body_yaw_rate_deg_s = 2000\n",
            "212",
        ),
    )?;
    let ya = yaw_a.data[yaw_a.column_index("yaw_torque_mean")?];
    let h = out.sweep(
        "set-H-yaw-2000",
        &ch10_spec(
            "H (wings fixed at mid-stroke, α = 90°, no flapping)",
            "stroke_amplitude_deg = 0\nrotation_amplitude_deg = 0\n",
            "body_yaw_rate_deg_s = 2000\n",
            "212",
        )
        .replace("rotation_amplitude_deg = 45\n", ""),
    )?;
    let yh = h.data[h.column_index("yaw_torque_mean")?];

    // Fig. 7: set A, torque against rate (−3000 … 3000 deg/s) and against frequency (53 … 318 Hz).
    let rates: Vec<f64> = (-6..=6).map(|k| k as f64 * 500.0).collect();
    let freqs: Vec<f64> = (1..=6).map(|k| k as f64 * 53.0).collect();
    let list = |v: &[f64]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ");
    let mut lin_rows = vec![];
    let mut s_rate = vec![];
    let mut s_freq = vec![];
    let colours = [RED, GREEN, BLUE];
    let mut fig7 = String::new();
    let mut r2_min = 1.0f64;
    for j in 0..3 {
        let m = out.sweep(
            &format!("fig7a-{}", names[j]),
            &ch10_spec(
                "A",
                &ch10_kinematics(set_a),
                &format!("{} = [{}]\n", RATE_KEYS[j], list(&rates)),
                "212",
            ),
        )?;
        let tc = m.column_index(TORQUE_KEYS[j])?;
        let y: Vec<f64> = m.data.chunks_exact(m.width()).map(|r| r[tc]).collect();
        let (sl, _, r2) = linear_fit(&rates, &y);
        r2_min = r2_min.min(r2);
        let _ = writeln!(fig7, "| {} rotation, −3000 … 3000 deg/s at 212 Hz | slope {:.4e} N m/(deg/s) = −C of {:.2}×10⁻¹² N m s | r² = {:.6} |", names[j], sl, -sl.to_degrees() * 1e12, r2);
        for (x, v) in rates.iter().zip(&y) {
            lin_rows.push(vec![
                "rate".into(),
                names[j].into(),
                num(*x),
                "212".into(),
                num(*v),
            ]);
        }
        s_rate.push((
            format!("{} rotation", names[j]),
            rates
                .iter()
                .copied()
                .zip(y.iter().map(|v| v * 1e9))
                .collect::<Vec<_>>(),
            colours[j],
            false,
            false,
        ));
        let m = out.sweep(
            &format!("fig7b-{}", names[j]),
            &ch10_spec(
                "A",
                &ch10_kinematics(set_a),
                &format!("{} = 2000\n", RATE_KEYS[j]),
                &format!("[{}]", list(&freqs)),
            ),
        )?;
        let tc = m.column_index(TORQUE_KEYS[j])?;
        let y: Vec<f64> = m.data.chunks_exact(m.width()).map(|r| r[tc]).collect();
        let (_, _, r2f) = linear_fit(&freqs, &y);
        r2_min = r2_min.min(r2f);
        let _ = writeln!(fig7, "| {} rotation at 2000 deg/s, 53 … 318 Hz | through zero: τ(53 Hz)·6 / τ(318 Hz) = {:.4} | r² = {:.6} |", names[j], y[0] * 6.0 / y[5], r2f);
        for (x, v) in freqs.iter().zip(&y) {
            lin_rows.push(vec![
                "frequency".into(),
                names[j].into(),
                "2000".into(),
                num(*x),
                num(*v),
            ]);
        }
        s_freq.push((
            format!("{} rotation", names[j]),
            freqs
                .iter()
                .copied()
                .zip(y.iter().map(|v| v * 1e9))
                .collect::<Vec<_>>(),
            colours[j],
            false,
            false,
        ));
    }
    out.csv(
        "fig7_linearity.csv",
        &[
            "series",
            "axis",
            "rate_deg_s",
            "frequency_hz",
            "torque_mean_N_m",
        ],
        &lin_rows,
    )?;
    plot::lines(
        &Lines {
            title: "CH10 Fig. 7A: flapping counter-torque against body angular velocity (set A, 212 Hz)",
            x_label: "body angular velocity (deg/s)",
            y_label: "stroke-averaged torque about the rotation axis (10⁻⁹ N m)",
            series: s_rate,
        },
        &out.path("fig7a.png"),
    )?;
    plot::lines(
        &Lines {
            title: "CH10 Fig. 7B: flapping counter-torque against flapping frequency (set A, 2000 deg/s)",
            x_label: "flapping frequency (Hz)",
            y_label: "stroke-averaged torque about the rotation axis (10⁻⁹ N m)",
            series: s_freq,
        },
        &out.path("fig7b.png"),
    )?;
    let readme = format!(
        r#"# CH10 aerodynamic damping: Table 2 and the linearity of Fig. 7

Regenerate with `flapsweep reproduce cheng2010-damping`.

**What ran.** For each kinematics set A–G of CH10 Table 1 (`set-*.toml`, f64 reference): the
`drosophila` wing preset (R = 2.5 mm, aspect ratio 7.5; CH10's morphology comes from Cheng et al.
2009, not among the seeds) in air (ρ = 1.225 kg/m³), both wings, 212 Hz, φ = (Φ/2) cos 2πnt,
θ = (Θ/2) cos(4πnt + β) + Θ0 (G: θ ∝ φ, 30° at the reversals), ψ = 45° sin 2πnt; translational
force only (CH10 neglects rotational lift and wake capture: `rotational = "constant"` with
C_rot = 0, `added_mass = false`), torques with all force at CH10's 70 % centre of pressure, hinges
at the centre of mass. The rotation rate (`model.rotation_rate`, docs/MODEL.md §7) enters no term
of this set-up (it multiplies C_rot = 0, and the added mass is off), so the change of its default
from `alpha-dot` to `spanwise` left every force and torque here unchanged, bit for bit, the sets
with deviation included. Each set is swept over body rates {{0, ω_j}} about roll x_s, pitch y_s and
yaw z_s with CH10's rates (2000, 1000, 2000 deg/s), and the damping coefficient is
C_i−j = −(τ̄_i(ω_j) − τ̄_i(0)) / ω_j (CH10 eq. 3–7; the zero-rate torque, non-zero for the
pitch of sets with a deviation offset, is subtracted), in 10⁻¹² N m s with ω in rad/s.

**Table 2** (`damping.csv` has all nine coefficients of every set; cross terms that the paper
gives as 0 are, in ours, at most {worst_cross:.2e}×10⁻¹² N m s):

| set | coefficient | CH10 | ours | difference |
|---|---|---|---|---|
{readme_rows}
**Reference torques** (yaw rotation at 2000 deg/s):

| case | CH10 | ours | difference |
|---|---|---|---|
| set A, stroke-averaged yaw torque | 9.37×10⁻¹⁰ N m | {ya:.3e} N m | {da} |
| wings fixed at mid-stroke, α = 90° (H) | 3.62×10⁻¹¹ N m | {yh:.3e} N m | {dh} |

**Linearity (Fig. 7)**, set A (`fig7_linearity.csv`, `fig7a.png`, `fig7b.png`):

| series | fit | |
|---|---|---|
{fig7}
**Differences.** Yaw: our C_zs−zs lies within {yaw_lo:+.0} … {yaw_hi:+.0} % of CH10's for A–G, and
the reference torques of set A and of the fixed wings (H) within the percentages above (both are
counter-torques, negative about +z_s for a positive yaw rate; the table compares magnitudes).
Roll and pitch: ours are {roll_lo:+.0} … {roll_hi:+.0} % (roll) and {pitch_lo:+.0} … {pitch_hi:+.0} % (pitch) off. The likely
causes, not verified here: the hinges are put at the centre of mass, as this reproduction was
asked to do, so roll and pitch see only the wings' own lever arms, while in the fly the hinges
sit above and ahead of the centre of mass (CH10 uses Cheng et al. 2009's body; its geometry is not
among the seeds); and our Drosophila planform (a beta-distribution stand-in with R = 2.5 mm, AR
7.5) is not CH10's measured wing, which changes the 70 % centre-of-pressure arm and the area.
Cross terms: zero to round-off for the kinematics symmetric between the wings (A–F), as CH10
Eq. 5–6 predict (CH10 gives −0.06 for two cross terms of C and D, which ours give as zero); for G they
appear as in CH10, with CH10's sign (see the table): the sign follows the direction of G's
deviation, θ = +(30°/70°)·φ here (φ > 0 behind mid-stroke: the wing higher at the rear reversal); with the opposite
slope both cross terms change sign. CH10's Fig. 2G is not given numerically in the text.
Linearity (CH10 Fig. 7): the counter-torque is linear in the body angular velocity and in the
flapping frequency to r² ≥ {r2_min:.4} over −3000 … 3000 deg/s and 53 … 318 Hz, and the frequency
series runs through zero, as the quasi-steady torque model predicts (CH10 Eqns 1–2). The sign
convention is CH10's: positive C is a counter-torque.
"#,
        da = pct(ya.abs() * 1e10, 9.37).replace(" (", " ×10⁻¹⁰ N m ("),
        dh = pct(yh.abs() * 1e11, 3.62).replace(" (", " ×10⁻¹¹ N m ("),
        yaw_lo = diag_dev[2].iter().copied().fold(f64::INFINITY, f64::min),
        yaw_hi = diag_dev[2]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        roll_lo = diag_dev[0].iter().copied().fold(f64::INFINITY, f64::min),
        roll_hi = diag_dev[0]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        pitch_lo = diag_dev[1].iter().copied().fold(f64::INFINITY, f64::min),
        pitch_hi = diag_dev[1]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
    );
    out.text("README.md", &readme)?;
    out.text("cheng2010_table1_kinematics.csv", CH10_TABLE1)?;
    out.text("cheng2010_table2_damping.csv", CH10_TABLE2)?;
    Ok(())
}
