//! `flapsweep trim`: the kinematics that minimise an objective subject to constraints, over the
//! box of a spec's swept axes ([`crate::trim`]).

use super::BackendArg;
use crate::app::adapter_cache;
use crate::backend::choice::Choice;
use crate::backend::{Backend, Kind};
use crate::core::params::Slot;
use crate::core::trace::{self, TRACE_COLUMNS};
use crate::io::{self, Dtype, TableWriter};
use crate::trim::{self, Optimum, Problem, Settings, Trim};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(after_help = "Examples:\n  \
flapsweep trim examples/trim-hover.toml --minimize power_mean --weight-mg 1\n  \
flapsweep trim examples/trim-hover.toml --minimize power_mean --weight-mg 1 --require \"pitch_torque_mean = 0\" --json\n  \
flapsweep trim examples/trim-hover.toml --minimize power_mean --over weight_mg=0.5:2:16 --out curve.csv\n  \
flapsweep trim examples/trim-forward.toml --minimize power_mean --weight-mg 1 \\\n      \
--require \"horizontal_force_mean = body_drag\" --over flight_speed_m_s=0:1:11 --out power-curve.csv\n\n\
The spec's swept axes are the free parameters, bounded by a range's from/to or a list's min and \
max; every other key is fixed. EXPR is the expression language of `sweep --by`: the output \
columns (power_mean, vertical_force_mean, pitch_torque_mean, force_peak, …), the parameters \
(stroke_amplitude_deg, frequency_hz, …) and body_drag = ½ ρ V² S_b (body.drag_area_m2 at the \
flight speed V). A global stage (a scrambled Sobol' sample of the box, on --backend) picks the \
best --starts seeds by the objective plus a penalty on the constraints' violation; from each, \
SQP in f64 with exact gradients (dual numbers through the reference model) converges to a local \
optimum. The report gives the optimum, every output, the constraint residuals, the Lagrange \
multipliers (∂ objective / ∂ right-hand side: for the weight, the marginal power per newton), \
the KKT residual, the distinct local optima and the work of each stage, and ends with the lines \
to paste into a spec.")]
pub struct TrimArgs {
    /// The spec (TOML); its swept axes are the free parameters.
    pub spec: PathBuf,
    /// The objective to minimise (maximise X with `--minimize "-X"`).
    #[arg(long, value_name = "EXPR")]
    pub minimize: String,
    /// A constraint, "EXPR = VALUE", "EXPR <= VALUE" or "EXPR >= VALUE" (either side may be an
    /// expression); repeat for more.
    #[arg(long, value_name = "CONSTRAINT")]
    pub require: Vec<String>,
    /// Shorthand for --require "vertical_force_mean = M·g" with M in mg (g = 9.80665 m/s²).
    #[arg(long, value_name = "M")]
    pub weight_mg: Option<f64>,
    /// Sobol' points of the global stage (default: about 1 s on the backend; 0: start from the
    /// box's centre).
    #[arg(long, value_name = "N")]
    pub global: Option<u64>,
    /// Local starts: the best seeds of the global stage, each apart from the better ones.
    #[arg(long, value_name = "K", default_value_t = 8)]
    pub starts: usize,
    /// Seed of the Sobol' scrambling.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where the global stage runs (the local stage is always the f64 reference).
    #[arg(long, value_enum, default_value_t = BackendArg(Kind::Auto))]
    pub backend: BackendArg,
    /// Use the adapter whose name contains this text (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// A sequence of trims, KEY=FROM:TO:N (N values from FROM to TO), each warm-started from the
    /// last: KEY is weight_mg or a parameter the spec fixes (e.g. flight_speed_m_s). One CSV row
    /// per value goes to --out.
    #[arg(long, value_name = "KEY=RANGE")]
    pub over: Option<String>,
    /// Without --over: the optimum's time series (CSV, as `flapsweep trace`); with --over: the
    /// sequence's table (CSV).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out.
    #[arg(long)]
    pub force: bool,
    /// Print the whole report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `--over KEY=FROM:TO:N`: what it sets, and its values.
enum Over {
    Weight(Vec<f64>),
    Slot(Slot, Vec<f64>),
}

fn parse_over(text: &str, problem: &Problem) -> Result<Over, String> {
    let bad =
        |why: &str| format!("--over {text}: {why}; write KEY=FROM:TO:N, e.g. weight_mg=0.5:2:16");
    let (key, range) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let parts: Vec<&str> = range.split(':').collect();
    if parts.len() != 3 {
        return Err(bad("the range is FROM:TO:N"));
    }
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(from), Some(to)) = (num(parts[0]), num(parts[1])) else {
        return Err(bad("FROM and TO must be numbers"));
    };
    let n: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| bad("N must be a whole number ≥ 1"))?;
    let values = crate::sampling::linspace(from, to, n);
    let key = key.trim();
    if key == "weight_mg" {
        if values.iter().any(|v| *v <= 0.0) {
            return Err(bad("a weight is > 0 mg"));
        }
        return Ok(Over::Weight(values));
    }
    let Some(slot) = Slot::by_name(key) else {
        return Err(format!("--over {text}: unknown key `{key}`; give weight_mg or a parameter (`flapsweep params` lists them)"));
    };
    if problem.free.iter().any(|f| f.slot == slot) {
        return Err(format!("--over {text}: {key} is a free parameter of the trim (a swept axis of the spec); --over takes a parameter the spec fixes"));
    }
    for v in &values {
        crate::core::params::check(slot, *v).map_err(|e| format!("--over {text}: {e}"))?;
    }
    Ok(Over::Slot(slot, values))
}

