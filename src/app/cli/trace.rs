//! `flapsweep trace`: one combination over one wingbeat, as a time series.

use crate::core::model;
use crate::core::trace::TRACE_COLUMNS;
use crate::io::{self, Dtype, TableWriter};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
#[command(
    after_help = "Examples:\n  flapsweep trace examples/trace-robofly.toml --out trace.csv\n  \
flapsweep trace examples/hover-map.toml --index 1000 --out k1000.csv\n\n\
The CSV has one row per time sample (time, angles, and every force term, torque and power, \
each column named with its unit); the .json sidecar holds the spec and the stroke averages, \
which are also printed. Draw it with `flapsweep plot trace.csv --out trace.png`."
)]
pub struct TraceArgs {
    /// The spec (TOML); it may not sweep anything unless --index picks a combination.
    pub spec: PathBuf,
    /// Output CSV of the time series.
    #[arg(long, default_value = "trace.csv")]
    pub out: PathBuf,
    /// Pick combination K (0-based, row K of `flapsweep sweep`'s output) of a sweep spec.
    #[arg(long)]
    pub index: Option<u64>,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// The combination a trace of `spec` (named `shown`) evaluates: `index`, or the only one.
pub fn pick(spec: &crate::spec::Spec, shown: &str, index: Option<u64>) -> Result<u64, String> {
    let n = spec.combinations();
    match index {
        Some(i) if i >= n => Err(format!("--index {i} is out of range: the spec has {n} combinations (0 … {})", n - 1)),
        Some(i) => Ok(i),
        None if n > 1 => Err(format!(
            "{shown} sweeps {} parameter{} ({n} combinations); a trace is one combination: give single values, or pick one with --index K",
            spec.axes.len(),
            if spec.axes.len() == 1 { "" } else { "s" }
        )),
        None => Ok(0),
    }
}

pub fn run(a: TraceArgs) -> Result<(), String> {
    let spec = super::load_spec(&a.spec, false)?;
    let index = pick(&spec, &a.spec.display().to_string(), a.index)?;
    if !io::is_special(&a.out) && io::Format::from_path(&a.out)? != io::Format::Csv {
        return Err(format!(
            "--out {}: a trace is written as CSV; name it .csv",
            a.out.display()
        ));
    }
    io::check_target(&a.out, a.force)?;
    let rows = crate::backend::reference::trace(&spec, index);
    let names: Vec<String> = TRACE_COLUMNS.iter().map(|c| c.0.to_string()).collect();
    let units: Vec<String> = TRACE_COLUMNS.iter().map(|c| c.1.to_string()).collect();
    let io_err = |e: std::io::Error| {
        if e.raw_os_error() == Some(28) {
            format!(
                "writing {}: no space left on the device (os error 28); free some space and run again",
                a.out.display()
            )
        } else {
            format!("writing {}: {e}", a.out.display())
        }
    };
    let mut w = TableWriter::create_as(
        &a.out,
        io::Format::Csv,
        &names,
        &units,
        rows.len() as u64,
        Dtype::F64,
    )
    .map_err(io_err)?;
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    if let Err(e) = w.write_f64(&flat).and_then(|_| w.sync()) {
        w.abandon();
        return Err(io_err(e));
    }
    let p = spec.params(index);
    let (s, _) = model::evaluate(&p, &spec.fourier, &spec.elements(), spec.time_samples);
    let summary = serde_json::json!({
        "format": "flapsweep trace",
        "crate_version": env!("CARGO_PKG_VERSION"),
        "spec_source": spec.source,
        "spec": spec.text,
        "index": index,
        "columns": TRACE_COLUMNS.iter().map(|(n, u)| serde_json::json!({"name": n, "unit": u})).collect::<Vec<_>>(),
        "stroke_averages": model::QUANTITIES.iter().zip(s.to_array()).map(|(q, v)| serde_json::json!({"name": q.name, "unit": q.unit, "value": v})).collect::<Vec<_>>(),
    });
    w.finish(&summary).map_err(io_err)?;
    println!(
        "wrote {} samples to {} (sidecar {})",
        rows.len(),
        a.out.display(),
        io::sidecar_path(&a.out).display()
    );
    let wings = match model::Consts::new(&p).wings {
        1 => "right wing",
        _ => "both wings",
    };
    println!("stroke averages ({wings}):");
    for (model::Quantity { name, unit, .. }, v) in model::QUANTITIES.iter().zip(s.to_array()) {
        println!("  {name:<20} {v:>14.6e} {unit}");
    }
    Ok(())
}
