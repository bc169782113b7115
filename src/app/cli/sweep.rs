//! `flapsweep sweep`: a spec's whole grid or sample, written as a force map.

use super::{BackendArg, OnDeviceErrorArg};
use crate::app::adapter_cache;
use crate::app::progress::{Bar, ROWS};
use crate::app::signals::{self, EXIT_STOPPED};
use crate::backend::choice::{Choice, GpuSettings};
use crate::backend::{validate, Kind};
use crate::plan::{Outcome, Output, Plan, SweepRequest};
use crate::reduce::{self, Key, Request, Takes, Value};
use crate::run::{FaultPlan, OnDeviceError};
use crate::sampling::ShardArg;
use crate::spec::Spec;
use clap::parser::ValueSource;
use clap::{value_parser, Arg, ArgAction, ArgMatches, Args, Command, FromArgMatches};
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
    #[arg(long, value_enum, default_value_t = BackendArg(Kind::Auto))]
    pub backend: BackendArg,
    /// Use the adapter whose name contains this text (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// No progress bar and no messages (the Fourier fit's residuals included); errors and a stop
    /// are still said.
    #[arg(long, short)]
    pub quiet: bool,
    /// With --quiet: still end with one summary line (rows, rate, fresh or resumed), as a batch
    /// job's log wants (`flapsweep slurm`'s tasks pass it).
    #[arg(long)]
    pub log_line: bool,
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
    pub shard: Option<ShardArg>,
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
    #[arg(long, value_enum, default_value_t = OnDeviceErrorArg(OnDeviceError::Fail))]
    pub on_device_error: OnDeviceErrorArg,
    #[command(flatten)]
    pub reductions: ReductionArgs,
    /// Injected faults for the tests (`run::FaultPlan`): `fail-chunk=N,poll-timeout-ms=T,chunk-delay-ms=T`.
    #[arg(long, hide = true, value_name = "FAULTS")]
    pub test_faults: Option<FaultPlan>,
}

/// The reductions of a sweep as it streams (`sweep`, and each task of `slurm`): a flag per key
/// of [`reduce::KINDS`] (`--name`, under "Reductions"), the keys given.
#[derive(Clone, Debug, Default)]
pub struct ReductionArgs {
    /// The flags given (a key not given is `None` or `false`).
    pub given: Request,
}

/// A key's flag.
fn flag(key: &Key) -> Arg {
    let arg = Arg::new(key.name)
        .long(key.name)
        .help(key.help)
        .help_heading("Reductions");
    match key.takes {
        Takes::Text { value, .. } => arg.value_name(value).value_parser(value_parser!(String)),
        Takes::Count { value, .. } => arg.value_name(value).value_parser(value_parser!(usize)),
        Takes::Switch => arg.action(ArgAction::SetTrue),
    }
}

impl clap::Args for ReductionArgs {
    fn augment_args(cmd: Command) -> Command {
        reduce::keys().fold(cmd, |cmd, key| cmd.arg(flag(key)))
    }
    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl FromArgMatches for ReductionArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut a = ReductionArgs::default();
        a.update_from_arg_matches(m)?;
        Ok(a)
    }

    /// Takes the flags given on the command line.
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        for key in reduce::keys() {
            if m.value_source(key.name) != Some(ValueSource::CommandLine) {
                continue;
            }
            let value = match key.takes {
                Takes::Text { .. } => m.get_one::<String>(key.name).cloned().map(Value::Text),
                Takes::Count { .. } => m.get_one::<usize>(key.name).copied().map(Value::Count),
                Takes::Switch => Some(Value::Switch(m.get_flag(key.name))),
            };
            if let Some(v) = value {
                self.given.set(key.name, v);
            }
        }
        Ok(())
    }
}