pub fn run(a: TrimArgs) -> Result<(), String> {
    let spec = super::load_spec(&a.spec, a.json)?;
    let mut require = a.require.clone();
    let over_weight = a
        .over
        .as_deref()
        .is_some_and(|o| o.trim_start().starts_with("weight_mg"));
    if let Some(m) = a.weight_mg {
        if !(m.is_finite() && m > 0.0) {
            return Err(format!("--weight-mg {m}: a body mass is a number > 0 (mg)"));
        }
    }
    // The weight's constraint comes first, so that --over weight_mg moves constraint 0.
    let weight = a.weight_mg.or(over_weight.then_some(1.0));
    if let Some(m) = weight {
        require.insert(0, format!("vertical_force_mean = {:e}", m * 1e-6 * trim::G));
    }
    let problem = Problem::new(spec, &a.minimize, &require).map_err(|e| e.to_string())?;
    let over = a
        .over
        .as_deref()
        .map(|o| parse_over(o, &problem))
        .transpose()?;
    if let Some(out) = &a.out {
        if !io::is_special(out) && io::Format::from_path(out)? != io::Format::Csv {
            return Err(format!(
                "--out {}: the output is CSV; name it .csv",
                out.display()
            ));
        }
        io::check_target(out, a.force)?;
    }
    let mut choice = Choice::new(a.backend.0, a.adapter.as_deref());
    adapter_cache::recall(&mut choice);
    let opened = choice.open()?;
    let backend: &dyn Backend = &*opened.backend;
    let global = match a.global {
        Some(n) => n,
        None => trim::global_size(&problem, backend, 1.0).map_err(|e| e.to_string())?,
    };
    let settings = Settings {
        global,
        starts: a.starts.max(1),
        seed: a.seed,
        warm: Vec::new(),
    };
    if !a.json {
        eprintln!("{}", opened.line);
    }
    match over {
        None => {
            let t = trim::solve(&problem, backend, &settings).map_err(|e| e.to_string())?;
            if let (Some(out), Some(o)) = (&a.out, &t.optimum) {
                write_trace(out, &problem, o)?;
            }
            if a.json {
                println!("{}", serde_json::to_string_pretty(&t).expect("plain data"));
            } else {
                print!("{}", describe(&problem, &t));
            }
            if t.optimum.is_none() {
                return Err(match &t.infeasible {
                    Some(_) => "infeasible: no point of the box meets the constraints (see above)".into(),
                    None => "no start converged to a local optimum (constraints to 1e-9, KKT residual below 1e-8)".into(),
                });
            }
            Ok(())
        }
        Some(over) => {
            let (key, values) = match &over {
                Over::Weight(v) => ("weight_mg".to_string(), v.clone()),
                Over::Slot(s, v) => (s.info().name.to_string(), v.clone()),
            };
            let trims = trim::sequence(&problem, backend, &settings, &values, |p, v| match &over {
                Over::Weight(_) => {
                    let base = weight.unwrap_or(1.0) * 1e-6 * trim::G;
                    p.constraints[0].shift = v * 1e-6 * trim::G - base;
                }
                Over::Slot(s, _) => p.spec.base[*s] = v,
            });
            let table = sequence_csv(&problem, &key, &values, &trims);
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("trim-over.csv"));
            io::check_target(&out, a.force)?;
            io::write_atomic(&out, table.as_bytes())
                .map_err(|e| format!("writing {}: {e}", out.display()))?;
            if a.json {
                let list: Vec<serde_json::Value> = values
                    .iter()
                    .zip(&trims)
                    .map(|(v, t)| match t {
                        Ok(t) => serde_json::json!({ key.as_str(): v, "trim": t }),
                        Err(e) => serde_json::json!({ key.as_str(): v, "error": e.to_string() }),
                    })
                    .collect();
                println!(
                    "{}",
                    serde_json::to_string_pretty(&list).expect("plain data")
                );
            } else {
                print!("{table}");
                eprintln!("wrote {} rows to {}", values.len(), out.display());
            }
            Ok(())
        }
    }
}

