//! The sweep engine: backends, chunked evaluation, streaming output, resume.
//!
//! A sweep's rows are produced chunk by chunk by one of three backends — the GPU kernel, the
//! CPU path (the same model in f32 on all cores, the kernel's mirror) or the f64 reference — and
//! streamed to a temporary file. After every chunk the file is synced and a manifest records
//! how many rows are durable, so `--resume` continues a killed run where it stopped. The file
//! is renamed into place (sidecar last) only when every row is written. A special target (a device
//! such as `/dev/full`, a pipe) is written straight to, with no partial file, manifest or sidecar.
//!
//! Test hooks (environment variables): `FLAPSWEEP_FAIL_CHUNK=N` fails the GPU's N-th chunk,
//! `FLAPSWEEP_POLL_TIMEOUT_MS=T` sets the GPU poll timeout, `FLAPSWEEP_TEST_CHUNK_DELAY_MS=T`
//! pauses after each durable chunk (so that tests can kill a sweep mid-run).

use crate::backend::gpu::Prepared;
use crate::backend::{cpu_rows, Engine, Rows};
use crate::core::model::{self, QUANTITIES};
use crate::core::params::Slot;
use crate::io::{self, TableWriter};
use crate::spec::Spec;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// `FLAPSWEEP_TEST_CHUNK_DELAY_MS=T`: the test hook that pauses T ms after each durable chunk, so
/// that the kill-and-resume test can stop a sweep mid-run on however fast a machine.
fn chunk_delay_from_env() -> Option<Duration> {
    let ms: u64 = std::env::var("FLAPSWEEP_TEST_CHUNK_DELAY_MS")
        .ok()?
        .parse()
        .ok()?;
    Some(Duration::from_millis(ms))
}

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
}

/// The manifest of a partial output: which spec made it and how far it got.
#[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
struct Manifest {
    fingerprint: String,
    rows_done: u64,
    bytes_done: u64,
    /// A device error after which the chunks went to the CPU (`--on-device-error cpu`): a
    /// resumed run stays on the CPU and the sidecar still records it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fallback_reason: Option<String>,
    #[serde(default)]
    fallback_chunks: u64,
}

pub fn manifest_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    out.with_file_name(format!(".{name}.manifest.json"))
}

/// FNV-1a, for the manifest's fingerprint.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Column names and units of a sweep's rows.
pub fn columns(spec: &Spec) -> (Vec<String>, Vec<String>) {
    let mut names: Vec<String> = spec.axes.iter().map(|a| a.name().to_string()).collect();
    let mut units: Vec<String> = spec
        .axes
        .iter()
        .map(|a| a.slot.info().unit.to_string())
        .collect();
    for q in QUANTITIES {
        names.push(q.name.to_string());
        units.push(q.unit.to_string());
    }
    names.push("valid".into());
    units.push(String::new());
    (names, units)
}

/// The JSON sidecar of a sweep's output.
pub fn sidecar(
    spec: &Spec,
    engine: &Engine,
    report: &Report,
    tolerance: serde_json::Value,
) -> serde_json::Value {
    let (names, units) = columns(spec);
    let axes: Vec<serde_json::Value> = spec
        .axes
        .iter()
        .map(|a| {
            serde_json::json!({
                "name": a.name(),
                "section": a.slot.info().section,
                "unit": a.slot.info().unit,
                "values": a.values,
                "log": a.log,
                "continuous": a.continuous,
                "choices": match a.slot.info().kind { crate::core::params::Kind::Choice(c) => serde_json::json!(c), _ => serde_json::Value::Null },
            })
        })
        .collect();
    let base: serde_json::Map<String, serde_json::Value> = Slot::ALL
        .iter()
        .filter(|s| !spec.axes.iter().any(|a| a.slot == **s))
        .map(|s| {
            (
                format!("{}.{}", s.info().section, s.info().name),
                serde_json::json!(spec.base[*s]),
            )
        })
        .collect();
    let columns: Vec<serde_json::Value> = names
        .iter()
        .zip(&units)
        .map(|(n, u)| serde_json::json!({ "name": n, "unit": u }))
        .collect();
    serde_json::json!({
        "format": "flapsweep sweep",
        "crate_version": env!("CARGO_PKG_VERSION"),
        "spec_source": spec.source,
        "spec": spec.text,
        "rows": spec.combinations(),
        "dtype": engine.dtype().descr(),
        "row_order": "C order; grid sampling: mixed radix over the axes, last axis fastest",
        "sampling": format!("{:?}", spec.sampling),
        "time_samples": spec.time_samples,
        "blade_elements": spec.blade_elements,
        "axes": axes,
        "columns": columns,
        "quantities": QUANTITIES.iter().map(|q| serde_json::json!({"name": q.name, "unit": q.unit, "meaning": q.doc})).collect::<Vec<_>>(),
        "fixed_parameters": base,
        "wing": { "name": spec.wing.name, "morphology": spec.wing.morphology() },
        "backend": engine.describe(),
        "tolerance": tolerance,
        "span_integration": span_integration(spec),
        "device_error_fallback": report.fallback_reason.as_ref().map(|r| serde_json::json!({ "reason": r, "chunks_on_cpu": report.fallback_chunks })),
    })
}

