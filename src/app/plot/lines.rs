//! Line charts: named (x, y) series (the reproduced figures), one chart or several stacked
//! (`fit --plot`), the legend above the data.

use super::{err, legend_row, span_of, title_block, xy_chart, Area, Figure, Format};
use super::{Mark, Pen, Style};
use plotters::prelude::*;
use std::path::Path;

/// One series of a line chart: (name, points, colour, dashed, markers only).
pub type Series = (String, Vec<(f64, f64)>, RGBColor, bool, bool);

/// A line chart: several named (x, y) series. The axis labels give the unit in a final
/// parenthesis (`lift (N)`), from which the ticks take an SI prefix.
pub struct Lines<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

/// Draws one chart on `area`: its title, legend and axes.
fn draw_chart(area: &Area, pen: &Pen, l: &Lines) -> Result<(), String> {
    let area = title_block(area, pen, l.title, "")?;
    let entries: Vec<(Mark, String)> = l
        .series
        .iter()
        .filter(|s| !s.0.is_empty())
        .map(|(name, _, c, dashed, markers)| {
            let mark = if *markers {
                Mark::Dot(*c, 1.4 * pen.line)
            } else {
                Mark::Line(*c, 1.2 * pen.line, *dashed)
            };
            (mark, name.clone())
        })
        .collect();
    let area = legend_row(&area, pen, &entries)?;
    let (xlo, xhi) = span_of(l.series.iter().flat_map(|s| s.1.iter().map(|p| p.0)), 0.03);
    let (ylo, yhi) = span_of(l.series.iter().flat_map(|s| s.1.iter().map(|p| p.1)), 0.06);
    let mut chart = xy_chart(&area, pen, (xlo, xhi), (ylo, yhi), l.x_label, l.y_label)?;
    for (_, pts, colour, dashed, markers) in &l.series {
        let colour = *colour;
        if *markers {
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new(*p, pen.px(1.4 * pen.line), colour.filled())),
                )
                .map_err(err)?;
        } else if *dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    pen.px(4.0 * pen.line) as u32,
                    pen.px(2.5 * pen.line) as u32,
                    colour.stroke_width(pen.w(1.2 * pen.line)),
                ))
                .map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    colour.stroke_width(pen.w(1.2 * pen.line)),
                ))
                .map_err(err)?;
        }
    }
    Ok(())
}

struct Chart<'a, 'b>(&'a Lines<'b>);

impl Figure for Chart<'_, '_> {
    fn size(&self, style: Style) -> (f64, f64) {
        match style {
            Style::Paper => (85.0, 70.0),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        draw_chart(root, pen, self.0)
    }
}

struct Stacked<'a, 'b>(&'a [Lines<'b>]);

impl Figure for Stacked<'_, '_> {
    fn size(&self, style: Style) -> (f64, f64) {
        let n = self.0.len().max(1) as f64;
        match style {
            Style::Paper => (85.0, 55.0 * n),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        for (area, l) in root.split_evenly((self.0.len(), 1)).iter().zip(self.0) {
            draw_chart(area, pen, l)?;
        }
        Ok(())
    }
}

/// Draws line charts stacked top to bottom to `out` (the panels of `fit --plot`).
pub fn stacked(panels: &[Lines], out: &Path) -> Result<(), String> {
    stacked_as(panels, out, &Format::default(), "--plot")
}

/// [`stacked`] in `fmt`; `flag` names the option that gave `out`.
pub fn stacked_as(panels: &[Lines], out: &Path, fmt: &Format, flag: &str) -> Result<(), String> {
    super::save_as(&Stacked(panels), out, fmt, flag)
}

/// Draws a line chart to `out`.
pub fn lines(l: &Lines, out: &Path) -> Result<(), String> {
    lines_as(l, out, &Format::default())
}

/// [`lines`] in `fmt`.
pub fn lines_as(l: &Lines, out: &Path, fmt: &Format) -> Result<(), String> {
    super::save(&Chart(l), out, fmt)
}

/// The SVG of a line chart.
pub fn lines_svg(l: &Lines, fmt: &Format) -> Result<String, String> {
    super::to_svg(&Chart(l), fmt)
}
