//! `flapsweep bench`: one standard workload on every path, side by side, in one run.
//!
//! # The workloads
//! * **forward** (the standard workload, `examples/bench-forward.toml`, built in): the hover
//!   map's kinematics and model — robofly wing in mineral oil, Berman–Wang kinematics,
//!   dickinson1999 translational, theory rotational, added mass, integrated torques, both
//!   wings — in slow forward flight (body velocity 0.02 / 0.05 m/s), 128 time samples × 16
//!   blade elements × 2 wings. The body velocity makes u0 ≠ 0, so every path runs its
//!   element loop with all terms on.
//! * **hover** (`examples/hover-map.toml`, built in): the same without body velocity, where
//!   the span-moment collapse is exact and every path takes it.
//!
//! # The paths
//! The f64 reference (`model::evaluate::<f64>`) on all cores, as `sweep --backend reference`
//! runs it, so that every ratio is at the same thread count; the CPU fast path
//! (`fastpath::rows`) on all cores; the GPU path (`Gpu::run_chunk`: dispatch, copy, readback)
//! on every adapter wgpu finds. Each is timed on the spec's first combinations (grid order:
//! the fast axes all vary), calibrated so that one repetition lasts about `--seconds`, and the
//! median of `--reps` repetitions is reported, with the range.
//!
//! Rates: combinations/s, and element evaluations/s = combinations/s × time samples × blade
//! elements × wings (for the collapsed workload an *equivalent* rate: the evaluations the
//! element loop would have made). Ratios are to the f64 reference on the same workload.
//!
//! # Design workloads
//! Workloads in which every combination has its own kinematics, with ns per instant and the
//! fraction of the flop limit: [`design`].
//!
//! # End to end
//! A whole sweep (`Plan::run`: spec → NPY + sidecar on disk, chunked, synced, manifest) of a
//! subset of the forward workload (`--e2e-rows` combinations: its leading axes trimmed) is
//! timed against the same rows produced by the path alone in the same chunks (kernel time).
//!
//! Speed is never asserted here: the figures go to the screen, `--json` or `--markdown`
//! (`flapsweep bench --markdown > results/BENCHMARKS.md` regenerates the record).

use crate::backend::choice::Choice;
use crate::backend::gpu::{self, Api, Gpu};
use crate::backend::{fastpath, validate, Backend, Device, FastPath};
use crate::core::model::{self, Integration};
use crate::core::params::Params;
use crate::plan::{Plan, SweepRequest};
use crate::run::{Cancel, Silent};
use crate::spec::Spec;
use clap::Args;
use std::path::Path;
use std::time::Instant;

mod design;
mod kernel;
mod storage;

/// The standard workload's spec text.
pub const FORWARD_SPEC: &str = include_str!("../../examples/bench-forward.toml");
/// The collapsed workload's spec text.
pub const HOVER_SPEC: &str = include_str!("../../examples/hover-map.toml");

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Print Markdown (the results/BENCHMARKS.md record) instead of the table.
    #[arg(long, conflicts_with = "json")]
    pub markdown: bool,
    /// Repetitions per path (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Target duration of one repetition, seconds.
    #[arg(long, default_value_t = 0.5)]
    pub seconds: f64,
    /// Combinations in the end-to-end sweep (0: skip it).
    #[arg(long, default_value_t = 50_000)]
    pub e2e_rows: u64,
    /// Skip the GPU adapters whose name or API contains this text (e.g. `gl`); repeatable.
    #[arg(long)]
    pub skip: Vec<String>,
    /// Only the CPU paths.
    #[arg(long)]
    pub no_gpu: bool,
    /// Instead: sharding overhead, merge throughput, Zarr against NPY (`bench/storage.rs`).
    #[arg(long)]
    pub storage: bool,
    /// With --storage: trim the hover map to about this many combinations (0: all of it).
    #[arg(long, default_value_t = 0)]
    pub storage_rows: u64,
}

/// One path on one workload.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measurement {
    pub workload: String,
    pub path: String,
    /// What the path is (threads, precision, adapter).
    pub detail: String,
    pub combinations_per_rep: u64,
    pub reps: usize,
    pub combinations_per_s: f64,
    pub combinations_per_s_min: f64,
    pub combinations_per_s_max: f64,
    pub element_evals_per_s: f64,
    /// Ratio of combinations/s to the reference on the same workload.
    pub ratio_to_reference: Option<f64>,
    /// GPU only, where the adapter has timestamp queries: combinations/s of the compute pass
    /// alone (device timestamps, median), without upload, copy and readback.
    pub device_kernel_combinations_per_s: Option<f64>,
}

