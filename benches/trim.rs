//! `flapsweep trim` on the worked hover problem (examples/trim-hover.toml: four free
//! parameters, 1 mg): the global stage of 2¹⁶ Sobol' points on the CPU fast path plus 8 local
//! starts, and the 16-point power curve over body mass 0.5–2 mg with warm starts; the median of
//! 3 runs of each, side by side in one process, with the evaluations of each stage. Run:
//! `cargo bench --bench trim` (targets: one trim ≤ 5 s, the curve ≤ 4× one trim).

use flapsweep::backend::FastPath;
use flapsweep::spec::Spec;
use flapsweep::trim::{self, Problem, Settings};
use std::path::Path;
use std::time::Instant;

const SPEC: &str = include_str!("../examples/trim-hover.toml");

fn weight(mg: f64) -> f64 {
    mg * 1e-6 * trim::G
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let spec = Spec::parse(SPEC, "trim-hover.toml", Path::new("examples")).unwrap();
    let require = [format!("vertical_force_mean = {:e}", weight(1.0))];
    let problem = Problem::new(spec, "power_mean", &require).unwrap();
    let settings = Settings {
        global: 1 << 16,
        starts: 8,
        ..Settings::default()
    };
    let masses: Vec<f64> = (0..16).map(|i| 0.5 + 1.5 * i as f64 / 15.0).collect();
    let (mut one, mut curve) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        let t = Instant::now();
        let r = trim::solve(&problem, &FastPath, &settings).unwrap();
        one.push(t.elapsed().as_secs_f64());
        let o = r.optimum.as_ref().expect("an optimum");
        println!(
            "one trim: {:.3} s; global {} points in {:.3} s, local {} evaluations with gradients in {:.3} s; P = {:.6e} W, {} distinct optima",
            one.last().unwrap(),
            r.global.evaluations,
            r.global.seconds,
            r.local.evaluations,
            r.local.seconds,
            o.objective,
            r.local_optima.len()
        );
        let t = Instant::now();
        let trims = trim::sequence(&problem, &FastPath, &settings, &masses, |p, m| {
            p.constraints[0].shift = weight(m) - weight(1.0);
        });
        curve.push(t.elapsed().as_secs_f64());
        let evaluations: Vec<u64> = trims
            .iter()
            .map(|t| {
                t.as_ref()
                    .map_or(0, |t| t.global.evaluations + t.local.evaluations)
            })
            .collect();
        let converged = trims
            .iter()
            .filter(|t| {
                matches!(
                    t,
                    Ok(trim::Trim {
                        optimum: Some(_),
                        ..
                    })
                )
            })
            .count();
        println!(
            "power curve: {:.3} s, {converged}/16 optima, evaluations per point {evaluations:?}",
            curve.last().unwrap()
        );
    }
    let (a, b) = (median(one), median(curve));
    println!(
        "median: one trim {a:.3} s, 16-point power curve {b:.3} s = {:.2} × one trim ({} threads)",
        b / a,
        rayon::current_num_threads()
    );
}
