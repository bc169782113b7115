//! The `flapsweep` command line.

use clap::{Parser, Subcommand};
use flapsweep::app::cli;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "flapsweep",
    version,
    about = "Quasi-steady aerodynamics of flapping wings, swept over millions of parameter combinations.",
    long_about = "flapsweep evaluates the revised quasi-steady blade-element model of flapping wings \
(Sane & Dickinson 2002; the MFI force-map paper; Cheng et al. 2010): translational, rotational and \
added-mass forces, torques about the centre of mass and aerodynamic power, for single wingbeats \
(`trace`) or whole design spaces (`sweep`) on any GPU through wgpu, with an f64 CPU reference that \
checks every GPU number (`validate`).\n\nStart with:\n  flapsweep wing --preset robofly\n  \
flapsweep trace examples/trace-robofly.toml --out trace.csv\n  flapsweep sweep            # the built-in \
hover map, 1,370,250 combinations → hover-map.npy\n  flapsweep params           # every key a spec accepts"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a wing's morphology: area, mean chord, aspect ratio, moments of area.
    Wing(cli::WingArgs),
    /// Evaluate one parameter combination over one wingbeat and write the time series.
    Trace(cli::TraceArgs),
    /// Sweep a spec's grid or sample and write a force map (NPY + JSON sidecar, or CSV).
    Sweep(cli::SweepArgs),
    /// Check the GPU (or CPU f32) path against the f64 reference on a sample of a spec.
    Validate(cli::ValidateArgs),
    /// List the GPU adapters wgpu finds, per backend.
    Adapters,
    /// List every parameter a spec accepts, with its unit, default and allowed range.
    Params,
    /// Look up a force map by interpolation (`table query`) or invert it (`table invert`).
    Table(flapsweep::table::TableArgs),
    /// Draw a force map as a heat map with contours, or force traces by component (PNG/SVG).
    Plot(flapsweep::app::plot::PlotArgs),
    /// Regenerate a reproduced paper result in results/NAME (spec, sweep, CSV, figures, README).
    Reproduce(flapsweep::app::reproduce::ReproduceArgs),
    /// Time the standard workload on every path (f64 reference, CPU fast path, each GPU).
    Bench(flapsweep::app::bench::BenchArgs),
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Wing(a) => cli::wing(a),
        Command::Trace(a) => cli::trace(a),
        Command::Sweep(a) => cli::sweep(a),
        Command::Validate(a) => cli::validate(a),
        Command::Adapters => cli::adapters(),
        Command::Table(a) => flapsweep::table::run(a),
        Command::Plot(a) => flapsweep::app::plot::run(a),
        Command::Reproduce(a) => flapsweep::app::reproduce::cmd(a),
        Command::Bench(a) => flapsweep::app::bench::run(a),
        Command::Params => {
            print!("{}", flapsweep::spec::slot_reference());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
