//! `flapsweep bench --storage`: what sharding, merging and a Zarr store cost, on the hover map
//! (`examples/hover-map.toml`, trimmed to `--storage-rows` combinations if given) on the CPU
//! fast path.
//!
//! * **Sharding overhead**: the sum of the times of 4 shards (`sweep --shard I/4`, one after
//!   another) against one unsharded run of the same rows. The brief's target is ≤ 1.1×.
//! * **Merge throughput**: `run::merge::merge` of those 4 shards, bytes written per second.
//! * **Zarr against NPY**: the whole sweep to a `.zarr` store and to an `.npy` file: the run's
//!   time, the time spent writing (`run::Report::write`), the uncompressed bytes written per
//!   second of it, and the bytes on disk.
//!
//! Each figure is the median of `--reps` runs (at most 3). Nothing is asserted.

use super::{load, median, subset, BenchArgs, HOVER_SPEC};
use crate::backend::choice::Choice;
use crate::backend::Kind;
use crate::io::Dtype;
use crate::plan::{Plan, SweepRequest};
use crate::run::{self, merge, Silent};
use crate::sampling::Shard;
use crate::spec::Spec;
use std::path::Path;
use std::time::Instant;

/// Shards in the overhead measurement.
pub const SHARDS: u64 = 4;

/// The storage figures.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Storage {
    pub workload: String,
    pub rows: u64,
    pub reps: usize,
    /// One unsharded NPY sweep, seconds.
    pub npy_s: f64,
    /// Of it: writing (s), and the file's bytes (sidecar not counted).
    pub npy_write_s: f64,
    pub npy_bytes: u64,
    /// The shards' times, each the median over reps, seconds.
    pub shard_s: Vec<f64>,
    /// Sum of the shard times over `npy_s`.
    pub shard_overhead: f64,
    /// The same in CPU seconds (this process, all threads): one run, the 4 shards' sum, ratio.
    pub npy_cpu_s: f64,
    pub shard_cpu_s: f64,
    pub shard_overhead_cpu: f64,
    pub merge_s: f64,
    pub merge_mb_per_s: f64,
    /// One unsharded Zarr sweep, seconds; of it writing; bytes on disk (every file of the store).
    pub zarr_s: f64,
    pub zarr_write_s: f64,
    pub zarr_bytes: u64,
    /// Uncompressed bytes of the store's arrays (quantities and flag) over `zarr_write_s`.
    pub zarr_write_mb_per_s: f64,
    pub npy_write_mb_per_s: f64,
    /// Zarr bytes over NPY bytes.
    pub size_ratio: f64,
}

/// CPU seconds this process has used, all threads (user + system): on a shared machine a
/// steadier measure of work than the wall clock.
fn cpu_s() -> f64 {
    // SAFETY: getrusage writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn size_of(p: &Path) -> u64 {
    match std::fs::metadata(p) {
        Ok(m) if m.is_dir() => std::fs::read_dir(p)
            .map(|d| d.flatten().map(|e| size_of(&e.path())).sum())
            .unwrap_or(0),
        Ok(m) => m.len(),
        Err(_) => 0,
    }
}

/// One sweep of `spec` on the fast path into `out` (its shard `shard` into the shard's file
/// beside it): its report.
fn sweep_once(spec: &Spec, out: &Path, shard: Option<Shard>) -> Result<run::Report, String> {
    let cpu = Choice::new(Kind::Cpu, None);
    Plan::sweep(SweepRequest {
        shard,
        ..SweepRequest::new(spec.clone(), out.to_path_buf(), cpu)
    })
    .map_err(crate::Error::from)
    .and_then(|p| p.open_and_run())
    .map(|o| o.report)
    .map_err(|e| e.to_string())
}

