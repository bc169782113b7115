//! A grid sweep written as a Zarr v3 store ([`crate::io::zarr`]): one array per quantity of
//! [`QUANTITIES`] and the `valid` flag over the axes, a coordinate array per axis.
//!
//! Unsharded, the store is built in a temporary folder beside the target (`.map.zarr.partial`)
//! and renamed into place when whole. A shard (`--shard I/N`) writes its own chunks of the one
//! store in place, under a lock of its own (`shards/.I-of-N.lock`), so every shard of a sweep
//! runs at once into the same store; the shards' slices are whole chunks
//! ([`Shard::range_over`]). The store's metadata is created once, by whichever shard comes
//! first ([`Store::create`]); each shard records its progress (`shards/I-of-N.progress.json`,
//! for `--resume`) and, when done, its completion record (`shards/I-of-N.json`: its sidecar,
//! with the shard's range and the spec hash). [`verify`] checks that every shard's record is
//! there.

use super::manifest::{self, Manifest};
use super::{progress_bar, stop, Chunk, FaultPlan, Options, Producer, Report, ROWS};
use crate::backend::{Engine, Rows};
use crate::core::model::QUANTITIES;
use crate::io::sidecar::{Fallback, Sidecar, ToleranceRecord};
use crate::io::zarr::{self, layout, shard_range, Store, Values, SIDECAR_KEY};
use crate::io::{self, Dtype};
use crate::sampling::shard::spec_hash;
use crate::sampling::Shard;
use crate::spec::Spec;
use rayon::prelude::*;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The files of shard `s` in `store`: (completion record, progress record, lock path); the
/// whole sweep (`None`) has only a progress record.
fn shard_files(store: &Path, s: Option<Shard>) -> (PathBuf, PathBuf, PathBuf) {
    match s {
        Some(s) => {
            let dir = store.join("shards");
            let stem = format!("{}-of-{}", s.index, s.count);
            (
                dir.join(format!("{stem}.json")),
                dir.join(format!("{stem}.progress.json")),
                dir.join(stem),
            )
        }
        None => (
            PathBuf::new(),
            store.join("progress.json"),
            store.to_path_buf(),
        ),
    }
}

/// True when `out` is a complete unsharded store of `spec` on `engine`.
fn complete_store(out: &Path, spec: &Spec, engine: &Engine) -> bool {
    let Ok(attrs) = zarr::attributes(out) else {
        return false;
    };
    let Ok(side) = serde_json::from_value::<Sidecar>(attrs[SIDECAR_KEY].clone()) else {
        return false;
    };
    !out.join("progress.json").exists()
        && !out.join("shards").exists()
        && side.spec == spec.text
        && side.backend.short_name() == engine.short_name()
        && side.dtype == engine.dtype().descr()
}