/// An end-to-end sweep against the path alone.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EndToEnd {
    pub path: String,
    pub format: String,
    pub rows: u64,
    pub chunk_rows: u64,
    pub bytes: u64,
    /// Median over reps of the whole `Plan::run`, and of the path alone in the same chunks.
    pub end_to_end_s: f64,
    pub kernel_s: f64,
    /// Of the end-to-end run: time producing rows and writing them (`run::Report`).
    pub compute_s: f64,
    pub write_s: f64,
    pub ratio: f64,
    pub write_mb_per_s: f64,
}

/// A benchmark target of the project brief and whether this run met it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Target {
    pub target: String,
    pub measured: String,
    pub met: Option<bool>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Bench {
    pub machine: serde_json::Value,
    pub workload: serde_json::Value,
    pub measurements: Vec<Measurement>,
    pub end_to_end: Vec<EndToEnd>,
    pub targets: Vec<Target>,
    pub design: Option<design::Report>,
    pub notes: Vec<String>,
}

fn load(text: &str, name: &str) -> Result<Spec, String> {
    Spec::parse(text, name, Path::new(".")).map_err(|e| e.to_string())
}

/// The wings the model evaluates for the spec's base combination.
fn wings(spec: &Spec) -> usize {
    crate::core::model::Consts::new(&spec.base).wings
}

fn evals_per_combination(spec: &Spec) -> f64 {
    spec.time_samples as f64 * spec.blade_elements as f64 * wings(spec) as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A batch size and the combinations/s of each repetition.
type Timing = (u64, Vec<f64>);

/// Calibrates a batch size so that `run(n)` lasts about `seconds`, then times `reps` batches.
/// Returns (batch size, combinations/s of each rep).
fn time_path(
    reps: usize,
    seconds: f64,
    first: u64,
    max: u64,
    mut run: impl FnMut(u64) -> Result<(), String>,
) -> Result<(u64, Vec<f64>), String> {
    let mut n = first.min(max).max(1);
    loop {
        let t = Instant::now();
        run(n)?;
        let dt = t.elapsed().as_secs_f64();
        if dt >= seconds * 0.25 || n >= max {
            n = ((n as f64 * seconds / dt.max(1e-6)) as u64).clamp(1, max);
            break;
        }
        n = (n * 4).min(max);
    }
    let mut rates = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        run(n)?;
        rates.push(n as f64 / t.elapsed().as_secs_f64().max(1e-9));
    }
    Ok((n, rates))
}

fn measurement(
    workload: &str,
    path: &str,
    detail: String,
    spec: &Spec,
    (n, mut rates): (u64, Vec<f64>),
) -> Measurement {
    let lo = rates.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = rates.iter().cloned().fold(0.0, f64::max);
    let med = median(&mut rates);
    Measurement {
        workload: workload.into(),
        path: path.into(),
        detail,
        combinations_per_rep: n,
        reps: rates.len(),
        combinations_per_s: med,
        combinations_per_s_min: lo,
        combinations_per_s_max: hi,
        element_evals_per_s: med * evals_per_combination(spec),
        ratio_to_reference: None,
        device_kernel_combinations_per_s: None,
    }
}

/// The f64 reference on all cores (rayon), as `sweep --backend reference` runs it.
fn reference(a: &BenchArgs, spec: &Spec, how: Integration) -> Result<(u64, Vec<f64>), String> {
    use rayon::prelude::*;
    let el = spec.elements();
    let params: Vec<Params<f64>> = (0..spec.combinations().min(1 << 16))
        .map(|i| spec.params(i))
        .collect();
    let max = params.len() as u64;
    let first = 4 * rayon::current_num_threads() as u64;
    let mut sink = 0.0;
    let r = time_path(a.reps, a.seconds, first, max, |n| {
        sink += params[..n as usize]
            .par_iter()
            .map(|p| {
                let (s, _) = model::evaluate_with(p, &spec.fourier, &el, spec.time_samples, how);
                s.lift_mean
            })
            .sum::<f64>();
        Ok(())
    });
    std::hint::black_box(sink);
    r
}

/// The CPU fast path on all cores.
fn fast(a: &BenchArgs, spec: &Spec) -> Result<(u64, Vec<f64>), String> {
    let el = spec.elements();
    let max = spec.combinations();
    time_path(a.reps, a.seconds, 256, max, |n| {
        std::hint::black_box(fastpath::rows(spec, &el, 0, n));
        Ok(())
    })
}

