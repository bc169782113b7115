//! The GPU parity check (cross-validation): on the software GPU (lavapipe where there
//! is no hardware), every kinematics family and every model option, with random combinations
//! from fixed seeds (`[sampling] mode = "random"`), is checked by `validate::run` against the
//! f64 reference (the forward error bound of `validate`'s module doc) and against the f32 CPU
//! mirror of the kernel (`model::evaluate::<f32>`).
//!
//! # The GPU–mirror bound
//! The kernel and the mirror run the same formulas in the same order with the same polynomial
//! sin/cos/atan/asin/tanh/exp (`real::poly_*`); what is left to differ are the built-ins the
//! kernel still calls — sqrt (Vulkan: ≤ 3 ULP), division (≤ 2.5 ULP) — and the compiler's
//! freedom to fuse a·b + c. Each such difference is a few ULP of one contribution; the sums
//! over N_e elements × 2 wings and N_t samples add them (≤ N_t·N_e contributions, but errors
//! of opposite signs mostly cancel) relative to the scale S = Σ|contributions|, and a peak
//! (force_peak, omega_hat_peak) may pick its maximum at the same sample with a value that
//! carries tanh's error amplified by the rotation's steepness (C_η). We assert **≤ 256 ULP of
//! S** per output. Observed on lavapipe: ≤ 45 ULP for every family here, ≤ 38 ULP for every
//! output but ω̂ in `validate examples/hover-map.toml --sample 20000`; so the bound has a
//! margin for another driver's tanh/sqrt, and it is half the f32-vs-f64 bound (for
//! N_e = 2 × 8, N_t = 48: (16 + 48 + 2 + 30)u + 16·64u = 1120u ≈ 560 ULP of S), so a kernel
//! that drifts from its mirror (a changed term, order or constant) shows here first.
//!
//! **Except ω̂_peak**: at a symmetric stroke reversal ω̂ = c̄·α̇/U is a ratio of two vanishing
//! quantities, and one ULP of difference in a built-in (sqrt of |v|², a fused multiply-add) is
//! amplified by the cancellation that the scale S_ω̂ measures. There the GPU and the mirror each
//! stay within the f64 bound but on opposite sides of the reference (hover map, 20 000 samples:
//! 774 ULP apart, each ≈ 0.56 of its bound). For ω̂ we assert what follows from both being
//! within the bound — |GPU − mirror| ≤ 2·bound — which also checks the mirror.

mod common;

use flapsweep::backend::gpu::Gpu;
use flapsweep::backend::validate::{self, Report};
use flapsweep::backend::FastPath;
use flapsweep::core::kinematics::MAX_FOURIER_TERMS;
use flapsweep::core::model::QUANTITIES;
use flapsweep::core::params::Slot;
use flapsweep::spec::Spec;
use std::sync::OnceLock;

/// GPU − mirror bound, in ULPs (2⁻²³) of each output's scale S (see the module doc).
const MIRROR_ULPS: f64 = 256.0;

/// One GPU for every test of this binary (opening lavapipe and compiling the kernel is the slow
/// part); `None` only under `FLAPSWEEP_NO_GPU=1`.
fn engine() -> Option<&'static Gpu> {
    static E: OnceLock<Option<Gpu>> = OnceLock::new();
    E.get_or_init(|| common::gpu("gpu_parity")).as_ref()
}

/// Every model option as a list axis (random sampling draws each independently).
const MODEL: &str = r#"
[model]
translational = ["dickinson1999", "whitney-wood2010", "wang2004", "dickinson-form"]
rotational = ["theory", "constant", "sd2002-measured"]
rotational_coefficient = { from = 0.5, to = 2.5, steps = 5 }
axis = { from = -0.25, to = 1.25, steps = 7 }
added_mass = [true, false]
added_mass_scale = { from = 0.0, to = 2.0, steps = 5 }
rotational_drag_coefficient = [0.0, -2.0, 3.5]
rotational_theory_scale = [0.6, 1.0, 1.5]
"lift_coefficients[0]" = { from = -0.5, to = 1.0, steps = 4 }
"lift_coefficients[1]" = { from = 0.5, to = 2.5, steps = 5 }
"drag_coefficients[0]" = { from = 0.5, to = 3.0, steps = 6 }
"drag_coefficients[1]" = { from = -2.5, to = 0.5, steps = 7 }
torque = ["integrated", "centre-of-pressure"]
rotation_rate = ["alpha-dot", "spanwise"]
wings = [1, 2]
"#;

