//! The `flapsweep plot` command: a heat map of a force map, force traces, or a reduced
//! sweep's Pareto front, by what the input is.

use super::{heatmap_as, traces_as, AxisText, FigureArgs, Front, HeatMap, Trace};
use crate::table::ForceMap;
use std::path::{Path, PathBuf};

/// At most this many kept rows are drawn under a front (every k-th row beyond it).
const MAX_SAMPLE: usize = 20_000;

/// A CSV opened past its header, the header's names without their ` [unit]`, and its labels.
type CsvHead = (csv::Reader<std::fs::File>, Vec<String>, Vec<String>);

/// Opens a CSV and reads its header.
fn csv_header(path: &Path) -> Result<CsvHead, String> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let labels: Vec<String> = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let names = labels
        .iter()
        .map(|h| h.split(" [").next().unwrap_or(h).trim().to_string())
        .collect();
    Ok((rdr, names, labels))
}

/// Whether a CSV is a reduced sweep's `pareto.csv`: it has `max:`/`min:` objective columns.
fn is_front_csv(path: &Path) -> bool {
    csv_header(path).is_ok_and(|(_, names, _)| names.iter().any(|n| objective(n).is_some()))
}

/// `max:EXPR` / `min:EXPR` as (maximize, EXPR).
fn objective(column: &str) -> Option<(bool, &str)> {
    column
        .strip_prefix("max:")
        .map(|e| (true, e))
        .or_else(|| column.strip_prefix("min:").map(|e| (false, e)))
}

/// The rows of a CSV as numbers, each line's error naming the file and line.
fn csv_rows(
    mut rdr: csv::Reader<std::fs::File>,
    path: &Path,
    mut each: impl FnMut(&[f64]),
) -> Result<(), String> {
    let mut row = Vec::new();
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        row.clear();
        for (c, f) in rec.iter().enumerate() {
            row.push(f.trim().parse::<f64>().map_err(|_| {
                format!(
                    "{} line {}, column {}: `{f}` is not a number",
                    path.display(),
                    line + 2,
                    c + 1
                )
            })?);
        }
        each(&row);
    }
    Ok(())
}