impl ReductionArgs {
    /// The flags again, as a command line passes them on (each value quoted by `quote`): those
    /// with a value, then the switches.
    pub fn to_args(&self, quote: impl Fn(&str) -> String) -> String {
        let (switches, values): (Vec<&Key>, Vec<&Key>) =
            reduce::keys().partition(|k| k.takes == Takes::Switch);
        let mut out = String::new();
        for key in values.into_iter().chain(switches) {
            match self.given.get(key.name) {
                Some(Value::Text(v)) => out.push_str(&format!(" --{} {}", key.name, quote(&v))),
                Some(Value::Count(k)) => {
                    out.push_str(&format!(" --{} {}", key.name, quote(&k.to_string())))
                }
                Some(Value::Switch(_)) => out.push_str(&format!(" --{}", key.name)),
                None => {}
            }
        }
        out
    }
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

impl PosePrePass {
    /// The GPU's setting (`None`: the adapter's default).
    fn setting(self) -> Option<bool> {
        match self {
            PosePrePass::Auto => None,
            PosePrePass::On => Some(true),
            PosePrePass::Off => Some(false),
        }
    }
}

/// What `a` asks for, before any check.
fn request(a: &SweepArgs) -> Result<SweepRequest, String> {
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
    let shard = a
        .shard
        .map(|s| s.resolve(|k| std::env::var(k).ok()))
        .transpose()?;
    let mut backend = Choice {
        gpu: GpuSettings {
            share_poses: a.pose_pre_pass.setting(),
            timeout: None,
        },
        ..Choice::new(a.backend.0, a.adapter.as_deref())
    };
    adapter_cache::recall(&mut backend);
    Ok(SweepRequest {
        out: a.out.clone(),
        shard,
        reductions: a.reductions.given.clone(),
        force: a.force,
        resume: a.resume,
        chunk_rows: a.chunk_rows,
        zarr_chunk_kib: a.zarr_chunk_kib,
        max_combinations: a.max_combinations,
        on_device_error: a.on_device_error.0,
        faults: a.test_faults.clone().unwrap_or_default(),
        tolerance: Some(validate::Tolerance::default().describe()),
        ..SweepRequest::new(spec, default_out, backend)
    })
}

pub fn run(a: SweepArgs) -> Result<(), String> {
    let plan = Plan::sweep(request(&a)?)?;
    let cancel = signals::stop_token()?;
    let opened = plan.open()?;
    adapter_cache::keep(&opened);
    if !a.quiet {
        for line in plan.describe(&opened) {
            eprintln!("{line}");
        }
    }
    let mut bar = Bar::new(ROWS, a.quiet);
    let outcome = plan.run(&*opened.backend, &cancel, &mut bar)?;
    match &plan.output {
        Output::Reduced { dir, .. } => said_reduced(&plan, dir, &outcome, a.quiet && !a.log_line),
        _ => said_written(&plan, &outcome, a.quiet && !a.log_line),
    }
    Ok(())
}

/// The warning of a sweep whose every row is invalid.
fn all_invalid(rows: u64) -> String {
    format!(
        "warning: all {rows} rows are invalid (valid = 0): every combination gives a non-finite result; check the spec's values (sizes, speeds, densities whose forces overflow)"
    )
}

/// What a sweep into a table or store says when it ends (or exits 75 when it was stopped).
fn said_written(plan: &Plan, outcome: &Outcome, quiet: bool) {
    let r = &outcome.report;
    let out = plan.out_path();
    if r.already_complete {
        if !quiet {
            eprintln!(
                "{} is complete ({} rows of this spec and backend): nothing to do",
                out.display(),
                r.rows
            );
        }
        return;
    }
    if let Some(reason) = r.stopped {
        // Said even with -q: the run is not complete.
        eprintln!(
            "stopped by {}: {} of {} rows of {} are saved; `--resume` continues from there (exit status {EXIT_STOPPED})",
            signals::name(reason),
            r.kept,
            plan.rows(),
            out.display(),
        );
        std::process::exit(EXIT_STOPPED.into());
    }
    if r.resumed_at == 0 && r.rows > 0 && r.valid == 0 {
        // Said even with -q: the map holds nothing.
        eprintln!("{}", all_invalid(r.rows));
    }
    if !quiet {
        let secs = r.elapsed.as_secs_f64();
        eprintln!(
            "wrote {} rows to {} in {secs:.2} s ({:.0} combinations/s; compute {:.2} s, writing {:.2} s){}",
            r.rows,
            out.display(),
            (r.rows - r.resumed_at) as f64 / secs.max(1e-9),
            r.compute.as_secs_f64(),
            r.write.as_secs_f64(),
            if r.resumed_at > 0 {
                format!(", resumed at row {} (kept by an earlier run)", r.resumed_at)
            } else {
                ", a fresh run".to_string()
            }
        );
    }
}

/// What a reduced sweep says when it ends (or exits 75 when it was stopped).
fn said_reduced(plan: &Plan, dir: &std::path::Path, outcome: &Outcome, quiet: bool) {
    let r = &outcome.report;
    let n = plan.rows();
    if let Some(reason) = r.stopped {
        eprintln!(
            "stopped by {} after {} of {n} rows: a reduced sweep keeps nothing partial, so {} is left as it was; run it again (exit status {EXIT_STOPPED})",
            signals::name(reason),
            r.rows,
            dir.display(),
        );
        std::process::exit(EXIT_STOPPED.into());
    }
    let reducer = outcome.reducer.as_ref().expect("a reduced run's reducer");
    if r.rows > 0 && reducer.invalid == reducer.rows {
        eprintln!("{}", all_invalid(r.rows));
    }
    if quiet {
        return;
    }
    let secs = r.elapsed.as_secs_f64();
    eprintln!(
        "reduced {} rows in {secs:.2} s ({:.0} combinations/s): {} invalid{}",
        r.rows,
        r.rows as f64 / secs.max(1e-9),
        reducer.invalid,
        reducer.said(),
    );
    for f in &outcome.files {
        eprintln!("  wrote {}", f.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        r: ReductionArgs,
    }

    /// Each key of the registry is a flag under "Reductions"; the flags given are read into
    /// the request and passed on as given.
    #[test]
    fn the_reduction_flags_are_the_registry_keys() {
        let cmd = Cli::command();
        for key in reduce::keys() {
            let arg = cmd.get_arguments().find(|a| a.get_id() == key.name);
            let arg = arg.unwrap_or_else(|| panic!("--{}", key.name));
            assert_eq!(arg.get_long(), Some(key.name));
            assert_eq!(arg.get_help_heading(), Some("Reductions"));
        }
        let a = Cli::parse_from([
            "x",
            "--summary",
            "--pareto",
            "max:lift_mean,min:power_mean",
            "--top",
            "5",
            "--min",
            "--by",
            "lift_mean",
        ])
        .r;
        let want = Request {
            top: Some(5),
            by: Some("lift_mean".into()),
            min: true,
            pareto: Some("max:lift_mean,min:power_mean".into()),
            summary: true,
            ..Request::default()
        };
        assert_eq!(a.given, want);
        assert_eq!(
            a.to_args(|s| format!("'{s}'")),
            " --top '5' --by 'lift_mean' --pareto 'max:lift_mean,min:power_mean' --min --summary"
        );
        assert_eq!(Cli::parse_from(["x"]).r.given, Request::default());
    }
}
