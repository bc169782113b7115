//! A sweep's plan: its output (a table, a Zarr store, a folder of reductions, or memory), its
//! shard, and the checks on all of them, in the order the command line has always made them.

use super::{Error, Output, Plan};
use crate::backend::choice::Choice;
use crate::io::sidecar::ToleranceRecord;
use crate::io::{self, Format};
use crate::reduce::{self, Reducer, Request};
use crate::run::sinks::reduce::{check_folder, resume_refused};
use crate::run::{FaultPlan, OnDeviceError};
use crate::sampling::Shard;
use crate::spec::Spec;
use std::path::PathBuf;

/// A sweep as asked for.
#[derive(Clone, Debug)]
pub struct SweepRequest {
    pub spec: Spec,
    /// The output (`None`: `default_out`, or for reductions `default_out` with `.reduced`).
    pub out: Option<PathBuf>,
    pub default_out: PathBuf,
    /// Keep the rows in memory instead of writing them.
    pub in_memory: bool,
    pub backend: Choice,
    pub shard: Option<Shard>,
    /// The reductions asked for over the spec's `[output]` table: a key given here overrides
    /// the table's ([`Request::over`]).
    pub reductions: Request,
    pub force: bool,
    pub resume: bool,
    pub chunk_rows: Option<u64>,
    /// Uncompressed size of a Zarr store's chunks, in KiB.
    pub zarr_chunk_kib: Option<u64>,
    /// Refuse sweeps of more combinations than this.
    pub max_combinations: u64,
    pub on_device_error: OnDeviceError,
    pub faults: FaultPlan,
    pub tolerance: Option<ToleranceRecord>,
}

impl SweepRequest {
    /// The whole sweep of `spec` into `default_out` on `backend`, replacing what is there,
    /// nothing else asked for: what `reproduce`, `bench` and embedding programs start from
    /// (change fields with `..`).
    pub fn new(spec: Spec, default_out: PathBuf, backend: Choice) -> SweepRequest {
        SweepRequest {
            reductions: Request::default(),
            spec,
            out: None,
            default_out,
            in_memory: false,
            backend,
            shard: None,
            force: true,
            resume: false,
            chunk_rows: None,
            zarr_chunk_kib: None,
            max_combinations: u64::MAX,
            on_device_error: OnDeviceError::Fail,
            faults: FaultPlan::default(),
            tolerance: None,
        }
    }
}

impl Plan {
    /// Checks a sweep request and resolves it into a plan.
    pub fn sweep(r: SweepRequest) -> Result<Plan, Error> {
        let n = r.spec.combinations();
        let reductions = r.reductions.over_spec(&r.spec).map_err(Error::Reduce)?;
        if !reductions.any() {
            // A key that only qualifies a reduction (`--by`, `--min`) without it: its kind's own
            // refusal, not a message about the output's name.
            Reducer::new(&r.spec, &reductions).map_err(Error::Reduce)?;
        }
        let (shard, range, output) = if r.in_memory {
            check_chunk_rows(&r)?;
            (None, 0..n, Output::Memory)
        } else if reductions.any() {
            reduced(&r, &reductions, n)?
        } else {
            stored(&r, n)?
        };
        Ok(Plan {
            spec: r.spec,
            shard,
            range,
            output,
            backend: r.backend,
            force: r.force,
            resume: r.resume,
            chunk_rows: r.chunk_rows,
            on_device_error: r.on_device_error,
            faults: r.faults,
            tolerance: r.tolerance,
        })
    }
}

type Resolved = (Option<Shard>, std::ops::Range<u64>, Output);

/// Refuses a sweep of more combinations than `--max-combinations`.
fn check_size(r: &SweepRequest, n: u64) -> Result<(), Error> {
    if n > r.max_combinations {
        return Err(Error::Invalid(format!(
            "{}: the sweep has {n} combinations, more than --max-combinations {} allows; \
             raise --max-combinations if you mean it, or sweep fewer values",
            r.spec.source, r.max_combinations
        )));
    }
    Ok(())
}

