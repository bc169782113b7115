//! The papers reproduced: `flapsweep reproduce NAME` regenerates `results/NAME/` — its spec(s),
//! the sweep output, the CSV tables, the figures and a README that sets the paper's numbers
//! beside ours.
//!
//! Every sweep runs through the library's sweep engine on the f64 reference backend, so a
//! result regenerates bit for bit on any machine, with or without a GPU; `tests/reproduce.rs`
//! regenerates each into a temporary folder and compares it with what is committed.
//!
//! | name | paper | what |
//! |---|---|---|
//! | `sd2002-rotational-coefficient` | SD02 Fig. 2B–C, Table 1, eq. 7, 9, 12 | C_rot,exp from 171 constant-rotation trials |
//! | `sd2002-revised-model` | SD02 Fig. 3 | force traces by component, advanced / symmetrical / delayed rotation |
//! | `mfi-force-map` | MFI Figs. 3–5, 11 | two-actuator lift and thrust maps over phase × voltage |
//! | `cheng2010-damping` | CH10 Table 2, Fig. 7 | damping coefficients for kinematics A–G, linearity |

use crate::app::plot::{self, HeatMap, Lines};
use crate::backend::{BackendKind, Engine};
use crate::io::{self, Dtype, TableWriter};
use crate::spec::Spec;
use crate::sweep::{self, OnDeviceError};
use crate::table::ForceMap;
use plotters::style::RGBColor;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The reproducible results.
pub const NAMES: &[&str] = &[
    "sd2002-rotational-coefficient",
    "sd2002-revised-model",
    "mfi-force-map",
    "cheng2010-damping",
];

const SD02_TABLE1: &str =
    include_str!("../../../results/sd2002-rotational-coefficient/sd2002_table1.csv");
const CH10_TABLE1: &str =
    include_str!("../../../results/cheng2010-damping/cheng2010_table1_kinematics.csv");
const CH10_TABLE2: &str =
    include_str!("../../../results/cheng2010-damping/cheng2010_table2_damping.csv");

/// Regenerates result `name` into `dir` (created if missing). Returns the files written.
pub fn run(name: &str, dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Out {
        dir: dir.to_path_buf(),
        files: vec![],
    };
    match name {
        "sd2002-rotational-coefficient" => sd2002_rotational(&mut out)?,
        "sd2002-revised-model" => sd2002_revised(&mut out)?,
        "mfi-force-map" => mfi_force_map(&mut out)?,
        "cheng2010-damping" => cheng2010_damping(&mut out)?,
        _ => {
            return Err(format!(
                "reproduce: no result `{name}`; the results are: {}",
                NAMES.join(", ")
            ))
        }
    }
    Ok(out.files)
}

/// The output folder and what has been written to it.
struct Out {
    dir: PathBuf,
    files: Vec<PathBuf>,
}

impl Out {
    fn path(&mut self, name: &str) -> PathBuf {
        let p = self.dir.join(name);
        self.files.push(p.clone());
        p
    }

