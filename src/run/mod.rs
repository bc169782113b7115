//! A whole sweep: chunked evaluation on a backend, streaming output, resume.
//!
//! A sweep's rows are produced chunk by chunk by one of three backends — the GPU kernel, the
//! CPU path (the same model in f32 on all cores, the kernel's mirror) or the f64 reference — and
//! streamed to a temporary file. After every chunk the file is synced and a manifest
//! ([`manifest`]) records how many rows are durable, so `--resume` continues a killed run where
//! it stopped (and finds a complete output of the same spec and backend complete). The file is
//! renamed into place, the sidecar ([`sidecar`]) last, only when every row is written. A special
//! target (a device such as `/dev/full`, a pipe) is written straight to, with no partial file,
//! manifest or sidecar. Tests inject device faults through [`run_with_faults`] ([`faults`]).
//! One process at a time writes an output ([`io::lock`]); chunks are sized by time
//! ([`chunks`]); a stop signal ([`stop`]) ends the run at the next safe point, its rows kept.

pub mod chunks;
pub mod faults;
pub mod manifest;
pub mod merge;
pub mod reduced;
pub mod stop;
pub mod zarr;

pub use crate::io::sidecar::{columns, span_integration, Sidecar};
pub use crate::sampling::{Shard, ShardArg};
pub use faults::FaultPlan;
pub use manifest::manifest_path;

use crate::backend::gpu::Prepared;
use crate::backend::{cpu_rows, Engine, Rows};
use crate::backend::{DeviceError, Fault};
use crate::core::wing::Element;
use crate::io::sidecar::{Fallback, ToleranceRecord};
use crate::io::{self, TableWriter};
use crate::spec::Spec;
use manifest::{Found, Manifest};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An I/O error while writing `out`, with what to do about a full disk.
fn write_error(out: &Path, e: &std::io::Error, resumable: bool) -> String {
    let full = e.raw_os_error() == Some(28) || e.kind() == std::io::ErrorKind::StorageFull;
    let again = if resumable {
        "; the rows done so far are kept: `--resume` continues from there"
    } else {
        ""
    };
    if full {
        format!(
            "writing {}: no space left on the device (os error 28); free some space and run again{again}",
            out.display()
        )
    } else {
        format!("writing {}: {e}{again}", out.display())
    }
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub rows: u64,
    pub chunks: u64,
    pub resumed_at: u64,
    pub elapsed: Duration,
    /// Time spent producing rows (kernel + readback, or CPU evaluation).
    pub compute: Duration,
    /// Time spent writing them.
    pub write: Duration,
    /// Chunks finished on the CPU after a device error (`--on-device-error cpu`).
    pub fallback_chunks: u64,
    pub fallback_reason: Option<String>,
    /// `--resume` found the output complete (same spec and backend): nothing was run.
    pub already_complete: bool,
    /// The stop signal ([`stop::SIGNALS`]) that ended the run early; `rows` are durable.
    pub stopped: Option<&'static str>,
}

/// What to do when the device fails mid-sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnDeviceError {
    /// Stop with an error naming the chunk; the rows done so far stay for `--resume`.
    Fail,
    /// Finish the remaining chunks on the CPU path and record it in the sidecar.
    Cpu,
}

/// Options of one sweep run.
#[derive(Clone, Debug)]
pub struct Options {
    pub out: PathBuf,
    pub force: bool,
    pub resume: bool,
    pub quiet: bool,
    /// Rows per chunk (default: what fits the device, at most 2^20).
    pub chunk_rows: Option<u64>,
    pub on_device_error: OnDeviceError,
    /// Run only this shard of the sweep, into `out` as given (`Shard::path` names it for the
    /// command line).
    pub shard: Option<Shard>,
    /// Uncompressed bytes per chunk of a `.zarr` output (default `io::zarr::CHUNK_BYTES`).
    pub zarr_chunk_bytes: Option<u64>,
}

