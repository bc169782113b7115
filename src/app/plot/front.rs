//! A 2-objective Pareto front (red, joined) over the designs it was chosen from (grey, drawn
//! first, under it), the legend above the data.

use super::{err, legend_row, span_of, title_block, xy_chart, Area, Figure, Format};
use super::{Mark, Pen, Style};
use plotters::prelude::*;
use std::path::Path;

/// A front and its sample as (x, y) points; the axis labels give the unit in a final
/// parenthesis (`mean power P̄ (W)`), from which the ticks take an SI prefix.
pub struct Front<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub front: &'a [(f64, f64)],
    pub sample: &'a [(f64, f64)],
    /// The sample's legend entry (none is drawn when the sample is empty).
    pub sample_label: &'a str,
}

const GREY: RGBColor = RGBColor(170, 170, 170);
const RED: RGBColor = RGBColor(200, 30, 30);

impl Figure for Front<'_> {
    fn size(&self, style: Style) -> (f64, f64) {
        match style {
            Style::Paper => (85.0, 75.0),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        let f = self;
        let area = title_block(root, pen, f.title, "")?;
        let mut entries = vec![];
        if !f.sample.is_empty() {
            entries.push((Mark::Dot(GREY, 0.9 * pen.line), f.sample_label.to_string()));
        }
        let n = f.front.len();
        entries.push((
            Mark::Dot(RED, 1.6 * pen.line),
            format!("Pareto front ({n} design{})", if n == 1 { "" } else { "s" }),
        ));
        let area = legend_row(&area, pen, &entries)?;
        let all = || f.sample.iter().chain(f.front);
        let (xlo, xhi) = span_of(all().map(|p| p.0), 0.04);
        let (ylo, yhi) = span_of(all().map(|p| p.1), 0.05);
        let mut chart = xy_chart(&area, pen, (xlo, xhi), (ylo, yhi), f.x_label, f.y_label)?;
        let dot = pen.px(0.9 * pen.line).max(2);
        chart
            .draw_series(
                f.sample
                    .iter()
                    .map(|p| Circle::new(*p, dot, GREY.mix(0.6).filled())),
            )
            .map_err(err)?;
        let mut line = f.front.to_vec();
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        line.dedup();
        chart
            .draw_series(LineSeries::new(
                line.clone(),
                RED.stroke_width(pen.w(pen.line)),
            ))
            .map_err(err)?;
        chart
            .draw_series(
                line.iter()
                    .map(|p| Circle::new(*p, pen.px(1.6 * pen.line), RED.filled())),
            )
            .map_err(err)?;
        Ok(())
    }
}

/// Draws a Pareto front over its sample to `out` (.png, .svg or .pdf) in the default format.
pub fn front(f: &Front, out: &Path) -> Result<(), String> {
    super::save(f, out, &Format::default())
}

/// [`front`] in `fmt`.
pub fn save_front(f: &Front, out: &Path, fmt: &Format) -> Result<(), String> {
    super::save(f, out, fmt)
}

/// The SVG of a front.
pub fn front_svg(f: &Front, fmt: &Format) -> Result<String, String> {
    super::to_svg(f, fmt)
}
