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
stroke-plane frame (with --forces-frame lab: x horizontal in the direction of flight, z vertical), at increasing \
(possibly non-uniform) times; --out writes the traces in both frames. The spec is one combination; the model is \
evaluated at the CSV's own times. Free coefficients (the force is linear in each): lift_coefficients = [c0, c1] \
and drag_coefficients = [d0, d1] (translational = \"dickinson-form\"; or one component, lift_coefficients[0]), \
rotational_coefficient (rotational = \"constant\"), rotational_theory_scale (rotational = \"theory\"), \
rotational_drag_coefficient, added_mass_scale (added_mass = true). The fitted values are \
printed as a [model] snippet to paste into the spec. --residual-only writes measured − model for the spec as it \
is: SD02's estimate of the wake-capture force (see README)."
)]
pub struct FitArgs {
    /// The spec (TOML), one combination.
    #[arg(required_unless_present = "case")]
    pub spec: Option<PathBuf>,
    /// The measured forces (CSV: t_s,fx_N,fy_N,fz_N).
    #[arg(long, required_unless_present = "case")]
    pub forces: Option<PathBuf>,
    /// A run of a joint fit, SPEC.toml:FORCES.csv (repeat for each run): one set of the free
    /// coefficients fitted to all runs at once, with per-run and total K and r².
    #[arg(
        long,
        value_name = "SPEC:CSV",
        conflicts_with_all = ["spec", "forces", "residual_only", "window", "out", "plot"]
    )]
    pub case: Vec<String>,
    /// The weights of the --case runs' rows in the least squares, one per run (default all 1).
    #[arg(long, value_name = "W1,W2,...", requires = "case")]
    pub weights: Option<String>,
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
    /// Use the samples with T0 ≤ t < T1 (seconds, half open: T1 = T0 + k/n takes exactly k
    /// wingbeats; a window that is not whole wingbeats is warned about).
    #[arg(long, value_name = "T0,T1")]
    pub window: Option<String>,
    /// The frame of the forces CSV (and of the fit, K and the report): stroke-plane, or lab
    /// (x horizontal in the direction of flight, z vertical: the stroke-plane frame turned by
    /// body.stroke_plane_angle_deg, docs/MODEL.md §2).
    #[arg(long, value_name = "FRAME", default_value = "stroke-plane")]
    pub forces_frame: String,
    /// The force components least squares, k_forces and the total r² use (default x,y,z;
    /// QSM-insects' K: --forces-frame lab --components x,z).
    #[arg(long, value_name = "C1,C2,...", default_value = "x,y,z")]
    pub components: String,
    /// Regularise: λ added to the column-normalised normal equations (only if asked).
    #[arg(long, value_name = "λ")]
    pub ridge: Option<f64>,
    /// Print the JSON report instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Write the per-sample traces (measured, model, each term, residual) as CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw measured against model per component (.png, .svg or .pdf).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The --plot figure's size, resolution and style.
    #[command(flatten)]
    pub figure: crate::app::plot::FigureArgs,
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
fn objective(a: &FitArgs) -> Result<fit::Objective, String> {
    Ok(fit::Objective {
        frame: fit::Frame::parse(&a.forces_frame)?,
        components: fit::parse_components(&a.components)?,
    })
}

fn free(a: &FitArgs) -> Result<Vec<crate::core::params::Slot>, String> {
    let free = match &a.free {
        Some(f) if !a.residual_only => fit::parse_free(f)?,
        _ => Vec::new(),
    };
    if !a.residual_only && free.is_empty() {
        return Err("--free names no coefficient; give some, or pass --residual-only".into());
    }
    Ok(free)
}

/// Loads every `--case` run and fits them jointly.
pub fn solve_joint(a: &FitArgs) -> Result<fit::Joint, String> {
    let objective = objective(a)?;
    let free = free(a)?;
    let mut runs: Vec<(Spec, Samples)> = Vec::new();
    for c in &a.case {
        let (spec, csv) = c.rsplit_once(':').ok_or_else(|| {
            format!("--case {c}: expected SPEC.toml:FORCES.csv, e.g. --case a.toml:a.csv")
        })?;
        let spec = super::load_spec(std::path::Path::new(spec), false)?;
        let data = fit::read_forces(std::path::Path::new(csv))?;
        runs.push((spec, data));
    }
    let weights: Vec<f64> = match &a.weights {
        None => vec![1.0; runs.len()],
        Some(w) => {
            let v: Vec<f64> = w
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("--weights {w}: expected numbers, e.g. --weights 1,0.5,2"))?;
            if v.len() != runs.len() {
                return Err(format!(
                    "--weights {w}: {} weight(s) for {} --case run(s); give one per run",
                    v.len(),
                    runs.len()
                ));
            }
            v
        }
    };
    let cases: Vec<fit::Case> = runs
        .iter()
        .zip(&weights)
        .map(|((spec, data), &weight)| fit::Case { spec, data, weight })
        .collect();
    Ok(fit::fit_joint(&cases, &free, a.ridge, objective)?)
}