impl Options {
    /// A whole sweep into `out` that replaces it, quietly, stopping on a device error: what
    /// `reproduce`, `bench` and library callers run (change fields with `..`).
    pub fn replacing(out: PathBuf) -> Options {
        Options {
            out,
            force: true,
            resume: false,
            quiet: true,
            chunk_rows: None,
            on_device_error: OnDeviceError::Fail,
            shard: None,
            zarr_chunk_bytes: None,
        }
    }
}

/// Runs a whole sweep into `opts.out`; `tolerance` is `validate::Tolerance::describe`'s record
/// (or null).
pub fn run(
    spec: &Spec,
    engine: &mut Engine,
    opts: &Options,
    tolerance: serde_json::Value,
) -> Result<Report, String> {
    run_with_faults(spec, engine, opts, tolerance, &FaultPlan::default())
}

/// [`run`] with injected faults (tests only).
pub fn run_with_faults(
    spec: &Spec,
    engine: &mut Engine,
    opts: &Options,
    tolerance: serde_json::Value,
    faults: &FaultPlan,
) -> Result<Report, String> {
    let tolerance: Option<ToleranceRecord> = serde_json::from_value(tolerance)
        .map_err(|e| format!("internal error: the tolerance record: {e}"))?;
    if let (Engine::Gpu(g), Some(t)) = (&mut *engine, faults.poll_timeout) {
        g.timeout = t;
    }
    if io::zarr::is_store(&opts.out) {
        return zarr::run(spec, engine, opts, tolerance, faults);
    }
    let combinations = spec.combinations();
    let range = opts
        .shard
        .map_or(0..combinations, |s| s.range(combinations));
    let shard_record = opts.shard.map(|s| s.record(&spec.text, combinations));
    if shard_record.is_some()
        && (io::is_special(&opts.out)
            || io::Format::from_path(&opts.out).ok() != Some(io::Format::Npy))
    {
        return Err(format!(
            "--shard: --out {} must be an .npy file (shards are merged into one NPY by `flapsweep merge`)",
            opts.out.display()
        ));
    }
    // Rows of this output; `start` below runs over combination indices.
    let total = range.end - range.start;
    let (names, units) = columns(spec);
    let width = names.len();
    let dtype = engine.dtype();
    let fingerprint = manifest::fingerprint(spec, engine, &opts.out);
    let manifest_file = manifest_path(&opts.out);
    // One writer per output, before anything is read or written.
    let _lock = match io::is_special(&opts.out) {
        true => None,
        false => Some(io::OutputLock::acquire(&opts.out)?),
    };

    // Start, or pick up a partial run (or find the output complete).
    let mut resumed_at = 0;
    let mut resumed_fallback: (Option<String>, u64) = (None, 0);
    let mut writer = None;
    if opts.resume {
        match manifest::find(spec, engine, &opts.out, shard_record.as_ref())? {
            Found::Nothing => {}
            Found::Complete => {
                return Ok(Report {
                    rows: total,
                    resumed_at: total,
                    already_complete: true,
                    ..Default::default()
                })
            }
            Found::Partial(m) => {
                writer = Some(
                    TableWriter::resume(&opts.out, width, total, dtype, m.rows_done, m.bytes_done)
                        .map_err(|e| format!("--resume: cannot reopen the partial output: {e}"))?,
                );
                resumed_at = m.rows_done;
                resumed_fallback = (m.fallback_reason, m.fallback_chunks);
            }
        }
    }
    // Prepare the device before any file is made, so that a failed pipeline leaves nothing.
    let on_cpu_already = resumed_fallback.0.is_some();
    let mut producer = Producer::new(spec, engine, width, opts.chunk_rows, on_cpu_already)?;
    let mut writer = match writer {
        Some(w) => w,
        None => {
            io::check_target(&opts.out, opts.force)?;
            let w = TableWriter::create(&opts.out, &names, &units, total, dtype)
                .map_err(|e| format!("--out {}: {e}", opts.out.display()))?;
            // A manifest of an older killed run would now describe the wrong partial file.
            if !w.is_direct() {
                let _ = std::fs::remove_file(&manifest_file);
            }
            w
        }
    };

    let bar = progress_bar(total, opts.quiet, ROWS);
    bar.set_position(resumed_at);
    bar.reset_eta();
    let mut report = Report {
        resumed_at,
        fallback_reason: resumed_fallback.0,
        fallback_chunks: resumed_fallback.1,
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut start = range.start + resumed_at;
    let mut ordinal = resumed_at / producer.sizer.next();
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
                bar.println(fallback_notice(&e));
                report.fallback_reason = Some(e.to_string());
                continue;
            }
            Err(e) => {
                bar.abandon();
                let saved = start - range.start;
                if saved == 0 || writer.is_direct() {
                    // Nothing durable: leave nothing behind.
                    writer.abandon();
                    return Err(format!("{e}; no rows were saved"));
                }
                let _ = writer.sync();
                return Err(format!(
                    "{e}. {saved} of {total} rows are saved; `--resume` continues from there"
                ));
            }
        };
        if n == 0 {
            continue; // stopped before the first slice
        }
        if producer.on_cpu {
            report.fallback_chunks += 1;
        }
        report.compute += tc.elapsed();
        let tw = Instant::now();
        let resumable = !writer.is_direct();
        let io_err = |e: std::io::Error| write_error(&opts.out, &e, resumable);
        if let Err(e) = rows.write(&mut writer).and_then(|_| writer.sync()) {
            bar.abandon();
            if writer.is_direct() {
                writer.abandon();
            }
            return Err(io_err(e));
        }
        if !writer.is_direct() {
            let bytes_done = std::fs::metadata(writer.temp_path()).map_err(io_err)?.len();
            let m = Manifest {
                fingerprint: fingerprint.clone(),
                rows_done: start + n - range.start,
                bytes_done,
                fallback_reason: report.fallback_reason.clone(),
                fallback_chunks: report.fallback_chunks,
            };
            io::write_atomic(
                &manifest_file,
                serde_json::to_string(&m).unwrap().as_bytes(),
            )
            .map_err(io_err)?;
        }
        report.write += tw.elapsed();
        producer.sizer.observe(n, tc.elapsed());
        if let Some(d) = faults.chunk_delay {
            std::thread::sleep(d);
        }
        start += n;
        ordinal += 1;
        report.chunks += 1;
        bar.set_position(start - range.start);
    }
    report.elapsed = t0.elapsed();
    if report.stopped.is_some() && start < range.end {
        report.rows = start - range.start;
        bar.abandon();
        if report.rows == 0 {
            // Nothing durable: leave nothing behind.
            writer.abandon();
        }
        return Ok(report);
    }
    report.rows = total;
    bar.finish_and_clear();
    let fallback = report.fallback_reason.clone().map(|reason| Fallback {
        chunks_on_cpu: report.fallback_chunks,
        reason,
    });
    let mut side = Sidecar::new(spec, engine.describe(), engine.dtype(), fallback, tolerance);
    if let Some(r) = shard_record {
        side = side.for_shard(r);
    }
    let side = side.to_json();
    let direct = writer.is_direct();
    writer
        .finish(&side)
        .map_err(|e| write_error(&opts.out, &e, !direct))?;
    if !direct {
        let _ = std::fs::remove_file(&manifest_file);
    }
    Ok(report)
}

