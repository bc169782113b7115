//! The fitted-coefficient keys (docs/MODEL.md §6, §8): `translational =
//! "dickinson-form"` with its defaults is `dickinson1999` bit for bit on every path (f64
//! reference, f32 mirror, fast path, GPU kernel), `added_mass_scale` scales SD02 eq. 3, and the
//! vector keys parse unambiguously.

mod common;

use flapsweep::backend::{fastpath, reference};
use flapsweep::core::params::Slot;
use flapsweep::spec::Spec;
use std::path::Path;

fn parse(text: &str) -> Result<Spec, String> {
    Spec::parse(text, "k.toml", Path::new(".")).map_err(|e| e.to_string())
}

/// A small grid that takes both the span-moment collapse (no body motion) and the element loop
/// (body velocity), with every rotational model.
fn grid(model: &str) -> Spec {
    common::spec(&format!(
        r#"
[wing]
preset = "robofly"
[kinematics]
family = "sinusoid"
frequency_hz = 0.2
stroke_amplitude_deg = [90, 160]
rotation_amplitude_deg = [20, 45, 70]
[body]
body_velocity_x_m_s = [0.0, 0.03]
[model]
rotational = ["theory", "constant", "sd2002-measured"]
{model}
[resolution]
time_samples = 24
blade_elements = 8
"#
    ))
}

const DEFAULT_FORM: &str = "translational = \"dickinson-form\"\nlift_coefficients = [0.225, 1.58]\ndrag_coefficients = [1.92, -1.55]";

#[test]
fn dickinson_form_with_its_defaults_is_dickinson1999_on_every_cpu_path() {
    let a = grid("translational = \"dickinson1999\"");
    for form in [DEFAULT_FORM, "translational = \"dickinson-form\""] {
        let b = grid(form);
        assert_eq!(a.combinations(), b.combinations());
        let (ea, eb) = (a.elements(), b.elements());
        let n = a.combinations();
        let r64 = |s: &Spec, e| reference::cpu_rows::<f64>(s, e, 0, n);
        let r32 = |s: &Spec, e| reference::cpu_rows::<f32>(s, e, 0, n);
        assert_eq!(r64(&a, &ea), r64(&b, &eb), "f64 reference");
        assert_eq!(r32(&a, &ea), r32(&b, &eb), "f32 mirror");
        assert_eq!(
            fastpath::rows(&a, &ea, 0, n),
            fastpath::rows(&b, &eb, 0, n),
            "fast path"
        );
    }
}

#[test]
fn dickinson_form_with_its_defaults_is_dickinson1999_on_the_gpu() {
    let Some(gpu) = common::gpu("coefficient_keys") else {
        return;
    };
    let a = grid("translational = \"dickinson1999\"");
    let b = grid(DEFAULT_FORM);
    let n = a.combinations();
    let (ra, rb) = (gpu_rows(&gpu, &a), gpu_rows(&gpu, &b));
    assert!(ra.iter().any(|v| *v != 0.0));
    assert_eq!(ra, rb, "compiled-in dickinson1999 vs dickinson-form");
    // And with the set a swept axis (read per combination): the two halves of the grid agree.
    let both = grid(
        "translational = [\"dickinson1999\", \"dickinson-form\"]\nlift_coefficients = [0.225, 1.58]",
    );
    assert_eq!(both.combinations(), 2 * n);
    let r = gpu_rows(&gpu, &both);
    // The set is the last axis (fastest): rows 2i and 2i + 1 differ only in it.
    let axes = both.axes.len();
    assert_eq!(both.axes[axes - 1].slot, Slot::Translational);
    let width = flapsweep::backend::row_width(axes);
    for i in 0..n as usize {
        let (x, y) = (2 * i * width, (2 * i + 1) * width);
        assert_eq!(
            r[x + axes..x + width],
            r[y + axes..y + width],
            "rows {} and {}",
            2 * i,
            2 * i + 1
        );
    }
}

