//! The `flapsweep` command line.

use clap::{Parser, Subcommand};
use flapsweep::app::{bench, cli, reproduce};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "flapsweep",
    version,
    about = "Quasi-steady aerodynamics of flapping wings, swept over millions of parameter combinations.",
    long_about = long_about()
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

// The commands: each variant holds its arguments, and `Command::run` hands them to the command's
// `run`.
#[derive(Subcommand)]
enum Command {
    /// Print a wing's morphology: area, mean chord, aspect ratio, moments of area.
    Wing(cli::wing::WingArgs),
    /// Evaluate one parameter combination over one wingbeat and write the time series.
    Trace(cli::trace::TraceArgs),
    /// Sweep a spec's grid or sample and write a force map (NPY + JSON sidecar, or CSV).
    Sweep(cli::sweep::SweepArgs),
    /// Join the shards of a sharded sweep (`sweep --shard I/N`) into the file one run writes.
    Merge(cli::merge::MergeArgs),
    /// Write (and with --submit, submit) a SLURM job array that runs a sweep's shards, and the
    /// merge job after it.
    Slurm(cli::slurm::SlurmArgs),
    /// Sobol' sensitivity indices (S1, ST, optionally S2) of a spec's swept parameters.
    Sensitivity(cli::sensitivity::SensitivityArgs),
    /// Check the GPU (or CPU f32) path against the f64 reference on a sample of a spec.
    Validate(cli::validate::ValidateArgs),
    /// List the GPU adapters wgpu finds, per backend.
    Adapters(cli::adapters::AdaptersArgs),
    /// List every key a spec accepts: each parameter with its unit, default and allowed range,
    /// then the settings (wing, resolution, sampling, output keys).
    Params(cli::params::ParamsArgs),
    /// Fit the model's linear coefficients to measured forces, or write the residual (wake capture).
    Fit(cli::fit::FitArgs),
    /// Look up a force map by interpolation (`table query`), invert it (`table invert`) or export
    /// it as C for a controller or as a MATLAB file (`table export`).
    Table(cli::table::TableArgs),
    /// Check a sweep's outputs against their records: an NPY/CSV table's rows against the
    /// checksum its sidecar records, a Zarr store's completeness and every chunk.
    Verify(cli::verify::VerifyArgs),
    /// Draw a force map as a heat map with contours, or force traces by component (PNG/SVG).
    Plot(cli::verify::PlotTarget),
    /// The cheapest kinematics that meet constraints (e.g. carry a weight): a global Sobol'
    /// search of the spec's box, then exact local optimisation with multipliers.
    Trim(cli::trim::TrimArgs),
    /// Regenerate a reproduced paper result in results/NAME (spec, sweep, CSV, figures, README).
    Reproduce(reproduce::ReproduceArgs),
    /// Time the standard workload on every path (f64 reference, CPU fast path, each GPU).
    Bench(bench::BenchArgs),
}

impl Command {
    fn run(self) -> Result<(), String> {
        match self {
            Command::Wing(a) => cli::wing::run(a),
            Command::Trace(a) => cli::trace::run(a),
            Command::Sweep(a) => cli::sweep::run(a),
            Command::Merge(a) => cli::merge::run(a),
            Command::Slurm(a) => cli::slurm::run(a),
            Command::Sensitivity(a) => cli::sensitivity::run(a),
            Command::Validate(a) => cli::validate::run(a),
            Command::Adapters(a) => cli::adapters::run(a),
            Command::Params(a) => cli::params::run(a),
            Command::Fit(a) => cli::fit::run(a),
            Command::Table(a) => cli::table::run(a),
            Command::Trim(a) => cli::trim::run(a),
            Command::Plot(a) => a.run(),
            Command::Verify(a) => cli::verify::run(a),
            Command::Reproduce(a) => reproduce::cmd(a),
            Command::Bench(a) => bench::run(a),
        }
    }
}

/// `flapsweep --help`: what the model is and where to start.
fn long_about() -> String {
    let n = flapsweep::spec::Spec::hover_map()
        .combinations()
        .to_string();
    let mut grouped = String::new();
    for (i, c) in n.chars().enumerate() {
        if i > 0 && (n.len() - i) % 3 == 0 {
            grouped.push(',');
        }
        grouped.push(c);
    }
    format!(
        "flapsweep evaluates the revised quasi-steady blade-element model of flapping wings \
(Sane & Dickinson 2002; the MFI force-map paper; Cheng et al. 2010): translational, rotational and \
added-mass forces, torques about the centre of mass and aerodynamic power, for single wingbeats \
(`trace`) or whole design spaces (`sweep`) on any GPU through wgpu, with an f64 CPU reference that \
checks every GPU number (`validate`).\n\nStart with:\n  flapsweep wing --preset robofly\n  \
flapsweep trace examples/trace-robofly.toml --out trace.csv\n  flapsweep sweep            # the built-in \
hover map, {grouped} combinations → hover-map.npy\n  flapsweep params           # every key a spec accepts"
    )
}

/// Gives wgpu's drivers a private runtime folder when `XDG_RUNTIME_DIR` is not set (Mesa's
/// Vulkan drivers complain about a missing one on every instance): `$TMPDIR/flapsweep-xdg-<uid>`,
/// mode 0700. Runs before any wgpu instance or thread exists; an existing setting is left alone.
fn ensure_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|v| !v.is_empty()) {
        return;
    }
    if let Some(dir) = private_runtime_dir() {
        std::env::set_var("XDG_RUNTIME_DIR", dir);
    }
}

/// `$TMPDIR/flapsweep-xdg-<uid>`, created with mode 0700 if missing; `None` when it cannot be
/// made or is not a folder of this user's with that mode (then the variable stays unset).
#[cfg(unix)]
fn private_runtime_dir() -> Option<std::path::PathBuf> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let uid = std::fs::metadata("/proc/self").map(|m| m.uid()).ok()?;
    let dir = std::env::temp_dir().join(format!("flapsweep-xdg-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    let m = std::fs::symlink_metadata(&dir).ok()?;
    (m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o777 == 0o700).then_some(dir)
}

#[cfg(not(unix))]
fn private_runtime_dir() -> Option<std::path::PathBuf> {
    None
}

fn main() -> ExitCode {
    main_with(std::env::args_os())
}

/// The command line run on `args` (the program's name first): what `main` runs, and what the
/// Python package's `python -m flapsweep` and `flapsweep` script run (`python/src/lib.rs`
/// includes this file as a module).
pub fn main_with(args: impl IntoIterator<Item = std::ffi::OsString>) -> ExitCode {
    ensure_runtime_dir();
    match Args::parse_from(args).command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