/// Where a sweep's rows come from, chunk by chunk (shared by [`run`] and
/// [`reduced::run_reduced`]): the engine with its prepared pipeline, the time-based chunk
/// [`chunks::Sizer`], and whether the device has failed over to the CPU path.
pub(crate) struct Producer<'a> {
    spec: &'a Spec,
    engine: &'a Engine,
    prepared: Option<Prepared>,
    elements: Vec<Element>,
    pub sizer: chunks::Sizer,
    /// The remaining chunks run on the CPU path (`--on-device-error cpu` after a device error).
    pub on_cpu: bool,
}

/// What [`Producer::next`] produced.
pub(crate) enum Chunk {
    /// `n` rows (fewer than asked when a stop came between CPU slices; 0: none).
    Rows(Rows, u64),
    /// The device failed and the remaining chunks go to the CPU path; nothing was produced.
    FellBack(DeviceError),
}

impl<'a> Producer<'a> {
    /// Prepares the device (before any file is made, so that a failed pipeline leaves nothing)
    /// and sizes chunks of `width` columns; `on_cpu`: a resumed run that had failed over.
    pub fn new(
        spec: &'a Spec,
        engine: &'a Engine,
        width: usize,
        chunk_rows: Option<u64>,
        on_cpu: bool,
    ) -> Result<Producer<'a>, String> {
        let (prepared, most) = match engine {
            Engine::Gpu(g) => (
                Some(g.prepare(spec).map_err(|e| e.to_string())?),
                g.chunk_rows(width, 1 << 20),
            ),
            _ => (None, 1 << 20),
        };
        Ok(Producer {
            spec,
            engine,
            prepared,
            elements: spec.elements(),
            sizer: chunks::Sizer::new(most, chunk_rows),
            on_cpu,
        })
    }

    /// The next chunk from combination `start`, at most up to `end`. A device error is returned
    /// unless `on_device_error` moves the run to the CPU path; `injected` fails the chunk as the
    /// device would (tests only, [`FaultPlan`]).
    pub fn next(
        &mut self,
        start: u64,
        end: u64,
        on_device_error: OnDeviceError,
        injected: bool,
    ) -> Result<Chunk, DeviceError> {
        let n = self.sizer.next().min(end - start);
        match (self.engine, self.on_cpu) {
            (Engine::Gpu(g), false) => {
                let result = if injected {
                    Err(DeviceError::at(
                        start,
                        Fault::Injected,
                        "injected fault (--test-faults fail-chunk)",
                    ))
                } else {
                    g.run_chunk(self.spec, self.prepared.as_ref().unwrap(), start, n)
                };
                match result {
                    Ok(r) => Ok(Chunk::Rows(Rows::F32(r), n)),
                    Err(e) if on_device_error == OnDeviceError::Cpu => {
                        self.on_cpu = true;
                        Ok(Chunk::FellBack(e))
                    }
                    Err(e) => Err(e),
                }
            }
            (e, _) => {
                let (rows, done) = cpu_chunk(self.spec, &self.elements, e, start, n, &self.sizer);
                Ok(Chunk::Rows(rows, done))
            }
        }
    }
}