fn gpu_rows(gpu: &flapsweep::backend::gpu::Gpu, s: &Spec) -> Vec<f32> {
    let prep = gpu.prepare(s).expect("kernel prepares");
    gpu.run_chunk(s, &prep, 0, s.combinations())
        .expect("kernel runs")
}

#[test]
fn other_coefficients_change_the_force_and_added_mass_scale_scales_it() {
    let base = grid("translational = \"dickinson-form\"");
    let other = grid(
        "translational = \"dickinson-form\"\nlift_coefficients = [0.3, 1.2]\ndrag_coefficients = [2.1, -1.4]",
    );
    let n = base.combinations();
    let (e0, e1) = (base.elements(), other.elements());
    assert_ne!(
        reference::cpu_rows::<f64>(&base, &e0, 0, n),
        reference::cpu_rows::<f64>(&other, &e1, 0, n)
    );
    // added_mass_scale: the added-mass force is linear in it (SD02 eq. 3 × s).
    let p = base.base;
    let fourier = base.fourier;
    let k = |s: f64| {
        let mut q = p;
        q[Slot::AddedMassScale] = s;
        flapsweep::core::model::Consts::new(&q)
    };
    let t = 0.37 / p[Slot::Frequency];
    let added = |s: f64| {
        let (_, w) = flapsweep::core::model::instant(&p, &k(s), &fourier, &e0, t);
        w[0].added
    };
    let (a1, a3) = (added(1.0), added(3.0));
    assert!(a1.length() > 0.0);
    assert!((a3 - a1 * 3.0).length() <= 1e-14 * a3.length());
    assert_eq!(added(0.0).length(), 0.0);
}

#[test]
fn vector_keys_parse_and_ambiguous_input_is_refused() {
    let s = parse(
        "[model]\ntranslational = \"dickinson-form\"\nlift_coefficients = [0.3, 1.2]\n\"drag_coefficients[1]\" = [-1.0, -1.5, -2.0]\n",
    )
    .unwrap();
    assert_eq!(s.base[Slot::LiftCoefficient0], 0.3);
    assert_eq!(s.base[Slot::LiftCoefficient1], 1.2);
    assert_eq!(s.axes.len(), 1);
    assert_eq!(s.axes[0].slot, Slot::DragCoefficient1);
    assert_eq!(s.axes[0].name(), "drag_coefficients[1]");

    let cases: &[(&str, &[&str])] = &[
        // Three values: not a vector of two, and not an axis either.
        (
            "[model]\ntranslational = \"dickinson-form\"\nlift_coefficients = [0.1, 0.2, 0.3]\n",
            &["k.toml:3:21", "model.lift_coefficients takes exactly 2 numbers", "\"lift_coefficients[0]\" = [0.1, 0.2, 0.3]"],
        ),
        // A list inside the vector: say where to put an axis.
        (
            "[model]\ntranslational = \"dickinson-form\"\nlift_coefficients = [[0.1, 0.2], 1.58]\n",
            &["k.toml:3:22", "model.lift_coefficients[0] (in model.lift_coefficients) must be one number", "its own key"],
        ),
        (
            "[model]\ntranslational = \"dickinson-form\"\ndrag_coefficients = 1.9\n",
            &["k.toml:3:21", "must be a list of 2 numbers"],
        ),
        // The vector and one of its components.
        (
            "[model]\ntranslational = \"dickinson-form\"\n\"lift_coefficients[0]\" = [0.1, 0.2]\nlift_coefficients = [0.1, 1.5]\n",
            &["k.toml:4:1", "both given"],
        ),
        // Under another coefficient set the keys would be ignored: refused.
        (
            "[model]\nlift_coefficients = [0.1, 1.5]\n",
            &["k.toml:2:1", "only with model.translational = \"dickinson-form\""],
        ),
        (
            "[model]\ntranslational = \"dickinson-form\"\nlift_coefficients = [0.1, nan]\n",
            &["k.toml:3:27", "model.lift_coefficients[1]", "not a finite number"],
        ),
    ];
    for (text, want) in cases {
        let e = parse(text).expect_err(text);
        for w in *want {
            assert!(e.contains(w), "{text}\n→ {e}\nlacks `{w}`");
        }
    }
}
