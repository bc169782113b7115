//! `flapsweep sweep`: a spec's whole grid or sample, written as a force map.

use crate::backend::validate;
use crate::backend::{BackendKind, Engine};
use crate::core::model;
use crate::core::params::Slot;
use crate::io;
use crate::reduce::{Reducer, Request};
use crate::run::{self, OnDeviceError};
use crate::spec::Spec;
use clap::Args;
use std::path::PathBuf;

/// Default guard against accidental huge sweeps.
pub const DEFAULT_MAX_COMBINATIONS: u64 = 10_000_000_000;

#[derive(Args)]
#[command(after_help = "Examples:\n  \
flapsweep sweep                      # the built-in hover map → hover-map.npy\n  \
flapsweep sweep my.toml --out my.csv --backend cpu\n  \
flapsweep sweep big.toml --resume    # continue a killed run\n  \
flapsweep sweep big.toml --shard 2/8 --resume   # one of 8 shards → big.shard-2-of-8.npy\n  \
flapsweep merge --out big.npy big.shard-*.npy   # the 8 shards → what one run writes\n  \
flapsweep sweep --out hover.zarr     # a Zarr v3 store for xarray.open_zarr (grid sweeps)\n  \
flapsweep sweep --pareto \"max:lift_mean,min:power_mean\" --top 20 --by \"lift_mean / power_mean\" \
--summary --out hover-reduced   # answers, not a map\n\n\
The reduction flags may also be given as keys of an [output] table in the spec (keep = \"…\", \
top = 20, by = \"…\", min = true, pareto = \"…\", summary = true); a flag overrides its key. \
Rows with valid = 0 are never kept, ranked or on a front. A reduced sweep cannot be resumed.\n\n\
Under a scheduler: SIGTERM, SIGINT or SIGUSR1 stops the sweep within seconds, keeps every \
finished row and exits with status 75 (EX_TEMPFAIL); `--resume` continues, byte-identical. Chunks \
hold about 2 s of work, so even a SIGKILL loses only seconds. One process at a time writes an \
output (a lock file .NAME.lock beside it); a second is refused, naming the first's pid and \
host.\n\n\
Each row is one combination: the swept parameters, the stroke-averaged forces, torques and power, \
the peak force, ω̂ and Re, and a `valid` flag (the sidecar .json names every column with its \
unit; `flapsweep params` lists the keys a spec can sweep). Check the GPU's numbers with \
`flapsweep validate SPEC`; look a map up or invert it with `flapsweep table`.")]
pub struct SweepArgs {
    /// The spec (TOML). Without one, the built-in hover map of examples/hover-map.toml.
    pub spec: Option<PathBuf>,
    /// Output: .npy (with a .json sidecar) or .csv. Default: hover-map.npy for the built-in
    /// spec, else the spec's name with .npy. With a reduction (--keep, --top, --pareto,
    /// --summary) a folder for its files, default the spec's name with .reduced.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the model runs: a GPU through wgpu (auto, or one API), the CPU in f32, or the f64
    /// reference.
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    /// Use the adapter whose name contains this text (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// No progress bar and no messages (the Fourier fit's residuals included); errors and a stop
    /// are still said.
    #[arg(long, short)]
    pub quiet: bool,
    /// Replace an existing output.
    #[arg(long)]
    pub force: bool,
    /// Continue a killed run from its last completed chunk.
    #[arg(long)]
    pub resume: bool,
    /// Refuse sweeps of more combinations than this (a guard against a range that is larger than
    /// meant).
    #[arg(long, default_value_t = DEFAULT_MAX_COMBINATIONS)]
    pub max_combinations: u64,
    /// Rows per chunk (default: about 2 s of work, measured as the sweep runs, within what the
    /// device's memory allows).
    #[arg(long)]
    pub chunk_rows: Option<u64>,
    /// Run shard I of N (0-based) only: a contiguous slice of the combinations, written to
    /// NAME.shard-I-of-N.npy beside --out. `slurm` takes I and N from the job array
    /// (SLURM_ARRAY_TASK_ID, _COUNT, _MIN, _STEP). `flapsweep merge` joins the shards. With
    /// --out NAME.zarr every shard writes its own chunks of the one store, all at once, and
    /// `flapsweep merge --out NAME.zarr` only checks that every shard finished.
    #[arg(long, value_name = "I/N|slurm")]
    pub shard: Option<run::ShardArg>,
    /// Uncompressed size of a chunk of each array of a .zarr output, in KiB (all shards of a
    /// store must use the same).
    #[arg(long, value_name = "KIB")]
    pub zarr_chunk_kib: Option<u64>,
    /// The GPU's pose pre-pass: where the fastest axes of a grid are not kinematic (x̂0, force
    /// sets, body rates), compute each run's kinematics and wing poses once and let its
    /// combinations load them (the rows are bit for bit the same either way). auto: on hardware
    /// adapters, off on software ones such as lavapipe, where it is slower (`flapsweep bench`
    /// measures both ways). No effect on the CPU backends.
    #[arg(long, value_enum, default_value_t = PosePrePass::Auto)]
    pub pose_pre_pass: PosePrePass,
    /// What to do when the GPU fails mid-sweep.
    #[arg(long, value_enum, default_value_t = OnDeviceError::Fail)]
    pub on_device_error: OnDeviceError,
    /// Reduce as the sweep streams (no dense map; `--out` is then a folder): write only the rows
    /// where this condition on outputs and swept parameters holds, to kept.csv (--top and
    /// --pareto then rank only these rows; --summary describes all). Arithmetic,
    /// comparisons, `&& || !`, abs sqrt min max: "lift_mean > 2e-5 && power_mean / lift_mean < 0.3".
    #[arg(long, value_name = "EXPR", help_heading = "Reductions")]
    pub keep: Option<String>,
    /// Keep the K best rows by --by (top.csv); ties go to the lower index.
    #[arg(long, value_name = "K", help_heading = "Reductions")]
    pub top: Option<usize>,
    /// The objective --top ranks by, an expression: "lift_mean / power_mean".
    #[arg(long, value_name = "EXPR", help_heading = "Reductions")]
    pub by: Option<String>,
    /// --top takes the smallest --by values instead of the largest.
    #[arg(long, help_heading = "Reductions")]
    pub min: bool,
    /// The exact Pareto front of 2–4 objectives (pareto.csv): "max:lift_mean,min:power_mean".
    #[arg(long, value_name = "OBJECTIVES", help_heading = "Reductions")]
    pub pareto: Option<String>,
    /// Each output's min, max (with their indices), mean and std, and per grid axis value the
    /// marginal mean and max (summary.json).
    #[arg(long, help_heading = "Reductions")]
    pub summary: bool,
    /// Injected faults for the tests (`run::FaultPlan`): `fail-chunk=N,poll-timeout-ms=T,chunk-delay-ms=T`.
    #[arg(long, hide = true, value_name = "FAULTS")]
    pub test_faults: Option<run::FaultPlan>,
}