/// Body rotation and translation (and the hinge offset), ranges about zero.
const BODY: &str = r#"
[body]
body_roll_rate_deg_s = { from = -20, to = 20, steps = 5 }
body_pitch_rate_deg_s = { from = -20, to = 20, steps = 5 }
body_yaw_rate_deg_s = { from = -20, to = 20, steps = 5 }
body_velocity_x_m_s = { from = -0.05, to = 0.05, steps = 5 }
body_velocity_y_m_s = { from = -0.03, to = 0.03, steps = 5 }
body_velocity_z_m_s = { from = -0.03, to = 0.03, steps = 5 }
body_angle_deg = { from = 0, to = 90, steps = 4 }
hinge_x_m = { from = -0.02, to = 0.02, steps = 3 }
hinge_z_m = { from = 0.0, to = 0.03, steps = 3 }
"#;

const FLUID: &str = r#"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
"#;

const RESOLUTION: &str = r#"
[resolution]
time_samples = 48
blade_elements = 8
"#;

/// Fourier coefficients (degrees) for `family = "fourier"`: a stroke, a deviation and a rotation
/// with a few harmonics.
const FOURIER: &str = r#"fourier = { terms = 3, phi_a0 = 5.0, phi_a = [70.0, 0.0, -4.0], phi_b = [0.0, 6.0, 0.0], theta_a0 = 2.0, theta_a = [0.0, 8.0, 0.0], theta_b = [3.0, 0.0, 1.0], psi_a0 = 0.0, psi_a = [0.0, 0.0, 3.0], psi_b = [50.0, 0.0, -6.0] }"#;

/// The kinematics block of each family, with its parameters as ranges.
fn kinematics(family: &str) -> String {
    let specific = match family {
        "sinusoid" => {
            r#"frequency_hz = { from = 0.1, to = 0.3, steps = 5 }
stroke_amplitude_deg = { from = 60, to = 180, steps = 5 }
stroke_offset_deg = { from = -10, to = 10, steps = 3 }
rotation_amplitude_deg = { from = 20, to = 80, steps = 5 }
rotation_phase = { from = -0.2, to = 0.2, steps = 5 }
deviation_amplitude_deg = { from = 0, to = 30, steps = 4 }
deviation_phase_deg = { from = -90, to = 90, steps = 5 }
deviation_offset_deg = { from = -15, to = 15, steps = 3 }
deviation_stroke_slope = [0.0, 0.43]"#
        }
        "berman-wang" => {
            r#"frequency_hz = 0.168
stroke_amplitude_deg = { from = 60, to = 180, steps = 5 }
alpha_mid_deg = { from = 10, to = 80, steps = 8 }
rotation_phase = { from = -0.25, to = 0.25, steps = 5 }
stroke_shape_k = { from = 0.01, to = 0.95, steps = 5 }
rotation_shape_c_eta = { from = 0.1, to = 8.0, steps = 5 }
deviation_amplitude_deg = { from = 0, to = 20, steps = 3 }
deviation_phase_deg = { from = 0, to = 90, steps = 3 }"#
        }
        "sane-dickinson" => {
            r#"frequency_hz = { from = 0.12, to = 0.25, steps = 3 }
stroke_amplitude_deg = { from = 60, to = 180, steps = 5 }
stroke_shape_k = { from = 0.01, to = 0.95, steps = 5 }
alpha_mid_deg = { from = 10, to = 80, steps = 8 }
rotation_phase = { from = -0.25, to = 0.25, steps = 5 }
rotation_duration = { from = 0.05, to = 0.45, steps = 5 }"#
        }
        "constant-rotation" => {
            r#"frequency_hz = { from = 0.1, to = 0.5, steps = 3 }
tip_speed_m_s = { from = 0.05, to = 0.4, steps = 5 }
angular_velocity_rad_s = { from = -3.0, to = 3.0, steps = 7 }
stroke_offset_deg = { from = -30, to = 30, steps = 3 }"#
        }
        "fourier" => FOURIER,
        "two-actuator" => {
            r#"frequency_hz = { from = 0.1, to = 0.3, steps = 3 }
voltage_pp_v = { from = 20, to = 120, steps = 6 }
actuator_phase_deg = { from = -90, to = 90, steps = 7 }
stroke_gain_deg_per_v = { from = 0.8, to = 1.6, steps = 3 }
rotation_gain_deg_per_v = { from = 1.0, to = 3.0, steps = 3 }
deviation_amplitude_deg = [0.0, 10.0]"#
        }
        other => panic!("no family {other}"),
    };
    format!("[kinematics]\nfamily = \"{family}\"\n{specific}\n")
}

