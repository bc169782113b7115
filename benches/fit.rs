//! `flapsweep fit` end to end, spec parsing included: one wingbeat of 200
//! non-uniform samples of a model-generated forces CSV, every linear coefficient free (the
//! Dickinson form's c0, c1, d0, d1, C_rot, the added-mass scale: 6). Run:
//! `cargo bench --bench fit` (QSM-insects' L-BFGS-B, 14 coefficients: 0.7–0.9 s).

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

criterion_group!(benches, bench);
criterion_main!(benches);
