//! A measured rotation axis (docs/MODEL.md §3, §9): the `x_le_m` column of a wing CSV gives each
//! blade element its own x̂0 = x_LE/c. A column that follows a straight line is that
//! `wing.axis_line`, so both specs must give the same forces to round-off: on the f64 reference
//! and on the f32 fast path (the GPU kernel reads the same per-element x̂0: `tests/gpu_parity.rs`).

mod common;

use flapsweep::backend::fastpath;
use flapsweep::backend::row_width;
use flapsweep::backend::validate::scale;
use flapsweep::core::model::{self, N_QUANTITIES, QUANTITIES};
use flapsweep::core::wing::AxisLine;
use flapsweep::spec::Spec;

/// Forward flight with body motion (u0 ≠ 0: the element loop) and every rotational model, on a
/// tapered wing whose chord table has a root offset.
const REST: &str = r#"
[fluid]
density_kg_m3 = 1.2
[kinematics]
family = "sinusoid"
frequency_hz = 150
stroke_amplitude_deg = [110, 150]
rotation_amplitude_deg = [30, 55]
deviation_amplitude_deg = [0, 12]
[body]
body_velocity_x_m_s = [0.0, 1.5]
body_velocity_z_m_s = [0.0, -0.3]
[model]
rotational = ["theory", "constant", "sd2002-measured"]
rotation_rate = ["alpha-dot", "spanwise"]
[resolution]
time_samples = 40
blade_elements = 11
"#;

/// The chord table (mm) of a bumblebee-like wing.
const KNOTS_MM: &[[f64; 2]] = &[[1.0, 1.2], [4.0, 3.6], [9.0, 4.1], [13.0, 2.0], [14.0, 0.0]];

/// The pair of specs: the same straight axis as `axis_line` and as an `x_le_m` column.
fn specs(dir: &common::TempDir) -> (Spec, Spec) {
    let axis = AxisLine::new(9.0, [0.004, -0.0009]);
    let mut csv = String::from("# the leading edge ahead of a straight axis\nr_m,chord_m,x_le_m\n");
    let mut plain = String::from("r_m,chord_m\n");
    for &[r, c] in KNOTS_MM {
        let (r, c) = (r * 1e-3, c * 1e-3);
        csv += &format!("{r:e},{c:e},{:e}\n", -axis.y_m(r));
        plain += &format!("{r:e},{c:e}\n");
    }
    std::fs::write(dir.join("le.csv"), csv).unwrap();
    std::fs::write(dir.join("plain.csv"), plain).unwrap();
    let line = format!(
        "[wing]\ncsv = \"plain.csv\"\naxis_line = {{ angle_deg = {}, point_m = [{}, {}] }}\n{REST}",
        axis.angle_deg, axis.point_m[0], axis.point_m[1]
    );
    let measured = format!("[wing]\ncsv = \"le.csv\"\n{REST}");
    let parse = |t: &str| Spec::parse(t, "t.toml", dir.path()).unwrap_or_else(|e| panic!("{e}"));
    (parse(&line), parse(&measured))
}

#[test]
fn a_straight_x_le_column_is_that_axis_line() {
    let dir = common::TempDir::new("measured-axis");
    let (line, measured) = specs(&dir);
    assert!(line.axis_line.is_some() && line.leading_edge.is_none());
    assert!(measured.axis_line.is_none() && measured.leading_edge.is_some());
    let (el_line, el_measured) = (line.elements(), measured.elements());
    assert_eq!(el_line.len(), el_measured.len());
    let x0: Vec<f64> = el_measured.iter().map(|e| e.x0_hat).collect();
    assert!(
        x0.iter().all(|v| v.is_finite()) && x0.windows(2).any(|w| w[0] != w[1]),
        "x̂0 varies along the span: {x0:?}"
    );
    assert_eq!(line.combinations(), measured.combinations());

    // f64 reference: every output, every combination, to round-off of its scale.
    let mut worst = 0.0f64;
    for i in 0..line.combinations() {
        let (a, sa) = model::evaluate(&line.params(i), &line.fourier, &el_line, line.time_samples);
        let (b, _) = model::evaluate(
            &measured.params(i),
            &measured.fourier,
            &el_measured,
            measured.time_samples,
        );
        let (a, b) = (a.to_array(), b.to_array());
        for q in 0..N_QUANTITIES {
            let e = (a[q] - b[q]).abs() / scale(q, &sa, a[q]).max(1e-300);
            assert!(
                e < 1e-12,
                "combination {i}: {} {} vs {} ({e:e} of its scale)",
                QUANTITIES[q].name,
                a[q],
                b[q]
            );
            worst = worst.max(e);
        }
    }
    eprintln!("f64: worst difference {worst:e} of the scale");

    // The f32 fast path: the same rows, to a few f32 roundings of each output's scale (the two
    // x̂0 tables differ in their last f64 bits, so they may round to neighbouring f32 values).
    let n = line.combinations();
    let (ra, rb) = (
        fastpath::rows(&line, &el_line, 0, n),
        fastpath::rows(&measured, &el_measured, 0, n),
    );
    let w = row_width(line.axes.len());
    let k = line.axes.len();
    for (i, (x, y)) in ra.chunks(w).zip(rb.chunks(w)).enumerate() {
        let (_, s) = model::evaluate(
            &line.params(i as u64),
            &line.fourier,
            &el_line,
            line.time_samples,
        );
        for q in 0..N_QUANTITIES {
            let (a, b) = (x[k + q] as f64, y[k + q] as f64);
            let bound = 16.0 * f32::EPSILON as f64 * scale(q, &s, a).max(1e-300);
            assert!(
                (a - b).abs() <= bound,
                "fast path, combination {i}: {} {a} vs {b}",
                QUANTITIES[q].name
            );
        }
        assert_eq!(x[k + N_QUANTITIES], 1.0);
    }
}