/// Which span integration the sweep's combinations take (recorded in the sidecar): the exact
/// span-moment collapse (`model::collapses`: no body translation, and no body rotation or no
/// hinge offset, with a constant axis) or the blade-element loop.
pub fn span_integration(spec: &Spec) -> serde_json::Value {
    use crate::core::params::Slot as S;
    let deciding = [
        S::BodyVelocityX,
        S::BodyVelocityY,
        S::BodyVelocityZ,
        S::BodyRollRate,
        S::BodyPitchRate,
        S::BodyYawRate,
        S::HingeX,
        S::HingeY,
        S::HingeZ,
    ];
    let elements = spec.elements();
    let constant_axis = model::span_moments(&elements).is_some();
    let swept = spec.axes.iter().any(|a| deciding.contains(&a.slot));
    let taken = if !constant_axis {
        "none: the rotation axis varies along the span (blade-element loop)"
    } else if swept {
        "per combination: body motion or hinge position is swept"
    } else if model::collapses(&model::Consts::new(&spec.base)) {
        "all: exact span-moment collapse"
    } else {
        "none: body motion with a hinge offset (blade-element loop)"
    };
    serde_json::json!({
        "collapse": taken,
        "rule": "collapse when u0 = v_b + Ω_b × h = 0 for both wings and the axis is constant; it equals the element loop to round-off",
    })
}

