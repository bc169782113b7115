//! `table export`: the generated C, compiled by the system C compiler with
//! `-std=c99 -Wall -Wextra -Werror -pedantic` into a small harness, gives the map's lookup
//! (`ForceMap::interpolate`, what `table query` prints) at 10⁴ random points of the box and at
//! every node, within a bound of f32 roundings (plus, for f16 and i16 tables, their reported
//! quantisation error); its Jacobian agrees with central differences of the interpolant inside
//! each cell; outside the box it clamps and says which axes. The surrogate's reported errors
//! are those of its compiled C, and a polynomial map is fitted exactly. A Zarr store exports as
//! its NPY file. The MAT file's arrays are the map's, in MATLAB's column-major order.

mod common;
use common::*;

use flapsweep::export::c::{self, Dtype};
use flapsweep::export::surrogate::Surrogate;
use flapsweep::export::{mat, HeldOut, Provenance, Selection, Source};
use flapsweep::table::ForceMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A 4-D grid (linear stroke amplitude and angle of attack, log-spaced frequency, unevenly
/// spaced rotation phase) × 2 force-coefficient sets, small enough for the reference.
const SPEC: &str = r#"
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = { from = 0.1, to = 0.4, steps = 4, spacing = "log" }
stroke_amplitude_deg = { from = 80, to = 160, steps = 5 }
alpha_mid_deg = { from = 20, to = 60, steps = 5 }
rotation_phase = [-0.1, 0.0, 0.05, 0.2]
[model]
translational = ["dickinson1999", "wang2004"]
rotational = "theory"
added_mass = true
[resolution]
time_samples = 16
blade_elements = 4
"#;

const QUANTITIES: [&str; 3] = ["lift_mean", "thrust_mean", "power_mean"];

/// The test map, swept once per test binary by the f64 reference.
fn map_path() -> &'static Path {
    static PATH: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("flapsweep-export-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("map.toml"), SPEC).unwrap();
        let spec = flapsweep::Spec::load(&dir.join("map.toml")).unwrap();
        let out = dir.join("map.npy");
        let reference = flapsweep::BackendChoice::new(flapsweep::BackendKind::Reference, None);
        flapsweep::Plan::sweep(flapsweep::SweepRequest::new(spec, out.clone(), reference))
            .map_err(flapsweep::Error::from)
            .and_then(|p| p.open_and_run())
            .unwrap();
        out
    })
}

fn source() -> Source {
    Source::load(map_path()).unwrap()
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The force-coefficient axis fixed at the set `name`.
fn coefficients(src: &Source, name: &str) -> (String, f64) {
    let k = src.map.axis_index("translational").unwrap();
    (
        "translational".into(),
        src.map.axes[k].parse_value(name).unwrap(),
    )
}

fn provenance(s: &Source) -> Provenance {
    Provenance::of(s, "flapsweep table export (test)")
}

/// A small deterministic generator of uniform numbers in [0, 1).
struct Uniform(u64);
impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The harness: reads points (D floats a line) from stdin, prints the status, out[Q] and
/// jacobian[Q][D] of `NAME_eval` for each.
fn harness(name: &str) -> String {
    let p = name.to_ascii_uppercase();
    format!(
        r#"#include <stdio.h>
#include "{name}.h"
int main(void)
{{
    float x[{p}_DIMS], out[{p}_QUANTITIES], jac[{p}_QUANTITIES][{p}_DIMS];
    for (;;) {{
        int k, q, status;
        for (k = 0; k < {p}_DIMS; k++) {{
            if (scanf("%f", &x[k]) != 1) {{
                return 0;
            }}
        }}
        status = {name}_eval(x, out, jac);
        printf("%d", status);
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            printf(" %.9g", out[q]);
        }}
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            for (k = 0; k < {p}_DIMS; k++) {{
                printf(" %.9g", jac[q][k]);
            }}
        }}
        printf("\n");
        /* The Jacobian may be NULL, and then the values are the same. */
        {{
            float again[{p}_QUANTITIES];
            {name}_eval(x, again, NULL);
            for (q = 0; q < {p}_QUANTITIES; q++) {{
                if (again[q] != out[q]) {{
                    return 3;
                }}
            }}
        }}
    }}
}}
"#
    )
}