fn random_spec(wing: &str, kin: &str, count: u64, seed: u64) -> Spec {
    common::spec(&random_text(wing, kin, MODEL, count, seed))
}

/// The text of [`random_spec`] with a given `[model]` block.
fn random_text(wing: &str, kin: &str, model: &str, count: u64, seed: u64) -> String {
    format!(
        "[wing]\n{wing}\n{FLUID}\n{kin}\n{BODY}\n{model}\n{RESOLUTION}\n[sampling]\nmode = \"random\"\ncount = {count}\nseed = {seed}\n"
    )
}

/// The model options without `axis` (a per-element axis replaces it).
fn model_without_axis() -> String {
    let m = MODEL.replace("axis = { from = -0.25, to = 1.25, steps = 7 }\n", "");
    assert!(!m.contains("axis ="));
    m
}

/// Runs the parity check and asserts both bounds; also that every listed option of every
/// categorical axis was drawn at least once (so "every option" is not left to chance).
fn check(name: &str, spec: &Spec, seed: u64) -> Option<Report> {
    let engine = engine()?;
    let report = validate::run(spec, engine, None, seed).expect("validation runs");
    eprintln!(
        "--- {name}\n{}worst GPU−mirror: {:.1} ULP of S",
        report.render(3),
        report.worst_ulps.iter().fold(0.0f64, |a, b| a.max(*b))
    );
    assert!(
        report.passed(),
        "{name}: {} of {} values exceed the f32 forward error bound against the f64 reference\n{}",
        report.failures,
        report.checked,
        report.render(10)
    );
    for (q, ulps) in report.worst_ulps.iter().enumerate() {
        let limit = mirror_limit(q, &report);
        assert!(
            *ulps <= limit,
            "{name}: {} differs from the f32 CPU mirror by {ulps:.1} ULP of its scale (bound {limit:.0})\n{}",
            QUANTITIES[q].name,
            report.render(10)
        );
    }
    assert!(
        report.cases.len() as u64 >= spec.combinations(),
        "{name}: every sampled combination is checked ({} of {})",
        report.cases.len(),
        spec.combinations()
    );
    for axis in &spec.axes {
        if axis.continuous {
            continue;
        }
        for v in &axis.values {
            // The checked vectors are the f32-rounded inputs the kernel sees.
            let v32 = *v as f32 as f64;
            assert!(
                report.cases.iter().any(|c| c.params[axis.slot] == v32),
                "{name}: {} = {v} was never drawn; raise the count",
                axis.name()
            );
        }
    }
    Some(report)
}

/// The GPU − mirror bound of quantity `q`, in ULPs of S (see the module doc).
fn mirror_limit(q: usize, report: &Report) -> f64 {
    if QUANTITIES[q].name == "omega_hat_peak" {
        2.0 * report.factor * 8_388_608.0
    } else {
        MIRROR_ULPS
    }
}

fn family_test(family: &str, seed: u64) {
    let spec = random_spec("preset = \"robofly\"", &kinematics(family), 96, seed);
    let fam = spec.base.choice(Slot::Family);
    assert_eq!(flapsweep::core::params::FAMILIES[fam], family);
    check(family, &spec, seed);
}

#[test]
fn parity_sinusoid() {
    family_test("sinusoid", 11);
}

#[test]
fn parity_berman_wang() {
    family_test("berman-wang", 12);
}

#[test]
fn parity_sane_dickinson() {
    family_test("sane-dickinson", 13);
}

#[test]
fn parity_constant_rotation() {
    family_test("constant-rotation", 14);
}

#[test]
fn parity_fourier() {
    let spec = random_spec(
        "preset = \"robofly\"",
        &format!(
            "{}frequency_hz = {{ from = 0.1, to = 0.3, steps = 3 }}\n",
            kinematics("fourier")
        ),
        96,
        15,
    );
    assert_eq!(spec.fourier.terms, 3, "the coefficients reach the spec");
    check("fourier", &spec, 15);
}