/// The line printed when a device error moves the rest of a sweep to the CPU path.
pub(crate) fn fallback_notice(e: &DeviceError) -> String {
    format!("{e}; finishing the remaining chunks on the CPU path (--on-device-error cpu)")
}

/// A chunk on a CPU path (the f64 reference, or the f32 fast path of `backend::fastpath`),
/// evaluated slice by slice until done or a stop is requested: the rows of the finished slices
/// and their count.
fn cpu_chunk(
    spec: &Spec,
    elements: &[Element],
    engine: &Engine,
    start: u64,
    n: u64,
    sizer: &chunks::Sizer,
) -> (Rows, u64) {
    let mut rows = match engine {
        Engine::Reference => Rows::F64(Vec::new()),
        _ => Rows::F32(Vec::new()),
    };
    let mut done = 0;
    while done < n && stop::requested().is_none() {
        let k = sizer.slice().min(n - done);
        match &mut rows {
            Rows::F64(v) => v.extend(cpu_rows::<f64>(spec, elements, start + done, k)),
            Rows::F32(v) => v.extend(crate::backend::fastpath::rows(
                spec,
                elements,
                start + done,
                k,
            )),
        }
        done += k;
    }
    (rows, done)
}

/// The progress line of a sweep, in combinations.
pub const ROWS: &str = "{bar:40} {pos}/{len} combinations  {per_sec}  ETA {eta}";
/// The progress line of a merge, in bytes.
pub const BYTES: &str = "{bar:40} {bytes}/{total_bytes}  {bytes_per_sec}  ETA {eta}";

/// A progress bar on stderr of `total` units laid out by `template` ([`ROWS`], [`BYTES`]);
/// hidden when `quiet`.
pub fn progress_bar(total: u64, quiet: bool, template: &str) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::stderr_with_hz(4),
    );
    bar.set_style(indicatif::ProgressStyle::with_template(template).unwrap());
    bar
}
