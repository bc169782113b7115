//! `flapsweep sensitivity`: Sobol' indices of a spec's swept parameters
//! ([`crate::reduce::sensitivity`]), printed as a table or written as JSON.

use super::BackendArg;
use crate::app::adapter_cache::{self, backend_choice};
use crate::app::plot::{self, SobolBars, SobolPanel};
use crate::backend::Kind;
use crate::core::model::QUANTITIES;
use crate::plan::{Output, Plan, SensitivityRequest};
use crate::reduce::sensitivity::Estimates;
use crate::run::{Cancel, Silent};
use crate::spec::Spec;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
#[command(after_help = "Examples:\n  \
flapsweep sensitivity examples/design-space.toml --outputs lift_mean,power_mean --n 2^12\n  \
flapsweep sensitivity my.toml --outputs lift_mean --n 4096 --second-order --json\n  \
flapsweep sensitivity examples/design-space.toml --n 2^10 --plot sobol.png\n  \
flapsweep sensitivity my.toml --n 2^12 --second-order --json --evaluations y.npy --backend vulkan\n\n\
Each swept parameter is taken as uniform over its range (in the log for a log axis; a list \
axis picks one of its values). Saltelli's design costs N(D+2) evaluations, N(2D+2) with \
--second-order, for D parameters (at most 8). S1 (Saltelli 2010) is the share of the output's \
variance that one parameter explains alone; ST (Jansen) adds its interactions, so ST − S1 is \
what it explains only together with others and ST ≈ 0 means it does not matter. The 95 % \
intervals come from --batches independent batches of the N base points (batch means). --plot \
draws S1 and ST of each parameter as bars with those intervals as error bars, one panel per \
output. As in SALib, each output is centred by its mean over the whole design before S1 and \
S2 are estimated. The design runs on any --backend (a GPU takes its points as uploaded \
parameter values). --evaluations writes every evaluation in SALib's order (for each base \
point: A, AB_1..AB_D, [BA_1..BA_D,] B), one row each: the D parameter values, then the \
outputs, so that SALib's `sobol.analyze(problem, Y[:, D + k])` reproduces S1, ST and S2 \
(.ci/check_salib.py does).")]
pub struct SensitivityArgs {
    /// The spec (TOML): its swept parameters are the inputs.
    pub spec: PathBuf,
    /// The outputs, comma-separated (names as in `QUANTITIES`: lift_mean, power_mean, …).
    #[arg(long, value_delimiter = ',', default_value = "lift_mean,power_mean")]
    pub outputs: Vec<String>,
    /// Base points N: a power of two, as 4096 or 2^12.
    #[arg(long, default_value = "2^12")]
    pub n: String,
    /// Also second-order indices S_ij (N(2D+2) evaluations).
    #[arg(long)]
    pub second_order: bool,
    /// Batches of base points for the confidence intervals (2 to N).
    #[arg(long, default_value_t = 16)]
    pub batches: usize,
    /// Write JSON to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also draw S1 and ST per parameter as a bar chart with 95 % error bars: .png, .svg or .pdf.
    #[arg(long, value_name = "FIG.png|svg|pdf")]
    pub plot: Option<PathBuf>,
    /// The --plot figure's size, resolution and style.
    #[command(flatten)]
    pub figure: plot::FigureArgs,
    /// Also write every evaluation of the design (.npy, f64; or .csv): one row per evaluation
    /// in SALib's order, the parameter values then the outputs (NaN where invalid).
    #[arg(long, value_name = "FILE.npy|csv")]
    pub evaluations: Option<PathBuf>,
    /// Replace an existing --evaluations file.
    #[arg(long)]
    pub force: bool,
    /// Where the model runs: a GPU through wgpu (auto, or one API), the CPU in f32, or the f64
    /// reference.
    #[arg(long, value_enum, default_value_t = BackendArg(Kind::Auto))]
    pub backend: BackendArg,
    /// With a GPU backend: the first adapter whose name contains this (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// Parses `4096` or `2^12` as a power of two ≥ 2.
pub fn parse_n(s: &str) -> Result<u64, String> {
    let bad = || format!("--n {s}: must be a power of two from 2 to 2^30, as 4096 or 2^12");
    let n = match s.split_once('^') {
        Some((b, k)) if b.trim() == "2" => {
            let k: u32 = k.trim().parse().map_err(|_| bad())?;
            if !(1..=30).contains(&k) {
                return Err(bad());
            }
            1u64 << k
        }
        Some(_) => return Err(bad()),
        None => s.trim().parse().map_err(|_| bad())?,
    };
    if n < 2 || !n.is_power_of_two() || n > 1 << 30 {
        return Err(bad());
    }
    Ok(n)
}

pub fn run(a: SensitivityArgs) -> Result<(), String> {
    let spec = Spec::load(&a.spec)?;
    let n = parse_n(&a.n)?;
    let plan = Plan::sensitivity(SensitivityRequest {
        spec,
        outputs: a.outputs.clone(),
        n,
        second_order: a.second_order,
        batches: a.batches,
        evaluations: a.evaluations.clone(),
        force: a.force,
        backend: backend_choice(a.backend.0, a.adapter.as_deref()),
    })?;
    if let Some(p) = &a.plot {
        plot::figure_kind("--plot", p)?;
        a.figure.format()?;
    }
    let Output::Sobol(design) = &plan.output else {
        unreachable!("a sensitivity plan sums Sobol' indices")
    };
    let (outputs, evaluations) = (&design.outputs, plan.rows());
    let names: Vec<&str> = plan.spec.axes.iter().map(|x| x.name()).collect();
    let opened = plan.open()?;
    adapter_cache::keep(&opened);
    let engine = &*opened.backend;
    eprintln!("{}", opened.line);
    let t0 = std::time::Instant::now();
    let acc = plan
        .run(engine, &Cancel::new(), &mut Silent)?
        .sobol
        .expect("a sensitivity run's sums");
    let mut js = serde_json::Map::new();
    let mut drawn = Vec::new();
    let mut text = format!(
        "{} parameters, N = {n}: {evaluations} evaluations in {:.1} s on {}{}\n",
        names.len(),
        t0.elapsed().as_secs_f64(),
        engine.short_name(),
        if acc.skipped > 0 {
            format!(
                " ({} base points skipped: an invalid evaluation)",
                acc.skipped
            )
        } else {
            String::new()
        }
    );
    for (k, &o) in outputs.iter().enumerate() {
        let Estimates {
            first,
            total,
            second,
        } = acc.estimates(k);
        let q = QUANTITIES[o].name;
        text.push_str(&format!(
            "\n{q}\n  {:<24} {:>22} {:>22}\n",
            "parameter", "S1 (95 % interval)", "ST (95 % interval)"
        ));
        for (i, name) in names.iter().enumerate() {
            let (s, t) = (&first[i], &total[i]);
            text.push_str(&format!(
                "  {name:<24} {:>6.3} [{:>6.3}, {:>6.3}] {:>6.3} [{:>6.3}, {:>6.3}]\n",
                s.value, s.low, s.high, t.value, t.low, t.high
            ));
        }
        if let Some(s2) = &second {
            text.push_str(&format!("  {:<47} {:>22}\n", "pair", "S2 (95 % interval)"));
            for i in 0..names.len() {
                for j in i + 1..names.len() {
                    if let Some(e) = &s2[i][j] {
                        let pair = format!("{} × {}", names[i], names[j]);
                        text.push_str(&format!(
                            "  {pair:<47} {:>6.3} [{:>6.3}, {:>6.3}]\n",
                            e.value, e.low, e.high
                        ));
                    }
                }
            }
        }
        js.insert(
            q.into(),
            serde_json::json!({"first": first, "total": total, "second": second}),
        );
        drawn.push((q, first, total));
    }
    if let Some(p) = &a.plot {
        let panels: Vec<SobolPanel> = drawn
            .iter()
            .map(|(q, first, total)| SobolPanel {
                output: q,
                first,
                total,
            })
            .collect();
        let title = format!(
            "Sobol' indices of {} (N = {n}, 95 % intervals)",
            a.spec.file_name().map_or_else(
                || a.spec.display().to_string(),
                |f| f.to_string_lossy().to_string()
            )
        );
        plot::bars::sobol_as(
            &SobolBars {
                title: &title,
                parameters: &names,
                panels: &panels,
            },
            p,
            &a.figure.format()?,
            "--plot",
        )?;
        // With --json, stdout holds only the JSON.
        eprintln!("wrote {}", p.display());
    }
    if a.json {
        let out = serde_json::json!({
            "spec": a.spec.display().to_string(),
            "parameters": names,
            "n": n,
            "evaluations": evaluations,
            "batches": a.batches,
            "skipped_base_points": acc.skipped,
            "backend": engine.info(),
            "indices": js,
        });
        println!("{}", crate::io::json_pretty(&out));
    } else {
        print!("{text}");
    }
    Ok(())
}
