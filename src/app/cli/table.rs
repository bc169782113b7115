//! The `flapsweep table` command: `query` (a point, or every point of a CSV), `invert`, and
//! `export` (C for a controller, a polynomial surrogate, a MATLAB file: `crate::export`).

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
    /// Write the map where it is used: C for a flight controller (the table and its lookup with
    /// the Jacobian, or a smooth polynomial surrogate), or a MATLAB file.
    Export(ExportArgs),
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
        TableCommand::Export(e) => export_cmd(e),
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
        let row = map
            .query(&at, a.clamp)
            .map_err(|e| format!("{e}{}", e.clamp_hint()))?;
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
        .map_err(|e| format!("--batch {}: {e}{}", batch.display(), e.clamp_hint()))?;
    let t_interp = t1.elapsed();
    let t2 = std::time::Instant::now();
    let names: Vec<String> = map.columns.iter().map(|c| c.0.clone()).collect();
    let units: Vec<String> = map.columns.iter().map(|c| c.1.clone()).collect();
    match &a.out {
        Some(p) => {
            // Never onto the map, its sidecar or the points read.
            crate::io::check_output(p, a.force, &[&a.map, batch], true)?;
            let mut w =
                crate::io::TableWriter::create(p, &names, &units, n as u64, crate::io::Dtype::F64)
                    .map_err(|e| format!("--out {}: {e}", p.display()))?;
            w.write_f64(&out)
                .map_err(|e| format!("--out {}: {e}", p.display()))?;
            let rows_checksum = w.checksum();
            w.finish(&serde_json::json!({
                "format": "flapsweep table query",
                "map": a.map,
                "points": batch,
                "clamp": a.clamp,
                "rows_checksum": rows_checksum,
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

#[derive(clap::Args)]
#[command(after_help = "Formats:\n  \
c          NAME.h + NAME.c: the table of the quantities (--dtype f32, f16 or i16) and\n             \
int NAME_eval(const float x[D], float out[Q], float jacobian[Q][D]), the\n             \
multilinear lookup of `table query --clamp` (in ln x on log axes) with its exact\n             \
derivative; C99, no allocation, no state, only floorf/logf from libm. For a\n             \
controller that needs the map's own values.\n  \
surrogate  NAME.h + NAME.c + NAME.json: per quantity, the least-squares polynomial of total\n             \
degree --degree in the axes scaled to [-1, 1], with the same NAME_eval and an\n             \
analytic Jacobian. Smooth and cheap: the form a QP or LQR controller wants. Its\n             \
rms/max errors at the nodes and at held-out cell centres (the model itself, run\n             \
from the map's spec) are printed and stored.\n  \
mat        NAME.mat (MAT v5): one array per quantity shaped over the axes, one vector per\n             \
axis, `axes`, `log_axes`, `units`, `spec`; for MATLAB's load and interpn, Octave\n             \
and scipy.io.loadmat (see examples/matlab/).\n\n\
Outside the map's box NAME_eval clamps each x[k] to the nearest end and returns a bit mask\n\
of the clamped axes (0: inside). Axes not kept (--axes) are fixed with --at, by the map's\n\
interpolation; categorical axes must be fixed at one of their options.\n\n\
Examples:\n  \
flapsweep table export map.npy --format c --quantities lift_mean,power_mean --out lift_map\n  \
flapsweep table export map.npy --format c --dtype i16 --quantities lift_mean \\\n      \
--axes stroke_amplitude_deg,alpha_mid_deg --at rotation_phase=0 --out lift16\n  \
flapsweep table export map.npy --format surrogate --degree 3 --quantities lift_mean --out lift_fit\n  \
flapsweep table export map.npy --format mat --out map.mat")]
pub struct ExportArgs {
    /// The force map (.npy with its .json sidecar, or a .zarr store) of a grid sweep.
    pub map: PathBuf,
    /// c, surrogate or mat (see below).
    #[arg(long, value_name = "FORMAT")]
    pub format: String,
    /// The quantities, in the order of out[q] (mat: default every quantity).
    #[arg(long, value_delimiter = ',', value_name = "Q1,Q2,...")]
    pub quantities: Vec<String>,
    /// The output: DIR/NAME, without extension; NAME prefixes the C identifiers.
    #[arg(long, value_name = "NAME")]
    pub out: PathBuf,
    /// With --format c: the table's element type, f32, f16 or i16 (scaled per quantity).
    #[arg(long, value_name = "TYPE")]
    pub dtype: Option<String>,
    /// With --format surrogate: the polynomial's total degree.
    #[arg(long, value_name = "N")]
    pub degree: Option<usize>,
    /// The axes to keep, in any order (they stay in the map's order); default every
    /// continuous axis with two or more nodes that --at does not fix.
    #[arg(long, value_delimiter = ',', value_name = "AXIS,...")]
    pub axes: Vec<String>,
    /// The value of each axis that is not kept, `name=value,…` (categorical: an option name).
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub at: Vec<String>,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
}

/// The export formats.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    C,
    Surrogate,
    Mat,
}

fn export_cmd(a: ExportArgs) -> Result<(), String> {
    use crate::export::{self, c::Dtype, surrogate::Surrogate, OutputName, Selection, Source};
    let format = match a.format.as_str() {
        "c" => Format::C,
        "surrogate" => Format::Surrogate,
        "mat" => Format::Mat,
        f => return Err(format!("--format {f}: allowed are c, surrogate, mat")),
    };
    if a.dtype.is_some() && format != Format::C {
        return Err("--dtype applies to --format c only".into());
    }
    if a.degree.is_some() != (format == Format::Surrogate) {
        return Err(match format {
            Format::Surrogate => {
                "--format surrogate needs --degree N (the polynomial's total degree, e.g. 2 or 3)"
                    .into()
            }
            _ => "--degree applies to --format surrogate only".into(),
        });
    }
    let dtype = match a.dtype.as_deref() {
        None => Dtype::F32,
        Some(d) => Dtype::parse(d)
            .ok_or_else(|| format!("--dtype {d}: allowed are {}", Dtype::NAMES.join(", ")))?,
    };
    let out = OutputName::parse(&a.out, format != Format::Mat)?;
    let source = Source::load(&a.map)?;
    let at = parse_assignments("--at", &a.at, Some(&source.map))?;
    let mut quantities = a.quantities.clone();
    if quantities.is_empty() && format == Format::Mat {
        quantities = source
            .map
            .quantity_names()
            .into_iter()
            .filter(|n| n != crate::io::zarr::VALID)
            .collect();
    }
    let keep = (!a.axes.is_empty()).then_some(a.axes.as_slice());
    let sel = Selection::new(&source.map, &quantities, keep, &at)?;
    let prov = export::Provenance::of(&source, &command_line());
    let written = |files: &[(PathBuf, Vec<u8>)]| {
        files
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let axes: Vec<&str> = sel.axes.iter().map(|a| a.name.as_str()).collect();
    match format {
        Format::C => {
            let g = export::c::generate(&sel, dtype, &out.name, &prov)?;
            let files = vec![
                (out.file("h"), g.header.into_bytes()),
                (out.file("c"), g.source.into_bytes()),
            ];
            export::write_files(&files, a.force)?;
            println!(
                "wrote {}: {} over {} ({} nodes), {} table of {} bytes",
                written(&files),
                quantities.join(", "),
                axes.join(", "),
                sel.nodes(),
                dtype.name(),
                g.table_bytes
            );
            println!("max quantisation error over the nodes:");
            for (j, (q, unit)) in sel.quantities.iter().enumerate() {
                println!(
                    "  {q:<26} {:.3e}{} ({:.2e} of the max |value|)",
                    g.encoded.error[j],
                    unit_suffix(unit),
                    export::c::relative(g.encoded.error[j], g.encoded.magnitude[j])
                );
            }
        }
        Format::Surrogate => {
            let s = Surrogate::fit(&source, &sel, a.degree.unwrap())?;
            let (h, c) = s.c_files(&out.name, &sel, &prov);
            let json = crate::io::json_pretty(&s.to_json(&out.name, &sel, &prov));
            let files = vec![
                (out.file("h"), h.into_bytes()),
                (out.file("c"), c.into_bytes()),
                (out.file("json"), format!("{json}\n").into_bytes()),
            ];
            export::write_files(&files, a.force)?;
            println!(
                "wrote {}: degree {} over {} ({} terms per quantity)",
                written(&files),
                s.degree,
                axes.join(", "),
                s.exponents.len()
            );
            for l in s.error_lines(&sel) {
                println!("{l}");
            }
        }
        Format::Mat => {
            let bytes = export::mat::write(&sel, &prov)?;
            let files = vec![(out.file("mat"), bytes)];
            export::write_files(&files, a.force)?;
            println!(
                "wrote {}: {} over {} ({} nodes)",
                written(&files),
                quantities.join(", "),
                axes.join(", "),
                sel.nodes()
            );
        }
    }
    Ok(())
}

/// The command line as typed (arguments with spaces quoted), for the files' provenance.
fn command_line() -> String {
    let mut args: Vec<String> = std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || c == '\'') {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect();
    if let Some(first) = args.first_mut() {
        *first = "flapsweep".into();
    }
    args.join(" ")
}
