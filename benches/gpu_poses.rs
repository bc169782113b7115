//! The pose pre-pass (`Gpu::share_poses`) against every combination computing its own poses,
//! side by side in one process on the first GPU adapter (lavapipe where there is no GPU): the
//! hover map (x̂0 fastest: runs of 10), the forward workload (body velocity × x̂0 fastest: runs
//! of 20) and the design workload (fastest axis kinematic: no pre-pass either way, so the two
//! columns measure the noise). `REPS` repetitions in alternating order (the machine may be
//! shared: both see the same load), medians, combinations/s. Each repetition runs the spec's
//! first `ROWS` combinations at the spec's resolution. `cargo bench --bench gpu_poses`.

use flapsweep::backend::gpu::{pose_run_len, Api, Gpu};
use flapsweep::spec::Spec;
use std::path::Path;
use std::time::Instant;

const ROWS: u64 = 10_000;
const REPS: usize = 11;

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` does not: then one short
    // repetition of 128 rows checks that the bench runs.
    let timed = std::env::args().any(|a| a == "--bench");
    let (rows_cap, reps) = if timed { (ROWS, REPS) } else { (128, 1) };
    let mut g = match Gpu::open(Api::Any, None) {
        Ok(g) => g,
        Err(e) if std::env::var("FLAPSWEEP_NO_GPU").as_deref() == Ok("1") => {
            eprintln!("\n!!!!!!!! gpu_poses: NO GPU, NOTHING MEASURED ({e}) !!!!!!!!\n");
            return;
        }
        Err(e) => {
            eprintln!("gpu_poses: no GPU adapter ({e}): nothing measured (FLAPSWEEP_NO_GPU=1 says so on purpose)");
            std::process::exit(1);
        }
    };
    println!("adapter: {} ({})", g.adapter.name, g.adapter.device_type);
    let workloads = [
        ("hover", flapsweep::spec::HOVER_MAP),
        ("forward", include_str!("../examples/bench-forward.toml")),
        ("design", include_str!("../examples/bench-design.toml")),
    ];
    for (name, text) in workloads {
        let spec = Spec::parse(text, name, Path::new(".")).expect("spec parses");
        let rows = rows_cap.min(spec.combinations());
        let prep = g.prepare(&spec).expect("prepare");
        // Compiles the pre-pass and warms both paths (not timed).
        for share in [false, true] {
            g.share_poses = share;
            g.run_chunk(&spec, &prep, 0, 64).expect("warm-up");
        }
        let mut times = [Vec::new(), Vec::new()];
        for rep in 0..reps {
            // Alternating order, so that neither always runs first.
            let order = if rep % 2 == 0 { [0, 1] } else { [1, 0] };
            for i in order {
                g.share_poses = i == 1;
                let t = Instant::now();
                g.run_chunk(&spec, &prep, 0, rows).expect("chunk");
                times[i].push(t.elapsed().as_secs_f64());
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let alone = median(&mut times[0]);
        let shared = median(&mut times[1]);
        println!(
            "{name}: {rows} combinations × {} instants × {} elements, runs of {}: unshared {:.0} comb/s, shared {:.0} comb/s ({:.2}×)",
            spec.time_samples,
            spec.blade_elements,
            pose_run_len(&spec),
            rows as f64 / alone,
            rows as f64 / shared,
            alone / shared
        );
    }
}