/// `--pose-pre-pass`: the GPU shares a grid's kinematics across runs of combinations or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PosePrePass {
    /// The adapter's default (`Gpu::share_poses`: on for hardware, off for software).
    Auto,
    /// Wherever a grid's runs of shared kinematics are 2 or more combinations long.
    On,
    /// Never: every combination computes its own poses.
    Off,
}

/// Opens the backend of `a` with its `--pose-pre-pass` choice applied; the line says which
/// backend runs and, on a GPU, whether the pre-pass does.
fn open_engine(a: &SweepArgs) -> Result<(Engine, String), String> {
    let (mut engine, mut line) = Engine::open(a.backend, a.adapter.as_deref())?;
    match &mut engine {
        Engine::Gpu(g) => {
            match a.pose_pre_pass {
                PosePrePass::Auto => {}
                PosePrePass::On => g.share_poses = true,
                PosePrePass::Off => g.share_poses = false,
            }
            line += &format!(
                "; pose pre-pass {} where a grid's fastest axes are not kinematic",
                if g.share_poses { "on" } else { "off" }
            );
        }
        _ if a.pose_pre_pass != PosePrePass::Auto => {
            line += "; --pose-pre-pass has no effect here (it is the GPU's)";
        }
        _ => {}
    }
    Ok((engine, line))
}