/// The sequence as CSV: the value, the status, the objective, the free parameters, each
/// constraint's multiplier, the KKT residual and the evaluations.
fn sequence_csv(
    problem: &Problem,
    key: &str,
    values: &[f64],
    trims: &[Result<Trim, trim::Error>],
) -> String {
    let mut head = vec![key.to_string(), "status".into(), "objective".into()];
    head.extend(problem.free.iter().map(|f| f.name().to_string()));
    head.extend((0..problem.constraints.len()).map(|i| format!("multiplier_{i}")));
    head.extend([
        "kkt_residual".into(),
        "max_violation".into(),
        "evaluations".into(),
    ]);
    let mut s = head.join(",") + "\n";
    for (v, t) in values.iter().zip(trims) {
        let mut row = vec![format!("{v}")];
        match t {
            Ok(Trim {
                optimum: Some(o),
                global,
                local,
                ..
            }) => {
                row.push("optimum".into());
                row.push(format!("{:e}", o.objective));
                row.extend(o.parameters.iter().map(|(_, x)| format!("{x}")));
                row.extend(o.constraints.iter().map(|c| format!("{:e}", c.multiplier)));
                row.push(format!("{:e}", o.kkt_residual));
                row.push(format!("{:e}", o.max_violation));
                row.push(format!("{}", global.evaluations + local.evaluations));
            }
            other => {
                row.push(match other {
                    Ok(Trim {
                        infeasible: Some(_),
                        ..
                    }) => "infeasible".into(),
                    Ok(_) => "not converged".into(),
                    Err(e) => format!("\"error: {}\"", e.to_string().replace('"', "'")),
                });
                row.extend(std::iter::repeat_n(String::new(), head.len() - 2));
            }
        }
        s += &(row.join(",") + "\n");
    }
    s
}

