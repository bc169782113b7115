//! `flapsweep sensitivity` on the model: the first-order indices of a 2-parameter spec against
//! brute force from a dense grid (S1_i = Var(E[Y | X_i]) / Var(Y) by the midpoint rule), and the
//! command's table and JSON. Ishigami's analytic indices are checked beside the estimator
//! (`src/reduce/sensitivity.rs`).

mod common;

use common::{run_in, stderr, TempDir};
use flapsweep::backend::{row, row_width, Engine};
use flapsweep::core::model::QUANTITIES;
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
    let acc = sensitivity::run(&spec, &Engine::Reference, &outs, 1 << 13, false, 16).unwrap();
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
        let (first, total, _) = acc.estimates(k);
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
    assert!(js["indices"]["power_mean"]["second"][0][1].is_number());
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
    for name in [
        "stroke_amplitude_deg",
        "alpha_mid_deg",
        "lift_mean",
        "power_mean",
    ] {
        assert!(svg.contains(name), "the SVG lacks `{name}`");
    }
    let o = run_in(
        d.path(),
        &["sensitivity", "s.toml", "--n", "2^6", "--plot", "sobol.jpg"],
        &[],
    );
    assert!(
        !o.status.success()
            && stderr(&o).contains("--plot sobol.jpg: the figure's name must end in .png or .svg"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("sobol.jpg").exists());
}