/// Any backend through its prepared job, in the chunks it allows: what `auto` runs.
fn through(a: &BenchArgs, backend: &dyn Backend, spec: &Spec) -> Result<Timing, String> {
    let mut job = backend.prepare(spec)?;
    let chunk = backend.chunk_rows(spec.layout(), 1 << 20);
    time_path(a.reps, a.seconds, 256, spec.combinations(), |n| {
        let mut start = 0;
        while start < n {
            let m = chunk.min(n - start);
            std::hint::black_box(job.range(start, m)?);
            start += m;
        }
        Ok(())
    })
}

/// The GPU path: one dispatch (in chunks the device allows) plus readback. Also returns the
/// device-timestamp kernel rate (median), where the adapter has timestamp queries.
fn gpu_path(a: &BenchArgs, g: &Gpu, spec: &Spec) -> Result<(Timing, Option<f64>), String> {
    let prep = g.prepare(spec)?;
    let chunk = g.chunk_rows(spec.layout(), 1 << 20);
    let max = spec.combinations();
    let mut kernel: Vec<Option<f64>> = Vec::new();
    let r = time_path(a.reps, a.seconds, 1024, max, |n| {
        let mut start = 0;
        let mut ks = Some(0.0);
        while start < n {
            let m = chunk.min(n - start);
            std::hint::black_box(
                g.run_chunk(spec, &prep, start, m)
                    .map_err(|e| e.to_string())?,
            );
            ks = match (ks, g.last_kernel_seconds()) {
                (Some(a), Some(b)) => Some(a + b),
                _ => None,
            };
            start += m;
        }
        kernel.push(ks.map(|k| n as f64 / k.max(1e-12)));
        Ok(())
    })?;
    let mut last: Vec<f64> = kernel[kernel.len() - r.1.len()..]
        .iter()
        .flatten()
        .copied()
        .collect();
    let k = (last.len() == r.1.len()).then(|| median(&mut last));
    Ok((r, k))
}

/// The spec with its leading axes trimmed so that it has about `rows` combinations (grid).
pub fn subset(spec: &Spec, rows: u64) -> Spec {
    let mut s = spec.clone();
    for i in 0..s.axes.len() {
        let total = s.combinations();
        if total <= rows {
            break;
        }
        let rest = total / s.axes[i].values.len() as u64;
        let keep = rows.div_ceil(rest.max(1)).max(1) as usize;
        let len = s.axes[i].values.len();
        s.axes[i].values.truncate(keep.min(len));
    }
    s
}

fn end_to_end(
    a: &BenchArgs,
    spec: &Spec,
    engine: &dyn Backend,
    label: &str,
    dir: &Path,
    ext: &str,
) -> Result<EndToEnd, String> {
    let s = subset(spec, a.e2e_rows);
    let rows = s.combinations();
    let chunk = match engine.device() {
        Device::Gpu { .. } => engine.chunk_rows(s.layout(), 1 << 20),
        Device::Cpu => 1 << 16,
    };
    let out = dir.join(format!(
        "bench-{}.{ext}",
        label.replace([':', ' ', '/', '(', ')', ','], "_")
    ));
    let plan = Plan::sweep(SweepRequest {
        chunk_rows: Some(chunk),
        tolerance: Some(validate::Tolerance::default().describe()),
        ..SweepRequest::new(s.clone(), out.clone(), Choice::default())
    })?;
    let reps = a.reps.clamp(1, 3);
    let (mut e2e, mut kern, mut comp, mut wr) = (vec![], vec![], vec![], vec![]);
    let mut job = engine.prepare(&s)?;
    let mut bytes = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let r = plan.run(engine, &Cancel::new(), &mut Silent)?.report;
        e2e.push(t.elapsed().as_secs_f64());
        comp.push(r.compute.as_secs_f64());
        wr.push(r.write.as_secs_f64());
        bytes = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        let t = Instant::now();
        let mut start = 0;
        while start < rows {
            let m = chunk.min(rows - start);
            std::hint::black_box(job.range(start, m)?);
            start += m;
        }
        kern.push(t.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_file(crate::io::sidecar_path(&out));
    let (e, k, c, w) = (
        median(&mut e2e),
        median(&mut kern),
        median(&mut comp),
        median(&mut wr),
    );
    Ok(EndToEnd {
        path: label.to_string(),
        format: ext.into(),
        rows,
        chunk_rows: chunk,
        bytes,
        end_to_end_s: e,
        kernel_s: k,
        compute_s: c,
        write_s: w,
        ratio: e / k.max(1e-9),
        write_mb_per_s: bytes as f64 / 1e6 / w.max(1e-9),
    })
}

fn machine(gpus: &[(Api, gpu::AdapterSummary)]) -> serde_json::Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let mem = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .next()
            .map(|l| l.split_whitespace().nth(1).unwrap_or("0").to_string())
    });
    serde_json::json!({
        "cpu": cpu,
        "logical_cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "rayon_threads": rayon::current_num_threads(),
        "memory_kib": mem,
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
        "fast_path": fastpath::describe(),
        "build": if cfg!(debug_assertions) { "debug (numbers not representative: use --release)" } else { "release" },
        "adapters": gpus.iter().map(|(api, a)| serde_json::json!({"api": api.name(), "adapter": a})).collect::<Vec<_>>(),
        "unix_time": std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0),
    })
}