/// The optimum's time series (the columns of `flapsweep trace`).
fn write_trace(out: &Path, problem: &Problem, o: &Optimum) -> Result<(), String> {
    let spec = &problem.spec;
    let p = problem.params(&o.z);
    let rows = trace::rows(
        &p,
        &spec.fourier,
        &spec.elements(),
        spec.wing.morphology().r2_hat,
        spec.time_samples,
    );
    let names: Vec<String> = TRACE_COLUMNS.iter().map(|c| c.0.to_string()).collect();
    let units: Vec<String> = TRACE_COLUMNS.iter().map(|c| c.1.to_string()).collect();
    let err = |e: std::io::Error| format!("writing {}: {e}", out.display());
    let mut w = TableWriter::create_as(
        out,
        io::Format::Csv,
        &names,
        &units,
        rows.len() as u64,
        Dtype::F64,
    )
    .map_err(err)?;
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    if let Err(e) = w.write_f64(&flat).and_then(|_| w.sync()) {
        w.abandon();
        return Err(err(e));
    }
    let meta = serde_json::json!({
        "format": "flapsweep trace",
        "crate_version": env!("CARGO_PKG_VERSION"),
        "spec_source": spec.source,
        "spec": spec.text,
        "trim_optimum": o,
        "columns": TRACE_COLUMNS.iter().map(|(n, u)| serde_json::json!({"name": n, "unit": u})).collect::<Vec<_>>(),
    });
    w.finish(&meta).map_err(err)
}

/// The plain report; it ends with the lines to paste into a spec.
pub fn describe(problem: &Problem, t: &Trim) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "minimize {} over {} free parameters:",
        t.objective,
        t.free.len()
    );
    for (name, lo, hi) in &t.free {
        let _ = writeln!(s, "  {name:<26} {lo} … {hi}");
    }
    let _ = writeln!(
        s,
        "global stage: {} Sobol' points on {} in {:.2} s; local stage: {} evaluations with gradients in {:.2} s",
        t.global.evaluations, t.backend, t.global.seconds, t.local.evaluations, t.local.seconds
    );
    if let Some(inf) = &t.infeasible {
        let _ = writeln!(s, "INFEASIBLE: \"{}\" cannot hold in this box: it needs {:e}, the box reaches at most {:e} at", inf.constraint, inf.needed, inf.reached_lhs);
        for (n, v) in &inf.parameters {
            let _ = writeln!(s, "  {n:<26} {v:.6}");
        }
        return s;
    }
    let Some(o) = &t.optimum else {
        let _ = writeln!(s, "no start converged to a local optimum");
        return s;
    };
    let _ = writeln!(
        s,
        "optimum: {} = {:.9e} (KKT residual {:.1e}, {} iterations)",
        t.objective, o.objective, o.kkt_residual, o.iterations
    );
    for (n, v) in &o.parameters {
        let _ = writeln!(s, "  {n:<26} {v:.6}");
    }
    let _ = writeln!(
        s,
        "constraints (multiplier: ∂ objective / ∂ right-hand side):"
    );
    for c in &o.constraints {
        let _ = writeln!(
            s,
            "  {:<40} {:e} vs {:e}  relative residual {:.1e}  {}  multiplier {:.6e}",
            c.text,
            c.lhs,
            c.rhs,
            c.relative,
            if c.active { "active" } else { "inactive" },
            c.multiplier
        );
    }
    for b in &o.bounds {
        let _ = writeln!(
            s,
            "  bound {} {} = {}  multiplier {:.6e}",
            b.parameter, b.side, b.value, b.multiplier
        );
    }
    let _ = writeln!(
        s,
        "distinct local optima among the starts ({}):",
        t.local_optima.len()
    );
    for l in &t.local_optima {
        let at: Vec<String> = l
            .parameters
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4}"))
            .collect();
        let _ = writeln!(
            s,
            "  {:.9e}  ({} start{})  {}",
            l.objective,
            l.starts,
            if l.starts == 1 { "" } else { "s" },
            at.join(", ")
        );
    }
    let _ = writeln!(s, "outputs:");
    for ((n, v), q) in o.outputs.iter().zip(crate::core::model::QUANTITIES) {
        let _ = writeln!(s, "  {n:<22} {v:>16.9e} {}", q.unit);
    }
    let mut sections: Vec<&str> = Vec::new();
    for f in &problem.free {
        let sec = f.slot.info().section;
        if !sections.contains(&sec) {
            sections.push(sec);
        }
    }
    for sec in sections {
        let _ = writeln!(s, "[{sec}]");
        for (f, (n, v)) in problem.free.iter().zip(&o.parameters) {
            if f.slot.info().section == sec {
                let _ = writeln!(s, "{n} = {v}");
            }
        }
    }
    s
}