/// Compiles `NAME.c` (written with its header into `dir`) with the harness, as the issue asks.
fn compile(dir: &Path, name: &str, header: &str, source: &str) -> PathBuf {
    std::fs::write(dir.join(format!("{name}.h")), header).unwrap();
    std::fs::write(dir.join(format!("{name}.c")), source).unwrap();
    std::fs::write(dir.join("harness.c"), harness(name)).unwrap();
    let exe = dir.join("harness");
    let o = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .arg(dir.join("harness.c"))
        .arg(dir.join(format!("{name}.c")))
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .output()
        .expect("the system C compiler `cc` runs");
    assert!(
        o.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    exe
}

/// One evaluation's answer.
struct Answer {
    status: u32,
    out: Vec<f64>,
    jac: Vec<f64>,
}

/// Runs the harness on `points` (each rounded to f32 as it is printed exactly).
fn run(exe: &Path, points: &[Vec<f32>], q: usize) -> Vec<Answer> {
    let input: String = points
        .iter()
        .map(|p| {
            p.iter()
                .map(|v| format!("{v:e}"))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        use std::io::Write;
        stdin.write_all(input.as_bytes()).unwrap();
    });
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(o.status.success(), "harness: {:?}", o.status);
    let text = String::from_utf8(o.stdout).unwrap();
    let answers: Vec<Answer> = text
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|w| w.parse().unwrap()).collect();
            let d = (v.len() - 1 - q) / q;
            Answer {
                status: v[0] as u32,
                out: v[1..1 + q].to_vec(),
                jac: v[1 + q..1 + q + q * d].to_vec(),
            }
        })
        .collect();
    assert_eq!(answers.len(), points.len());
    answers
}

fn f32s(p: &[f64]) -> Vec<f32> {
    p.iter().map(|v| *v as f32).collect()
}

fn widen(p: &[f32]) -> Vec<f64> {
    p.iter().map(|v| f64::from(*v)).collect()
}

/// The cell of `x` on a kept axis (as the lookup places it) and its coordinates c_i, c_{i+1}.
fn cell(a: &flapsweep::table::MapAxis, x: f64) -> (usize, f64, f64) {
    let c = |v: f64| if a.log { v.ln() } else { v };
    let i = a
        .values
        .partition_point(|n| *n <= x)
        .clamp(1, a.values.len() - 1)
        - 1;
    (i, c(a.values[i]), c(a.values[i + 1]))
}

/// The bound on |C − table query| for quantity magnitude `m` at `x` (inside the box), in
/// units of f32's ε·m, from the C's operations: the table's rounding (½); each of the D
/// reductions a + t·(b − a), |b − a| ≤ 2m (3); the decoding of a scaled table (2); and on each
/// axis the error δt of t = (u − c_i)·(1/w) in f32, times |b − a| ≤ 2m, where δt/ε ≈
/// (logf's ulp of |u| on a log axis + the stored node's rounding |f32(c_i) − c_i|/ε +
/// |u − c_i|)/w + 2 (the stored 1/w and the product). Then a factor 2 of margin.
fn f32_bound(sel: &Selection, x: &[f64], m: f64) -> f64 {
    let eps = f64::from(f32::EPSILON);
    let mut units = 0.5 + 3.0 * sel.axes.len() as f64 + 2.0;
    for (a, &v) in sel.axes.iter().zip(x) {
        let (_, c0, c1) = cell(a, v);
        let u = if a.log { v.ln() } else { v };
        let stored = (f64::from(c0 as f32) - c0).abs() / eps;
        let logf = if a.log { u.abs() } else { 0.0 };
        let dt = (logf + stored + (u - c0).abs()) / (c1 - c0) + 2.0;
        units += 2.0 * dt;
    }
    2.0 * units * eps * m
}

