//! The lab frame (docs/MODEL.md §2, §10): `body.stroke_plane_angle_deg` β, `fluid.flight_speed_m_s`
//! V and `fluid.climb_angle_deg` γ.
//!
//! - The lab-frame columns are the stroke-plane ones rotated by β, F_V = −F_x sin β + F_z cos β
//!   and F_H = F_x cos β + F_z sin β, on every backend (f64 reference, f32 mirror, fast path, GPU
//!   kernel), to the rounding of the rotation itself.
//! - Hover with a horizontal stroke plane: vertical = lift and horizontal = thrust, exactly.
//! - The flight keys are the body velocity V (cos(γ + β), 0, sin(γ + β)) in stroke-plane
//!   components: the same outputs as those `body_velocity_*` keys, to round-off.
//! - A trace's per-sample lab columns are its stroke-plane forces rotated, and average to the
//!   sweep's columns.

mod common;

use flapsweep::backend::validate::{self, scale, Report};
use flapsweep::backend::{reference, Backend, FastPath};
use flapsweep::core::model::{self, N_QUANTITIES, QUANTITIES};
use flapsweep::core::params::Slot;
use flapsweep::core::trace::TRACE_COLUMNS;

fn col(name: &str) -> usize {
    QUANTITIES
        .iter()
        .position(|q| q.name == name)
        .unwrap_or_else(|| panic!("no output {name}"))
}

fn trace_col(name: &str) -> usize {
    TRACE_COLUMNS.iter().position(|c| c.0 == name).unwrap()
}

/// Forward, climbing and descending flight with a tilted stroke plane, every option mixed.
const FLIGHT: &str = r#"
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
flight_speed_m_s = { from = 0.0, to = 0.06, steps = 4 }
climb_angle_deg = { from = -30, to = 30, steps = 5 }
[kinematics]
family = ["sinusoid", "berman-wang"]
frequency_hz = 0.168
stroke_amplitude_deg = { from = 90, to = 160, steps = 3 }
alpha_mid_deg = { from = 20, to = 60, steps = 3 }
deviation_amplitude_deg = [0, 10]
[body]
stroke_plane_angle_deg = { from = -20, to = 60, steps = 5 }
body_angle_deg = [0, 45]
[model]
rotational = ["theory", "constant"]
rotation_rate = ["alpha-dot", "spanwise"]
wings = [1, 2]
[resolution]
time_samples = 48
blade_elements = 8
[sampling]
mode = "random"
count = 64
seed = 5
"#;

/// |lab − stroke-plane columns rotated by β| for one row of outputs, relative to |F_x| + |F_z|.
fn rotation_error(p: &flapsweep::core::params::Params<f64>, row: &[f64; N_QUANTITIES]) -> f64 {
    let beta = p[Slot::StrokePlaneAngle].to_radians();
    let (fx, fz) = (row[col("thrust_mean")], row[col("lift_mean")]);
    let v = -fx * beta.sin() + fz * beta.cos();
    let h = fx * beta.cos() + fz * beta.sin();
    let e = (row[col("vertical_force_mean")] - v)
        .abs()
        .max((row[col("horizontal_force_mean")] - h).abs());
    e / (fx.abs() + fz.abs()).max(1e-300)
}

/// Every case of a validation report: the tested backend, its f32 mirror and the reference each
/// hold the rotation, and the tested backend passes the f32 bound on the new columns too.
fn check_rotation(report: &Report, what: &str) {
    assert!(
        report.passed(),
        "{what}: fails the f32 bound\n{}",
        report.render(10)
    );
    assert!(!report.cases.is_empty());
    let mut worst = [0.0f64; 3];
    for c in &report.cases {
        let errs = [
            rotation_error(&c.params, &c.reference),
            rotation_error(&c.params, &c.tested),
            rotation_error(&c.params, &c.mirror),
        ];
        // f64: a few roundings; f32: the rotation in f32 with the kernel's polynomial sine.
        for (k, (e, tol)) in errs.iter().zip([1e-14, 1e-6, 1e-6]).enumerate() {
            assert!(*e <= tol, "{what}, {}: rotation error {e:e} ({k})", c.label);
            worst[k] = worst[k].max(*e);
        }
    }
    eprintln!("{what}: worst rotation error (reference, tested, mirror) {worst:?}");
    // β and the flight keys do vary over the cases.
    let betas: std::collections::BTreeSet<i64> = report
        .cases
        .iter()
        .map(|c| c.params[Slot::StrokePlaneAngle].round() as i64)
        .collect();
    assert!(
        betas.len() >= 4,
        "{what}: stroke-plane angles drawn {betas:?}"
    );
}

#[test]
fn lab_columns_are_the_stroke_plane_columns_rotated_on_the_cpu() {
    let spec = common::spec(FLIGHT);
    let report = validate::run(&spec, &FastPath, None, 5).expect("validation runs");
    check_rotation(&report, "fast path");
}

#[test]
fn lab_columns_are_the_stroke_plane_columns_rotated_on_the_gpu() {
    let Some(gpu) = common::gpu("lab_frame") else {
        return;
    };
    let spec = common::spec(FLIGHT);
    let report = validate::run(&spec, &gpu, None, 5).expect("runs");
    check_rotation(&report, "GPU");
}

