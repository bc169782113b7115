//! The CPU fast path (src/backend/fastpath.rs) is a real backend: `validate::run` on `FastPath`
//! checks it against the f64 reference with the GPU's bound (validate.rs module doc), on the
//! element loop (forward flight: u0 ≠ 0) for every coefficient set and option, with an axis
//! line (MFI eq. 8: x̂0 per element), and on the span-moment collapse (hover).

mod common;

use flapsweep::backend::fastpath;
use flapsweep::backend::row_width;
use flapsweep::backend::validate;
use flapsweep::backend::FastPath;
use flapsweep::core::kinematics::MAX_FOURIER_TERMS;
use flapsweep::core::model::N_QUANTITIES;
use flapsweep::core::params::Params;
use flapsweep::spec::Spec;
use std::path::Path;

fn spec(text: &str) -> Spec {
    Spec::parse(text, "test.toml", Path::new(".")).expect("spec parses")
}

const OPTIONS: &str = r#"
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = { from = 60, to = 180, steps = 5 }
alpha_mid_deg = { from = 10, to = 80, steps = 5 }
rotation_phase = [-0.2, 0.0, 0.2]
rotation_shape_c_eta = [0.5, 5.0]
[body]
body_velocity_x_m_s = [0.0, 0.04]
body_velocity_z_m_s = [0.0, -0.01]
[model]
translational = ["dickinson1999", "whitney-wood2010", "wang2004", "dickinson-form"]
rotational = ["theory", "constant", "sd2002-measured"]
rotation_rate = ["alpha-dot", "spanwise"]
torque = ["integrated", "centre-of-pressure"]
axis = [0.0, 0.25, 0.6]
"lift_coefficients[0]" = [-0.3, 0.225, 0.9]
"lift_coefficients[1]" = [0.5, 1.58, 2.4]
"drag_coefficients[0]" = [0.8, 1.92, 3.0]
"drag_coefficients[1]" = [-2.5, -1.55, 0.4]
added_mass_scale = [0.0, 1.0, 1.7]
[resolution]
time_samples = 64
blade_elements = 13
"#;

fn check(s: &Spec, sample: u64) -> validate::Report {
    let r = validate::run(s, &FastPath, Some(sample), 3).expect("validation runs");
    print!("{}", r.render(3));
    assert!(r.checked >= sample * N_QUANTITIES as u64);
    assert!(
        r.passed(),
        "the fast path exceeds the bound: worst {:e}",
        r.worst()
    );
    r
}

#[test]
fn fast_path_passes_validation_for_every_option() {
    check(&spec(OPTIONS), 1500);
}

#[test]
fn fast_path_passes_validation_with_an_axis_line() {
    // The axis line replaces `[model] axis` (a spec may give only one axis).
    let text = OPTIONS
        .replace(
            "preset = \"robofly\"",
            "preset = \"robofly\"\naxis_line = { angle_deg = 8.0, point_m = [0.05, -0.01] }",
        )
        .replace("axis = [0.0, 0.25, 0.6]\n", "");
    let s = spec(&text);
    assert!(s.axis_line.is_some());
    check(&s, 800);
}

/// The `fourier` family with every harmonic the engine holds (`MAX_FOURIER_TERMS`), in hover
/// (the collapse) and in forward flight (the element loop).
#[test]
fn fast_path_passes_validation_with_all_fourier_terms() {
    let n = MAX_FOURIER_TERMS;
    let text = OPTIONS
        .replace(
            "family = \"berman-wang\"",
            &format!("family = \"fourier\"\n{}", common::fourier_all_terms(n)),
        )
        .replace("alpha_mid_deg = { from = 10, to = 80, steps = 5 }\n", "")
        .replace("rotation_shape_c_eta = [0.5, 5.0]\n", "")
        .replace("rotation_phase = [-0.2, 0.0, 0.2]\n", "")
        .replace(
            "stroke_amplitude_deg = { from = 60, to = 180, steps = 5 }\n",
            "",
        );
    let s = spec(&text);
    assert_eq!(s.fourier.terms, n);
    check(&s, 400);
}

#[test]
fn fast_path_passes_validation_on_the_collapsed_hover_map() {
    check(&Spec::hover_map(), 1000);
}