/// 10⁴ random points of the box (the C's box is the f32 of the map's ends, so a point is looked
/// up with `--clamp`: an end rounded to f32 may lie outside the map by a rounding) (uniform in c), every node, and points outside.
fn points(sel: &Selection, seed: u64) -> (Vec<Vec<f32>>, usize) {
    let mut u = Uniform(seed);
    let mut pts = vec![];
    for _ in 0..10_000 {
        pts.push(
            sel.axes
                .iter()
                .map(|a| {
                    let (lo, hi) = if a.log {
                        (a.lo().ln(), a.hi().ln())
                    } else {
                        (a.lo(), a.hi())
                    };
                    let c = lo + u.next() * (hi - lo);
                    (if a.log { c.exp() } else { c }) as f32
                })
                .collect(),
        );
    }
    for r in 0..sel.nodes() {
        pts.push(f32s(&sel.node_point(r)));
    }
    let inside = pts.len();
    // Outside: one axis beyond an end (or NaN), the others inside.
    for i in 0..200 {
        let mut p = pts[i].clone();
        let k = i % sel.axes.len();
        let a = &sel.axes[k];
        p[k] = match i % 3 {
            0 => (a.lo() - 0.5 * (a.hi() - a.lo()) * u.next() - 1e-3 * a.lo().abs()) as f32,
            1 => (a.hi() + 0.5 * (a.hi() - a.lo()) * u.next() + 1e-3 * a.hi().abs()) as f32,
            _ => f32::NAN,
        };
        if a.log && p[k] <= 0.0 {
            p[k] = (a.lo() * 0.5) as f32;
        }
        pts.push(p);
    }
    (pts, inside)
}

/// The C table of `sel` in `dtype` holds the map's lookup: values everywhere in the box, the
/// Jacobian inside cells, the clamping outside.
fn check_table(src: &Source, sel: &Selection, dtype: Dtype, tag: &str) {
    let dir = TempDir::new(tag);
    let name = format!("map_{tag}");
    let g = c::generate(sel, dtype, &name, &provenance(src)).unwrap();
    let exe = compile(dir.path(), &name, &g.header, &g.source);
    let q = sel.quantities.len();
    let d = sel.axes.len();
    let (pts, inside) = points(sel, 7 + dtype as u64);
    let answers = run(&exe, &pts, q);
    let m = &g.encoded.magnitude;
    let mut worst = vec![0.0f64; q];
    // The largest |C − table query| in units of f32's ε times the quantity's magnitude.
    let mut worst_eps = vec![0.0f64; q];
    for (i, (p, a)) in pts.iter().zip(&answers).enumerate() {
        let x = widen(p);
        if i < inside {
            assert_eq!(a.status, 0, "{tag}: {x:?} is inside the box");
            let want = sel.lookup(&src.map, &x, true).unwrap();
            for j in 0..q {
                let tol = g.encoded.error[j] + f32_bound(sel, &x, m[j]);
                let err = (a.out[j] - want[j]).abs();
                worst[j] = worst[j].max(err / tol);
                worst_eps[j] = worst_eps[j].max(err / (f64::from(f32::EPSILON) * m[j]));
                assert!(
                    err <= tol,
                    "{tag} {}: C {} vs table query {} at {x:?} (|diff| {err:e} > {tol:e})",
                    sel.quantities[j].0,
                    a.out[j],
                    want[j]
                );
            }
        } else {
            // Clamped: the value at the nearest end (NaN: the lower end), the axis flagged,
            // its Jacobian column 0.
            let k = (i - inside) % d;
            assert_eq!(a.status, 1 << k, "{tag}: axis {k} of {x:?} is outside");
            let mut xc = x.clone();
            let ax = &sel.axes[k];
            xc[k] = if x[k].is_nan() || x[k] < ax.lo() {
                ax.lo()
            } else {
                ax.hi()
            };
            let want = sel.lookup(&src.map, &xc, true).unwrap();
            for j in 0..q {
                let tol = g.encoded.error[j] + f32_bound(sel, &xc, m[j]);
                assert!((a.out[j] - want[j]).abs() <= tol, "{tag}: clamped {x:?}");
                assert_eq!(a.jac[j * d + k], 0.0, "{tag}: clamped axis's Jacobian");
            }
        }
    }
    println!(
        "{tag}: worst |C − table query| per quantity: {worst:.3?} of the bound, {worst_eps:.2?} ε·max|value|"
    );
    check_jacobian(src, sel, &g.encoded.error, &exe, tag);
}