pub fn run(a: SweepArgs) -> Result<(), String> {
    let source = a
        .spec
        .as_ref()
        .map_or("<built-in hover-map>".to_string(), |p| {
            p.display().to_string()
        });
    let (spec, default_out) = match &a.spec {
        Some(p) => (
            super::load_spec(p, a.quiet)?,
            p.with_extension("npy")
                .file_name()
                .map(PathBuf::from)
                .unwrap_or_else(|| "map.npy".into()),
        ),
        None => (Spec::hover_map(), PathBuf::from("hover-map.npy")),
    };
    let request = Request {
        keep: a.keep.clone().or(spec.output.keep.clone()),
        top: a.top.or(spec.output.top),
        by: a.by.clone().or(spec.output.by.clone()),
        min: a.min || spec.output.min,
        pareto: a.pareto.clone().or(spec.output.pareto.clone()),
        summary: a.summary || spec.output.summary,
    };
    if request.any() {
        if a.shard.is_some() {
            return Err(
                "--shard with --keep, --top, --pareto or --summary: a reduced sweep runs \
                        in one process for now; shard the plain sweep (and merge it) instead"
                    .into(),
            );
        }
        return run_reduced(&a, &spec, &source, &default_out, &request);
    }
    let whole = a.out.clone().unwrap_or(default_out);
    let zarr = io::zarr::is_store(&whole);
    if !zarr {
        io::Format::from_path(&whole)?;
    }
    let shard = a
        .shard
        .map(|s| s.resolve(|k| std::env::var(k).ok()))
        .transpose()?;
    // Shards of a Zarr store write into the one store; of an NPY, each into its own file.
    let out = match (shard, zarr) {
        (Some(s), false) => s.path(&whole),
        _ => whole.clone(),
    };
    let chunk_bytes = a.zarr_chunk_kib.map(|k| k.saturating_mul(1024));
    if a.zarr_chunk_kib == Some(0) {
        return Err("--zarr-chunk-kib 0 is out of range: must be ≥ 1".into());
    }
    let n = spec.combinations();
    if n > a.max_combinations {
        return Err(format!(
            "{source}: the sweep has {n} combinations, more than --max-combinations {} allows; \
             raise --max-combinations if you mean it, or sweep fewer values",
            a.max_combinations
        ));
    }
    if !a.resume && !zarr {
        io::check_target(&out, a.force)?;
    }
    if a.chunk_rows == Some(0) {
        return Err("--chunk-rows 0 is out of range: must be ≥ 1".into());
    }
    run::stop::install()?;
    let (mut engine, line) = open_engine(&a)?;
    if !a.quiet {
        eprintln!("{line}");
        let wings = if spec.axes.iter().any(|a| a.slot == Slot::Wings) {
            "1 or 2 wings".to_string()
        } else {
            match model::Consts::new(&spec.base).wings {
                1 => "1 wing".to_string(),
                w => format!("{w} wings"),
            }
        };
        eprintln!(
            "{n} combinations × {} time samples × {} blade elements × {wings}",
            spec.time_samples, spec.blade_elements
        );
        if let Some(s) = shard {
            let r = shard_range(&spec, &engine, s, zarr, chunk_bytes)?;
            eprintln!(
                "shard {} of {}: combinations {}..{} ({} rows) → {}",
                s.index,
                s.count,
                r.start,
                r.end,
                r.end - r.start,
                out.display()
            );
        }
    }
    let opts = run::Options {
        shard,
        zarr_chunk_bytes: chunk_bytes,
        ..options(&a, &out)
    };
    let tol = validate::Tolerance::default().describe();
    let faults = a.test_faults.unwrap_or_default();
    let r = run::run_with_faults(&spec, &mut engine, &opts, tol, &faults)?;
    if r.already_complete {
        if !a.quiet {
            eprintln!(
                "{} is complete ({} rows of this spec and backend): nothing to do",
                out.display(),
                r.rows
            );
        }
        return Ok(());
    }
    if let Some(sig) = r.stopped {
        // Said even with -q: the run is not complete.
        let n = match shard {
            Some(s) => {
                let r = shard_range(&spec, &engine, s, zarr, chunk_bytes)?;
                r.end - r.start
            }
            None => n,
        };
        eprintln!(
            "stopped by {sig}: {} of {n} rows of {} are saved; `--resume` continues from there (exit status {})",
            r.rows,
            out.display(),
            run::stop::EXIT_STOPPED
        );
        std::process::exit(run::stop::EXIT_STOPPED.into());
    }
    if !a.quiet {
        let secs = r.elapsed.as_secs_f64();
        eprintln!(
            "wrote {} rows to {} in {secs:.2} s ({:.0} combinations/s; compute {:.2} s, writing {:.2} s){}",
            r.rows,
            out.display(),
            (r.rows - r.resumed_at) as f64 / secs.max(1e-9),
            r.compute.as_secs_f64(),
            r.write.as_secs_f64(),
            if r.resumed_at > 0 { format!(", resumed at row {}", r.resumed_at) } else { String::new() }
        );
    }
    Ok(())
}