/// [`super::run_with_faults`] for an `.zarr` output.
pub fn run(
    spec: &Spec,
    engine: &mut Engine,
    opts: &Options,
    tolerance: Option<ToleranceRecord>,
    faults: &FaultPlan,
) -> Result<Report, String> {
    let dtype = engine.dtype();
    let (grid, vars) = layout(
        spec,
        dtype,
        opts.zarr_chunk_bytes.unwrap_or(zarr::CHUNK_BYTES),
    )?;
    let total = grid.total();
    let range = opts.shard.map_or(0..total, |s| shard_range(&grid, s));
    let shard_record = opts
        .shard
        .map(|s| s.record_of(&spec.text, total, range.clone()));
    let out = &opts.out;
    if out.exists() && !out.is_dir() {
        return Err(format!(
            "--out {}: exists and is not a folder (a Zarr store is one)",
            out.display()
        ));
    }
    // Unsharded: build beside, rename at the end. A shard: write in place.
    let work = match opts.shard {
        Some(_) => out.clone(),
        None => io::temp_path(&io::resolve(out)),
    };
    let _lock = match opts.shard {
        Some(_) => {
            fs::create_dir_all(out.join("shards"))
                .map_err(|e| format!("--out {}: {e}", out.display()))?;
            None
        }
        None => Some(io::OutputLock::acquire(out)?),
    };
    let (record_file, progress_file, lock_at) = shard_files(&work, opts.shard);
    let _shard_lock = match opts.shard {
        Some(_) => Some(io::OutputLock::acquire(&lock_at)?),
        None => None,
    };
    let fingerprint = manifest::fingerprint(spec, engine, out);
    let mut side = Sidecar::new(spec, engine.describe(), engine.dtype(), None, tolerance);
    let root_attrs = |side: &Sidecar| serde_json::json!({ SIDECAR_KEY: side.to_json() });
    // The store's metadata, created where absent and checked where present: a shard's before
    // anything of it is touched, the whole sweep's in its fresh temporary folder (below).
    let open_store = |side: &Sidecar| -> Result<Store, String> {
        let store = Store::open(&work)?;
        store.create(&vars, root_attrs(side))?;
        let root = zarr::attributes(&work)?;
        let hash = root[SIDECAR_KEY]["spec"].as_str().map(spec_hash);
        if hash.as_deref() != Some(&spec_hash(&spec.text)[..]) {
            return Err(format!(
                "--out {}: the store holds another spec's sweep; remove it (or write to another) to start over",
                out.display()
            ));
        }
        Ok(store)
    };
    let mut store = match opts.shard {
        Some(_) => Some(open_store(&side)?),
        None => None,
    };

    // Start, or pick up a partial run (or find the output complete).
    let mut resumed_at = 0;
    let mut fallback: (Option<String>, u64) = (None, 0);
    let progress: Option<Manifest> = fs::read_to_string(&progress_file)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let done_before = match opts.shard {
        Some(_) => record_file.exists(),
        None => complete_store(out, spec, engine),
    };
    if opts.resume && done_before {
        if let Some(r) = &shard_record {
            let side = Sidecar::read(&record_file)?;
            if side.shard.as_ref() != Some(r) || side.backend.short_name() != engine.short_name() {
                return Err(format!(
                    "--resume: {} records a different spec, backend or shard; run without --resume (with --force) to redo the shard",
                    record_file.display()
                ));
            }
        }
        return Ok(Report {
            rows: range.end - range.start,
            resumed_at: range.end - range.start,
            already_complete: true,
            ..Default::default()
        });
    }
    match (&progress, opts.resume) {
        (Some(m), true) if m.fingerprint == fingerprint => {
            resumed_at = m.rows_done;
            fallback = (m.fallback_reason.clone(), m.fallback_chunks);
        }
        (Some(_), true) => {
            return Err(format!(
                "--resume: the partial output in {} was made by a different spec, backend or output; run without --resume (with --force) to start over",
                work.display()
            ))
        }
        _ => {
            let started = done_before || progress.is_some();
            if opts.shard.is_some() && started && !opts.force {
                return Err(format!(
                    "--out {}: shard {} has been run into it already; pass --resume to continue it or --force to redo it",
                    out.display(),
                    shard_record.as_ref().map_or(0, |r| r.index)
                ));
            }
            if opts.shard.is_none() {
                if out.exists() && !opts.force {
                    return Err(format!(
                        "--out {}: exists; pass --force to replace it (it is left as it is)",
                        out.display()
                    ));
                }
                let _ = fs::remove_dir_all(&work);
            }
            if opts.shard.is_some() {
                let _ = fs::remove_file(&record_file);
                let _ = fs::remove_file(&progress_file);
            }
        }
    }

    // Prepare the device before any file is made, so that a failed pipeline leaves nothing.
    let width = crate::backend::row_width(spec.axes.len());
    let mut producer = Producer::new(spec, engine, width, opts.chunk_rows, fallback.0.is_some())?;
    let store = match store.take() {
        Some(s) => s,
        None => open_store(&side)?,
    };
    // The coordinates (each shard writes the same values).
    let n_q = QUANTITIES.len();
    for (a, v) in spec.axes.iter().zip(&vars[n_q + 1..]) {
        let all = 0..a.values.len() as u64;
        store.write_chunk(v, std::slice::from_ref(&all), Values::F64(&a.values))?;
    }

    let bar = progress_bar(range.end - range.start, opts.quiet, ROWS);
    bar.set_position(resumed_at);
    bar.reset_eta();
    let mut report = Report {
        resumed_at,
        fallback_reason: fallback.0,
        fallback_chunks: fallback.1,
        ..Default::default()
    };
    let t0 = Instant::now();
    // Rows from `flushed` (a chunk boundary) on are held until their chunk is whole.
    let mut flushed = range.start + resumed_at;
    let mut start = flushed;
    let mut pending = Pending::new(n_q, dtype);
    let mut ordinal = 0;
    let n_axes = spec.axes.len();
    while start < range.end {
        if let Some(sig) = stop::requested() {
            report.stopped = Some(sig);
            break;
        }
        let tc = Instant::now();
        let injected = faults.fail_chunk == Some(ordinal);
        let (rows, n) = match producer.next(start, range.end, opts.on_device_error, injected) {
            Ok(Chunk::Rows(rows, n)) => (rows, n),
            Ok(Chunk::FellBack(e)) => {
                bar.println(super::fallback_notice(&e));
                report.fallback_reason = Some(e.to_string());
                continue;
            }
            Err(e) => {
                bar.abandon();
                let saved = flushed - range.start;
                return Err(format!(
                    "{e}. {saved} rows of {} are saved; `--resume` continues from there",
                    out.display()
                ));
            }
        };
        if n == 0 {
            continue;
        }
        if producer.on_cpu {
            report.fallback_chunks += 1;
        }
        report.compute += tc.elapsed();
        let tw = Instant::now();
        pending.push(&rows, n_axes, width);
        start += n;
        // Write every chunk that is now whole.
        let mut k = grid
            .chunk_starting_at(flushed)
            .expect("a shard starts on a chunk boundary");
        let mut wrote = false;
        while grid.rows(k).end <= start && k < grid.chunks() {
            let len = (grid.rows(k).end - flushed) as usize;
            let region = grid.region(k);
            // The arrays' chunks compress and write in parallel.
            vars[..=n_q]
                .par_iter()
                .enumerate()
                .try_for_each(|(i, v)| store.write_chunk(v, &region, pending.values(i, len)))?;
            pending.drop_front(len);
            flushed += len as u64;
            k += 1;
            wrote = true;
        }
        if wrote {
            let m = Manifest {
                fingerprint: fingerprint.clone(),
                rows_done: flushed - range.start,
                bytes_done: 0,
                fallback_reason: report.fallback_reason.clone(),
                fallback_chunks: report.fallback_chunks,
            };
            io::write_atomic(
                &progress_file,
                serde_json::to_string(&m).unwrap().as_bytes(),
            )
            .map_err(|e| format!("writing {}: {e}", progress_file.display()))?;
        }
        report.write += tw.elapsed();
        producer.sizer.observe(n, tc.elapsed());
        if let Some(d) = faults.chunk_delay {
            std::thread::sleep(d);
        }
        ordinal += 1;
        report.chunks += 1;
        bar.set_position(start - range.start);
    }
    report.elapsed = t0.elapsed();
    if report.stopped.is_some() && flushed < range.end {
        report.rows = flushed - range.start;
        bar.abandon();
        return Ok(report);
    }
    report.rows = range.end - range.start;
    bar.finish_and_clear();
    side.device_error_fallback = report.fallback_reason.clone().map(|reason| Fallback {
        chunks_on_cpu: report.fallback_chunks,
        reason,
    });
    let fail = |e: std::io::Error| format!("writing {}: {e}", out.display());
    match shard_record {
        Some(r) => {
            let side = side.for_shard(r);
            io::write_atomic(
                &record_file,
                serde_json::to_string_pretty(&side.to_json())
                    .unwrap()
                    .as_bytes(),
            )
            .map_err(fail)?;
            let _ = fs::remove_file(&progress_file);
        }
        None => {
            store.set_attributes(root_attrs(&side))?;
            let _ = fs::remove_file(&progress_file);
            drop(store);
            replace_dir(&work, out).map_err(fail)?;
        }
    }
    Ok(report)
}

