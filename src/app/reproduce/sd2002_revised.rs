//! SD02 Fig. 3: the revised quasi-steady model's force traces by component for advanced,
//! symmetrical and delayed rotation.

use super::common::num;
use super::Out;
use crate::app::plot;
use std::fmt::Write as _;

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    let cases = [("advanced", 0.08), ("symmetrical", 0.0), ("delayed", -0.08)];
    let mut traces = vec![];
    let mut rows = vec![];
    for (name, phase) in cases {
        let spec = format!(
            r#"# SD02 Fig. 3, {name} rotation: the revised quasi-steady model (translational + rotational with
# C_rot = 1.55 + added mass, SD02 eq. 2 without wake capture), robofly in mineral oil, one wing.
# Kinematics: our smooth Sane–Dickinson family (src/core/kinematics/sane_dickinson.rs): stroke 160°, α_mid 40°,
# flip over 16 % of the cycle, centred {when}. Regenerate: flapsweep reproduce sd2002-revised-model
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "sane-dickinson"
frequency_hz = 0.168
stroke_amplitude_deg = 160
stroke_shape_k = 0.9
alpha_mid_deg = 40
rotation_phase = {phase}
rotation_duration = 0.16
[model]
translational = "dickinson1999"
rotational = "constant"
rotational_coefficient = 1.55
axis = 0.25
added_mass = true
wings = 1
[resolution]
time_samples = 400
blade_elements = 32
"#,
            when = match name {
                "advanced" => "8 % of the cycle before each stroke reversal",
                "delayed" => "8 % of the cycle after each stroke reversal",
                _ => "on each stroke reversal",
            },
            phase = num(phase),
        );
        let p = out.trace(name, &spec)?;
        let mut t = plot::Trace::load(&p)?;
        t.title = format!("{name} rotation");
        let n = t.phase.len() as f64;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
        let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        rows.push(vec![
            name.to_string(),
            num(phase),
            num(mean(&t.lift[3])),
            num(mean(&t.drag[3])),
            num(mean(&t.lift[0])),
            num(mean(&t.lift[1])),
            num(mean(&t.lift[2])),
            num(peak(&t.lift[3])),
            num(peak(&t.drag[3])),
        ]);
        traces.push(t);
    }
    out.csv(
        "summary.csv",
        &[
            "rotation",
            "rotation_phase",
            "lift_mean_N",
            "drag_mean_N",
            "lift_mean_translational_N",
            "lift_mean_rotational_N",
            "lift_mean_added_mass_N",
            "lift_peak_N",
            "drag_peak_N",
        ],
        &rows,
    )?;
    plot::traces(&traces, &out.path("fig3.png"))?;
    let mut t = String::new();
    let _ = writeln!(t, "| rotation | mean lift (N) | of which translational | rotational | added mass | mean drag (N) | peak lift (N) |");
    let _ = writeln!(t, "|---|---|---|---|---|---|---|");
    for r in &rows {
        let v: Vec<f64> = r[2..].iter().map(|x| x.parse().unwrap()).collect();
        let _ = writeln!(
            t,
            "| {} | {:.4} | {:.4} | {:+.4} | {:+.4} | {:.4} | {:.4} |",
            r[0], v[0], v[2], v[3], v[4], v[1], v[5]
        );
    }
    let readme = format!(
        r#"# SD02 revised quasi-steady model: force traces by component (Fig. 3)

Regenerate with `flapsweep reproduce sd2002-revised-model`.

**What ran.** `advanced.toml`, `symmetrical.toml`, `delayed.toml`: one robofly wing in mineral oil
(ρ = 880 kg/m³, ν = 1.2×10⁻⁴ m²/s), 0.168 Hz, stroke amplitude 160°, mid-stroke angle of attack
40°, flip duration 16 % of the cycle, rotation centred 8 % of the cycle before (advanced), on
(symmetrical) or after (delayed) each stroke reversal — the `sane-dickinson` family, our smooth
stand-in for the Sane & Dickinson (2001) patterns, which are not among the seeds. Model: SD02's
revised quasi-steady model — translational (Dickinson 1999 fits, SD02 eq. 5–6), rotational with
the constant C_rot = 1.55 (SD02: ω̂ = 0.374, x̂0 = 0.25), added mass (SD02 eq. 3), no wake capture.
The rotational rate is the wing's spanwise angular velocity (`rotation_rate = "spanwise"`, the
default, docs/MODEL.md §7); without deviation or body motion it equals α̇ exactly, so the numbers
are those of `rotation_rate = "alpha-dot"` to round-off (the stroke averages to 1e-15; the
symmetrical pattern's mean rotational lift is zero to round-off, of either sign).
The traces (`*.csv`, `flapsweep trace`'s columns) are plotted as SD02 Fig. 3 in `fig3.png`: lift
(force along z_s) above drag (horizontal force against the direction of the stroke), one line per
term; the downstroke (φ decreasing, sweeping forward) is shaded.

**Stroke averages** (`summary.csv`):

{t}
**Beside the paper.** SD02 Fig. 3 shows measured forces beside the revised model for the same
three patterns and gives no table of numbers, so the comparison is of shape: as in the paper,
advanced rotation puts a rotational lift peak before each reversal that adds to the
translational lift at the end of the stroke and raises the mean; delayed rotation flips the wing
after the reversal, so the rotational force at the start of the stroke acts downward and the mean
lift falls; symmetrical rotation lies between. The added-mass force is largest at the reversals; its
mean lift (column "added mass" above) is not zero because the wing normal, along which it acts,
turns during the flip. What the model cannot show is wake capture (SD02 eq. 2,
Fig. 4): the measured peaks just after reversal that SD02 isolates as F_wc are absent here by
construction. Absolute force levels depend on our kinematics family (SD02 do not give the stroke
shape of the 2001 patterns in the seeds) and on the oil density (not given in SD02; 880 kg/m³
assumed), so they are not compared.
"#
    );
    out.text("README.md", &readme)?;
    Ok(())
}
