//! `flapsweep sensitivity` on the model: the first-order indices of a 2-parameter spec against
//! brute force from a dense grid (S1_i = Var(E[Y | X_i]) / Var(Y) by the midpoint rule), and the
//! command's table and JSON. Ishigami's analytic indices are checked beside the estimator
//! (`src/reduce/sensitivity.rs`).

mod common;

use common::{run_in, stderr, TempDir};
use flapsweep::backend::choice::Choice;
use flapsweep::backend::{row, row_width, Kind};
use flapsweep::core::model::QUANTITIES;
use flapsweep::plan::{Plan, SensitivityRequest};
use flapsweep::reduce::sensitivity;

const SPEC: &str = r#"[wing]
preset = "robofly"

[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4

[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = { from = 60, to = 180, steps = 2 }
alpha_mid_deg = { from = 10, to = 80, steps = 2 }
rotation_phase = 0.05

[model]
translational = "dickinson1999"
rotational = "theory"
added_mass = true

[resolution]
time_samples = 16
blade_elements = 4
"#;

#[test]
fn first_order_indices_match_a_dense_grid() {
    let spec = common::spec(SPEC);
    let outs: Vec<usize> = ["lift_mean", "power_mean"]
        .iter()
        .map(|n| QUANTITIES.iter().position(|q| q.name == *n).unwrap())
        .collect();
    let acc = Plan::sensitivity(SensitivityRequest {
        spec: spec.clone(),
        outputs: vec!["lift_mean".into(), "power_mean".into()],
        n: 1 << 13,
        second_order: false,
        batches: 16,
        evaluations: None,
        force: false,
        backend: Choice::new(Kind::Reference, None),
    })
    .map_err(flapsweep::Error::from)
    .and_then(|p| p.open_and_run())
    .unwrap()
    .sobol
    .unwrap();
    assert_eq!(acc.skipped, 0);
    // Brute force: M × M midpoints of the unit square, mapped onto the axes' ranges.
    let m = 96;
    let elements = spec.elements();
    let w = row_width(2);
    let mut y = vec![vec![0.0; m * m]; outs.len()];
    let mut r = vec![0.0f64; w];
    for i in 0..m {
        for j in 0..m {
            let mut p = spec.base;
            let u = [(i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64];
            for (a, x) in spec.axes.iter().zip(u) {
                p[a.slot] = a.sample(x);
            }
            row::<f64>(&spec, &p, &elements, &mut r);
            assert_eq!(r[w - 1], 1.0);
            for (k, &o) in outs.iter().enumerate() {
                y[k][i * m + j] = r[2 + o];
            }
        }
    }
    for (k, yk) in y.iter().enumerate() {
        let mean = yk.iter().sum::<f64>() / yk.len() as f64;
        let var = yk.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / yk.len() as f64;
        let cond = |axis: usize| {
            let means: Vec<f64> = (0..m)
                .map(|a| {
                    (0..m)
                        .map(|b| {
                            if axis == 0 {
                                yk[a * m + b]
                            } else {
                                yk[b * m + a]
                            }
                        })
                        .sum::<f64>()
                        / m as f64
                })
                .collect();
            means.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / m as f64 / var
        };
        let sensitivity::Estimates { first, total, .. } = acc.estimates(k);
        for axis in 0..2 {
            let s1 = cond(axis);
            let e = &first[axis];
            eprintln!(
                "output {k} axis {axis}: S1 brute {s1:.4}, Saltelli {e:?}, ST {:?}",
                total[axis]
            );
            assert!(
                (e.value - s1).abs() < 0.01,
                "output {k}, axis {axis}: {e:?} vs {s1}"
            );
            assert!(total[axis].value >= s1 - 0.03, "ST ≥ S1");
        }
    }
}

#[test]
fn the_command_prints_a_table_and_json_and_refuses_bad_input() {
    let d = TempDir::new("sensitivity");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let o = run_in(
        d.path(),
        &[
            "sensitivity",
            "s.toml",
            "--n",
            "2^8",
            "--json",
            "--second-order",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let js: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(js["evaluations"], 256 * 6);
    assert_eq!(js["parameters"][1], "alpha_mid_deg");
    let s1 = &js["indices"]["lift_mean"]["first"][0];
    assert!(s1["low"].as_f64().unwrap() <= s1["value"].as_f64().unwrap());
    // S2 with its interval above the diagonal, nothing on or below it.
    let s2 = &js["indices"]["power_mean"]["second"];
    let (v, lo, hi) = (
        s2[0][1]["value"].as_f64().unwrap(),
        s2[0][1]["low"].as_f64().unwrap(),
        s2[0][1]["high"].as_f64().unwrap(),
    );
    assert!(lo < v && v < hi, "{s2}");
    assert!(s2[1][0].is_null() && s2[0][0].is_null(), "{s2}");
    let o = run_in(
        d.path(),
        &["sensitivity", "s.toml", "--n", "2^6", "--second-order"],
        &[],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("S2 (95 % interval)") && out.contains("stroke_amplitude_deg × alpha_mid_deg"),
        "{out}"
    );
    let o = run_in(d.path(), &["sensitivity", "s.toml", "--n", "256"], &[]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("stroke_amplitude_deg") && out.contains("S1 (95 % interval)"),
        "{out}"
    );
    for (args, says) in [
        (vec!["--n", "1000"], "--n 1000: must be a power of two"),
        (
            vec!["--outputs", "lift"],
            "unknown output `lift`; allowed are lift_mean",
        ),
        (vec!["--batches", "1"], "--batches 1: must be from 2"),
        (
            vec!["--evaluations", "y.txt"],
            "--evaluations y.txt: the file name must end in .npy or .csv",
        ),
    ] {
        let mut a = vec!["sensitivity", "s.toml"];
        a.extend(args);
        let o = run_in(d.path(), &a, &[]);
        assert!(
            !o.status.success() && stderr(&o).contains(says),
            "{a:?}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn plot_draws_s1_and_st_bars_as_png_and_svg_and_refuses_other_names() {
    let d = TempDir::new("sensitivity-plot");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    for fig in ["sobol.png", "sobol.svg"] {
        let o = run_in(
            d.path(),
            &[
                "sensitivity",
                "s.toml",
                "--n",
                "2^6",
                "--json",
                "--plot",
                fig,
            ],
            &[],
        );
        assert!(o.status.success(), "{fig}: {}", stderr(&o));
        // stdout stays the JSON alone.
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap();
        assert!(
            std::fs::metadata(d.join(fig)).unwrap().len() > 1000,
            "{fig}"
        );
    }
    let svg = std::fs::read_to_string(d.join("sobol.svg")).unwrap();
    // The parameters by their symbols, the outputs by name (the label table).
    for name in ["Φ", "α<tspan", "mean lift L̄", "mean power P̄"] {
        assert!(svg.contains(name), "the SVG lacks `{name}`");
    }
    let o = run_in(
        d.path(),
        &["sensitivity", "s.toml", "--n", "2^6", "--plot", "sobol.jpg"],
        &[],
    );
    assert!(
        !o.status.success()
            && stderr(&o)
                .contains("--plot sobol.jpg: the figure's name must end in .png, .svg or .pdf"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("sobol.jpg").exists());
}

/// `--evaluations` writes the design in SALib's order, one row per evaluation: for each base
/// point A, AB_1, AB_2, BA_1, BA_2, B (AB_i is A with coordinate i from B, BA_i the other way
/// round), the parameter values then the outputs; the indices recomputed from the file with
/// SALib's estimators (centred by the mean of every evaluation) are the JSON's. An existing
/// file is kept without --force.
#[test]
fn evaluations_are_written_in_salibs_order() {
    let d = TempDir::new("sensitivity-evaluations");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let args = [
        "sensitivity",
        "s.toml",
        "--n",
        "2^7",
        "--second-order",
        "--json",
        "--outputs",
        "lift_mean",
        "--evaluations",
        "y.npy",
    ];
    let o = run_in(d.path(), &args, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let js: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (rows, cols, y) = flapsweep::io::read_npy(&d.join("y.npy")).unwrap();
    let (n, per) = (128, 6);
    assert_eq!((rows, cols), (n * per, 3));
    let at = |r: usize, c: usize| y[r * cols + c];
    let (mut fb_dab, mut var_ab, mut sum, mut mean_ab) = ([0.0; 2], Vec::new(), 0.0, 0.0);
    for j in 0..n {
        let r = j * per;
        let (a, b) = (r, r + per - 1);
        for i in 0..2 {
            for k in 0..2 {
                let (ab, ba) = (at(r + 1 + i, k), at(r + 3 + i, k));
                let (want_ab, want_ba) = if k == i {
                    (at(b, k), at(a, k))
                } else {
                    (at(a, k), at(b, k))
                };
                assert_eq!(
                    (ab, ba),
                    (want_ab, want_ba),
                    "base point {j}, AB/BA_{i}, column {k}"
                );
            }
        }
        for row in r..r + per {
            sum += at(row, 2);
        }
        var_ab.extend([at(a, 2), at(b, 2)]);
        mean_ab += at(a, 2) + at(b, 2);
    }
    let m = sum / (n * per) as f64;
    mean_ab /= 2.0 * n as f64;
    let v = var_ab.iter().map(|x| (x - mean_ab).powi(2)).sum::<f64>() / var_ab.len() as f64;
    for j in 0..n {
        let r = j * per;
        for (i, s) in fb_dab.iter_mut().enumerate() {
            *s += (at(r + per - 1, 2) - m) * (at(r + 1 + i, 2) - at(r, 2));
        }
    }
    for (i, s) in fb_dab.iter().enumerate() {
        let ours = js["indices"]["lift_mean"]["first"][i]["value"]
            .as_f64()
            .unwrap();
        let from_file = s / n as f64 / v;
        assert!(
            (ours - from_file).abs() < 1e-12,
            "S1 of axis {i}: JSON {ours}, from the file {from_file}"
        );
    }
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("y.json")).unwrap()).unwrap();
    assert_eq!(side["rows"], (n * per) as u64);
    assert_eq!(side["parameters"][0], "stroke_amplitude_deg");
    let before = std::fs::read(d.join("y.npy")).unwrap();
    let o = run_in(d.path(), &args, &[]);
    assert!(
        !o.status.success() && stderr(&o).contains("--evaluations y.npy: exists; pass --force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(d.join("y.npy")).unwrap(), before);
}

/// `sensitivity` runs on a GPU (lavapipe here): the design's points are uploaded, and the
/// indices are those of `--backend cpu` (both f32 paths, each within the f32 bound of the f64
/// reference) to 10⁻⁵: the two paths' outputs differ by a few f32 ULP (≈ 10⁻⁶ relative, see
/// tests/gpu_parity.rs), and an index, a ratio of sums over the same design, by no more
/// (lavapipe: 6·10⁻⁸).
#[test]
fn a_gpu_gives_the_cpus_indices() {
    let Some(backend) = common::gpu_backend() else {
        return;
    };
    let d = TempDir::new("sensitivity-gpu");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let indices = |backend: &str| {
        let o = run_in(
            d.path(),
            &[
                "sensitivity",
                "s.toml",
                "--n",
                "2^9",
                "--second-order",
                "--json",
                "--backend",
                backend,
            ],
            &[],
        );
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (gpu, cpu) = (indices(&backend), indices("cpu"));
    assert_eq!(gpu["backend"]["kind"], "gpu", "{}", gpu["backend"]);
    assert_eq!(cpu["backend"]["kind"], "cpu");
    let mut worst = 0.0f64;
    for out in ["lift_mean", "power_mean"] {
        for kind in ["first", "total"] {
            for i in 0..2 {
                let g = gpu["indices"][out][kind][i]["value"].as_f64().unwrap();
                let c = cpu["indices"][out][kind][i]["value"].as_f64().unwrap();
                worst = worst.max((g - c).abs());
            }
        }
        let g = gpu["indices"][out]["second"][0][1]["value"]
            .as_f64()
            .unwrap();
        let c = cpu["indices"][out]["second"][0][1]["value"]
            .as_f64()
            .unwrap();
        worst = worst.max((g - c).abs());
    }
    eprintln!("largest |GPU − CPU| over S1, ST, S2: {worst:.2e}");
    assert!(worst < 1e-5, "GPU and CPU indices differ by {worst}");
}