/// Measures the storage figures.
pub fn collect(a: &BenchArgs) -> Result<Storage, String> {
    let hover = load(HOVER_SPEC, "hover-map")?;
    let spec = match a.storage_rows {
        0 => hover,
        n => subset(&hover, n),
    };
    let rows = spec.combinations();
    let reps = a.reps.clamp(1, 3);
    let dir = std::env::temp_dir().join(format!("flapsweep-bench-storage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (mut npy, mut npy_w, mut zarr, mut zarr_w, mut merge_t) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut shard_t: Vec<Vec<f64>> = vec![vec![]; SHARDS as usize];
    let (mut npy_cpu, mut shard_cpu) = (vec![], vec![]);
    let whole = dir.join("map.npy");
    let store = dir.join("map.zarr");
    let mut merged_bytes = 0;
    for _ in 0..reps {
        let (t, c) = (Instant::now(), cpu_s());
        let r = sweep_once(&spec, &whole, None)?;
        npy.push(t.elapsed().as_secs_f64());
        npy_cpu.push(cpu_s() - c);
        npy_w.push(r.write.as_secs_f64());
        let mut parts = vec![];
        let c = cpu_s();
        for i in 0..SHARDS {
            let s = Shard::new(i, SHARDS)?;
            let p = s.path(&whole);
            let t = Instant::now();
            sweep_once(&spec, &whole, Some(s))?;
            shard_t[i as usize].push(t.elapsed().as_secs_f64());
            parts.push(p);
        }
        shard_cpu.push(cpu_s() - c);
        let merged = dir.join("merged.npy");
        let t = Instant::now();
        let m = merge::merge(&merged, &parts, true, &mut Silent)?;
        merge_t.push(t.elapsed().as_secs_f64());
        merged_bytes = m.bytes;
        let t = Instant::now();
        let r = sweep_once(&spec, &store, None)?;
        zarr.push(t.elapsed().as_secs_f64());
        zarr_w.push(r.write.as_secs_f64());
    }
    let npy_bytes = size_of(&whole);
    let zarr_bytes = size_of(&store);
    let _ = std::fs::remove_dir_all(&dir);
    let shard_s: Vec<f64> = shard_t.iter_mut().map(|v| median(v)).collect();
    let npy_s = median(&mut npy);
    let (npy_cpu_s, shard_cpu_s) = (median(&mut npy_cpu), median(&mut shard_cpu));
    let (merge_s, zarr_s) = (median(&mut merge_t), median(&mut zarr));
    let (npy_write_s, zarr_write_s) = (median(&mut npy_w), median(&mut zarr_w));
    // The arrays hold the quantities and the flag (1 byte), not the axis columns.
    let n_q = crate::core::model::QUANTITIES.len() as u64;
    let zarr_raw = rows * (n_q * Dtype::F32.size() as u64 + 1);
    Ok(Storage {
        workload: format!("hover map ({rows} combinations), CPU fast path"),
        rows,
        reps,
        npy_s,
        npy_write_s,
        npy_bytes,
        shard_overhead: shard_s.iter().sum::<f64>() / npy_s.max(1e-9),
        shard_s,
        npy_cpu_s,
        shard_cpu_s,
        shard_overhead_cpu: shard_cpu_s / npy_cpu_s.max(1e-9),
        merge_s,
        merge_mb_per_s: merged_bytes as f64 / 1e6 / merge_s.max(1e-9),
        zarr_s,
        zarr_write_s,
        zarr_bytes,
        zarr_write_mb_per_s: zarr_raw as f64 / 1e6 / zarr_write_s.max(1e-9),
        npy_write_mb_per_s: npy_bytes as f64 / 1e6 / npy_write_s.max(1e-9),
        size_ratio: zarr_bytes as f64 / npy_bytes.max(1) as f64,
    })
}

/// The figures as a Markdown section (the text output is the same table).
pub fn render(s: &Storage) -> String {
    let shards: Vec<String> = s.shard_s.iter().map(|t| format!("{t:.2}")).collect();
    let mb = |b: u64| b as f64 / 1e6;
    format!(
        "## Storage: shards, merge, Zarr\n\n\
         {}, median of {} run(s); `flapsweep bench --storage`.\n\n\
         | figure | value |\n|---|---|\n\
         | one unsharded NPY sweep | {:.2} s |\n\
         | {SHARDS} shards, one after another | {} s (sum {:.2} s) |\n\
         | sharding overhead (sum of shards / one run; target ≤ 1.1×) | {:.3}× wall clock, {:.3}× CPU time ({:.2} s / {:.2} s) |\n\
         | merge of the {SHARDS} shards | {:.2} s, {:.0} MB/s |\n\
         | NPY: sweep, writing, size | {:.2} s, {:.2} s ({:.0} MB/s), {:.1} MB |\n\
         | Zarr (zstd): sweep, writing, size | {:.2} s, {:.2} s ({:.0} MB/s uncompressed), {:.1} MB |\n\
         | Zarr size / NPY size | {:.3} |\n",
        s.workload,
        s.reps,
        s.npy_s,
        shards.join(" + "),
        s.shard_s.iter().sum::<f64>(),
        s.shard_overhead,
        s.shard_overhead_cpu,
        s.shard_cpu_s,
        s.npy_cpu_s,
        s.merge_s,
        s.merge_mb_per_s,
        s.npy_s,
        s.npy_write_s,
        s.npy_write_mb_per_s,
        mb(s.npy_bytes),
        s.zarr_s,
        s.zarr_write_s,
        s.zarr_write_mb_per_s,
        mb(s.zarr_bytes),
        s.size_ratio
    )
}

/// `flapsweep bench --storage`: measures and prints (JSON with `--json`).
pub fn run(a: &BenchArgs) -> Result<(), String> {
    let s = collect(a)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&s).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", render(&s));
    }
    Ok(())
}