/// The `fourier` family with every harmonic the engine holds (`MAX_FOURIER_TERMS`), each with
/// a coefficient ∝ 1/k like measured angles: the kernel's coefficient layout (`FOURIER_STRIDE`)
/// and loop reach the last harmonic as the f64 reference and the mirror do.
#[test]
fn parity_fourier_all_terms() {
    let n = MAX_FOURIER_TERMS;
    let spec = random_spec(
        "preset = \"robofly\"",
        &format!(
            "[kinematics]\nfamily = \"fourier\"\nfrequency_hz = {{ from = 0.1, to = 0.3, steps = 3 }}\n{}",
            common::fourier_all_terms(n)
        ),
        64,
        21,
    );
    assert_eq!(spec.fourier.terms, n, "the coefficients reach the spec");
    assert!(spec.fourier.psi.b[n - 1] != 0.0);
    check("fourier, all terms", &spec, 21);
}

#[test]
fn parity_two_actuator() {
    family_test("two-actuator", 16);
}

/// A per-element rotation axis x̂0(r) (MFI: a straight axis line at an angle to the span) on the
/// MFI wing, every family mixed (family itself a random axis).
#[test]
fn parity_axis_line_all_families() {
    let kin = format!(
        "[kinematics]\nfamily = [\"sinusoid\", \"berman-wang\", \"sane-dickinson\", \"constant-rotation\", \"fourier\", \"two-actuator\"]\nfrequency_hz = {{ from = 100, to = 140, steps = 3 }}\nstroke_amplitude_deg = {{ from = 60, to = 150, steps = 4 }}\nalpha_mid_deg = {{ from = 20, to = 70, steps = 4 }}\ntip_speed_m_s = {{ from = 1, to = 3, steps = 3 }}\nangular_velocity_rad_s = {{ from = -300, to = 300, steps = 3 }}\n{FOURIER}\n"
    );
    let spec = common::spec(&random_text(
        "preset = \"mfi\"\naxis_line = { angle_deg = 12.0, point_m = [0.0, -0.0005] }",
        &kin,
        &model_without_axis(),
        144,
        17,
    ));
    assert!(spec.axis_line.is_some());
    let elements = spec.elements();
    let x0: Vec<f64> = elements.iter().map(|e| e.x0_hat).collect();
    assert!(
        x0.iter().all(|v| v.is_finite()) && x0.windows(2).any(|w| w[0] != w[1]),
        "an axis line gives each element its own x̂0: {x0:?}"
    );
    check("axis line, all families", &spec, 17);
}

