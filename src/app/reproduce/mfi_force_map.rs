//! MFI Figs. 3–5 and 11: the two-actuator lift and thrust maps over actuator phase × voltage.

use super::common::{num, BLUE, RED};
use super::Out;
use crate::app::plot::{self, HeatMap, Lines};
use crate::table::ForceMap;

/// The thorax inclination of MFI Fig. 5.
const MFI_TILT_DEG: f64 = 14.3;

pub(super) fn run(out: &mut Out) -> Result<(), String> {
    let spec = r#"# MFI force maps (MFI Figs. 3-4): the two-actuator drive over actuator phase −60 … 60° ×
# peak-to-peak voltage 12 … 84 V at the nominal 139 Hz, MFI wing (MFI eq. 9) in air, one wing.
# Transmission assumed (the thorax of MFI ref. 11 is not given): stroke φ = 1.4°/V × mean
# actuator volt (MFI: ≈1.4°/V), rotation ψ = 2.5°/V × differential volt (assumed).
# Regenerate: flapsweep reproduce mfi-force-map
[wing]
preset = "mfi"
[fluid]
density_kg_m3 = 1.225
kinematic_viscosity_m2_s = 1.5e-5
[kinematics]
family = "two-actuator"
frequency_hz = 139
actuator_phase_deg = { from = -60, to = 60, step = 5 }
voltage_pp_v = { from = 12, to = 84, step = 6 }
stroke_gain_deg_per_v = 1.4
rotation_gain_deg_per_v = 2.5
[model]
translational = "dickinson1999"
rotational = "theory"
axis = 0.25
added_mass = true
wings = 1
[resolution]
time_samples = 128
blade_elements = 24
"#;
    let map = out.sweep("force-map", spec)?;
    let (lc, tc) = (
        map.column_index("lift_mean")?,
        map.column_index("thrust_mean")?,
    );
    let peak = map.column_index("force_peak")?;
    // Zero phase: pure flapping (ψ ≡ 0) must give zero mean lift and zero net thrust.
    let mut zero_rows = vec![];
    for v in &map.axes[map.axis_index("voltage_pp_v")?].values {
        let row = map.query(
            &[
                ("actuator_phase_deg".into(), 0.0),
                ("voltage_pp_v".into(), *v),
            ],
            false,
        )?;
        let scale = row[peak].max(1e-300);
        if row[lc].abs() > 1e-9 * scale || row[tc].abs() > 1e-9 * scale {
            return Err(format!(
                "mfi-force-map: at zero phase and {v} V pure flapping gives lift {:e} N, thrust {:e} N (peak force {:e} N): not zero",
                row[lc], row[tc], row[peak]
            ));
        }
        zero_rows.push(vec![num(*v), num(row[lc]), num(row[tc]), num(row[peak])]);
    }
    out.csv(
        "zero_phase.csv",
        &[
            "voltage_pp_v",
            "lift_mean_N",
            "thrust_mean_N",
            "force_peak_N",
        ],
        &zero_rows,
    )?;
    // The map as a table, and re-oriented by 14.3° (MFI Fig. 5): the thorax tilted back so that
    // the force is rotated in the x_s–z_s plane, lift' = L cos β + T sin β, thrust' = T cos β − L sin β.
    let (cb, sb) = (
        MFI_TILT_DEG.to_radians().cos(),
        MFI_TILT_DEG.to_radians().sin(),
    );
    let phases = map.axes[map.axis_index("actuator_phase_deg")?]
        .values
        .clone();
    let volts = map.axes[map.axis_index("voltage_pp_v")?].values.clone();
    let mut rows = vec![];
    let mut tilted = map.clone();
    let w = map.width();
    for (i, r) in map.data.chunks_exact(w).enumerate() {
        let (l, t) = (r[lc], r[tc]);
        let (l2, t2) = (l * cb + t * sb, t * cb - l * sb);
        tilted.data[i * w + lc] = l2;
        tilted.data[i * w + tc] = t2;
        rows.push(vec![num(r[0]), num(r[1]), num(l), num(t), num(l2), num(t2)]);
    }
    out.csv(
        "force_map.csv",
        &[
            "actuator_phase_deg",
            "voltage_pp_v",
            "lift_mean_N",
            "thrust_mean_N",
            "lift_tilted_N",
            "thrust_tilted_N",
        ],
        &rows,
    )?;
    // The ideal drive's thrust is zero to round-off everywhere (see the README): a heat map of
    // round-off would mislead, so Fig. 4 is drawn only if the map has thrust.
    let lmax = map
        .data
        .chunks_exact(w)
        .fold(0.0f64, |a, r| a.max(r[lc].abs()));
    let tmax = map
        .data
        .chunks_exact(w)
        .fold(0.0f64, |a, r| a.max(r[tc].abs()));
    let has_thrust = tmax > 1e-9 * lmax;
    let mut figs = vec![
        (
            &map,
            "lift_mean",
            "fig3_lift.png",
            "MFI Fig. 3: mean lift, 139 Hz",
        ),
        (
            &tilted,
            "lift_mean",
            "fig5a_lift_tilted.png",
            "MFI Fig. 5a: mean lift, thorax inclined 14.3°",
        ),
        (
            &tilted,
            "thrust_mean",
            "fig5b_thrust_tilted.png",
            "MFI Fig. 5b: mean thrust, thorax inclined 14.3°",
        ),
    ];
    if has_thrust {
        figs.push((
            &map,
            "thrust_mean",
            "fig4_thrust.png",
            "MFI Fig. 4: mean thrust, 139 Hz",
        ));
    }
    for (m, z, file, title) in figs {
        plot::heatmap(
            &HeatMap {
                map: m,
                x: "actuator_phase_deg",
                y: "voltage_pp_v",
                z,
                at: &[],
                title: Some(title.into()),
                levels: None,
            },
            &out.path(file),
        )?;
    }
    // MFI Fig. 11: mean lift and thrust against phase at 84 V.
    let mut series = vec![];
    let mut fig11 = vec![];
    for p in &phases {
        let r = map.query(
            &[
                ("actuator_phase_deg".into(), *p),
                ("voltage_pp_v".into(), 84.0),
            ],
            false,
        )?;
        fig11.push(vec![num(*p), num(r[lc]), num(r[tc])]);
    }
    let col = |k: usize| -> Vec<(f64, f64)> {
        fig11
            .iter()
            .map(|r| (r[0].parse().unwrap(), r[k].parse::<f64>().unwrap() * 1e3))
            .collect()
    };
    series.push(("mean lift".to_string(), col(1), BLUE, false, false));
    series.push(("mean thrust".to_string(), col(2), RED, false, false));
    out.csv(
        "fig11.csv",
        &["actuator_phase_deg", "lift_mean_N", "thrust_mean_N"],
        &fig11,
    )?;
    plot::lines(
        &Lines {
            title: "MFI Fig. 11: mean forces against actuator phase, 84 V, 139 Hz",
            x_label: "actuator phase (deg)",
            y_label: "force (mN)",
            series,
        },
        &out.path("fig11.png"),
    )?;
    // Symmetry of the lift map in the phase: lift(−Δ) against −lift(Δ).
    let mut asym = 0.0f64;
    for v in &volts {
        for p in &phases {
            let a = map.query(
                &[
                    ("actuator_phase_deg".into(), *p),
                    ("voltage_pp_v".into(), *v),
                ],
                false,
            )?[lc];
            let b = map.query(
                &[
                    ("actuator_phase_deg".into(), -*p),
                    ("voltage_pp_v".into(), *v),
                ],
                false,
            )?[lc];
            asym = asym.max((a + b).abs() / lmax);
        }
    }
    // Extremes for the README.
    let ext = |m: &ForceMap, c: usize| {
        let mut best = (f64::NEG_INFINITY, 0.0, 0.0, f64::INFINITY, 0.0, 0.0);
        for r in m.data.chunks_exact(w) {
            if r[c] > best.0 {
                best = (r[c], r[0], r[1], best.3, best.4, best.5);
            }
            if r[c] < best.3 {
                best = (best.0, best.1, best.2, r[c], r[0], r[1]);
            }
        }
        best
    };
    let (l, l2, t2) = (ext(&map, lc), ext(&tilted, lc), ext(&tilted, tc));
    // MFI §III-C, Fig. 11: the ideal drive's largest mean lift (378 μN at 23° lag, 84 V).
    let (fig11_lift, fig11_phase) = fig11
        .iter()
        .map(|r| (r[1].parse::<f64>().unwrap(), r[0].parse::<f64>().unwrap()))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |a, b| if b.0 > a.0 { b } else { a },
        );
    let fig11_thrust = fig11
        .iter()
        .map(|r| r[2].parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    let paper_table = format!(
        "| number | MFI | ours | difference |\n|---|---|---|---|\n\
| largest mean lift, ideal sinusoidal drive, 84 V (§III-C, Fig. 11) | 378 μN at 23° lag | {:.0} μN at {}° (5° grid) | {:+.1} % |\n\
| mean thrust, ideal drive (Fig. 11) | < 9 μN, \"ripple … an artifact\" | largest {:.1e} N | zero by the half-stroke symmetry |\n\
| measured lift at 84 V over the phases (Fig. 3, with wake capture and the real thorax) | 135 … 169 μN | — | not modelled: a measurement |\n",
        fig11_lift * 1e6,
        fig11_phase,
        (fig11_lift * 1e6 / 378.0 - 1.0) * 100.0,
        fig11_thrust
    );
    let fmt = |e: (f64, f64, f64, f64, f64, f64)| {
        format!(
            "max {:.3} mN at {}°, {} V; min {:.3} mN at {}°, {} V",
            e.0 * 1e3,
            e.1,
            e.2,
            e.3 * 1e3,
            e.4,
            e.5
        )
    };
    let readme = format!(
        r#"# MFI force maps: two-actuator lift and thrust (Figs. 3–5, 11)

Regenerate with `flapsweep reproduce mfi-force-map`.

**What ran.** `force-map.toml` (25 phases × 13 voltages = 325 combinations, f64 reference,
`force-map.npy` + `.json`): the MFI wing (MFI eq. 9, with the minus sign the text lost) in air
(ρ = 1.225 kg/m³), one wing, at the nominal 139 Hz, driven by the ideal two-actuator model:
v1 = (V/2) cos 2πnt, v2 = (V/2) cos(2πnt − Δ), actuator phase Δ from −60° to 60° in 5° steps and
peak-to-peak voltage V from 12 to 84 V in 6 V steps (Figs. 3–4 layout). Revised quasi-steady model:
translational (SD02 eq. 5–6), rotational with C_rot = π(0.75 − x̂0) at x̂0 = 0.25, added mass.

**Transmission assumed.** MFI's thorax (its ref. 11) is not given, so the map from actuator
volts to wing angles is linear and stated: stroke φ = 1.4 °/V × (v1 + v2)/2 (MFI's ≈ 1.4 °/V
flapping gain) and rotation ψ = 2.5 °/V × (v2 − v1) (our assumption: at 84 V and ±60° it gives a
rotation amplitude of 2.5 × 84 × sin 30° = 105° peak to peak). The absolute levels and the
shape of the maps follow from that choice; a different rotation gain rescales the phase axis.

**Zero phase.** At Δ = 0 the drive is pure flapping (ψ ≡ 0, the wing vertical): the mean lift
and the net thrust vanish — checked for every voltage (|F| < 10⁻⁹ of the peak force; it is an
error of `reproduce` otherwise), listed in `zero_phase.csv`.

**Results** (`force_map.csv`, figures `fig3_lift.png`, `fig5a_lift_tilted.png`,
`fig5b_thrust_tilted.png`, `fig11.png` + `fig11.csv` at 84 V):

| map | ours |
|---|---|
| lift (Fig. 3) | {ml} |
| thrust (Fig. 4) | largest |thrust| {tmax:.1e} N against largest |lift| {lmax:.3e} N: zero to round-off |
| lift, inclined 14.3° (Fig. 5a) | {ml2} |
| thrust, inclined 14.3° (Fig. 5b) | {mt2} |

{paper_table}
**Beside the paper.** MFI gives its maps as contour figures without a table of numbers, so the
comparison is of shape, and here the ideal two-actuator model parts from the measured thorax in
one clear way. Mean lift grows with voltage and changes sign with the phase: it is nearly
antisymmetric in Δ (|lift(Δ) + lift(−Δ)| ≤ {asym:.1e} of the largest lift; the remainder comes
from the rotation axis at x̂0 = 0.25 and the added mass), with its extremes near ±30° and 84 V.
**The thrust is zero everywhere**, not only at Δ = 0: with both angles pure sinusoids at the
flapping frequency (φ from v1 + v2, ψ from v2 − v1), every upstroke is the mirror image of the
downstroke (φ(t + T/2) = −φ(t), ψ(t + T/2) = −ψ(t)), so the forward forces of the two half
strokes cancel for any phase and voltage. MFI's measured thrust ("only positive" at 84 V, so that
the thorax must be inclined by 14.3° to point the zero-phase force vertically) therefore comes
from what the linear transmission leaves out — harmonics and asymmetries of the real thorax
(their ref. 11), which would appear here as a stroke or rotation offset or a second harmonic.
Fig. 4 is not drawn (a map of round-off); the inclined maps of Fig. 5 are drawn from our maps
rotated by 14.3° in the x_s–z_s plane (lift' = L cos β + T sin β, thrust' = T cos β − L sin β),
so Fig. 5b is −sin 14.3° × our lift map: this rotation is a stated operation, not a reproduced
measurement. The zero-phase condition (zero mean lift, zero net thrust for pure flapping) holds.
"#,
        ml = fmt(l),
        tmax = tmax,
        lmax = lmax,
        asym = asym,
        ml2 = fmt(l2),
        mt2 = fmt(t2),
    );
    out.text("README.md", &readme)?;
    Ok(())
}
