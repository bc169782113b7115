//! `flapsweep fit`: the model's linear coefficients fitted to measured forces ([`crate::fit`]).

use crate::fit::{self, Samples};
use crate::spec::Spec;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
#[command(
    after_help = "Examples:\n  flapsweep fit wing.toml --forces forces.csv --free lift_coefficients,drag_coefficients,rotational_coefficient\n  \
flapsweep fit wing.toml --forces forces.csv --free lift_coefficients --window 2.0,8.0 --json --out fit.csv --plot fit.png\n  \
flapsweep fit wing.toml --forces forces.csv --residual-only --out wake.csv\n\n\
forces.csv has the header t_s,fx_N,fy_N,fz_N: the force on the spec's wings (wings = 1: the right wing) in the \
stroke-plane frame, at increasing (possibly non-uniform) times. The spec is one combination; the model is \
evaluated at the CSV's own times. Free coefficients (the force is linear in each): lift_coefficients = [c0, c1] \
and drag_coefficients = [d0, d1] (translational = \"dickinson-form\"; or one component, lift_coefficients[0]), \
rotational_coefficient (rotational = \"constant\"), added_mass_scale (added_mass = true). The fitted values are \
printed as a [model] snippet to paste into the spec. --residual-only writes measured − model for the spec as it \
is: SD02's estimate of the wake-capture force (see README)."
)]
pub struct FitArgs {
    /// The spec (TOML), one combination.
    pub spec: PathBuf,
    /// The measured forces (CSV: t_s,fx_N,fy_N,fz_N).
    #[arg(long)]
    pub forces: PathBuf,
    /// Comma-separated spec keys to fit.
    #[arg(
        long,
        value_name = "K1,K2,...",
        required_unless_present = "residual_only"
    )]
    pub free: Option<String>,
    /// Fit nothing: the residual measured − model of the spec as given.
    #[arg(long, conflicts_with = "free")]
    pub residual_only: bool,
    /// Use the samples with T0 ≤ t ≤ T1 (seconds; choose whole wingbeats).
    #[arg(long, value_name = "T0,T1")]
    pub window: Option<String>,
    /// Regularise: λ added to the column-normalised normal equations (only if asked).
    #[arg(long, value_name = "λ")]
    pub ridge: Option<f64>,
    /// Print the JSON report instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Write the per-sample traces (measured, model, each term, residual) as CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw measured against model per component (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
}

fn window(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || format!("--window {s}: expected T0,T1 in seconds, e.g. --window 2.0,8.0");
    if parts.len() != 2 {
        return Err(bad());
    }
    let t0: f64 = parts[0].parse().map_err(|_| bad())?;
    let t1: f64 = parts[1].parse().map_err(|_| bad())?;
    Ok((t0, t1))
}

/// Loads, windows and fits: what `run` does before writing anything.
pub fn solve(a: &FitArgs) -> Result<(Spec, Samples, fit::Fit), String> {
    let spec = Spec::load(&a.spec)?;
    let free = match &a.free {
        Some(f) if !a.residual_only => fit::parse_free(f)?,
        _ => Vec::new(),
    };
    if !a.residual_only && free.is_empty() {
        return Err("--free names no coefficient; give some, or pass --residual-only".into());
    }
    let mut data = fit::read_forces(&a.forces)?;
    if let Some(w) = &a.window {
        let (t0, t1) = window(w)?;
        data = data.window(t0, t1)?;
        if data.t.is_empty() {
            return Err(format!("--window {w}: holds no sample of {}", data.file));
        }
    }
    let f = fit::fit(&spec, &data, &free, a.ridge)?;
    Ok((spec, data, f))
}

pub fn run(a: FitArgs) -> Result<(), String> {
    // Never onto the spec or the forces it fits, `--force` or not.
    for p in a.out.iter().chain(a.plot.iter()) {
        crate::io::check_output(p, a.force, &[&a.spec, &a.forces], true)?;
    }
    let (spec, data, f) = solve(&a)?;
    if let Some(out) = &a.out {
        crate::io::write_atomic(out, fit::traces_csv(&spec, &data, &f).as_bytes())
            .map_err(|e| format!("writing {}: {e}", out.display()))?;
    }
    if let Some(plot) = &a.plot {
        plot_fit(&data, &f, plot, a.residual_only)?;
    }
    if a.json {
        println!("{}", crate::io::json_pretty(&f.report()));
    } else {
        print_summary(&f, &data);
    }
    Ok(())
}

fn print_summary(f: &fit::Fit, data: &Samples) {
    println!(
        "{} samples of {} ({:.3} wingbeats), {} free coefficient(s)",
        f.n_samples,
        data.file,
        f.cycles,
        f.free.len()
    );
    for (i, s) in f.free.iter().enumerate() {
        println!(
            "  {:<24} {:>14.6e} ± {:.2e}",
            s.info().name,
            f.coefficients[i],
            f.standard_errors[i]
        );
    }
    println!(
        "condition number {:.3e}, k_forces {:.4}, r² fx {:.4} fy {:.4} fz {:.4} total {:.4}",
        f.condition_number, f.k_forces, f.r2[0], f.r2[1], f.r2[2], f.r2_total
    );
    for w in &f.warnings {
        println!("warning: {w}");
    }
    if !f.free.is_empty() {
        println!("\n{}", f.snippet());
    }
}

fn plot_fit(
    data: &Samples,
    f: &fit::Fit,
    out: &std::path::Path,
    residual_only: bool,
) -> Result<(), String> {
    use crate::app::plot::{self, Lines};
    use plotters::style::RGBColor;
    let what = if residual_only {
        "model (spec)"
    } else {
        "fitted"
    };
    let titles = ["F_x (stroke plane)", "F_y", "F_z"];
    let panels: Vec<Lines> = (0..3)
        .map(|c| Lines {
            title: titles[c],
            x_label: "t (s)",
            y_label: "force (N)",
            series: vec![
                (
                    "measured".to_string(),
                    data.t
                        .iter()
                        .zip(&data.f)
                        .map(|(t, v)| (*t, v[c]))
                        .collect(),
                    RGBColor(40, 40, 40),
                    false,
                    false,
                ),
                (
                    what.to_string(),
                    data.t
                        .iter()
                        .zip(&f.model)
                        .map(|(t, v)| (*t, v[c]))
                        .collect(),
                    RGBColor(200, 60, 40),
                    true,
                    false,
                ),
            ],
        })
        .collect();
    plot::stacked(&panels, out)
}