/// Renames the folder `from` to `to`, replacing a store there (moved aside first, then removed).
fn replace_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    let to = io::resolve(to);
    if to.exists() {
        let name = to.file_name().unwrap_or_default().to_string_lossy();
        let old = to.with_file_name(format!(".{name}.old"));
        let _ = fs::remove_dir_all(&old);
        fs::rename(&to, &old)?;
        fs::rename(from, &to)?;
        fs::remove_dir_all(&old)
    } else {
        fs::rename(from, &to)
    }
}

/// Rows waiting for their chunk to be whole, one column per quantity array and the flag.
struct Pending {
    f32: Vec<Vec<f32>>,
    f64: Vec<Vec<f64>>,
    valid: Vec<bool>,
    dtype: Dtype,
}

impl Pending {
    fn new(n_q: usize, dtype: Dtype) -> Pending {
        let cols = |on: bool| if on { n_q } else { 0 };
        Pending {
            f32: vec![Vec::new(); cols(dtype == Dtype::F32)],
            f64: vec![Vec::new(); cols(dtype == Dtype::F64)],
            valid: Vec::new(),
            dtype,
        }
    }

    /// Appends rows of `width` columns (`n_axes` axis values first, the flag last).
    fn push(&mut self, rows: &Rows, n_axes: usize, width: usize) {
        match rows {
            Rows::F32(v) => {
                for row in v.chunks_exact(width) {
                    for (c, x) in row[n_axes..width - 1].iter().enumerate() {
                        match self.dtype {
                            Dtype::F32 => self.f32[c].push(*x),
                            Dtype::F64 => self.f64[c].push(*x as f64),
                        }
                    }
                    self.valid.push(row[width - 1] != 0.0);
                }
            }
            Rows::F64(v) => {
                for row in v.chunks_exact(width) {
                    for (c, x) in row[n_axes..width - 1].iter().enumerate() {
                        match self.dtype {
                            Dtype::F32 => self.f32[c].push(*x as f32),
                            Dtype::F64 => self.f64[c].push(*x),
                        }
                    }
                    self.valid.push(row[width - 1] != 0.0);
                }
            }
        }
    }

    /// The first `len` values of array `i` (the quantities, then the flag).
    fn values(&self, i: usize, len: usize) -> Values<'_> {
        match (self.dtype, i == self.f32.len().max(self.f64.len())) {
            (_, true) => Values::Bool(&self.valid[..len]),
            (Dtype::F32, false) => Values::F32(&self.f32[i][..len]),
            (Dtype::F64, false) => Values::F64(&self.f64[i][..len]),
        }
    }

    fn drop_front(&mut self, len: usize) {
        self.f32.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.f64.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.valid.drain(..len);
    }
}
