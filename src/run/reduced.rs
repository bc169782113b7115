//! A sweep reduced as it streams ([`crate::reduce`]): no dense map is written, only the
//! reductions, into a folder (`kept.csv`, `top.csv`, `pareto.csv`, `summary.json` and
//! `reductions.json`). Memory is bounded by one chunk and the reductions' state.
//!
//! `--resume` is refused: the reductions' state lives in memory, so a killed run starts again.
//! A stop signal ends the run at the next chunk with nothing written (the folder is left as it
//! was).

use super::{fallback_notice, progress_bar, stop, Chunk, Options, Producer};
use crate::backend::{Engine, Rows};
use crate::io;
use crate::reduce::{KeptWriter, Reducer};
use crate::spec::Spec;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The files a reduced sweep may write in its folder.
pub const FILES: [&str; 5] = [
    "kept.csv",
    "top.csv",
    "pareto.csv",
    "summary.json",
    "reductions.json",
];

/// Why `--resume` is refused with reductions.
pub const RESUME_REFUSED: &str = "--resume cannot continue a sweep with --keep, --top, --pareto \
or --summary: the reductions are held in memory, not on disk, so a killed run starts again \
(run it without --resume)";

/// What a reduced sweep did.
#[derive(Debug, Default)]
pub struct ReducedReport {
    pub rows: u64,
    pub chunks: u64,
    pub elapsed: Duration,
    pub files: Vec<PathBuf>,
    pub stopped: Option<&'static str>,
    pub fallback_reason: Option<String>,
}

/// Checks the output folder of a reduced sweep before any work: not a file, and holding no
/// earlier reductions unless `force`.
pub fn check_folder(dir: &Path, force: bool) -> Result<(), String> {
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "--out {}: with --keep, --top, --pareto or --summary the output is a folder (the reductions' files go in it), and this is a file",
            dir.display()
        ));
    }
    if !force {
        if let Some(f) = FILES.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
            return Err(format!(
                "--out {}: holds {} of an earlier run; pass --force to replace it (it is left as it is)",
                dir.display(),
                f.display()
            ));
        }
    }
    Ok(())
}

/// Runs the sweep of `spec` through `reducer`, writing its results into the folder `opts.out`.
/// `record` (backend, tolerance, …) goes into `reductions.json`.
pub fn run_reduced(
    spec: &Spec,
    engine: &mut Engine,
    opts: &Options,
    reducer: &mut Reducer,
    mut record: serde_json::Value,
) -> Result<ReducedReport, String> {
    if opts.resume {
        return Err(RESUME_REFUSED.into());
    }
    let dir = &opts.out;
    check_folder(dir, opts.force)?;
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    let _lock = io::OutputLock::acquire(dir)?;
    reducer.single = engine.dtype() == io::Dtype::F32;
    let total = spec.combinations();
    let width = crate::backend::row_width(spec.axes.len());
    let mut producer = Producer::new(spec, engine, width, opts.chunk_rows, false)?;
    let mut kept = match reducer.keep {
        Some(_) => Some(
            KeptWriter::create(dir, &reducer.columns, reducer.single).map_err(|e| e.to_string())?,
        ),
        None => None,
    };
    let bar = progress_bar(total, opts.quiet, super::ROWS);
    let mut report = ReducedReport::default();
    let t0 = Instant::now();
    let mut start = 0;
    let fail = |kept: Option<KeptWriter>, e: String| {
        if let Some(k) = kept {
            k.abandon();
        }
        Err(e)
    };
    while start < total {
        if let Some(sig) = stop::requested() {
            report.stopped = Some(sig);
            break;
        }
        let tc = Instant::now();
        let (rows, n) = match producer.next(start, total, opts.on_device_error, false) {
            Ok(Chunk::Rows(rows, n)) => (rows, n),
            Ok(Chunk::FellBack(e)) => {
                bar.println(fallback_notice(&e));
                report.fallback_reason = Some(e.to_string());
                continue;
            }
            Err(e) => {
                bar.abandon();
                return fail(kept, format!("{e}; no reductions were written"));
            }
        };
        if n == 0 {
            continue;
        }
        match &rows {
            Rows::F32(v) => reducer.feed_f32(start, v),
            Rows::F64(v) => reducer.feed(start, v),
        }
        if let Some(k) = &mut kept {
            if let Err(e) = k.write(&reducer.take_kept()) {
                bar.abandon();
                return fail(kept, e.to_string());
            }
        }
        producer.sizer.observe(n, tc.elapsed());
        start += n;
        report.chunks += 1;
        bar.set_position(start);
    }
    report.elapsed = t0.elapsed();
    report.rows = start;
    if report.stopped.is_some() && start < total {
        bar.abandon();
        if let Some(k) = kept {
            k.abandon();
        }
        return Ok(report);
    }
    bar.finish_and_clear();
    if let Some(r) = &report.fallback_reason {
        record["fallback_to_cpu"] = r.clone().into();
    }
    if let Some(k) = kept {
        report.files.push(k.finish().map_err(|e| e.to_string())?);
    }
    report.files.extend(
        reducer
            .write(spec, dir, record)
            .map_err(|e| e.to_string())?,
    );
    // With --force: no file of an earlier run is left beside this run's.
    for f in FILES {
        let p = dir.join(f);
        if !report.files.contains(&p) {
            let _ = std::fs::remove_file(p);
        }
    }
    Ok(report)
}