/// Runs a whole sweep into `opts.out`.
pub fn run(
    spec: &Spec,
    engine: &mut Engine,
    opts: &Options,
    tolerance: serde_json::Value,
) -> Result<Report, String> {
    let total = spec.combinations();
    let (names, units) = columns(spec);
    let width = names.len();
    let dtype = engine.dtype();
    let fingerprint = format!(
        "{:016x}",
        fnv1a(
            format!(
                "{}\u{0}{}\u{0}{}\u{0}{}",
                spec.text,
                engine.short_name(),
                names.join(","),
                opts.out.display()
            )
            .as_bytes()
        )
    );
    let manifest_file = manifest_path(&opts.out);
    let elements = spec.elements();

    // Start, or pick up a partial run.
    let mut resumed_at = 0;
    let mut resumed_fallback: (Option<String>, u64) = (None, 0);
    let mut writer = None;
    if opts.resume && io::is_special(&opts.out) {
        return Err(format!(
            "--resume: --out {} is a device or pipe, which keeps no partial output to resume",
            opts.out.display()
        ));
    }
    if opts.resume {
        if let Ok(text) = std::fs::read_to_string(&manifest_file) {
            let m: Manifest = serde_json::from_str(&text).map_err(|e| {
                format!(
                    "--resume: {} is damaged ({e}); delete it to start over",
                    manifest_file.display()
                )
            })?;
            if m.fingerprint != fingerprint {
                return Err(format!(
                    "--resume: the partial output beside {} was made by a different spec, backend or output; run without --resume (with --force) to start over",
                    opts.out.display()
                ));
            }
            writer = Some(
                TableWriter::resume(&opts.out, width, total, dtype, m.rows_done, m.bytes_done)
                    .map_err(|e| format!("--resume: cannot reopen the partial output: {e}"))?,
            );
            resumed_at = m.rows_done;
            resumed_fallback = (m.fallback_reason, m.fallback_chunks);
        }
    }
    // Prepare the device before any file is made, so that a failed pipeline leaves nothing.
    let prepared: Option<Prepared> = match engine {
        Engine::Gpu(g) => Some(g.prepare(spec)?),
        _ => None,
    };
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
    let chunk = match engine {
        Engine::Gpu(g) => g.chunk_rows(width, opts.chunk_rows.unwrap_or(1 << 20)),
        _ => opts.chunk_rows.unwrap_or(1 << 16),
    }
    .max(1);

    let bar = progress_bar(total, opts.quiet);
    bar.set_position(resumed_at);
    bar.reset_eta();
    let on_cpu_already = resumed_fallback.0.is_some();
    let mut report = Report {
        resumed_at,
        fallback_reason: resumed_fallback.0,
        fallback_chunks: resumed_fallback.1,
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut start = resumed_at;
    let mut ordinal = resumed_at / chunk;
    let mut on_cpu = on_cpu_already;
    while start < total {
        let n = chunk.min(total - start);
        let tc = Instant::now();
        let rows = match (&*engine, on_cpu) {
            (Engine::Gpu(g), false) => {
                match g.run_chunk(spec, prepared.as_ref().unwrap(), start, n, ordinal) {
                    Ok(r) => Rows::F32(r),
                    Err(e) if opts.on_device_error == OnDeviceError::Cpu => {
                        bar.println(format!("{e}; finishing the remaining chunks on the CPU path (--on-device-error cpu)"));
                        report.fallback_reason = Some(e.to_string());
                        on_cpu = true;
                        continue;
                    }
                    Err(e) => {
                        bar.abandon();
                        if start == 0 || writer.is_direct() {
                            // Nothing durable: leave nothing behind.
                            writer.abandon();
                            return Err(format!("{e}; no rows were saved"));
                        }
                        let _ = writer.sync();
                        return Err(format!("{e}. {start} of {total} rows are saved; `--resume` continues from there"));
                    }
                }
            }
            (Engine::Reference, _) => Rows::F64(cpu_rows::<f64>(spec, &elements, start, n)),
            // The CPU path: the vectorised f32 fast path (src/fastpath.rs).
            _ => Rows::F32(crate::backend::fastpath::rows(spec, &elements, start, n)),
        };
        if on_cpu {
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
                rows_done: start + n,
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
        if let Some(d) = chunk_delay_from_env() {
            std::thread::sleep(d);
        }
        start += n;
        ordinal += 1;
        report.chunks += 1;
        bar.set_position(start);
    }
    report.rows = total;
    report.elapsed = t0.elapsed();
    bar.finish_and_clear();
    let side = sidecar(spec, engine, &report, tolerance);
    let direct = writer.is_direct();
    writer
        .finish(&side)
        .map_err(|e| write_error(&opts.out, &e, !direct))?;
    if !direct {
        let _ = std::fs::remove_file(&manifest_file);
    }
    Ok(report)
}

fn progress_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::stderr_with_hz(4),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} combinations  {per_sec}  ETA {eta}",
        )
        .unwrap(),
    );
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: &str) -> Spec {
        let text = format!("[kinematics]\nfamily = \"berman-wang\"\nstroke_amplitude_deg = [90, 120]\n{extra}\n[resolution]\ntime_samples = 8\nblade_elements = 4\n");
        Spec::parse(&text, "t.toml", Path::new(".")).unwrap()
    }

    /// The sidecar records which span integration the combinations take (issue #5).
    #[test]
    fn span_integration_is_recorded() {
        let all = span_integration(&spec(""));
        assert!(
            all["collapse"].as_str().unwrap().starts_with("all"),
            "{all}"
        );
        let some = span_integration(&spec("[body]\nbody_velocity_x_m_s = [0.0, 0.1]"));
        assert!(
            some["collapse"]
                .as_str()
                .unwrap()
                .starts_with("per combination"),
            "{some}"
        );
        let none = span_integration(&spec("[body]\nbody_velocity_x_m_s = 0.1"));
        assert!(
            none["collapse"].as_str().unwrap().starts_with("none"),
            "{none}"
        );
    }
}
