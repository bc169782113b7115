//! `flapsweep wing`: a wing's morphology.

use crate::core::wing::Wing;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
#[command(after_help = "Examples:\n  flapsweep wing --preset robofly\n  \
flapsweep wing --csv chord.csv --json")]
pub struct WingArgs {
    /// A preset: robofly (SD02), mfi (MFI eq. 9), drosophila.
    #[arg(long, conflicts_with = "csv")]
    pub preset: Option<String>,
    /// A tabulated chord: CSV with header r_m,chord_m (or r_mm,chord_mm), optionally a third
    /// column x_le_m (x_le_mm): the leading edge ahead of the rotation axis (read and checked).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object in SI units instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: WingArgs) -> Result<(), String> {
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
        println!("{}", crate::io::json_pretty(&v));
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