/// Inside random cells (t ∈ [0.1, 0.9] on every axis) the C's Jacobian is the central
/// difference of the map's interpolant (in f64, steps of 10⁻³ of the cell), within 10⁻⁴ of the
/// largest slope the cell allows plus what quantisation can change.
fn check_jacobian(src: &Source, sel: &Selection, qerr: &[f64], exe: &Path, tag: &str) {
    let mut u = Uniform(99);
    let d = sel.axes.len();
    let q = sel.quantities.len();
    let mut pts = vec![];
    for _ in 0..500 {
        pts.push(
            sel.axes
                .iter()
                .map(|a| {
                    let i = (u.next() * (a.values.len() - 1) as f64) as usize;
                    let t = 0.1 + 0.8 * u.next();
                    let (c0, c1) = if a.log {
                        (a.values[i].ln(), a.values[i + 1].ln())
                    } else {
                        (a.values[i], a.values[i + 1])
                    };
                    let c = c0 + t * (c1 - c0);
                    (if a.log { c.exp() } else { c }) as f32
                })
                .collect::<Vec<f32>>(),
        );
    }
    let answers = run(exe, &pts, q);
    for (p, a) in pts.iter().zip(&answers) {
        let x = widen(p);
        for k in 0..d {
            let ax = &sel.axes[k];
            let (i, c0, c1) = cell(ax, x[k]);
            let h = 1e-3 * (ax.values[i + 1] - ax.values[i]);
            let (mut up, mut down) = (x.clone(), x.clone());
            up[k] += h;
            down[k] -= h;
            let (fu, fd) = (
                sel.lookup(&src.map, &up, false).unwrap(),
                sel.lookup(&src.map, &down, false).unwrap(),
            );
            let dtdx = if ax.log {
                1.0 / (x[k] * (c1 - c0))
            } else {
                1.0 / (c1 - c0)
            };
            for j in 0..q {
                let cd = (fu[j] - fd[j]) / (2.0 * h);
                let m = sel.values.chunks(q).fold(0.0f64, |m, r| m.max(r[j].abs()));
                let tol = (1e-4 * 2.0 * m + 2.0 * qerr[j]) * dtdx.abs();
                let got = a.jac[j * d + k];
                assert!(
                    (got - cd).abs() <= tol,
                    "{tag} d{}/d{}: C {got} vs central difference {cd} at {x:?} (tol {tol:e})",
                    sel.quantities[j].0,
                    ax.name
                );
            }
        }
    }
}

/// Every kept axis (the coefficient set fixed), f32: the lookup of `table query`.
#[test]
fn f32_table_is_the_lookup_of_table_query() {
    let src = source();
    let at = vec![coefficients(&src, "wang2004")];
    let sel = Selection::new(&src.map, &names(&QUANTITIES), None, &at).unwrap();
    assert_eq!(sel.axes.len(), 4, "frequency, amplitude, angle, phase");
    check_table(&src, &sel, Dtype::F32, "f32");
}

/// A slice: two axes kept, the frequency fixed between nodes and the phase at a node; the
/// selection's interpolation is the map's at the fixed values (multilinear is a tensor
/// product), so the C is compared with `table query` of the full map.
#[test]
fn a_slice_at_fixed_values_is_the_lookup_with_those_values() {
    let src = source();
    let at = vec![
        coefficients(&src, "dickinson1999"),
        ("frequency_hz".to_string(), 0.17),
        ("rotation_phase".to_string(), 0.05),
    ];
    let keep = names(&["alpha_mid_deg", "stroke_amplitude_deg"]);
    let sel = Selection::new(&src.map, &names(&["lift_mean"]), Some(&keep), &at).unwrap();
    let kept: Vec<&str> = sel.axes.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(kept, ["stroke_amplitude_deg", "alpha_mid_deg"], "map order");
    check_table(&src, &sel, Dtype::F32, "slice");
}

/// Half-precision and scaled 16-bit tables: within their reported quantisation error, which
/// is that of half's 11 and i16's 16 bits (and not 0: the tables are quantised).
#[test]
fn f16_and_i16_tables_hold_within_their_reported_error() {
    let src = source();
    let at = vec![coefficients(&src, "wang2004")];
    let sel = Selection::new(&src.map, &names(&QUANTITIES), None, &at).unwrap();
    for (dtype, bits) in [(Dtype::F16, 11), (Dtype::I16, 16)] {
        let e = c::encode(&sel, dtype);
        for j in 0..QUANTITIES.len() {
            let rel = e.error[j] / e.magnitude[j];
            assert!(
                rel > 0.0 && rel <= 2f64.powi(-bits + 1),
                "{dtype:?}: {rel:e}"
            );
        }
        check_table(&src, &sel, dtype, dtype.name());
    }
}

