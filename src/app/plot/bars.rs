//! Sobol' indices as bars: one panel per output, first-order S1 and total ST side by side per
//! parameter (its symbol under the bars), each with its 95 % interval; the legend above.

use super::{err, legend_row, title_block, Area, AxisText, Figure, Mark, Pen, Style};
use crate::reduce::sensitivity::Estimate;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Sobol' indices of one output: S1 and ST per parameter, each with its 95 % interval
/// ([`crate::reduce::sensitivity::Accumulator::estimates`]).
pub struct SobolPanel<'a> {
    pub output: &'a str,
    pub first: &'a [Estimate],
    pub total: &'a [Estimate],
}

/// A bar chart of Sobol' indices: one panel per output, S1 and ST side by side per parameter.
pub struct SobolBars<'a> {
    pub title: &'a str,
    pub parameters: &'a [&'a str],
    pub panels: &'a [SobolPanel<'a>],
}

/// Colours of S1 and ST.
const S1_COLOUR: RGBColor = RGBColor(40, 100, 180);
const ST_COLOUR: RGBColor = RGBColor(230, 140, 40);

/// An x axis of `n` unit slots `[i, i + 1)`, ticked at their centres (one per parameter).
struct Slots(RangedCoordf64, usize);

impl plotters::coord::ranged1d::Ranged for Slots {
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.0.map(v, limit)
    }
    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, _: H) -> Vec<f64> {
        (0..self.1).map(|i| i as f64 + 0.5).collect()
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.0.range()
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for Slots {
    fn format(v: &f64) -> String {
        super::tick(*v, 1.0)
    }
}

impl Figure for SobolBars<'_> {
    fn size(&self, style: Style) -> (f64, f64) {
        let n = self.panels.len().max(1) as f64;
        match style {
            Style::Paper => (85.0, 14.0 + 48.0 * n),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        let b = self;
        let root = title_block(root, pen, b.title, "")?;
        let root = legend_row(
            &root,
            pen,
            &[
                (Mark::Box(S1_COLOUR), "first order S_{1}".into()),
                (Mark::Box(ST_COLOUR), "total S_{T}".into()),
                (
                    Mark::Line(BLACK, 0.6 * pen.line, false),
                    "95 % interval".into(),
                ),
            ],
        )?;
        let d = b.parameters.len();
        let symbols: Vec<String> = b
            .parameters
            .iter()
            .map(|p| AxisText::symbol_of(p))
            .collect();
        for (area, p) in root.split_evenly((b.panels.len(), 1)).iter().zip(b.panels) {
            let finite = |e: &Estimate| e.low.is_finite() && e.high.is_finite();
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for e in p.first.iter().chain(p.total) {
                lo = lo.min(e.value);
                hi = hi.max(e.value);
                if finite(e) {
                    lo = lo.min(e.low);
                    hi = hi.max(e.high);
                }
            }
            let pad = 0.05 * (hi - lo);
            let caption = AxisText::of(p.output, "").text;
            let mut chart = ChartBuilder::on(area)
                .margin_left(pen.px(0.6 * pen.text))
                .caption(caption, pen.font(pen.text))
                .margin_right(pen.px(1.0 * pen.text))
                .x_label_area_size(pen.px(2.2 * pen.text))
                .y_label_area_size(pen.px(4.6 * pen.text))
                .build_cartesian_2d(Slots((0.0..d as f64).into(), d), lo - pad..hi + pad)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .light_line_style(TRANSPARENT)
                .bold_line_style(RGBColor(228, 228, 228).stroke_width(pen.w(0.4 * pen.line)))
                .axis_style(BLACK.stroke_width(pen.w(0.6 * pen.line)))
                .set_all_tick_mark_size(pen.px(0.35 * pen.small))
                .x_label_formatter(&|x| {
                    let i = x.floor() as usize;
                    symbols.get(i).cloned().unwrap_or_default()
                })
                .y_label_formatter(&|v| super::tick(*v, hi - lo))
                .y_labels(5)
                .label_style(pen.font(pen.small))
                .axis_desc_style(pen.font(pen.text))
                .y_desc("Sobol' index")
                .draw()
                .map_err(err)?;
            for (k, (est, colour)) in [(p.first, S1_COLOUR), (p.total, ST_COLOUR)]
                .into_iter()
                .enumerate()
            {
                // S1 on the left half of a parameter's slot, ST on the right.
                let x0 = |i: usize| i as f64 + 0.12 + 0.38 * k as f64;
                let x1 = |i: usize| x0(i) + 0.36;
                chart
                    .draw_series(est.iter().enumerate().map(|(i, e)| {
                        Rectangle::new([(x0(i), 0.0), (x1(i), e.value)], colour.filled())
                    }))
                    .map_err(err)?;
                chart
                    .draw_series(
                        est.iter()
                            .enumerate()
                            .filter(|(_, e)| finite(e))
                            .flat_map(|(i, e)| {
                                // The 95 % interval: a vertical line with caps.
                                let (xm, w) = (0.5 * (x0(i) + x1(i)), 0.08);
                                [
                                    vec![(xm, e.low), (xm, e.high)],
                                    vec![(xm - w, e.low), (xm + w, e.low)],
                                    vec![(xm - w, e.high), (xm + w, e.high)],
                                ]
                            })
                            .map(|pts| {
                                PathElement::new(pts, BLACK.stroke_width(pen.w(0.6 * pen.line)))
                            }),
                    )
                    .map_err(err)?;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (d as f64, 0.0)],
                    BLACK.mix(0.6).stroke_width(pen.w(0.4 * pen.line)),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// Draws Sobol' indices as bars with their 95 % intervals to `out` (.png, .svg or .pdf) in the
/// default format; `flag` names the option that gave `out`, for a refused name.
pub fn sobol(b: &SobolBars, out: &Path, flag: &str) -> Result<(), String> {
    sobol_as(b, out, &super::Format::default(), flag)
}

/// [`sobol`] in `fmt`.
pub fn sobol_as(b: &SobolBars, out: &Path, fmt: &super::Format, flag: &str) -> Result<(), String> {
    super::save_as(b, out, fmt, flag)
}
