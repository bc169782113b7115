//! Helpers shared by the reproduced results: number text, line fits, paper tables, colours.

use crate::app::plot;
use plotters::style::RGBColor;

/// Shortest round-trip text of a number.
pub(super) fn num(v: f64) -> String {
    format!("{v}")
}

/// Least-squares line y = a x + b: (slope a, intercept b, r²).
pub(super) fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let syy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    (slope, my - slope * mx, r2)
}

/// Rows of a paper table (CSV with `#` comments): header and records.
pub(super) fn paper_table(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

pub(super) fn pct(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        format!("{:+.3}", ours - paper)
    } else {
        format!(
            "{:+.3} ({:+.0} %)",
            ours - paper,
            100.0 * (ours - paper) / paper.abs()
        )
    }
}

pub(super) const BLUE: RGBColor = RGBColor(31, 119, 180);
pub(super) const RED: RGBColor = RGBColor(214, 39, 40);
pub(super) const GREEN: RGBColor = RGBColor(44, 160, 44);

/// A colour along a blue → orange ramp, for families of lines.
pub(super) fn ramp(t: f64) -> RGBColor {
    let c = plot::viridis(0.1 + 0.8 * t);
    RGBColor(c.0, c.1, c.2)
}