/// The workload name of the hover map measured with the pose pre-pass switched `on` (or off)
/// against the adapter's default.
fn pre_pass_workload(on: bool) -> String {
    format!("hover (pose pre-pass {})", if on { "on" } else { "off" })
}

/// Runs the whole bench.
pub fn collect(a: &BenchArgs) -> Result<Bench, String> {
    let fwd = load(FORWARD_SPEC, "examples/bench-forward.toml")?;
    let hover = load(HOVER_SPEC, "examples/hover-map.toml")?;
    let mut notes = Vec::new();
    let mut gpus = Vec::new();
    if !a.no_gpu {
        for api in [Api::Vulkan, Api::Metal, Api::Dx12, Api::Gl] {
            for ad in gpu::adapters(api) {
                let skip = a.skip.iter().any(|s| {
                    let s = s.to_lowercase();
                    ad.name.to_lowercase().contains(&s) || api.name().contains(&s)
                });
                if !skip {
                    gpus.push((api, ad));
                }
            }
        }
        if gpus.is_empty() {
            notes.push(format!(
                "no GPU adapter found ({})",
                gpu::install_hint(Api::Vulkan)
            ));
        }
    }
    let mut ms = Vec::new();
    let progress = |what: &str| {
        if !a.json && !a.markdown {
            eprintln!("measuring {what} …");
        } else {
            eprintln!("bench: {what}");
        }
    };
    let threads = rayon::current_num_threads();
    progress(&format!("f64 reference, {threads} threads"));
    ms.push(measurement(
        "forward",
        "reference",
        format!("f64, {threads} threads, element loop"),
        &fwd,
        reference(a, &fwd, Integration::Auto)?,
    ));
    ms.push(measurement(
        "hover",
        "reference",
        format!("f64, {threads} threads, span-moment collapse"),
        &hover,
        reference(a, &hover, Integration::Auto)?,
    ));
    ms.push(measurement(
        "hover (element loop forced)",
        "reference",
        format!("f64, {threads} threads, element loop"),
        &hover,
        reference(a, &hover, Integration::Elements)?,
    ));
    progress("CPU fast path");
    ms.push(measurement(
        "forward",
        "cpu",
        fastpath::describe(),
        &fwd,
        fast(a, &fwd)?,
    ));
    ms.push(measurement(
        "hover",
        "cpu",
        format!("{}, span-moment collapse", fastpath::describe()),
        &hover,
        fast(a, &hover)?,
    ));
    let designs = design::specs()?;
    ms.extend(design::cpu_measurements(a, &designs, &progress)?);
    let mut engines: Vec<(String, Box<dyn Backend>)> = vec![("cpu".into(), Box::new(FastPath))];
    for (api, ad) in &gpus {
        let label = format!("gpu:{} ({})", ad.name, api.name());
        progress(&label);
        match Gpu::open(*api, Some(&ad.name)) {
            Ok(mut g) => {
                let detail = format!(
                    "{} {}, workgroup {}",
                    ad.device_type,
                    ad.driver,
                    gpu::WORKGROUP_SIZE
                );
                if !g.timestamps {
                    notes.push(format!(
                        "{label}: no timestamp queries (Features::TIMESTAMP_QUERY): its kernel time is dispatch + readback"
                    ));
                }
                // The hover map a second time with the pose pre-pass switched the other way from
                // this adapter's default (`Gpu::share_poses`), side by side in the same run.
                let default = g.share_poses;
                for (name, sp, share) in [
                    ("forward".to_string(), &fwd, default),
                    ("hover".to_string(), &hover, default),
                    (pre_pass_workload(!default), &hover, !default),
                ] {
                    g.share_poses = share;
                    match gpu_path(a, &g, sp) {
                        Ok((r, k)) => {
                            let mut m = measurement(&name, &label, detail.clone(), sp, r);
                            m.device_kernel_combinations_per_s = k;
                            ms.push(m);
                        }
                        Err(e) => notes.push(format!("{label}: {name} failed: {e}")),
                    }
                }
                g.share_poses = default;
                let d = design::gpu_measurements(a, &g, &label, &detail, &designs, &mut notes);
                ms.extend(d);
                engines.push((label, Box::new(g)));
            }
            Err(e) => notes.push(format!("{label}: cannot open: {e}")),
        }
    }
    let ref_rate = |w: &str, ms: &[Measurement]| {
        ms.iter()
            .find(|m| m.path == "reference" && m.workload == w)
            .map(|m| m.combinations_per_s)
    };
    let refs: Vec<Option<f64>> = ms.iter().map(|m| ref_rate(&m.workload, &ms)).collect();
    for (m, r) in ms.iter_mut().zip(refs) {
        m.ratio_to_reference = r.map(|r| m.combinations_per_s / r);
    }

    let mut e2e = Vec::new();
    if a.e2e_rows > 0 {
        let dir = std::env::temp_dir().join(format!("flapsweep-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for (label, engine) in &engines {
            progress(&format!("end to end, {label}"));
            for ext in ["npy", "csv"] {
                match end_to_end(a, &fwd, &**engine, label, &dir, ext) {
                    Ok(r) => e2e.push(r),
                    Err(e) => notes.push(format!("{label}: end-to-end {ext} failed: {e}")),
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    let mut targets = targets(&ms, &e2e, fwd.blade_elements);
    targets.extend(design::targets(&ms));
    progress("flop limit (FMA loop)");
    let design = Some(design::report(&ms, &designs, design::peak_flops()));
    let workload = serde_json::json!({
        "standard": "forward: examples/bench-forward.toml — hover-map kinematics and model (robofly, mineral oil, Berman–Wang, dickinson1999 + theory rotational + added mass, integrated torques) at body velocity 0.02–0.05 m/s: element loop on every path",
        "collapsed": "hover: examples/hover-map.toml — the same without body velocity: span-moment collapse on every path",
        "time_samples": fwd.time_samples,
        "blade_elements": fwd.blade_elements,
        "wings": wings(&fwd),
        "element_evals_per_combination": evals_per_combination(&fwd),
        "reps": a.reps,
        "seconds_per_rep": a.seconds,
        "statistic": "median over reps (min–max given)",
    });
    Ok(Bench {
        machine: machine(&gpus),
        workload,
        measurements: ms,
        end_to_end: e2e,
        targets,
        design,
        notes,
    })
}

fn targets(ms: &[Measurement], e2e: &[EndToEnd], n_e: usize) -> Vec<Target> {
    let get = |w: &str, p: &str| ms.iter().find(|m| m.workload == w && m.path == p);
    let mut t = Vec::new();
    let reference = get("forward", "reference");
    let cpu = get("forward", "cpu");
    let lavapipe = ms.iter().find(|m| {
        m.workload == "forward" && m.path.contains("llvmpipe") && m.path.contains("vulkan")
    });
    if let (Some(r), Some(c)) = (reference, cpu) {
        let x = c.combinations_per_s / r.combinations_per_s;
        t.push(Target {
            target: "CPU fast path ≥ 10× the f64 reference at the same thread count (forward)"
                .into(),
            measured: format!("{x:.1}×"),
            met: Some(x >= 10.0),
        });
    }
    match (cpu, lavapipe) {
        (Some(c), Some(l)) => {
            let x = c.combinations_per_s / l.combinations_per_s;
            t.push(Target {
                target: "CPU fast path ≥ lavapipe (forward)".into(),
                measured: format!("{x:.2}× lavapipe"),
                met: Some(x >= 1.0),
            });
        }
        _ => t.push(Target {
            target: "CPU fast path ≥ lavapipe (forward)".into(),
            measured: "no lavapipe adapter in this run".into(),
            met: None,
        }),
    }
    match lavapipe {
        Some(l) => t.push(Target {
            target: "lavapipe ≥ 1e9 element evaluations/s (forward, all terms)".into(),
            measured: format!("{:.3e}/s", l.element_evals_per_s),
            met: Some(l.element_evals_per_s >= 1e9),
        }),
        None => t.push(Target {
            target: "lavapipe ≥ 1e9 element evaluations/s (forward, all terms)".into(),
            measured: "no lavapipe adapter in this run".into(),
            met: None,
        }),
    }
    let need = n_e as f64 / 2.0;
    for p in ms
        .iter()
        .filter(|m| m.workload == "hover")
        .map(|m| m.path.clone())
    {
        let h = get("hover", &p).unwrap();
        let elem = if p == "reference" {
            get("hover (element loop forced)", &p)
        } else {
            get("forward", &p)
        };
        if let Some(e) = elem {
            let x = h.combinations_per_s / e.combinations_per_s;
            t.push(Target {
                target: format!(
                    "collapse ≥ (blade elements ÷ 2 = {need}) × element-loop combinations/s — {p}"
                ),
                measured: format!(
                    "{x:.1}× ({} vs {})",
                    fmt_rate(h.combinations_per_s),
                    fmt_rate(e.combinations_per_s)
                ),
                met: Some(x >= need),
            });
        }
    }
    for e in e2e.iter().filter(|e| e.format == "npy") {
        t.push(Target {
            target: format!("end to end ≤ 1.5× kernel time, NPY — {}", e.path),
            measured: format!(
                "{:.2}× ({:.3} s vs {:.3} s, {} rows)",
                e.ratio, e.end_to_end_s, e.kernel_s, e.rows
            ),
            met: Some(e.ratio <= 1.5),
        });
    }
    t
}

fn fmt_rate(x: f64) -> String {
    format!("{x:.3e}/s")
}

fn yes(m: Option<bool>) -> &'static str {
    match m {
        Some(true) => "met",
        Some(false) => "NOT met",
        None => "not measured",
    }
}

/// The table for the terminal.
pub fn render_text(b: &Bench) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "machine: {} ({} logical cores, rayon {} threads), {}",
        b.machine["cpu"].as_str().unwrap_or("?"),
        b.machine["logical_cores"],
        b.machine["rayon_threads"],
        b.machine["build"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        o,
        "workload: {}",
        b.workload["standard"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        o,
        "          {}",
        b.workload["collapsed"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        o,
        "          {} time samples × {} blade elements × {} wings; median of {} reps\n",
        b.workload["time_samples"],
        b.workload["blade_elements"],
        b.workload["wings"],
        b.workload["reps"]
    );
    let _ = writeln!(
        o,
        "{:<28} {:<44} {:>12} {:>12} {:>9} {:>14}",
        "workload", "path", "comb/s", "elem-evals/s", "× ref", "kernel comb/s"
    );
    for m in &b.measurements {
        let _ = writeln!(
            o,
            "{:<28} {:<44} {:>12.4e} {:>12.4e} {:>9} {:>14}",
            m.workload,
            m.path,
            m.combinations_per_s,
            m.element_evals_per_s,
            m.ratio_to_reference
                .map(|r| format!("{r:.1}"))
                .unwrap_or_default(),
            m.device_kernel_combinations_per_s
                .map(|r| format!("{r:.4e}"))
                .unwrap_or_default()
        );
    }
    if !b.end_to_end.is_empty() {
        let _ = writeln!(
            o,
            "\nend to end (forward subset): whole sweep → file vs the path alone"
        );
        for e in &b.end_to_end {
            let _ = writeln!(o, "  {:<44} {:<4} {:>8} rows  e2e {:>7.3} s  kernel {:>7.3} s  ratio {:>5.2}  write {:>7.3} s ({:.0} MB/s)", e.path, e.format, e.rows, e.end_to_end_s, e.kernel_s, e.ratio, e.write_s, e.write_mb_per_s);
        }
    }
    if let Some(d) = &b.design {
        o += &design::render(d, false);
    }
    let _ = writeln!(o, "\ntargets:");
    for t in &b.targets {
        let _ = writeln!(o, "  [{}] {} — {}", yes(t.met), t.target, t.measured);
    }
    for n in &b.notes {
        let _ = writeln!(o, "note: {n}");
    }
    o
}

/// The Markdown record (results/BENCHMARKS.md).
pub fn render_markdown(b: &Bench) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "# Benchmarks\n");
    let _ = writeln!(o, "Regenerate with `cargo run --release -- bench --markdown > results/BENCHMARKS.md` (this record: `{}`). The machine is shared and noisy: the ratios are what count.\n",
        std::env::args().skip(1).collect::<Vec<_>>().join(" "));
    let _ = writeln!(o, "## Machine\n");
    let _ = writeln!(
        o,
        "- CPU: {} — {} logical cores, rayon {} threads",
        b.machine["cpu"].as_str().unwrap_or("?"),
        b.machine["logical_cores"],
        b.machine["rayon_threads"]
    );
    let _ = writeln!(
        o,
        "- CPU fast path: {}",
        b.machine["fast_path"].as_str().unwrap_or("")
    );
    let _ = writeln!(o, "- build: {}", b.machine["build"].as_str().unwrap_or(""));
    for a in b.machine["adapters"].as_array().into_iter().flatten() {
        let ad = &a["adapter"];
        let _ = writeln!(
            o,
            "- adapter: {} via {} ({}, {} {})",
            ad["name"].as_str().unwrap_or(""),
            a["api"].as_str().unwrap_or(""),
            ad["device_type"].as_str().unwrap_or(""),
            ad["driver"].as_str().unwrap_or(""),
            ad["driver_info"].as_str().unwrap_or("")
        );
    }
    let _ = writeln!(o, "- measured at unix time {}\n", b.machine["unix_time"]);
    let _ = writeln!(o, "## Workload\n");
    let _ = writeln!(
        o,
        "- standard — {}",
        b.workload["standard"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        o,
        "- collapsed — {}",
        b.workload["collapsed"].as_str().unwrap_or("")
    );
    let _ = writeln!(o, "- {} time samples × {} blade elements × {} wings = {} element evaluations per combination; median of {} repetitions of ≈ {} s each (min–max in the table)\n", b.workload["time_samples"], b.workload["blade_elements"], b.workload["wings"], b.workload["element_evals_per_combination"], b.workload["reps"], b.workload["seconds_per_rep"]);
    let _ = writeln!(o, "## Rates\n");
    let _ = writeln!(
        o,
        "| workload | path | detail | combinations/s (min–max) | element evals/s | × reference | compute pass alone (timestamps), comb/s |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for m in &b.measurements {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {:.3e} ({:.2e}–{:.2e}) | {:.3e} | {} | {} |",
            m.workload,
            m.path,
            m.detail,
            m.combinations_per_s,
            m.combinations_per_s_min,
            m.combinations_per_s_max,
            m.element_evals_per_s,
            m.ratio_to_reference
                .map(|r| format!("{r:.1}"))
                .unwrap_or_default(),
            m.device_kernel_combinations_per_s
                .map(|r| format!("{r:.3e}"))
                .unwrap_or_else(|| "—".into())
        );
    }
    if !b.end_to_end.is_empty() {
        let _ = writeln!(o, "\n## End to end\n");
        let _ = writeln!(o, "A whole `sweep` of a subset of the standard workload (spec → file + sidecar, chunked, synced, manifest), against the same rows from the path alone in the same chunks.\n");
        let _ = writeln!(o, "| path | format | rows | chunk | file MB | end to end s | kernel s | ratio | compute s | write s | write MB/s |");
        let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
        for e in &b.end_to_end {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.2} | {:.3} | {:.3} | {:.0} |",
                e.path,
                e.format,
                e.rows,
                e.chunk_rows,
                e.bytes as f64 / 1e6,
                e.end_to_end_s,
                e.kernel_s,
                e.ratio,
                e.compute_s,
                e.write_s,
                e.write_mb_per_s
            );
        }
    }
    if let Some(d) = &b.design {
        o += &design::render(d, true);
    }
    let _ = writeln!(o, "\n## Targets\n");
    let _ = writeln!(o, "| target | measured | |");
    let _ = writeln!(o, "|---|---|---|");
    for t in &b.targets {
        let _ = writeln!(o, "| {} | {} | {} |", t.target, t.measured, yes(t.met));
    }
    let _ = writeln!(o, "\n## What limits each path\n");
    let get = |w: &str, p: &str| {
        b.measurements
            .iter()
            .find(|m| m.workload == w && m.path.contains(p))
    };
    if let Some(r) = get("forward", "reference") {
        let threads = b.machine["rayon_threads"].as_u64().unwrap_or(1).max(1) as f64;
        let _ = writeln!(o, "- **f64 reference** (scalar, on all {threads} threads like the fast path, so the ratios are at the same thread count): {:.0} ns per element evaluation per thread; compute-bound (SD02 terms, two transcendental polynomials per element, the kinematics per instant). It is the yardstick, not optimised.", 1e9 * threads / r.element_evals_per_s);
    }
    if let Some(c) = get("forward", "cpu") {
        let threads = b.machine["rayon_threads"].as_u64().unwrap_or(1).max(1) as f64;
        let _ = writeln!(o, "- **CPU fast path**: {:.1} ns per element evaluation per thread ({} threads on a shared machine). Time samples run in the 8 lanes: the kinematics (real's branch-free polynomials), the pose, the section velocities, the element loop, the collapse, the force and torque assembly and the stroke sums are all vector code; poses and sections are also cached across combinations that share them. Compute-bound on the cores it gets: per element evaluation ≈ {:.0} flops (`bench::design::COUNT`): one square root, one division for the arctangent's ratio (`real::poly_atan_ratio`) and one for 1/U where the options read it, an arctangent polynomial and the sine and cosine polynomials of dickinson1999, each with one rounding instruction for its reduction.", 1e9 * threads / c.element_evals_per_s, threads, design::flops(design::Per::Element));
    }
    for m in b
        .measurements
        .iter()
        .filter(|m| m.workload == "forward" && m.path.starts_with("gpu:"))
    {
        let launch = m.device_kernel_combinations_per_s.map(|k| format!("the compute pass alone runs at {:.3e} combinations/s (timestamps), so dispatch, copy and readback cost {:.0} %", k, 100.0 * (1.0 - m.combinations_per_s / k).max(0.0))).unwrap_or_else(|| "no timestamps".into());
        let _ = writeln!(o, "- **{}**: {:.3e} element evaluations/s; {}. A software rasteriser runs the kernel on the same CPU cores (SIMD across invocations), so it is compute-bound on them and cannot beat a CPU path written for them; 1e9/s needs a hardware GPU.", m.path, m.element_evals_per_s, launch);
    }
    if let Ok(hover) = load(HOVER_SPEC, "examples/hover-map.toml") {
        let _ = writeln!(o, "{}", kernel::kernel_paragraph(&hover));
    }
    for m in b
        .measurements
        .iter()
        .filter(|m| m.workload == "hover" && m.path.starts_with("gpu:"))
    {
        let toggled = b.measurements.iter().find(|t| {
            t.path == m.path
                && (t.workload == pre_pass_workload(true) || t.workload == pre_pass_workload(false))
        });
        if let Some(t) = toggled {
            let _ = writeln!(o, "- **Pose pre-pass, measured on {}**: the hover map at {:.3e} combinations/s as the adapter runs it by default, {:.3e} with the pre-pass switched the other way ({}): {:.2}×.", m.path, m.combinations_per_s, t.combinations_per_s, t.workload, t.combinations_per_s / m.combinations_per_s);
        }
    }
    if let (Some(h), Some(f)) = (
        get("hover", "reference"),
        get("hover (element loop forced)", "reference"),
    ) {
        let _ = writeln!(o, "- **Span-moment collapse**: it removes the element loop ({:.1}× on the reference) but not the per-instant work of a combination: on the reference and the kernel the kinematics, pose and section velocities at every time sample; on the fast path (which caches those across combinations sharing them) the collapsed local forces, the force and torque assembly, and the kinematics, pose and sections once per kinematic combination (see the design workloads, where every combination has its own). That per-instant work, about as costly as 2–4 blade elements, bounds the gain below blade elements ÷ 2.", h.combinations_per_s / f.combinations_per_s);
    }
    if let Some(e) = b.end_to_end.iter().find(|e| e.format == "npy") {
        let _ = writeln!(o, "- **Output**: writing is {:.1} % of the end-to-end NPY sweep on {} (rows are streamed chunk by chunk, synced, with a manifest): the sweep is compute-bound, not output-bound. Host memory is bounded by the chunk: CPU chunks of 2^16 rows, GPU chunks of at most 2^20 rows (the rows buffer, its staging copy and the host copy), independent of the sweep's size.", 100.0 * e.write_s / e.end_to_end_s.max(1e-9), e.path);
    }
    for n in &b.notes {
        let _ = writeln!(o, "\nNote: {n}");
    }
    o
}

/// `flapsweep bench`.
pub fn run(a: BenchArgs) -> Result<(), String> {
    if a.reps == 0 {
        return Err("--reps must be ≥ 1".into());
    }
    if !(a.seconds > 0.0 && a.seconds <= 600.0) {
        return Err(format!(
            "--seconds {} is out of range: must be in (0, 600]",
            a.seconds
        ));
    }
    if a.storage {
        return storage::run(&a);
    }
    let b = collect(&a)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&b).map_err(|e| e.to_string())?
        );
    } else if a.markdown {
        print!("{}", render_markdown(&b));
    } else {
        print!("{}", render_text(&b));
    }
    Ok(())
}