/// A sweep with reductions: compiled and checked before the backend opens, written to a folder.
fn run_reduced(
    a: &SweepArgs,
    spec: &Spec,
    source: &str,
    default_out: &std::path::Path,
    request: &Request,
) -> Result<(), String> {
    let mut reducer = Reducer::new(spec, request).map_err(|e| e.to_string())?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| default_out.with_extension("reduced"));
    if io::Format::from_path(&out).is_ok() && !out.is_dir() {
        return Err(format!(
            "--out {}: with --keep, --top, --pareto or --summary the output is a folder for the \
             reductions' files (kept.csv, top.csv, pareto.csv, summary.json), not a .npy or .csv \
             file; name a folder",
            out.display()
        ));
    }
    let n = spec.combinations();
    if n > a.max_combinations {
        return Err(format!(
            "{source}: the sweep has {n} combinations, more than --max-combinations {} allows",
            a.max_combinations
        ));
    }
    if a.chunk_rows == Some(0) {
        return Err("--chunk-rows 0 is out of range: must be ≥ 1".into());
    }
    if a.resume {
        return Err(run::reduced::RESUME_REFUSED.into());
    }
    run::reduced::check_folder(&out, a.force)?;
    run::stop::install()?;
    let (mut engine, line) = open_engine(a)?;
    if !a.quiet {
        eprintln!("{line}");
        eprintln!(
            "{n} combinations × {} time samples × {} blade elements, reduced as they stream",
            spec.time_samples, spec.blade_elements
        );
    }
    let record = serde_json::json!({
        "backend": engine.describe(),
        "tolerance": validate::Tolerance::default().describe(),
    });
    let opts = options(a, &out);
    let r = run::reduced::run_reduced(spec, &mut engine, &opts, &mut reducer, record)?;
    if let Some(sig) = r.stopped {
        eprintln!(
            "stopped by {sig} after {} of {n} rows: a reduced sweep keeps nothing partial, so {} is left as it was; run it again (exit status {})",
            r.rows,
            out.display(),
            run::stop::EXIT_STOPPED
        );
        std::process::exit(run::stop::EXIT_STOPPED.into());
    }
    if !a.quiet {
        let secs = r.elapsed.as_secs_f64();
        eprintln!(
            "reduced {} rows in {secs:.2} s ({:.0} combinations/s): {} invalid{}{}",
            r.rows,
            r.rows as f64 / secs.max(1e-9),
            reducer.invalid,
            reducer
                .keep
                .as_ref()
                .map_or(String::new(), |_| format!(", {} kept", reducer.kept_rows)),
            reducer.front.as_ref().map_or(String::new(), |f| format!(
                ", {} on the Pareto front",
                f.points.len()
            )),
        );
        for f in &r.files {
            eprintln!("  wrote {}", f.display());
        }
    }
    Ok(())
}

/// The combinations shard `s` runs: a slice of whole blocks, for a Zarr store whole chunks.
fn shard_range(
    spec: &Spec,
    engine: &Engine,
    s: run::Shard,
    zarr: bool,
    chunk_bytes: Option<u64>,
) -> Result<std::ops::Range<u64>, String> {
    if !zarr {
        return Ok(s.range(spec.combinations()));
    }
    let bytes = chunk_bytes.unwrap_or(io::zarr::CHUNK_BYTES);
    let (grid, _) = crate::io::zarr::layout(spec, engine.dtype(), bytes)?;
    Ok(crate::io::zarr::shard_range(&grid, s))
}

fn options(a: &SweepArgs, out: &std::path::Path) -> run::Options {
    run::Options {
        out: out.to_path_buf(),
        force: a.force,
        resume: a.resume,
        quiet: a.quiet,
        chunk_rows: a.chunk_rows,
        on_device_error: a.on_device_error,
        shard: None,
        zarr_chunk_bytes: None,
    }
}
