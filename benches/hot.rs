//! Criterion benches of the hot functions on the standard workload's first combination
//! (examples/bench-forward.toml: element loop) and on the hover map's (span-moment collapse).
//! `cargo bench --bench hot`; the side-by-side figures of every path are `flapsweep bench`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use flapsweep::app::bench::{FORWARD_SPEC, HOVER_SPEC};
use flapsweep::core::kinematics;
use flapsweep::core::model::{self, Consts, Integration};
use flapsweep::core::params::Params;
use flapsweep::spec::Spec;
use std::path::Path;

fn spec(text: &str) -> Spec {
    Spec::parse(text, "bench.toml", Path::new(".")).unwrap()
}

fn hot(c: &mut Criterion) {
    let fwd = spec(FORWARD_SPEC);
    let hover = spec(HOVER_SPEC);
    let el = fwd.elements();
    let p64: Params<f64> = fwd.params(12_345);
    let p32: Params<f32> = p64.cast();
    let f64s = fwd.fourier;
    let f32s = fwd.fourier.cast::<f32>();
    let nt = fwd.time_samples;

    c.bench_function(
        "model::evaluate f64 (forward, 128 t × 16 el × 2 wings)",
        |b| b.iter(|| model::evaluate(black_box(&p64), &f64s, &el, nt)),
    );
    c.bench_function("model::evaluate f32 (forward)", |b| {
        b.iter(|| model::evaluate(black_box(&p32), &f32s, &el, nt))
    });
    let h64: Params<f64> = hover.params(12_345);
    c.bench_function("model::evaluate f64 (hover, collapsed)", |b| {
        b.iter(|| model::evaluate(black_box(&h64), &hover.fourier, &el, nt))
    });
    c.bench_function("model::evaluate f64 (hover, element loop forced)", |b| {
        b.iter(|| {
            model::evaluate_with(
                black_box(&h64),
                &hover.fourier,
                &el,
                nt,
                Integration::Elements,
            )
        })
    });

    // One wing at one instant: the element loop alone.
    let t = 0.3 / p64[flapsweep::core::params::Slot::Frequency];
    let k64 = Consts::new(&p64);
    let a64 = kinematics::angles(&p64, &f64s, t);
    let w64 = model::pose(&a64);
    let s64 = model::section(&w64, k64.hinge, k64.body_velocity, k64.body_rate);
    c.bench_function("model::blade_elements f64 (16 elements)", |b| {
        b.iter(|| model::blade_elements(&k64, black_box(&s64), 0.1, &el))
    });
    let k32 = Consts::new(&p32);
    let a32 = kinematics::angles(&p32, &f32s, t as f32);
    let w32 = model::pose(&a32);
    let s32 = model::section(&w32, k32.hinge, k32.body_velocity, k32.body_rate);
    c.bench_function("model::blade_elements f32 (16 elements)", |b| {
        b.iter(|| model::blade_elements(&k32, black_box(&s32), 0.1, &el))
    });
    let m64 = model::span_moments(&el).unwrap();
    c.bench_function("model::span_moment_sums f64 (the collapse)", |b| {
        b.iter(|| model::span_moment_sums(&k64, black_box(&s64), 0.1, &m64))
    });

    c.bench_function("kinematics::angles f64 (berman-wang)", |b| {
        b.iter(|| kinematics::angles(black_box(&p64), &f64s, black_box(t)))
    });
    c.bench_function("kinematics::angles f32 (berman-wang)", |b| {
        b.iter(|| kinematics::angles(black_box(&p32), &f32s, black_box(t as f32)))
    });

    let few = flapsweep::app::bench::subset(&fwd, 256);
    c.bench_function(
        "fastpath::rows (256 forward combinations, all cores)",
        |b| b.iter(|| flapsweep::backend::fastpath::rows(&few, &el, 0, few.combinations())),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = hot
}
criterion_main!(benches);