/// The surrogate's errors, as reported (printed, in the JSON and the C's comment), are the
/// errors its compiled C makes at the nodes and at the held-out cell centres, which are the
/// model's own values; its Jacobian is the derivative of its values.
#[test]
fn surrogate_reports_the_errors_its_c_makes() {
    let src = source();
    let at = vec![coefficients(&src, "wang2004")];
    let sel = Selection::new(&src.map, &names(&QUANTITIES), None, &at).unwrap();
    let s = Surrogate::fit(&src, &sel, 2).unwrap();
    assert_eq!(s.held_out, HeldOut::Model);
    assert_eq!(s.exponents.len(), 15, "C(2 + 4, 4) terms");
    let dir = TempDir::new("surrogate");
    let (h, cfile) = s.c_files("fit2", &sel, &provenance(&src));
    let exe = compile(dir.path(), "fit2", &h, &cfile);
    let q = sel.quantities.len();
    let d = sel.axes.len();
    let nodes: Vec<Vec<f64>> = (0..sel.nodes()).map(|r| sel.node_point(r)).collect();
    let centres = sel.cell_centres(flapsweep::export::surrogate::MAX_HELD_OUT);
    let (truth, how) = flapsweep::export::model_values(&src, &sel, &centres).unwrap();
    assert_eq!(how, HeldOut::Model);
    for (pts, truth, reported, what) in [
        (&nodes, &sel.values, &s.node_errors, "nodes"),
        (&centres, &truth, &s.held_out_errors, "held out"),
    ] {
        let answers = run(&exe, &pts.iter().map(|p| f32s(p)).collect::<Vec<_>>(), q);
        for j in 0..q {
            let diffs: Vec<f64> = answers
                .iter()
                .enumerate()
                .map(|(i, a)| a.out[j] - truth[i * q + j])
                .collect();
            let rms = (diffs.iter().map(|v| v * v).sum::<f64>() / diffs.len() as f64).sqrt();
            let max = diffs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let r = reported[j];
            assert!(r.max > 0.0, "a quadratic does not fit the model exactly");
            for (c, rep) in [(rms, r.rms), (max, r.max)] {
                assert!(
                    (c - rep).abs() <= 1e-6 * rep + 1e-9 * s.magnitude[j],
                    "{what} {}: C's error {c:e}, reported {rep:e}",
                    sel.quantities[j].0
                );
            }
        }
    }
    // The analytic Jacobian against central differences of the C's own values (f32 values,
    // steps of 10⁻³ of the box, exact for a quadratic but for rounding).
    let mut u = Uniform(5);
    for _ in 0..50 {
        let x: Vec<f64> = sel
            .axes
            .iter()
            .map(|a| a.lo() + (0.1 + 0.8 * u.next()) * (a.hi() - a.lo()))
            .collect();
        let base = run(&exe, &[f32s(&x)], q).remove(0);
        for k in 0..d {
            let a = &sel.axes[k];
            let h = 1e-2 * (a.hi() - a.lo());
            let (mut up, mut down) = (x.clone(), x.clone());
            up[k] += h;
            down[k] -= h;
            let ans = run(&exe, &[f32s(&up), f32s(&down)], q);
            let (xu, xd) = (f64::from(up[k] as f32), f64::from(down[k] as f32));
            for j in 0..q {
                let cd = (ans[0].out[j] - ans[1].out[j]) / (xu - xd);
                let scale = s.magnitude[j] / (a.hi() - a.lo());
                let tol = 2e-3 * scale + if a.log { 0.05 * cd.abs() } else { 0.0 };
                assert!(
                    (base.jac[j * d + k] - cd).abs() <= tol,
                    "surrogate d{}/d{}: {} vs {cd}",
                    sel.quantities[j].0,
                    a.name,
                    base.jac[j * d + k]
                );
            }
        }
    }
}