/// A measured axis (`x_le_m` column of the wing CSV: x̂0 = x_LE/c per element, docs/MODEL.md §3)
/// with a curved leading edge, x̂0 from 0.16 to 0.44 along the span; the kernel reads the
/// per-element x̂0 as for an axis line.
#[test]
fn parity_measured_axis() {
    let dir = common::TempDir::new("parity-le");
    std::fs::write(
        dir.join("bee.csv"),
        "r_mm,chord_mm,x_le_mm\n1,1.5,0.24\n4,3.6,0.9\n9,4.1,1.3\n13,2.2,0.97\n14,0.8,0.35\n",
    )
    .unwrap();
    let text = random_text(
        "csv = \"bee.csv\"",
        &kinematics("sinusoid"),
        &model_without_axis(),
        96,
        19,
    );
    let spec = Spec::parse(&text, "bee.toml", dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert!(spec.leading_edge.is_some());
    let x0: Vec<f64> = spec.elements().iter().map(|e| e.x0_hat).collect();
    assert!(
        x0.iter().all(|v| (0.15..0.45).contains(v)) && x0.windows(2).any(|w| w[0] != w[1]),
        "x̂0 = x_LE/c per element: {x0:?}"
    );
    check("measured axis (x_le_m)", &spec, 19);
}

/// The same families with a constant axis and no body motion, grid-free: a wider random draw
/// over the model options alone (robofly in oil, the SD02 set-up).
#[test]
fn parity_model_options_hover() {
    let kin = "[kinematics]\nfamily = [\"berman-wang\", \"sane-dickinson\", \"sinusoid\"]\nfrequency_hz = 0.168\nstroke_amplitude_deg = { from = 60, to = 180, steps = 5 }\nalpha_mid_deg = { from = 10, to = 80, steps = 8 }\nrotation_phase = { from = -0.25, to = 0.25, steps = 5 }\n";
    let spec = common::spec(&format!(
        "[wing]\npreset = \"robofly\"\n{FLUID}\n{kin}\n{MODEL}\n{RESOLUTION}\n[sampling]\nmode = \"random\"\ncount = 192\nseed = 18\n"
    ));
    assert!(spec.axis_line.is_none());
    let e = spec.elements();
    assert!(
        e.iter().all(|e| e.x0_hat.is_nan()),
        "a constant axis: no per-element x̂0"
    );
    check("model options (constant axis)", &spec, 18);
}

/// The shipped example, a validation sample as `flapsweep validate` draws it.
#[test]
fn parity_hover_map_sample() {
    hover_map_sample(Spec::hover_map());
}

/// The shipped example with an odd `time_samples`: sample 30 of 61 lies exactly on the stroke
/// reversal at T/2, where the section speed is zero to rounding (docs/MODEL.md §5).
#[test]
fn parity_hover_map_sample_on_the_reversal() {
    let mut spec = Spec::hover_map();
    spec.time_samples = 61;
    hover_map_sample(spec);
}

fn hover_map_sample(spec: Spec) {
    let Some(engine) = engine() else { return };
    let report = validate::run(&spec, engine, Some(300), 1).expect("validation runs");
    assert!(report.passed(), "{}", report.render(10));
    assert!(report.cases.len() >= 300);
    eprintln!(
        "hover map, {} samples: worst {:.3} of the bound, GPU−mirror {:.1} ULP",
        spec.time_samples,
        report.worst(),
        report.worst_ulps.iter().fold(0.0f64, |a, b| a.max(*b))
    );
    for (q, ulps) in report.worst_ulps.iter().enumerate() {
        assert!(
            *ulps <= mirror_limit(q, &report),
            "{}: {ulps}",
            QUANTITIES[q].name
        );
    }
}

/// [`MODEL`] with the translational set, rotational model and rotation rate fixed, as a random
/// spec of 24 draws.
fn compiled_in_spec(kin: &str, tr: &str, ro: &str, rate: &str, seed: u64) -> Spec {
    let model = MODEL
        .replace(
            "translational = [\"dickinson1999\", \"whitney-wood2010\", \"wang2004\", \"dickinson-form\"]",
            &format!("translational = \"{tr}\""),
        )
        .replace(
            "rotational = [\"theory\", \"constant\", \"sd2002-measured\"]",
            &format!("rotational = \"{ro}\""),
        )
        .replace(
            "rotation_rate = [\"alpha-dot\", \"spanwise\"]",
            &format!("rotation_rate = \"{rate}\""),
        );
    // The Dickinson-form coefficients are refused under another set.
    let model = if tr == "dickinson-form" {
        model
    } else {
        model
            .lines()
            .filter(|l| !l.contains("_coefficients["))
            .collect::<Vec<_>>()
            .join("\n")
    };
    common::spec(&format!(
        "[wing]\npreset = \"robofly\"\n{FLUID}\n{kin}\n{BODY}\n{model}\n{RESOLUTION}\n[sampling]\nmode = \"random\"\ncount = 24\nseed = {seed}\n"
    ))
}

/// Berman–Wang kinematics (its C_η = 50 edge cases included) with wang2004, constant, α̇
/// compiled in, seed 54: the kernel and the CPU fast path, both on `real`'s polynomial tanh
/// and asin, stay within the bound (before them the fast path exceeded it on draw #20's yaw
/// torque, 1.57 of the bound).
#[test]
fn parity_berman_wang_compiled_in_seed_54() {
    let spec = compiled_in_spec(
        &kinematics("berman-wang"),
        "wang2004",
        "constant",
        "alpha-dot",
        54,
    );
    check(
        "berman-wang compiled in: wang2004, constant, alpha-dot",
        &spec,
        54,
    );
    let cpu = validate::run(&spec, &FastPath, None, 54).expect("validation runs");
    assert!(cpu.passed(), "fast path:\n{}", cpu.render(10));
}

/// Options a sweep fixes are compiled into the kernel (`gpu::Options`, WGSL `override`
/// constants), so each fixed value is its own pipeline: every translational set × rotational
/// model × rotation rate, fixed, passes the same check as the per-combination kernel above
/// (where the three are axes, read per combination). Sinusoidal kinematics: the options are
/// under test here, and Berman–Wang's C_η = 50 edge case is sensitive on its own: it amplifies
/// the f32 error of tanh beyond the validation bound for some option sets and draws (e.g.
/// wang2004, constant, α̇: seed 54, its validation case 45), with the per-combination kernel as
/// well.
#[test]
fn parity_options_compiled_in() {
    use flapsweep::backend::gpu::Options;
    let kin = kinematics("sinusoid");
    let sets = [
        "dickinson1999",
        "whitney-wood2010",
        "wang2004",
        "dickinson-form",
    ];
    let models = ["theory", "constant", "sd2002-measured"];
    let rates = ["alpha-dot", "spanwise"];
    let mut n = 0;
    for (i, tr) in sets.iter().enumerate() {
        for (j, ro) in models.iter().enumerate() {
            for (k, rate) in rates.iter().enumerate() {
                let seed = 40 + n;
                let spec = compiled_in_spec(&kin, tr, ro, rate, seed);
                let fixed = Options::of_spec(&spec);
                assert_eq!(
                    (fixed.translational, fixed.rotational, fixed.rotation_rate),
                    (i as u32, j as u32, k as u32),
                    "{tr}, {ro}, {rate}: the choice indices are compiled in"
                );
                check(&format!("compiled in: {tr}, {ro}, {rate}"), &spec, seed);
                n += 1;
            }
        }
    }
    let free = Options::of_spec(&random_spec(
        "preset = \"robofly\"",
        &kinematics("sinusoid"),
        8,
        1,
    ));
    assert_eq!(
        free,
        Options::NONE_FIXED,
        "swept options are read per combination"
    );
}

/// The points mode (`Gpu::run_points`: what `flapsweep sensitivity` runs on a GPU), for random
/// point sets over every model option and the body's motion: the kernel's axis columns are the
/// uploaded values bit for bit, its outputs are those of the same vectors uploaded whole
/// (`run_params`) bit for bit, within the f64 forward error bound of the reference, and within
/// the GPU − mirror bound of the f32 mirror of the same points (`reference::point_rows`).
#[test]
fn points_mode_matches_the_reference_and_the_mirror() {
    use flapsweep::backend::{reference, row_width};
    use flapsweep::core::model::{self, N_QUANTITIES};
    use flapsweep::sampling::pcg::unit_hash;
    let Some(g) = engine() else {
        return;
    };
    for (family, seed) in [
        ("berman-wang", 31),
        ("sinusoid", 32),
        ("sane-dickinson", 33),
    ] {
        let spec = random_spec("preset = \"robofly\"", &kinematics(family), 1, seed);
        let (d, n) = (spec.axes.len(), 160u64);
        let values: Vec<f64> = (0..n)
            .flat_map(|i| {
                let spec = &spec;
                (0..d).map(move |j| spec.axes[j].sample(unit_hash(seed, i, j as u64)))
            })
            .collect();
        let v32: Vec<f32> = values.iter().map(|x| *x as f32).collect();
        let prep = g.prepare(&spec).unwrap();
        let rows = g.run_points(&spec, &prep, &v32).unwrap();
        let w = row_width(d);
        assert_eq!(rows.len(), n as usize * w);
        let params: Vec<_> = values
            .chunks_exact(d)
            .map(|u| spec.params_of_point(u).cast::<f32>())
            .collect();
        let whole = g.run_params(&spec, &prep, &params).unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&rows),
            bits(&whole),
            "{family}: points vs whole vectors"
        );
        let elements = spec.elements();
        let mirror = reference::point_rows::<f32>(&spec, &elements, &values);
        let mut report = Report {
            backend: "points".into(),
            factor: validate::Tolerance::default()
                .factor(spec.blade_elements * 2, spec.time_samples),
            ..Default::default()
        };
        for (i, (r, m)) in rows.chunks_exact(w).zip(mirror.chunks_exact(w)).enumerate() {
            for j in 0..d {
                assert_eq!(r[j].to_bits(), v32[i * d + j].to_bits(), "{family} row {i}");
            }
            let p = params[i].cast::<f64>();
            let (s, scales) = model::evaluate(&p, &spec.fourier, &elements, spec.time_samples);
            let column =
                |row: &[f32]| -> [f64; N_QUANTITIES] { std::array::from_fn(|q| row[d + q] as f64) };
            report.record(validate::Case {
                label: format!("{family} point {i}"),
                params: p,
                reference: s.to_array(),
                scales,
                tested: column(r),
                mirror: column(m),
                valid: r[w - 1] == 1.0,
            });
        }
        assert!(report.passed(), "{family}\n{}", report.render(10));
        for (q, ulps) in report.worst_ulps.iter().enumerate() {
            let limit = mirror_limit(q, &report);
            assert!(
                *ulps <= limit,
                "{family}: {} is {ulps:.1} ULP of S from the mirror (bound {limit:.0})",
                QUANTITIES[q].name
            );
        }
        eprintln!(
            "{family}: {d} axes, {n} points; worst fraction of the f64 bound {:.3}, worst GPU−mirror {:.1} ULP of S",
            report.worst(),
            report.worst_ulps.iter().fold(0.0f64, |a, b| a.max(*b))
        );
    }
}