fn check_chunk_rows(r: &SweepRequest) -> Result<(), Error> {
    match r.chunk_rows {
        Some(0) => Err(Error::Invalid(
            "--chunk-rows 0 is out of range: must be ≥ 1".into(),
        )),
        _ => Ok(()),
    }
}

/// A sweep with the reductions `request`: compiled and checked before the backend opens, into a
/// folder.
fn reduced(r: &SweepRequest, request: &Request, n: u64) -> Result<Resolved, Error> {
    let reducer = Reducer::new(&r.spec, request).map_err(Error::Reduce)?;
    let dir = r
        .out
        .clone()
        .unwrap_or_else(|| r.default_out.with_extension("reduced"));
    if Format::from_path(&dir).is_ok() && !dir.is_dir() {
        return Err(Error::Invalid(format!(
            "--out {}: with {} the output is a folder for the reductions' files ({}), not a .npy \
             or .csv file; name a folder",
            dir.display(),
            reduce::kind_flags(),
            reduce::kind_files()
        )));
    }
    check_size(r, n)?;
    check_chunk_rows(r)?;
    if r.resume {
        return Err(Error::Invalid(resume_refused()));
    }
    // A shard reduces its slice into a folder of its own beside the whole sweep's, for
    // `flapsweep merge` to combine.
    let dir = r.shard.map_or(dir.clone(), |s| s.path(&dir));
    check_folder(&dir, r.force).map_err(|e| Error::Refused(e.to_string()))?;
    let range = r.shard.map_or(0..n, |s| s.range(n));
    Ok((
        r.shard,
        range,
        Output::Reduced {
            dir,
            reducer: Box::new(reducer),
        },
    ))
}

/// A sweep written as a table or a Zarr store, whole or one shard of it.
fn stored(r: &SweepRequest, n: u64) -> Result<Resolved, Error> {
    let whole = r.out.clone().unwrap_or_else(|| r.default_out.clone());
    let zarr = io::zarr::is_store(&whole);
    if !zarr {
        Format::from_path(&whole).map_err(Error::Io)?;
    }
    // Shards of a Zarr store write into the one store; of an NPY, each into its own file.
    let out = match (r.shard, zarr) {
        (Some(s), false) => s.path(&whole),
        _ => whole.clone(),
    };
    if r.zarr_chunk_kib == Some(0) {
        return Err(Error::Invalid(
            "--zarr-chunk-kib 0 is out of range: must be ≥ 1".into(),
        ));
    }
    check_size(r, n)?;
    if !r.resume && !zarr {
        io::check_target(&out, r.force).map_err(Error::Io)?;
    }
    check_chunk_rows(r)?;
    if zarr {
        // Chunks small enough that every shard writes some.
        let bytes = io::zarr::layout::chunk_bytes(
            &r.spec,
            r.backend.dtype(),
            r.zarr_chunk_kib,
            r.shard.map(|s| s.count),
            &r.shard.map_or(String::new(), |s| {
                format!("--shard {}/{}", s.index, s.count)
            }),
        )
        .map_err(Error::Io)?;
        let (grid, vars) =
            io::zarr::layout(&r.spec, r.backend.dtype(), bytes).map_err(Error::Io)?;
        let range = r
            .shard
            .map_or(0..grid.total(), |s| io::zarr::shard_range(&grid, s));
        return Ok((
            r.shard,
            range,
            Output::Zarr {
                path: out,
                grid,
                vars,
            },
        ));
    }
    if r.shard.is_some()
        && (io::is_special(&out) || Format::from_path(&out).ok() != Some(Format::Npy))
    {
        return Err(Error::Invalid(format!(
            "--shard: --out {} must be an .npy file (shards are merged into one NPY by `flapsweep merge`)",
            out.display()
        )));
    }
    let range = r.shard.map_or(0..n, |s| s.range(n));
    Ok((r.shard, range, Output::Table(out)))
}
