//! The subcommands behind `src/main.rs`.

use crate::backend::gpu::{self, Api};
use crate::backend::validate;
use crate::backend::{BackendKind, Engine};
use crate::core::model;
use crate::core::trace::TRACE_COLUMNS;
use crate::core::wing::Wing;
use crate::io::{self, Dtype, TableWriter};
use crate::spec::Spec;
use crate::sweep::{self, OnDeviceError};
use clap::Args;
use std::path::{Path, PathBuf};

/// Default guard against accidental huge sweeps.
pub const DEFAULT_MAX_COMBINATIONS: u64 = 10_000_000_000;

#[derive(Args)]
pub struct WingArgs {
    /// A preset: robofly (SD02), mfi (MFI eq. 9), drosophila.
    #[arg(long, conflicts_with = "csv")]
    pub preset: Option<String>,
    /// A tabulated chord: CSV with header r_m,chord_m (or r_mm,chord_mm).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object in SI units instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn wing(a: WingArgs) -> Result<(), String> {
    let w = match (&a.preset, &a.csv) {
        (_, Some(p)) => Wing::from_csv(p)?,
        (Some(name), None) => Wing::preset(name)?,
        (None, None) => {
            return Err("give --preset NAME (robofly, mfi, drosophila) or --csv FILE".into())
        }
    };
    let m = w.morphology();
    if a.json {
        let mut v = serde_json::to_value(m).map_err(|e| e.to_string())?;
        v["name"] = serde_json::json!(w.name);
        println!("{}", serde_json::to_string_pretty(&v).unwrap());
        return Ok(());
    }
    println!("wing `{}`", w.name);
    let rows = [
        ("length R", m.length_m * 1e3, "mm"),
        ("root offset", m.root_offset_m * 1e3, "mm"),
        ("area S", m.area_m2 * 1e6, "mm²"),
        ("mean chord c̄ = S/R", m.mean_chord_m * 1e3, "mm"),
        ("aspect ratio 2R²/S (wing pair)", m.aspect_ratio, ""),
        ("r̂1", m.r1_hat, ""),
        ("r̂2", m.r2_hat, ""),
        ("r̂3", m.r3_hat, ""),
        ("∫ĉ² dr̂", m.c2_hat, ""),
        ("∫r̂ĉ² dr̂", m.rc2_hat, ""),
        ("I = ∫c r² dr", m.second_moment_m4 * 1e12, "mm⁴"),
        ("centre of area x", m.centre_of_area_m[0] * 1e3, "mm"),
        ("centre of area y", m.centre_of_area_m[1] * 1e3, "mm"),
    ];
    for (name, v, unit) in rows {
        println!("  {name:<32} {v:>12.6} {unit}");
    }
    Ok(())
}

#[derive(Args)]
pub struct TraceArgs {
    /// The spec (TOML); it may not sweep anything unless --index picks a combination.
    pub spec: PathBuf,
    /// Output CSV of the time series.
    #[arg(long, default_value = "trace.csv")]
    pub out: PathBuf,
    /// Pick combination K of a sweep spec.
    #[arg(long)]
    pub index: Option<u64>,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
}

pub fn trace(a: TraceArgs) -> Result<(), String> {
    let spec = Spec::load(&a.spec).map_err(|e| e.to_string())?;
    let n = spec.combinations();
    let index = match a.index {
        Some(i) if i >= n => return Err(format!("--index {i} is out of range: the spec has {n} combinations (0 … {})", n - 1)),
        Some(i) => i,
        None if n > 1 => {
            return Err(format!(
                "{} sweeps {} parameter{} ({n} combinations); a trace is one combination: give single values, or pick one with --index K",
                a.spec.display(),
                spec.axes.len(),
                if spec.axes.len() == 1 { "" } else { "s" }
            ))
        }
        None => 0,
    };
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
    println!("stroke averages (both wings):");
    for (model::Quantity { name, unit, .. }, v) in model::QUANTITIES.iter().zip(s.to_array()) {
        println!("  {name:<20} {v:>14.6e} {unit}");
    }
    Ok(())
}

#[derive(Args)]
pub struct SweepArgs {
    /// The spec (TOML). Without one, the built-in hover map of examples/hover-map.toml.
    pub spec: Option<PathBuf>,
    /// Output: .npy (with a .json sidecar) or .csv. Default: hover-map.npy for the built-in
    /// spec, else the spec's name with .npy.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    /// Use the adapter whose name contains this text (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Replace an existing output.
    #[arg(long)]
    pub force: bool,
    /// Continue a killed run from its last completed chunk.
    #[arg(long)]
    pub resume: bool,
    /// Refuse sweeps larger than this.
    #[arg(long, default_value_t = DEFAULT_MAX_COMBINATIONS)]
    pub max_combinations: u64,
    /// Rows per chunk (default: what the device allows, at most 2^20 on a GPU, 2^16 on the CPU).
    #[arg(long)]
    pub chunk_rows: Option<u64>,
    /// What to do when the GPU fails mid-sweep.
    #[arg(long, value_enum, default_value_t = OnDeviceError::Fail)]
    pub on_device_error: OnDeviceError,
}

