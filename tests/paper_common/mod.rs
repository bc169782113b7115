//! Helpers shared by the physics validation tests (`paper_*.rs`, `properties.rs`).
//!
//! Nothing here computes a model output: these are fits, tolerances, table printing and the
//! papers' tables as the repository holds them (the CSV files `flapsweep reproduce` also reads).

#![allow(dead_code)]

use flapsweep::core::params::{Params, Slot};
use flapsweep::core::wing::Wing;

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

/// SD02 Table 1 as committed (`results/sd2002-rotational-coefficient/sd2002_table1.csv`).
pub const SD02_TABLE1_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/results/sd2002-rotational-coefficient/sd2002_table1.csv"
));

/// CH10 Table 1 as committed (`results/cheng2010-damping/cheng2010_table1_kinematics.csv`).
pub const CH10_TABLE1_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/results/cheng2010-damping/cheng2010_table1_kinematics.csv"
));

/// CH10 Table 2 as committed (`results/cheng2010-damping/cheng2010_table2_damping.csv`).
pub const CH10_TABLE2_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/results/cheng2010-damping/cheng2010_table2_damping.csv"
));

/// The header line of a CSV table (the first line that is not a comment `#`), split at commas.
pub fn csv_header(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split(',').map(|f| f.trim().to_string()).collect())
        .unwrap_or_default()
}

/// The index of column `name` in a CSV table's header (panics naming the column if absent).
pub fn csv_column(text: &str, name: &str) -> usize {
    let header = csv_header(text);
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in the header {header:?}"))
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
