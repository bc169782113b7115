//! Helpers shared by the physics validation tests (`paper_*.rs`, `properties.rs`).
//!
//! Nothing here computes a model output: these are fits, tolerances, table printing and the
//! reading of the papers' tables from `shared/data/*.csv`.

#![allow(dead_code)]

use flapsweep::core::params::{Params, Slot};
use flapsweep::core::wing::Wing;
use std::path::PathBuf;

/// |a − b| / |b| (|a − b| when b = 0).
pub fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        (a - b).abs()
    } else {
        ((a - b) / b).abs()
    }
}

/// Signed difference in percent of the paper value.
pub fn pct(ours: f64, paper: f64) -> f64 {
    100.0 * (ours - paper) / paper
}

/// Ordinary least squares y = slope·x + intercept, and the coefficient of determination r².
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    assert_eq!(x.len(), y.len());
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my) * (v - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let e = b - (slope * a + intercept);
            e * e
        })
        .sum();
    let r2 = if syy > 0.0 { 1.0 - ss_res / syy } else { 1.0 };
    (slope, intercept, r2)
}

/// Defaults with the wing's R and c̄ in the parameter vector (the model scales the planform
/// to these slots).
pub fn params_for(wing: &Wing) -> Params<f64> {
    let mut p = Params::<f64>::defaults();
    p[Slot::WingLength] = wing.length_m;
    p[Slot::MeanChord] = wing.mean_chord_m;
    p
}

/// A data table of the papers (`shared/data/<name>`), if this checkout has it: beside the
/// repository (`../shared`) or inside it (`shared/`).
pub fn data_file(name: &str) -> Option<String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    [
        root.join("shared/data").join(name),
        root.join("../shared/data").join(name),
    ]
    .iter()
    .find_map(|p| std::fs::read_to_string(p).ok())
}

/// Rows of a CSV table without comment lines (`#`) and without the header line.
pub fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|f| f.trim().to_string()).collect())
        .collect()
}

/// sign(x) with sign(0) = 0.
pub fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