    fn text(&mut self, name: &str, text: &str) -> Result<(), String> {
        let p = self.path(name);
        io::write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// Writes a spec, sweeps it on the f64 reference and loads the map.
    fn sweep(&mut self, stem: &str, spec_text: &str) -> Result<ForceMap, String> {
        self.text(&format!("{stem}.toml"), spec_text)?;
        let spec = Spec::parse(spec_text, &format!("{stem}.toml"), &self.dir)
            .map_err(|e| e.to_string())?;
        let npy = self.path(&format!("{stem}.npy"));
        self.files.push(io::sidecar_path(&npy));
        let (mut engine, _) = Engine::open(BackendKind::Reference, None)?;
        let opts = sweep::Options {
            out: npy.clone(),
            force: true,
            resume: false,
            quiet: true,
            chunk_rows: None,
            on_device_error: OnDeviceError::Fail,
        };
        sweep::run(&spec, &mut engine, &opts, serde_json::Value::Null)?;
        ForceMap::load(&npy)
    }

    /// A CSV table: a header and rows of fields.
    fn csv(&mut self, name: &str, header: &[&str], rows: &[Vec<String>]) -> Result<(), String> {
        let mut w = csv::Writer::from_writer(vec![]);
        w.write_record(header).map_err(|e| e.to_string())?;
        for r in rows {
            w.write_record(r).map_err(|e| e.to_string())?;
        }
        let bytes = w.into_inner().map_err(|e| e.to_string())?;
        let p = self.path(name);
        io::write_atomic(&p, &bytes).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// A trace CSV (`flapsweep trace`'s columns) of a single-combination spec.
    fn trace(&mut self, stem: &str, spec_text: &str) -> Result<PathBuf, String> {
        self.text(&format!("{stem}.toml"), spec_text)?;
        let spec = Spec::parse(spec_text, &format!("{stem}.toml"), &self.dir)
            .map_err(|e| e.to_string())?;
        let rows = crate::backend::reference::trace(&spec, 0);
        let names: Vec<String> = crate::core::trace::TRACE_COLUMNS
            .iter()
            .map(|c| c.0.to_string())
            .collect();
        let units: Vec<String> = crate::core::trace::TRACE_COLUMNS
            .iter()
            .map(|c| c.1.to_string())
            .collect();
        let p = self.path(&format!("{stem}.csv"));
        self.files.push(io::sidecar_path(&p));
        let mut w = TableWriter::create(&p, &names, &units, rows.len() as u64, Dtype::F64)
            .map_err(|e| e.to_string())?;
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        w.write_f64(&flat).map_err(|e| e.to_string())?;
        w.finish(&serde_json::json!({"format": "flapsweep trace", "spec": spec_text}))
            .map_err(|e| e.to_string())?;
        Ok(p)
    }
}

/// Shortest round-trip text of a number.
fn num(v: f64) -> String {
    format!("{v}")
}

/// Least-squares line y = a x + b: (slope a, intercept b, r²).
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let syy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    (slope, my - slope * mx, r2)
}

/// Rows of a paper table (CSV with `#` comments): header and records.
fn paper_table(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn pct(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        format!("{:+.3}", ours - paper)
    } else {
        format!(
            "{:+.3} ({:+.0} %)",
            ours - paper,
            100.0 * (ours - paper) / paper.abs()
        )
    }
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);

/// A colour along a blue → orange ramp, for families of lines.
fn ramp(t: f64) -> RGBColor {
    let c = plot::viridis(0.1 + 0.8 * t);
    RGBColor(c.0, c.1, c.2)
}

// ---------------------------------------------------------------------------------------------
// SD02: the rotational coefficient from constant-rotation trials.

/// Trial length (s): the wing turns through α = ω·T, at most 1.52 rad (87°) at the fastest ω,
/// so α stays inside the 0–90° range the coefficient fits were measured for.
const SD02_TRIAL_S: f64 = 1.0;

fn sd2002_rotational(out: &mut Out) -> Result<(), String> {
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
    let _map = out.sweep("trials", &spec)?;
    let parsed = Spec::parse(&spec, "trials.toml", &out.dir).map_err(|e| e.to_string())?;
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
            title: "SD02 Fig. 2B: C_rot against the axis of rotation",
            x_label: "axis of rotation x̂0 (chord)",
            y_label: "C_rot,exp",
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
            title: "SD02 Fig. 2C: regression lines of C_rot,exp against x̂0",
            x_label: "axis of rotation x̂0 (chord)",
            y_label: "C_rot,exp",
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
    let _ = out.path("sd2002_table1.csv");
    let p = out.dir.join("sd2002_table1.csv");
    io::write_atomic(&p, SD02_TABLE1.as_bytes()).map_err(|e| e.to_string())?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// SD02 Fig. 3: the revised model's force traces.

fn sd2002_revised(out: &mut Out) -> Result<(), String> {
    let cases = [("advanced", 0.08), ("symmetrical", 0.0), ("delayed", -0.08)];
    let mut traces = vec![];
    let mut rows = vec![];
    for (name, phase) in cases {
        let spec = format!(
            r#"# SD02 Fig. 3, {name} rotation: the revised quasi-steady model (translational + rotational with
# C_rot = 1.55 + added mass, SD02 eq. 2 without wake capture), robofly in mineral oil, one wing.
# Kinematics: our smooth Sane–Dickinson family (src/kinematics.rs): stroke 160°, α_mid 40°,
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

// ---------------------------------------------------------------------------------------------
// MFI: two-actuator force maps.

/// The thorax inclination of MFI Fig. 5.
const MFI_TILT_DEG: f64 = 14.3;

fn mfi_force_map(out: &mut Out) -> Result<(), String> {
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

// ---------------------------------------------------------------------------------------------
// CH10: damping coefficients and their linearity.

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

fn cheng2010_damping(out: &mut Out) -> Result<(), String> {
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
        let at = |rates: [f64; 3]| -> Result<Vec<f64>, String> {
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
        let (sl, ic, r2) = linear_fit(&rates, &y);
        r2_min = r2_min.min(r2);
        let _ = writeln!(fig7, "| {} rotation, −3000 … 3000 deg/s at 212 Hz | slope {:.4e} N m/(deg/s) = −C of {:.2}×10⁻¹² N m s | r² = {:.6} |", names[j], sl, -sl.to_degrees() * 1e12, r2);
        let _ = ic;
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
at the centre of mass. Each set is swept over body rates {{0, ω_j}} about roll x_s, pitch y_s and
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
    for (name, text) in [
        ("cheng2010_table1_kinematics.csv", CH10_TABLE1),
        ("cheng2010_table2_damping.csv", CH10_TABLE2),
    ] {
        let p = out.dir.join(name);
        io::write_atomic(&p, text.as_bytes()).map_err(|e| e.to_string())?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The `flapsweep reproduce` command.

#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// The result: sd2002-rotational-coefficient, sd2002-revised-model, mfi-force-map,
    /// cheng2010-damping, or `all`.
    pub name: String,
    /// Write here instead of results/NAME (for `all`: results/ is replaced by this folder).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
}

pub fn cmd(a: ReproduceArgs) -> Result<(), String> {
    let names: Vec<&str> = if a.name == "all" {
        NAMES.to_vec()
    } else if NAMES.contains(&a.name.as_str()) {
        vec![a.name.as_str()]
    } else {
        return Err(format!(
            "reproduce: no result `{}`; the results are: {}, or all",
            a.name,
            NAMES.join(", ")
        ));
    };
    for n in names {
        let dir = match (&a.out_dir, a.name == "all") {
            (Some(d), true) => d.join(n),
            (Some(d), false) => d.clone(),
            (None, _) => Path::new("results").join(n),
        };
        let t = std::time::Instant::now();
        let files = run(n, &dir)?;
        println!(
            "{n}: wrote {} files to {} in {:.1} s",
            files.len(),
            dir.display(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