pub fn sweep(a: SweepArgs) -> Result<(), String> {
    let source = a
        .spec
        .as_ref()
        .map_or("<built-in hover-map>".to_string(), |p| {
            p.display().to_string()
        });
    let (spec, default_out) = match &a.spec {
        Some(p) => (
            Spec::load(p).map_err(|e| e.to_string())?,
            p.with_extension("npy")
                .file_name()
                .map(PathBuf::from)
                .unwrap_or_else(|| "map.npy".into()),
        ),
        None => (Spec::hover_map(), PathBuf::from("hover-map.npy")),
    };
    let out = a.out.clone().unwrap_or(default_out);
    io::Format::from_path(&out)?;
    let n = spec.combinations();
    if n > a.max_combinations {
        return Err(format!(
            "{source}: the sweep has {n} combinations, more than --max-combinations {} allows; \
             raise --max-combinations if you mean it, or sweep fewer values",
            a.max_combinations
        ));
    }
    if !a.resume {
        io::check_target(&out, a.force)?;
    }
    if a.chunk_rows == Some(0) {
        return Err("--chunk-rows 0 is out of range: must be ≥ 1".into());
    }
    let (mut engine, line) = Engine::open(a.backend, a.adapter.as_deref())?;
    if !a.quiet {
        eprintln!("{line}");
        eprintln!(
            "{n} combinations × {} time samples × {} blade elements × 2 wings",
            spec.time_samples, spec.blade_elements
        );
    }
    let opts = sweep::Options {
        out: out.clone(),
        force: a.force,
        resume: a.resume,
        quiet: a.quiet,
        chunk_rows: a.chunk_rows,
        on_device_error: a.on_device_error,
    };
    let tol = validate::Tolerance::default().describe();
    let r = sweep::run(&spec, &mut engine, &opts, tol)?;
    if !a.quiet {
        let secs = r.elapsed.as_secs_f64();
        eprintln!(
            "wrote {} rows to {} in {secs:.2} s ({:.0} combinations/s; compute {:.2} s, writing {:.2} s){}",
            r.rows,
            out.display(),
            (r.rows - r.resumed_at) as f64 / secs.max(1e-9),
            r.compute.as_secs_f64(),
            r.write.as_secs_f64(),
            if r.resumed_at > 0 { format!(", resumed at row {}", r.resumed_at) } else { String::new() }
        );
    }
    Ok(())
}

#[derive(Args)]
pub struct ValidateArgs {
    /// The spec (TOML). Without one, the built-in hover map.
    pub spec: Option<PathBuf>,
    /// Check this many combinations drawn at random (plus the edge cases); all if not given.
    #[arg(long)]
    pub sample: Option<u64>,
    /// Seed of the sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[arg(long)]
    pub adapter: Option<String>,
    /// How many of the worst cases to print.
    #[arg(long, default_value_t = 8)]
    pub worst: usize,
}

pub fn validate(a: ValidateArgs) -> Result<(), String> {
    let spec = match &a.spec {
        Some(p) => Spec::load(p).map_err(|e| e.to_string())?,
        None => Spec::hover_map(),
    };
    let (engine, line) = Engine::open(a.backend, a.adapter.as_deref())?;
    eprintln!("{line}");
    let report = validate::run(&spec, &engine, a.sample, a.seed)?;
    print!("{}", report.render(a.worst));
    if report.passed() {
        Ok(())
    } else {
        Err(format!(
            "{} of {} checked values exceed the tolerance",
            report.failures, report.checked
        ))
    }
}

pub fn adapters() -> Result<(), String> {
    let mut any = false;
    for api in [Api::Vulkan, Api::Metal, Api::Dx12, Api::Gl] {
        for ad in gpu::adapters(api) {
            any = true;
            println!(
                "{:<8} {:<40} {:<14} {} {}",
                api.name(),
                ad.name,
                ad.device_type,
                ad.driver,
                ad.driver_info
            );
        }
    }
    if !any {
        println!("no GPU adapter found; {}", gpu::install_hint(Api::Vulkan));
        println!("sweeps still run with --backend cpu (f32) or --backend reference (f64)");
    }
    Ok(())
}

/// `path` relative to the working folder, for messages.
pub fn shown(path: &Path) -> String {
    path.display().to_string()
}