/// `flapsweep plot pareto.csv`: the 2-objective front of a reduced sweep, over the kept rows it
/// was chosen from when the sweep had `--keep` (`kept.csv`, beside it), else alone.
fn plot_front(a: &PlotArgs) -> Result<(), String> {
    let path = &a.input[0];
    if a.input.len() != 1 || a.z.is_some() || !a.at.is_empty() {
        return Err(format!(
            "{}: a front takes one pareto.csv and --x/--y (its objectives); --z and --at are for a heat map",
            path.display()
        ));
    }
    let (rdr, names, labels) = csv_header(path)?;
    let objectives: Vec<usize> = (0..names.len())
        .filter(|&c| objective(&names[c]).is_some())
        .collect();
    let listed = || {
        objectives
            .iter()
            .map(|&c| names[c].as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if objectives.len() != 2 {
        return Err(format!(
            "{}: a front of {} objectives ({}); plot draws 2-objective fronts (sweep with --pareto \"max:a,min:b\")",
            path.display(),
            objectives.len(),
            listed()
        ));
    }
    // --x/--y: an objective as in the header (`max:lift_mean`) or its expression (`lift_mean`).
    let pick = |flag: &str, given: &Option<String>, default: usize| -> Result<usize, String> {
        let Some(g) = given else {
            return Ok(objectives[default]);
        };
        objectives
            .iter()
            .copied()
            .find(|&c| names[c] == g.trim() || objective(&names[c]).unwrap().1 == g.trim())
            .ok_or_else(|| {
                format!(
                    "{flag} {g}: not an objective of {}; its objectives are {}",
                    path.display(),
                    listed()
                )
            })
    };
    let (xc, yc) = (pick("--x", &a.x, 0)?, pick("--y", &a.y, 1)?);
    if xc == yc {
        return Err(format!(
            "--x and --y both name {}; give the two objectives",
            names[xc]
        ));
    }
    // An axis label: the objective's plain name, symbol and unit from the label table when
    // it is one column, else the expression with the column's unit (if any).
    let axis = |c: usize| -> (String, String) {
        let (_, e) = objective(&names[c]).unwrap();
        let unit = names
            .iter()
            .position(|n| n == e)
            .map_or(String::new(), |k| {
                labels[k]
                    .split_once(" [")
                    .map_or("", |(_, u)| u.trim_end_matches(']'))
                    .to_string()
            });
        let t = AxisText::of(e, &unit);
        let label = if t.unit.is_empty() {
            t.text.clone()
        } else {
            format!("{} ({})", t.text, t.unit)
        };
        (label, AxisText::symbol_of(e))
    };
    let mut front = Vec::new();
    csv_rows(rdr, path, |r| front.push((r[xc], r[yc])))?;
    if front.is_empty() {
        return Err(format!("{}: the front has no points", path.display()));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let (sample, note) = kept_sample(
        dir,
        &[
            objective(&names[xc]).unwrap().1,
            objective(&names[yc]).unwrap().1,
        ],
    )?;
    let sample_label = format!("kept designs ({note})");
    let ((xl, xs), (yl, ys)) = (axis(xc), axis(yc));
    let goal = |c: usize, s: &str| {
        let (max, _) = objective(&names[c]).unwrap();
        format!("{} {s}", if max { "most" } else { "least" })
    };
    let title = a
        .title
        .clone()
        .unwrap_or_else(|| format!("Pareto front: {} for {}", goal(yc, &ys), goal(xc, &xs)));
    super::front::save_front(
        &Front {
            title: &title,
            x_label: &xl,
            y_label: &yl,
            front: &front,
            sample: &sample,
            sample_label: &sample_label,
        },
        &a.out,
        &a.figure.format()?,
    )?;
    if sample.is_empty() {
        println!("the front alone: {note}");
    } else {
        println!("over {note} of {}", dir.join("kept.csv").display());
    }
    Ok(())
}

/// The objectives `exprs` on the kept rows of the reduced sweep in `dir`, at most
/// [`MAX_SAMPLE`] of them, and a note saying what was drawn. Empty, with the reason, when the
/// sweep had no `--keep` (then no rows but the front's are stored).
fn kept_sample(dir: &Path, exprs: &[&str]) -> Result<(Vec<(f64, f64)>, String), String> {
    let kept = dir.join("kept.csv");
    let record = dir.join("reductions.json");
    let keep: Option<serde_json::Value> = std::fs::read_to_string(&record)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .map(|js| js["request"]["keep"].clone())
        .filter(|k| !k.is_null());
    let (Some(_), true) = (&keep, kept.is_file()) else {
        return Ok((
            vec![],
            format!(
                "{} holds no kept rows from this run (kept.csv and reductions.json with a --keep); a sweep stores the rows a front is chosen from only with --keep",
                dir.display()
            ),
        ));
    };
    let (rdr, names, _) = csv_header(&kept)?;
    let compiled = exprs
        .iter()
        .map(|e| {
            crate::reduce::expr::Expr::compile(e, &names, crate::reduce::expr::Type::Number)
                .map_err(|m| format!("{}: objective `{e}`: {m}", kept.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut all = Vec::new();
    csv_rows(rdr, &kept, |r| {
        let p = (compiled[0].eval(r), compiled[1].eval(r));
        if p.0.is_finite() && p.1.is_finite() {
            all.push(p);
        }
    })?;
    let n = all.len();
    let step = n.div_ceil(MAX_SAMPLE).max(1);
    let sample: Vec<(f64, f64)> = all.into_iter().step_by(step).collect();
    let note = if step > 1 {
        format!("every {step}th of {n} kept rows")
    } else {
        format!("all {n} kept rows")
    };
    Ok((sample, note))
}

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
flapsweep plot map.npy --x stroke_amplitude_deg --y alpha_mid_deg --z lift_mean --out lift.png\n  \
flapsweep plot hover.csv --out trace.pdf --size 85x90\n  \
flapsweep plot answers/pareto.csv --x min:power_mean --y max:lift_mean --out front.png\n\n\
A pareto.csv (from `sweep --pareto` with two objectives) is drawn as the front in red over the \
designs it was chosen from in grey. Only the kept rows are stored with the front: when the \
sweep had --keep, its kept.csv beside pareto.csv is that sample (at most 20,000 of its rows are \
drawn); without --keep no dominated designs are stored and the front is drawn alone.")]
pub struct PlotArgs {
    /// A force map (.npy + .json, or a .zarr store, from `sweep`) for a heat map; one or more traces (.csv from
    /// `trace`) for force traces by component; or a reduced sweep's pareto.csv for its front.
    #[arg(required = true)]
    pub input: Vec<PathBuf>,
    /// Heat map: the axis along x. Front: the objective along x, as in pareto.csv's header
    /// (`min:power_mean`) or without its `max:`/`min:` (default: the first objective).
    #[arg(long)]
    pub x: Option<String>,
    /// Heat map: the axis along y. Front: the objective along y (default: the second).
    #[arg(long)]
    pub y: Option<String>,
    /// Heat map: the quantity shown in colour (e.g. lift_mean).
    #[arg(long)]
    pub z: Option<String>,
    /// Heat map: values of the map's other axes, `name=value,…`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub at: Vec<String>,
    /// The figure's title.
    #[arg(long)]
    pub title: Option<String>,
    /// The figure: .png, .svg or .pdf (vector; the same drawing as the PNG).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub figure: FigureArgs,
}

pub fn run(a: PlotArgs) -> Result<(), String> {
    super::figure_kind("--out", &a.out)?;
    let fmt = a.figure.format()?;
    if is_front_csv(&a.input[0]) {
        plot_front(&a)?;
        println!("wrote {}", a.out.display());
        return Ok(());
    }
    let is_map = crate::io::zarr::is_store(&a.input[0])
        || a.input[0]
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_map {
        if a.input.len() != 1 {
            return Err("a heat map takes one force map".into());
        }
        let (Some(x), Some(y), Some(z)) = (&a.x, &a.y, &a.z) else {
            return Err("a heat map needs --x AXIS --y AXIS --z QUANTITY".into());
        };
        let map = ForceMap::load(&a.input[0])?;
        let at = crate::table::parse_assignments("--at", &a.at, Some(&map))?;
        heatmap_as(
            &HeatMap {
                map: &map,
                x,
                y,
                z,
                at: &at,
                title: a.title.clone(),
                levels: None,
            },
            &a.out,
            &fmt,
        )?;
    } else {
        let mut ts = a
            .input
            .iter()
            .map(|p| Trace::load(p))
            .collect::<Result<Vec<_>, _>>()?;
        if let (Some(t), 1) = (&a.title, ts.len()) {
            ts[0].title = t.clone();
        }
        traces_as(&ts, &a.out, &fmt)?;
    }
    println!("wrote {}", a.out.display());
    Ok(())
}