pub fn solve(a: &FitArgs) -> Result<(Spec, Samples, fit::Fit), String> {
    let (Some(spec_path), Some(forces)) = (&a.spec, &a.forces) else {
        return Err("give the spec and --forces, or --case SPEC:CSV runs".into());
    };
    // A fitted `kinematics.fourier` prints its residual report, as `trace` does.
    let spec = super::load_spec(spec_path, false)?;
    let objective = objective(a)?;
    let free = free(a)?;
    let mut data = fit::read_forces(forces)?;
    let mut window_warning = None;
    if let Some(w) = &a.window {
        let (t0, t1) = window(w)?;
        data = data.window(t0, t1)?;
        if data.t.is_empty() {
            return Err(format!("--window {w}: holds no sample of {}", data.file));
        }
        window_warning = fit::window_warning(&spec, t0, t1);
    }
    let mut f = fit::fit_with(&spec, &data, &free, a.ridge, objective)?;
    f.warnings.extend(window_warning);
    Ok((spec, data, f))
}

pub fn run(a: FitArgs) -> Result<(), String> {
    if !a.case.is_empty() {
        let j = solve_joint(&a)?;
        if a.json {
            println!("{}", crate::io::json_pretty(&j.report()));
        } else {
            print_joint(&j);
        }
        return Ok(());
    }
    // Never onto the spec or the forces it fits, `--force` or not.
    let inputs: Vec<&std::path::Path> = a
        .spec
        .iter()
        .chain(&a.forces)
        .map(|p| p.as_path())
        .collect();
    for p in a.out.iter().chain(a.plot.iter()) {
        crate::io::check_output(p, a.force, &inputs, true)?;
    }
    let (spec, data, f) = solve(&a)?;
    if let Some(out) = &a.out {
        crate::io::write_atomic(out, fit::traces_csv(&spec, &data, &f).as_bytes())
            .map_err(|e| format!("writing {}: {e}", out.display()))?;
    }
    if let Some(plot) = &a.plot {
        plot_fit(&data, &f, plot, a.residual_only, &a.figure.format()?)?;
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
            "  {:<28} {:>14.6e} ± {:.2e}",
            s.info().name,
            f.coefficients[i],
            f.standard_errors[i]
        );
    }
    println!(
        "condition number {:.3e}, k_forces {:.4}, r² fx {:.4} fy {:.4} fz {:.4} total {:.4} ({} frame, components {})",
        f.condition_number,
        f.k_forces,
        f.r2[0],
        f.r2[1],
        f.r2[2],
        f.r2_total,
        f.objective.frame.name(),
        f.objective.component_names().join(",")
    );
    println!("{}", f.objective.k_definition());
    for w in &f.warnings {
        println!("warning: {w}");
    }
    if !f.free.is_empty() {
        println!("\n{}", f.snippet());
    }
}

fn print_joint(j: &fit::Joint) {
    let f = &j.cases[0];
    println!(
        "joint fit of {} runs, {} samples, {} free coefficient(s)",
        j.cases.len(),
        j.cases.iter().map(|c| c.n_samples).sum::<usize>(),
        f.free.len()
    );
    for (i, s) in f.free.iter().enumerate() {
        println!(
            "  {:<28} {:>14.6e} ± {:.2e}",
            s.info().name,
            f.coefficients[i],
            f.standard_errors[i]
        );
    }
    for ((c, (spec, forces)), w) in j.cases.iter().zip(&j.sources).zip(&j.weights) {
        println!(
            "  run {spec} : {forces} (weight {w}): {} samples, k_forces {:.4}, r² total {:.4}",
            c.n_samples, c.k_forces, c.r2_total
        );
    }
    println!(
        "condition number {:.3e}, total k_forces {:.4}, total r² {:.4}",
        f.condition_number, j.k_forces, j.r2_total
    );
    println!("{}", f.objective.k_definition());
    for w in &j.warnings {
        println!("warning: {w}");
    }
    println!("\n{}", f.snippet());
}

fn plot_fit(
    data: &Samples,
    f: &fit::Fit,
    out: &std::path::Path,
    residual_only: bool,
    fmt: &crate::app::plot::Format,
) -> Result<(), String> {
    use crate::app::plot::{self, Lines};
    use plotters::style::RGBColor;
    let what = if residual_only {
        "model (spec)"
    } else {
        "fitted"
    };
    let titles = match f.objective.frame {
        fit::Frame::StrokePlane => ["F_{x} (stroke plane)", "F_{y}", "F_{z}"],
        fit::Frame::Lab => ["F_{x} (lab: horizontal)", "F_{y}", "F_{z} (lab: vertical)"],
    };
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
    plot::stacked_as(&panels, out, fmt, "--plot")
}
