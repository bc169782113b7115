//! The `flapsweep table` command: `query` (a point, or every point of a CSV) and `invert`.

use crate::table::{parse_assignments, ForceMap, InvertOptions, Solution};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct TableArgs {
    #[command(subcommand)]
    pub command: TableCommand,
}

#[derive(clap::Subcommand)]
pub enum TableCommand {
    /// Interpolate the map at a point (or at every point of a CSV) and print the quantities.
    Query(QueryArgs),
    /// Find the parameters at which the map reaches target quantities.
    Invert(InvertArgs),
}

#[derive(clap::Args)]
pub struct QueryArgs {
    /// The force map (.npy with its .json sidecar, or a .zarr store, from `flapsweep sweep`).
    pub map: PathBuf,
    /// Axis values, `name=value,…` (categorical axes: an option name); with --batch, the values
    /// of the axes the CSV does not have.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub at: Vec<String>,
    /// Use the nearest edge for values outside the grid instead of an error.
    #[arg(long)]
    pub clamp: bool,
    /// A CSV of points: a header naming axes, one point per line.
    #[arg(long)]
    pub batch: Option<PathBuf>,
    /// With --batch: write the answers here (CSV) instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct InvertArgs {
    /// The force map (.npy with its .json sidecar, or a .zarr store).
    pub map: PathBuf,
    /// Target quantities, `lift_mean=1e-3,thrust_mean=0`.
    #[arg(long, required = true, value_name = "QUANTITY=VALUE,...")]
    pub target: Vec<String>,
    /// Axes held fixed, `name=value,…`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub fix: Vec<String>,
    /// Weights of the target quantities in the residual (default 1 each).
    #[arg(long, value_name = "QUANTITY=W,...")]
    pub weights: Vec<String>,
    /// At most this many solutions.
    #[arg(long, default_value_t = 10)]
    pub max: usize,
    /// Largest weighted residual (in units of each quantity's range over the map) that counts as
    /// reaching the target.
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
}

pub fn run(a: TableArgs) -> Result<(), String> {
    match a.command {
        TableCommand::Query(q) => query_cmd(q),
        TableCommand::Invert(i) => invert_cmd(i),
    }
}

fn unit_suffix(u: &str) -> String {
    if u.is_empty() {
        String::new()
    } else {
        format!(" {u}")
    }
}