/// A map whose values are a quadratic in the scaled axes is fitted exactly by degree 2 (to
/// f32 rounding), and not by degree 1.
#[test]
fn a_quadratic_map_is_fitted_exactly() {
    let mut src = source();
    let map = &src.map;
    let lift = map.column_index("lift_mean").unwrap();
    let mut data = map.data.clone();
    let w = map.width();
    for r in 0..map.rows() {
        let row = &mut data[r * w..(r + 1) * w];
        // frequency (log), amplitude, angle: axes 0, 1, 2 of the spec order.
        let (f, amp, alpha) = (row[0].ln(), row[1], row[2]);
        row[lift] = 1.0 + 0.5 * f - 0.25 * f * f + 0.01 * amp * alpha / 100.0 + 1e-4 * amp * amp;
    }
    let names_axes = map.axes.iter().map(|a| a.name.clone()).collect::<Vec<_>>();
    assert_eq!(
        names_axes[..3],
        ["frequency_hz", "stroke_amplitude_deg", "alpha_mid_deg"]
    );
    src.map = ForceMap::new(map.axes.clone(), map.columns.clone(), data).unwrap();
    let at = vec![
        coefficients(&src, "dickinson1999"),
        ("rotation_phase".to_string(), 0.0),
    ];
    let sel = Selection::new(&src.map, &names(&["lift_mean"]), None, &at).unwrap();
    let m = Surrogate::fit(&src, &sel, 2).unwrap();
    assert!(
        m.node_errors[0].max <= 1e-5 * m.magnitude[0],
        "{:?}",
        m.node_errors
    );
    let l = Surrogate::fit(&src, &sel, 1).unwrap();
    assert!(
        l.node_errors[0].max > 1e-3 * l.magnitude[0],
        "{:?}",
        l.node_errors
    );
}

/// A minimal reader of the MAT v5 file's double arrays: name → (dims, values).
fn read_mat_doubles(bytes: &[u8]) -> std::collections::BTreeMap<String, (Vec<usize>, Vec<f64>)> {
    let u32at = |b: &[u8], i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
    assert_eq!(&bytes[126..128], b"IM");
    assert_eq!(u16::from_le_bytes([bytes[124], bytes[125]]), 0x0100);
    let mut out = std::collections::BTreeMap::new();
    let mut i = 128;
    while i < bytes.len() {
        let (ty, n) = (u32at(bytes, i), u32at(bytes, i + 4) as usize);
        assert_eq!(ty, 14, "top-level elements are matrices");
        let m = &bytes[i + 8..i + 8 + n];
        let class = u32at(m, 8) & 0xff;
        let nd = u32at(m, 20) as usize / 4;
        let dims: Vec<usize> = (0..nd).map(|k| u32at(m, 24 + 4 * k) as usize).collect();
        let at = 24 + (4 * nd).div_ceil(8) * 8;
        let name_len = u32at(m, at + 4) as usize;
        let name = String::from_utf8(m[at + 8..at + 8 + name_len].to_vec()).unwrap();
        let data = at + 8 + name_len.div_ceil(8) * 8;
        if class == 6 {
            assert_eq!(u32at(m, data), 9, "{name}: miDOUBLE");
            let count = u32at(m, data + 4) as usize / 8;
            let v = (0..count)
                .map(|k| {
                    f64::from_le_bytes(m[data + 8 + 8 * k..data + 16 + 8 * k].try_into().unwrap())
                })
                .collect();
            out.insert(name, (dims, v));
        }
        i += 8 + n.div_ceil(8) * 8;
    }
    out
}

