//! `flapsweep fit` end to end, spec parsing included: one wingbeat of 200
//! non-uniform samples of a model-generated forces CSV, every linear coefficient free (the
//! Dickinson form's c0, c1, d0, d1, C_rot, the added-mass scale: 6). Run:
//! `cargo bench --bench fit` (QSM-insects' L-BFGS-B, 14 coefficients: 0.7–0.9 s).
//!
//! And a CFD-sized case: 2,210 samples of forward flight (u0 ≠ 0: the element loop) with 1,024
//! blade elements and 6 free coefficients, fitted (the design matrix from one pass of the model,
//! `model::linear_sums`) beside the same design built as before, one model evaluation per
//! column plus F(0) and the model at β̂ (8 evaluations).

use criterion::{criterion_group, criterion_main, Criterion};
use flapsweep::core::params::Slot;
use flapsweep::fit;
use flapsweep::spec::Spec;
use std::path::Path;

const SPEC: &str = r#"
[wing]
preset = "robofly"
[kinematics]
family = "sinusoid"
frequency_hz = 0.25
stroke_amplitude_deg = 150
alpha_mid_deg = 40
rotation_phase = 0.08
deviation_amplitude_deg = 10
[model]
translational = "dickinson-form"
rotational = "constant"
added_mass = true
wings = 1
"#;
const FREE: &str = "lift_coefficients,drag_coefficients,rotational_coefficient,added_mass_scale";

/// The forces CSV: the model with non-default coefficients at 200 jittered times of 4 s.
fn forces_csv() -> String {
    let s = Spec::parse(SPEC, "bench.toml", Path::new(".")).unwrap();
    let mut p = s.base;
    for (slot, v) in [
        (Slot::LiftCoefficient0, 0.31),
        (Slot::LiftCoefficient1, 1.37),
        (Slot::DragCoefficient0, 2.05),
        (Slot::DragCoefficient1, -1.28),
        (Slot::RotationalCoefficient, 1.21),
        (Slot::AddedMassScale, 0.83),
    ] {
        p[slot] = v;
    }
    let t: Vec<f64> = (0..200)
        .map(|i| 4.0 * (i as f64 + 0.5 + 0.3 * (i as f64 * 1.7).sin()) / 200.0)
        .collect();
    let mut out = String::from("t_s,fx_N,fy_N,fz_N\n");
    for (t, v) in t.iter().zip(fit::model_terms(&s, &p, &t)) {
        out.push_str(&format!("{t:e},{:e},{:e},{:e}\n", v[0].x, v[0].y, v[0].z));
    }
    out
}

/// The CFD-sized spec: forward flight, 1,024 elements.
const CFD: &str = r#"
[wing]
preset = "robofly"
[kinematics]
family = "sinusoid"
frequency_hz = 0.25
stroke_amplitude_deg = 150
alpha_mid_deg = 40
rotation_phase = 0.08
deviation_amplitude_deg = 10
[body]
body_velocity_x_m_s = 0.05
[model]
translational = "dickinson-form"
rotational = "constant"
added_mass = true
wings = 1
[resolution]
blade_elements = 1024
"#;

fn cfd_case() -> (Spec, fit::Samples) {
    let s = Spec::parse(CFD, "cfd.toml", Path::new(".")).unwrap();
    let mut p = s.base;
    p[Slot::DragCoefficient0] = 2.05;
    p[Slot::RotationalCoefficient] = 1.21;
    let n = 2210;
    let t: Vec<f64> = (0..n).map(|i| 4.0 * (i as f64 + 0.5) / n as f64).collect();
    let f = fit::model_terms(&s, &p, &t)
        .iter()
        .map(|v| [v[0].x, v[0].y, v[0].z])
        .collect();
    let data = fit::Samples {
        file: "cfd.csv".into(),
        lines: (2..n + 2).collect(),
        t,
        f,
    };
    (s, data)
}

fn bench_cfd(c: &mut Criterion) {
    let (s, data) = cfd_case();
    let free = fit::parse_free(FREE).unwrap();
    let mut g = c.benchmark_group("cfd-sized");
    g.sample_size(10);
    g.bench_function("fit 2210 samples x 1024 elements, 6 free (one pass)", |b| {
        b.iter(|| fit::fit(&s, &data, &free, None).unwrap())
    });
    g.bench_function(
        "design 2210 samples x 1024 elements, 6 free (one evaluation per column, before)",
        |b| {
            b.iter(|| {
                let mut p0 = s.base;
                for &f in &free {
                    p0[f] = 0.0;
                }
                let mut total = 0.0;
                for j in 0..free.len() + 2 {
                    let mut p = p0;
                    if j < free.len() {
                        p[free[j]] = 1.0;
                    }
                    total += fit::model_terms(&s, &p, &data.t)[0][0].x;
                }
                total
            })
        },
    );
    g.finish();
}

fn bench(c: &mut Criterion) {
    let csv = forces_csv();
    c.bench_function(
        "fit 200 samples, 6 free coefficients (spec + CSV parse + solve)",
        |b| {
            b.iter(|| {
                let s = Spec::parse(SPEC, "bench.toml", Path::new(".")).unwrap();
                let data = fit::parse_forces(&csv, "forces.csv").unwrap();
                let free = fit::parse_free(FREE).unwrap();
                fit::fit(&s, &data, &free, None).unwrap()
            })
        },
    );
}

criterion_group!(benches, bench, bench_cfd);
criterion_main!(benches);