#[test]
fn fast_path_passes_validation_with_body_rotation_one_wing_and_a_partial_lane() {
    // Body rates with an offset hinge (u0 = Ω × h ≠ 0: the element loop; h = 0: the collapse
    // with Ω ≠ 0), one wing and two, and 60 time samples (not a multiple of the 8 lanes: the
    // remainder of every per-instant loop; the odd count, with a sample on the reversal, is
    // the next test). The body-motion slots vary fastest, so
    // the cached sections are recomputed between combinations that share their poses.
    let text = OPTIONS
        .replace(
            "rotation_phase = [-0.2, 0.0, 0.2]",
            "rotation_phase = [-0.2, 0.1]",
        )
        .replace(
            "body_velocity_z_m_s = [0.0, -0.01]",
            "body_yaw_rate_deg_s = [0.0, 300.0]\nbody_roll_rate_deg_s = [0.0, -200.0]\n\
             hinge_y_m = [0.0, -0.01]",
        )
        .replace(
            "axis = [0.0, 0.25, 0.6]",
            "axis = [0.1, 0.5]\nwings = [1, 2]",
        )
        .replace("time_samples = 64", "time_samples = 60");
    let s = spec(&text);
    assert_eq!(s.time_samples, 60);
    check(&s, 1200);
}

#[test]
fn fast_path_rows_are_the_sweep_rows() {
    // rows() (the sweep's chunks, with an unaligned start and a partial last task) against
    // evaluate_params() on the same combinations: identical values, axis columns included.
    let s = spec(OPTIONS);
    let el = s.elements();
    let (start, count) = (1_234u64, 3 * fastpath::TASK_ROWS as u64 + 5);
    let rows = fastpath::rows(&s, &el, start, count);
    let w = row_width(s.axes.len());
    assert_eq!(rows.len(), count as usize * w);
    let params: Vec<Params<f32>> = (start..start + count).map(|i| s.params(i).cast()).collect();
    let sums = fastpath::evaluate_params(&s, &el, &params);
    for (i, (row, (p, q))) in rows.chunks(w).zip(params.iter().zip(&sums)).enumerate() {
        for (j, a) in s.axes.iter().enumerate() {
            assert_eq!(row[j], p[a.slot], "row {i} axis {j}");
        }
        let n = s.axes.len();
        assert_eq!(&row[n..n + N_QUANTITIES], &q.to_array()[..], "row {i}");
        assert_eq!(row[n + N_QUANTITIES], 1.0, "row {i} valid");
    }
}

#[test]
fn fast_path_passes_validation_with_a_sample_on_the_reversal() {
    // 61 time samples: the midpoint sample 30 lies at t = T/2, exactly on the Berman–Wang stroke
    // reversal, where the section speed U is zero up to rounding (docs/MODEL.md §5: such a U is
    // zero in every path, so α̇U, the translational brackets and α̇_tip are no 0/0 there).
    let s = spec(&OPTIONS.replace("time_samples = 64", "time_samples = 61"));
    assert_eq!(s.time_samples, 61);
    check(&s, 1500);
}

/// The rotational drag (docs/MODEL.md eq. 7.4, folded into the sums in closed form over the
/// span) and the scale on the theoretical C_rot, on the element loop (forward flight), with an
/// axis line (S_RD from the per-element x̂0) and on the collapsed hover map.
#[test]
fn fast_path_passes_validation_with_rotational_drag_and_theory_scale() {
    let text = OPTIONS.replace(
        "added_mass_scale = [0.0, 1.0, 1.7]",
        "added_mass_scale = [0.0, 1.0, 1.7]\nrotational_drag_coefficient = [-2.0, 0.0, 3.5]\n\
         rotational_theory_scale = [0.6, 1.5]",
    );
    assert_ne!(text, OPTIONS);
    check(&spec(&text), 1200);
    let line = text
        .replace(
            "preset = \"robofly\"",
            "preset = \"robofly\"\naxis_line = { angle_deg = 8.0, point_m = [0.05, -0.01] }",
        )
        .replace("axis = [0.0, 0.25, 0.6]\n", "");
    check(&spec(&line), 800);
    let hover = Spec::parse(
        &format!(
            "{}\n",
            std::fs::read_to_string(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/hover-map.toml")
            )
            .unwrap()
        )
        .replace(
            "[model]",
            "[model]\nrotational_drag_coefficient = [1.5, -0.5]",
        ),
        "hover.toml",
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples")
            .as_path(),
    )
    .expect("spec parses");
    check(&hover, 800);
}