/// Every quantity is an array over the kept axes with the map's values in column-major order
/// (element (i1, …, iD) = the map's node), every axis a vector of its nodes.
#[test]
fn mat_arrays_are_the_map_in_column_major_order() {
    let src = source();
    let at = vec![coefficients(&src, "wang2004")];
    let sel = Selection::new(&src.map, &names(&QUANTITIES), None, &at).unwrap();
    let bytes = mat::write(&sel, &provenance(&src)).unwrap();
    let vars = read_mat_doubles(&bytes);
    for a in &sel.axes {
        assert_eq!(vars[&a.name], (vec![a.values.len(), 1], a.values.clone()));
    }
    let dims = sel.dims();
    let strides = sel.strides();
    for (j, q) in QUANTITIES.iter().enumerate() {
        let (d, v) = &vars[*q];
        assert_eq!(d, &dims);
        // Column-major: the first index fastest.
        let mut idx = vec![0usize; dims.len()];
        for value in v {
            let r: usize = idx.iter().zip(&strides).map(|(i, s)| i * s).sum();
            let node = sel.node_point(r);
            let want = src.map.interpolate(&sel.map_point(&node), false).unwrap();
            assert_eq!(
                *value,
                want[src.map.column_index(q).unwrap()],
                "{q} at {idx:?}"
            );
            for (k, i) in idx.iter_mut().enumerate() {
                *i += 1;
                if *i < dims[k] {
                    break;
                }
                *i = 0;
            }
        }
        assert_eq!(v.len(), sel.nodes(), "{q}: {j}");
    }
    let logs = &vars["log_axes"].1;
    assert_eq!(
        logs,
        &sel.axes
            .iter()
            .map(|a| a.log as u8 as f64)
            .collect::<Vec<_>>()
    );
}

/// The command line writes the files it names, and they compile.
#[test]
fn the_command_writes_c_that_compiles() {
    let dir = TempDir::new("export-cli");
    let map = map_path().display().to_string();
    let out = run_ok(
        dir.path(),
        &[
            "table",
            "export",
            &map,
            "--format",
            "c",
            "--dtype",
            "i16",
            "--quantities",
            "lift_mean,power_mean",
            "--at",
            "translational=wang2004",
            "--out",
            "lift_map",
        ],
    );
    assert!(out.contains("lift_map.h, lift_map.c"), "{out}");
    assert!(out.contains("max quantisation error"), "{out}");
    let h = std::fs::read_to_string(dir.join("lift_map.h")).unwrap();
    assert!(h.contains("Command:  flapsweep table export"), "{h}");
    assert!(h.contains("lift_mean [N]"), "units in the comment");
    assert!(h.contains("frequency_hz [Hz]") && h.contains("log (interpolated in ln x)"));
    assert!(h.contains("[kinematics]"), "the spec in the comment");
    let c = std::fs::read_to_string(dir.join("lift_map.c")).unwrap();
    compile(dir.path(), "lift_map", &h, &c);
    // Only floorf and logf from libm.
    for f in ["sqrtf", "expf", "powf", "fabsf", "malloc"] {
        assert!(!c.contains(f), "{f} in the C");
    }
    // The surrogate's JSON records the errors it printed.
    let out = run_ok(
        dir.path(),
        &[
            "table",
            "export",
            &map,
            "--format",
            "surrogate",
            "--degree",
            "2",
            "--quantities",
            "lift_mean",
            "--at",
            "translational=wang2004",
            "--out",
            "fit",
        ],
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap();
    let rms = j["errors"]["held_out"]["lift_mean"]["rms"]
        .as_f64()
        .unwrap();
    assert!(out.contains(&format!("held out {rms:.3e}")), "{out}");
    assert_eq!(j["exponents"].as_array().unwrap().len(), 15);
}

/// A Zarr store of the same sweep exports the same selection as its NPY file.
#[test]
fn a_zarr_store_exports_as_its_npy_file() {
    let dir = TempDir::new("export-zarr");
    std::fs::write(dir.join("map.toml"), SPEC).unwrap();
    let spec = flapsweep::Spec::load(&dir.join("map.toml")).unwrap();
    let out = dir.join("map.zarr");
    let reference = flapsweep::BackendChoice::new(flapsweep::BackendKind::Reference, None);
    flapsweep::Plan::sweep(flapsweep::SweepRequest::new(spec, out.clone(), reference))
        .map_err(flapsweep::Error::from)
        .and_then(|p| p.open_and_run())
        .unwrap();
    let (npy, zarr) = (source(), Source::load(&out).unwrap());
    assert_eq!(npy.sidecar.spec, zarr.sidecar.spec);
    let at = vec![coefficients(&npy, "wang2004")];
    let a = Selection::new(&npy.map, &names(&QUANTITIES), None, &at).unwrap();
    let b = Selection::new(&zarr.map, &names(&QUANTITIES), None, &at).unwrap();
    assert_eq!(a.values, b.values);
    assert_eq!(a.axes, b.axes);
}