fn query_cmd(a: QueryArgs) -> Result<(), String> {
    let map = ForceMap::load(&a.map)?;
    let at = parse_assignments("--at", &a.at, Some(&map))?;
    let Some(batch) = &a.batch else {
        let row = map.query(&at, a.clamp)?;
        if a.json {
            let obj: serde_json::Map<String, serde_json::Value> = map
                .columns
                .iter()
                .zip(&row)
                .map(|((n, _), v)| (n.clone(), serde_json::json!(v)))
                .collect();
            println!(
                "{}",
                crate::io::json_pretty(&serde_json::Value::Object(obj))
            );
        } else {
            for ((n, u), v) in map.columns.iter().zip(&row) {
                println!("  {n:<26} {v:>16.9e}{}", unit_suffix(u));
            }
        }
        return Ok(());
    };
    let t0 = std::time::Instant::now();
    let mut rdr = csv::ReaderBuilder::new()
        .from_path(batch)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?;
    let header = rdr
        .headers()
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?
        .clone();
    // Header names may carry a unit, `name [unit]`.
    let mut col_axis = vec![];
    for h in header.iter() {
        let name = h.split(" [").next().unwrap_or(h).trim();
        col_axis.push(
            map.axis_index(name)
                .map_err(|e| format!("--batch header: {e}"))?,
        );
    }
    let mut template = vec![None; map.axes.len()];
    for (k, a) in map.axes.iter().enumerate() {
        if a.values.len() == 1 {
            template[k] = Some(a.values[0]);
        }
    }
    for (n, v) in &at {
        template[map.axis_index(n)?] = Some(*v);
    }
    for &k in &col_axis {
        template[k] = Some(f64::NAN);
    }
    let missing: Vec<String> = map
        .axes
        .iter()
        .zip(&template)
        .filter(|(_, t)| t.is_none())
        .map(|(a, _)| a.describe())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "--batch: the CSV and --at must give every axis; missing: {}",
            missing.join("; ")
        ));
    }
    let template: Vec<f64> = template.into_iter().map(Option::unwrap).collect();
    let mut points = vec![];
    let mut rec = csv::StringRecord::new();
    let mut line = 1usize;
    while rdr
        .read_record(&mut rec)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?
    {
        line += 1;
        let start = points.len();
        points.extend_from_slice(&template);
        for (field, &k) in rec.iter().zip(&col_axis) {
            points[start + k] = map.axes[k]
                .parse_value(field)
                .map_err(|e| format!("--batch {} line {line}: {e}", batch.display()))?;
        }
    }
    let t_read = t0.elapsed();
    let t1 = std::time::Instant::now();
    let n = points.len() / map.axes.len().max(1);
    let out = map
        .interpolate_batch(&points, a.clamp)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?;
    let t_interp = t1.elapsed();
    let t2 = std::time::Instant::now();
    let names: Vec<String> = map.columns.iter().map(|c| c.0.clone()).collect();
    let units: Vec<String> = map.columns.iter().map(|c| c.1.clone()).collect();
    match &a.out {
        Some(p) => {
            crate::io::check_target(p, a.force)?;
            let mut w =
                crate::io::TableWriter::create(p, &names, &units, n as u64, crate::io::Dtype::F64)
                    .map_err(|e| format!("--out {}: {e}", p.display()))?;
            w.write_f64(&out)
                .map_err(|e| format!("--out {}: {e}", p.display()))?;
            w.finish(&serde_json::json!({
                "format": "flapsweep table query",
                "map": a.map,
                "points": batch,
                "clamp": a.clamp,
            }))
            .map_err(|e| format!("--out {}: {e}", p.display()))?;
        }
        None => {
            use std::io::Write;
            let stdout = std::io::stdout();
            let mut s = std::io::BufWriter::new(stdout.lock());
            let head: Vec<String> = names
                .iter()
                .zip(&units)
                .map(|(n, u)| crate::io::csv::label(n, u))
                .collect();
            let _ = writeln!(s, "{}", head.join(","));
            for r in out.chunks_exact(map.width()) {
                let line: Vec<String> = r.iter().map(|v| v.to_string()).collect();
                let _ = writeln!(s, "{}", line.join(","));
            }
        }
    }
    eprintln!(
        "{n} points: read {:.3} s, interpolated {:.3} s ({:.2e} points/s), written {:.3} s",
        t_read.as_secs_f64(),
        t_interp.as_secs_f64(),
        n as f64 / t_interp.as_secs_f64().max(1e-9),
        t2.elapsed().as_secs_f64()
    );
    Ok(())
}

fn invert_cmd(a: InvertArgs) -> Result<(), String> {
    let map = ForceMap::load(&a.map)?;
    let targets = parse_assignments("--target", &a.target, None)?;
    let fix = parse_assignments("--fix", &a.fix, Some(&map))?;
    let weights = parse_assignments("--weights", &a.weights, None)?;
    if a.tolerance.is_nan() || a.tolerance < 0.0 {
        return Err("--tolerance must be ≥ 0".into());
    }
    let r = map.invert(&InvertOptions {
        targets: targets.clone(),
        fix,
        weights,
        max: a.max,
        tolerance: a.tolerance,
    })?;
    let axis_line = |s: &Solution| {
        map.axes
            .iter()
            .zip(&s.point)
            .map(|(ax, v)| match &ax.choices {
                Some(c) => format!(
                    "{}={}",
                    ax.name,
                    c.get(*v as usize).cloned().unwrap_or_default()
                ),
                None => format!("{}={v:.6}", ax.name),
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let target_line = |s: &Solution| {
        targets
            .iter()
            .map(|(n, _)| {
                let c = map.column_index(n).unwrap();
                format!("{n}={:.6e}", s.values[c])
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    if r.solutions.is_empty() {
        let n = r.nearest.as_ref().unwrap();
        println!(
            "the target is unreachable within the map ({} cells bracket it per quantity, none reaches it within tolerance {:e})",
            r.bracketing_cells, a.tolerance
        );
        println!(
            "nearest reachable point (weighted residual {:.3e}):",
            n.residual
        );
        println!("  {}", axis_line(n));
        println!("  gives {}", target_line(n));
        return Err("target unreachable".into());
    }
    println!(
        "{} solution(s){} from {} bracketing cell(s), best first:",
        r.found,
        if r.found > r.solutions.len() {
            format!(", the best {} shown (--max)", r.solutions.len())
        } else {
            String::new()
        },
        r.bracketing_cells
    );
    for (i, s) in r.solutions.iter().enumerate() {
        println!("{:>3}. {}", i + 1, axis_line(s));
        println!(
            "     gives {}  (residual {:.2e})",
            target_line(s),
            s.residual
        );
    }
    Ok(())
}