/// Hover (no flight speed, no body motion) with a horizontal stroke plane: vertical is lift and
/// horizontal is thrust, bit for bit, on every path.
#[test]
fn hover_with_a_horizontal_stroke_plane_gives_vertical_equal_lift() {
    let text = FLIGHT
        .replace(
            "flight_speed_m_s = { from = 0.0, to = 0.06, steps = 4 }\n",
            "",
        )
        .replace("climb_angle_deg = { from = -30, to = 30, steps = 5 }\n", "")
        .replace(
            "stroke_plane_angle_deg = { from = -20, to = 60, steps = 5 }",
            "stroke_plane_angle_deg = 0",
        );
    let spec = common::spec(&text);
    assert_eq!(spec.base[Slot::StrokePlaneAngle], 0.0);
    let mut engines: Vec<(&str, Box<dyn Backend>)> = vec![("fast path", Box::new(FastPath))];
    if let Some(g) = common::gpu("lab_frame hover") {
        engines.push(("GPU", Box::new(g)));
    }
    for (name, engine) in &engines {
        let report = validate::run(&spec, &**engine, None, 6).expect("validation runs");
        assert!(report.passed(), "{name}\n{}", report.render(10));
        for c in &report.cases {
            for (path, row) in [
                ("reference", &c.reference),
                (*name, &c.tested),
                ("mirror", &c.mirror),
            ] {
                assert_eq!(
                    row[col("vertical_force_mean")],
                    row[col("lift_mean")],
                    "{path}: {}",
                    c.label
                );
                assert_eq!(
                    row[col("horizontal_force_mean")],
                    row[col("thrust_mean")],
                    "{path}: {}",
                    c.label
                );
            }
        }
        // (validate adds edge cases such as ψ_m = 0, which makes no lift; most cases do.)
        let lifting = report
            .cases
            .iter()
            .filter(|c| c.reference[col("lift_mean")] != 0.0)
            .count();
        assert!(
            2 * lifting > report.cases.len(),
            "{name}: {lifting} lifting cases"
        );
    }
}

/// `flight_speed_m_s`, `climb_angle_deg` and the stroke-plane angle are the body velocity
/// V (cos(γ + β), 0, sin(γ + β)) of `body_velocity_x_m_s` and `body_velocity_z_m_s`.
#[test]
fn flight_keys_are_the_rotated_body_velocity() {
    let elements = common::spec(FLIGHT).elements();
    for (v, gamma, beta) in [
        (0.05, 0.0f64, 28.0f64),
        (0.03, 20.0, -10.0),
        (0.06, -35.0, 50.0),
    ] {
        let lab = common::spec(&format!(
            "[fluid]\nflight_speed_m_s = {v}\nclimb_angle_deg = {gamma}\n[body]\nstroke_plane_angle_deg = {beta}\n[resolution]\nblade_elements = 8\n"
        ));
        let path = (gamma + beta).to_radians();
        let old = common::spec(&format!(
            "[body]\nbody_velocity_x_m_s = {:e}\nbody_velocity_z_m_s = {:e}\nstroke_plane_angle_deg = {beta}\n[resolution]\nblade_elements = 8\n",
            v * path.cos(),
            v * path.sin()
        ));
        let (a, sa) = model::evaluate(&lab.base, &lab.fourier, &elements, lab.time_samples);
        let (b, _) = model::evaluate(&old.base, &old.fourier, &elements, old.time_samples);
        let (a, b) = (a.to_array(), b.to_array());
        for q in 0..N_QUANTITIES {
            let e = (a[q] - b[q]).abs() / scale(q, &sa, a[q]).max(1e-300);
            assert!(
                e < 1e-12,
                "V = {v}, γ = {gamma}, β = {beta}: {} {} vs {}",
                QUANTITIES[q].name,
                a[q],
                b[q]
            );
        }
        // Forward flight shifts the forces (the keys are not ignored).
        let hover = common::spec("[resolution]\nblade_elements = 8\n");
        let (h, _) = model::evaluate(&hover.base, &hover.fourier, &elements, hover.time_samples);
        assert!((h.lift_mean - a[col("lift_mean")]).abs() > 1e-3 * h.lift_mean.abs());
    }
}

/// The trace's per-sample `force_vertical`, `force_horizontal` are its `force_x`, `force_z`
/// rotated by β, and their means are the sweep's lab columns.
#[test]
fn trace_lab_columns_rotate_each_sample() {
    let spec = common::spec(
        "[fluid]\nflight_speed_m_s = 0.05\nclimb_angle_deg = 10\n[body]\nstroke_plane_angle_deg = 28\n[resolution]\ntime_samples = 64\nblade_elements = 8\n",
    );
    let rows = reference::trace(&spec, 0);
    assert_eq!(rows.len(), 64);
    let beta = 28f64.to_radians();
    let (fx, fz, v, h) = (
        trace_col("force_x"),
        trace_col("force_z"),
        trace_col("force_vertical"),
        trace_col("force_horizontal"),
    );
    let mut mean = [0.0; 2];
    for r in &rows {
        let s = r[fx].abs() + r[fz].abs();
        assert!((r[v] - (-r[fx] * beta.sin() + r[fz] * beta.cos())).abs() <= 1e-14 * s);
        assert!((r[h] - (r[fx] * beta.cos() + r[fz] * beta.sin())).abs() <= 1e-14 * s);
        mean[0] += r[v] / rows.len() as f64;
        mean[1] += r[h] / rows.len() as f64;
    }
    let (s, sc) = model::evaluate(
        &spec.base,
        &spec.fourier,
        &spec.elements(),
        spec.time_samples,
    );
    assert!((mean[0] - s.vertical_force_mean).abs() <= 1e-12 * sc.force);
    assert!((mean[1] - s.horizontal_force_mean).abs() <= 1e-12 * sc.force);
    // A tilted stroke plane in forward flight: the mean force has a horizontal part.
    assert!(s.horizontal_force_mean.abs() > 1e-3 * s.vertical_force_mean.abs());
}
