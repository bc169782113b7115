//! A heat map of one quantity of a force map over two of its axes, the others fixed.
//!
//! The colours are the map's multilinear interpolant on a fine raster (what `table query`
//! answers), linear in both axes, embedded as one image; the map's nodes, where the values are
//! computed rather than interpolated, are marked by dots (when there are few enough to see)
//! and counted in the subtitle, which also lists the fixed value of every other axis. Contour
//! lines are marching squares on the raster at round levels, each labelled, and marked on the
//! colour bar, whose label stands beside it.

use super::{err, mesh, nice_levels, png_image, span_of, tick, title_block, viridis, Area};
use super::{AxisText, Figure, Format, Pen, Style};
use crate::table::ForceMap;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// What a heat map shows.
pub struct HeatMap<'a> {
    pub map: &'a ForceMap,
    pub x: &'a str,
    pub y: &'a str,
    pub z: &'a str,
    /// Values of the other axes.
    pub at: &'a [(String, f64)],
    pub title: Option<String>,
    /// Contour levels (default: round levels, about six).
    pub levels: Option<Vec<f64>>,
}

/// The raster of a heat map: x values, y values, z[j][i] (row j = y).
pub struct Raster {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub z: Vec<Vec<f64>>,
}

impl HeatMap<'_> {
    /// The full point the map is sliced at: `at` for the other axes (single-node axes at their
    /// node), the x and y axes at their low ends.
    fn base(&self) -> Result<(usize, usize, Vec<f64>), String> {
        let m = self.map;
        let (kx, ky) = (m.axis_index(self.x)?, m.axis_index(self.y)?);
        if kx == ky {
            return Err("--x and --y must be different axes".into());
        }
        for k in [kx, ky] {
            let a = &m.axes[k];
            if a.categorical || a.values.len() < 2 {
                return Err(format!(
                    "{}: a heat-map axis must be continuous with at least two nodes",
                    a.describe()
                ));
            }
        }
        let mut at: Vec<(String, f64)> = self
            .at
            .iter()
            .filter(|(n, _)| n != self.x && n != self.y)
            .cloned()
            .collect();
        // A heat map is drawn inside the map: a value outside an axis is refused here, with
        // the axis's range (the lookup's own message suggests `table query --clamp`).
        for (n, v) in &at {
            let a = &m.axes[m.axis_index(n)?];
            if !a.categorical && (*v < a.lo() || *v > a.hi()) {
                return Err(format!(
                    "--at {n}={v}: outside the map, {}; a heat map is drawn inside the map's range",
                    a.describe()
                ));
            }
        }
        at.push((self.x.to_string(), m.axes[kx].lo()));
        at.push((self.y.to_string(), m.axes[ky].lo()));
        Ok((kx, ky, m.point_from(&at)?))
    }

    pub fn raster(&self, n: usize) -> Result<Raster, String> {
        let m = self.map;
        let (kx, ky, base) = self.base()?;
        let zc = m.column_index(self.z)?;
        let span = |k: usize| -> Vec<f64> {
            let a = &m.axes[k];
            (0..n)
                .map(|i| {
                    let t = i as f64 / (n - 1) as f64;
                    if i == n - 1 {
                        a.hi()
                    } else {
                        a.lo() + t * (a.hi() - a.lo())
                    }
                })
                .collect()
        };
        let (xs, ys) = (span(kx), span(ky));
        let mut z = vec![vec![0.0; n]; n];
        let mut p = base.clone();
        let mut row = vec![0.0; m.width()];
        for (j, y) in ys.iter().enumerate() {
            for (i, x) in xs.iter().enumerate() {
                p[kx] = *x;
                p[ky] = *y;
                m.interpolate_into(&p, false, &mut row)?;
                z[j][i] = row[zc];
            }
        }
        Ok(Raster { xs, ys, z })
    }

    /// "at Φ = 140°, n = 0.168 Hz; …": the fixed value of every other axis, and how the
    /// colours between the nodes are made.
    pub fn subtitle(&self) -> Result<String, String> {
        let m = self.map;
        let (kx, ky, base) = self.base()?;
        let mut fixed = vec![];
        for (k, a) in m.axes.iter().enumerate() {
            if k == kx || k == ky {
                continue;
            }
            let v = base[k];
            let value = match &a.choices {
                Some(c) => c
                    .get(v.round() as usize)
                    .cloned()
                    .unwrap_or_else(|| v.to_string()),
                None => {
                    let u = super::unit_text(&a.unit);
                    let num = super::tick(v, v.abs().max(1e-300) * 0.01);
                    if u.is_empty() {
                        num
                    } else if u == "°" {
                        format!("{num}°")
                    } else {
                        format!("{num} {u}")
                    }
                }
            };
            fixed.push(format!("{} = {value}", AxisText::symbol_of(&a.name)));
        }
        let (nx, ny) = (m.axes[kx].values.len(), m.axes[ky].values.len());
        let at = if fixed.is_empty() {
            String::new()
        } else {
            format!("at {}; ", fixed.join(", "))
        };
        let dots = if show_nodes(nx, ny) { " (dots)" } else { "" };
        Ok(format!(
            "{at}interpolated (multilinear) between the {nx} × {ny} nodes{dots}"
        ))
    }
}

fn show_nodes(nx: usize, ny: usize) -> bool {
    nx <= 40 && ny <= 40
}

/// Marching squares: the segments of the level-`c` contour of `r`.
pub fn contour(r: &Raster, c: f64) -> Vec<[(f64, f64); 2]> {
    let mut segs = vec![];
    let lerp = |a: f64, b: f64, za: f64, zb: f64| a + (c - za) / (zb - za) * (b - a);
    for j in 0..r.ys.len() - 1 {
        for i in 0..r.xs.len() - 1 {
            let (x0, x1, y0, y1) = (r.xs[i], r.xs[i + 1], r.ys[j], r.ys[j + 1]);
            let z = [r.z[j][i], r.z[j][i + 1], r.z[j + 1][i + 1], r.z[j + 1][i]];
            let corner = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
            let mut pts = vec![];
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if (z[a] < c) != (z[b] < c) {
                    let (pa, pb) = (corner[a], corner[b]);
                    pts.push((lerp(pa.0, pb.0, z[a], z[b]), lerp(pa.1, pb.1, z[a], z[b])));
                }
            }
            if pts.len() == 2 {
                segs.push([pts[0], pts[1]]);
            } else if pts.len() == 4 {
                segs.push([pts[0], pts[1]]);
                segs.push([pts[2], pts[3]]);
            }
        }
    }
    segs
}

/// Contour segments joined end to end into polylines (shared end points are bit-identical:
/// both cells interpolate the same edge).
pub fn chain(segs: &[[(f64, f64); 2]]) -> Vec<Vec<(f64, f64)>> {
    use std::collections::HashMap;
    let key = |p: (f64, f64)| (p.0.to_bits(), p.1.to_bits());
    let mut ends: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
    for (i, s) in segs.iter().enumerate() {
        ends.entry(key(s[0])).or_default().push(i);
        ends.entry(key(s[1])).or_default().push(i);
    }
    let mut used = vec![false; segs.len()];
    let mut lines = vec![];
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = std::collections::VecDeque::from(vec![segs[start][0], segs[start][1]]);
        for forward in [true, false] {
            loop {
                let end = if forward {
                    *line.back().unwrap()
                } else {
                    *line.front().unwrap()
                };
                let next = ends
                    .get(&key(end))
                    .and_then(|v| v.iter().copied().find(|&k| !used[k]));
                let Some(k) = next else { break };
                used[k] = true;
                let s = segs[k];
                let p = if key(s[0]) == key(end) { s[1] } else { s[0] };
                if forward {
                    line.push_back(p);
                } else {
                    line.push_front(p);
                }
            }
        }
        lines.push(line.into_iter().collect());
    }
    lines
}

/// The figure with its raster.
struct Drawn<'a, 'b> {
    h: &'a HeatMap<'b>,
    r: Raster,
}

impl Figure for Drawn<'_, '_> {
    fn size(&self, style: Style) -> (f64, f64) {
        match style {
            Style::Paper => (85.0, 78.0),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        draw(root, pen, self.h, &self.r)
    }
}

fn draw(root: &Area, pen: &Pen, h: &HeatMap, r: &Raster) -> Result<(), String> {
    let m = h.map;
    let ax = &m.axes[m.axis_index(h.x)?];
    let ay = &m.axes[m.axis_index(h.y)?];
    let zcol = &m.columns[m.column_index(h.z)?];
    let ztext = AxisText::of(&zcol.0, &zcol.1);
    let title = h.title.clone().unwrap_or_else(|| {
        let (l, _) = ztext.scaled(1.0);
        let t = l.split(" (").next().unwrap_or(&l).to_string();
        let mut t = t;
        if let Some(c) = t.get(..1) {
            t = c.to_uppercase() + &t[1..];
        }
        t
    });
    let body = title_block(root, pen, &title, &h.subtitle()?)?;
    let (zlo, zhi) = {
        let (lo, hi) = span_of(r.z.iter().flatten().copied(), 0.0);
        (lo, hi)
    };
    let levels = h.levels.clone().unwrap_or_else(|| nice_levels(zlo, zhi, 6));
    let (zlabel, zf) = ztext.scaled(zlo.abs().max(zhi.abs()));
    // The colour bar's strip on the right: bar, tick labels, and its label beside them.
    let (w, _) = body.dim_in_pixel();
    let font_small = pen.font(pen.small);
    let tick_w = levels
        .iter()
        .chain([zlo, zhi].iter())
        .map(|v| {
            body.estimate_text_size(&tick(v * zf, (zhi - zlo) * zf), &font_small.clone().into())
                .map_or(0, |(w, _)| w as i32)
        })
        .max()
        .unwrap_or(0);
    let bar_w = pen.px(0.9 * pen.text);
    let strip = bar_w + pen.px(0.4 * pen.small) + tick_w + pen.px(2.2 * pen.text);
    let (main, bar) = body.split_horizontally(w as i32 - strip);
    let (xt, yt) = (
        AxisText::of(&ax.name, &ax.unit),
        AxisText::of(&ay.name, &ay.unit),
    );
    let (xl, xf) = xt.scaled(ax.lo().abs().max(ax.hi().abs()));
    let (yl, yf) = yt.scaled(ay.lo().abs().max(ay.hi().abs()));
    let mut chart = ChartBuilder::on(&main)
        .margin_left(pen.px(0.6 * pen.text))
        .margin_right(pen.px(0.6 * pen.text))
        .margin_top(pen.px(0.3 * pen.text))
        .x_label_area_size(pen.px(2.9 * pen.text))
        .y_label_area_size(pen.px(4.6 * pen.text))
        .build_cartesian_2d(ax.lo()..ax.hi(), ay.lo()..ay.hi())
        .map_err(err)?;
    // The raster, one image (row 0 at the top: the highest y).
    let (nx, ny) = (r.xs.len() as u32, r.ys.len() as u32);
    let png = png_image(nx, ny, |i, j| {
        viridis((r.z[(ny - 1 - j) as usize][i as usize] - zlo) / (zhi - zlo))
    })?;
    let holder = pen.image(png);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(ax.lo(), ay.hi()), (ax.hi(), ay.lo())],
            holder.filled(),
        )))
        .map_err(err)?;
    // Contours, labelled where they are farthest from the frame and from earlier labels.
    let line = BLACK.mix(0.75).stroke_width(pen.w(0.6 * pen.line));
    let (sx, sy) = (ax.hi() - ax.lo(), ay.hi() - ay.lo());
    let mut placed: Vec<(f64, f64)> = vec![];
    let mut labels = vec![];
    for c in &levels {
        let lines = chain(&contour(r, *c));
        let mut best: Option<((f64, f64), f64)> = None;
        for l in &lines {
            if l.len() < 6 {
                continue;
            }
            for p in l.iter().step_by(2) {
                let (u, v) = ((p.0 - ax.lo()) / sx, (p.1 - ay.lo()) / sy);
                let edge = u.min(1.0 - u).min(v).min(1.0 - v);
                let near = placed
                    .iter()
                    .map(|q| ((q.0 - u).powi(2) + (q.1 - v).powi(2)).sqrt())
                    .fold(1.0f64, f64::min);
                let score = edge.min(0.5 * near);
                if best.is_none_or(|b| score > b.1) {
                    best = Some((*p, score));
                }
            }
        }
        for l in lines {
            chart
                .draw_series(std::iter::once(PathElement::new(l, line)))
                .map_err(err)?;
        }
        if let Some((p, score)) = best {
            if score > 0.04 {
                placed.push(((p.0 - ax.lo()) / sx, (p.1 - ay.lo()) / sy));
                labels.push((p, tick(c * zf, (zhi - zlo) * zf)));
            }
        }
    }
    if show_nodes(ax.values.len(), ay.values.len()) {
        let dot = pen.px(0.5 * pen.line).max(3);
        chart
            .draw_series(ay.values.iter().flat_map(|y| {
                ax.values
                    .iter()
                    .map(move |x| Circle::new((*x, *y), dot, WHITE.mix(0.8).filled()))
            }))
            .map_err(err)?;
    }
    let font_label = pen.font(0.85 * pen.small);
    for (p, text) in &labels {
        let (pw, ph) = body
            .estimate_text_size(text, &font_label.clone().into())
            .map_err(err)?;
        let (cx, cy) = chart.backend_coord(p);
        let (hw, hh) = (pw as i32 / 2 + pen.px(0.6), ph as i32 / 2 + pen.px(0.3));
        root.draw(&Rectangle::new(
            [(cx - hw, cy - hh), (cx + hw, cy + hh)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(err)?;
        let style = font_label
            .clone()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new(text.clone(), (cx, cy), style))
            .map_err(err)?;
    }
    mesh(
        &mut chart,
        pen,
        Some((&xl, xf, ax.hi() - ax.lo())),
        Some((&yl, yf, ay.hi() - ay.lo())),
        false,
    )?;
    // The colour bar, level for level beside the plotting area.
    let (ys, _) = (chart.backend_coord(&(ax.lo(), ay.hi())), ());
    let (ye, _) = (chart.backend_coord(&(ax.lo(), ay.lo())), ());
    let (top, bottom) = (ys.1, ye.1);
    let (bx0, _) = bar.get_base_pixel();
    let x0 = bx0 + pen.px(0.2 * pen.text);
    let x1 = x0 + bar_w;
    let steps = 128u32;
    let bar_png = png_image(1, steps, |_, j| {
        viridis(1.0 - (j as f64 + 0.5) / steps as f64)
    })?;
    let holder = pen.image(bar_png);
    root.draw(&Rectangle::new([(x0, top), (x1, bottom)], holder.filled()))
        .map_err(err)?;
    root.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(pen.w(0.4 * pen.line)),
    ))
    .map_err(err)?;
    let y_of = |v: f64| bottom - ((v - zlo) / (zhi - zlo) * (bottom - top) as f64).round() as i32;
    let tick_font = font_small
        .clone()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let bar_ticks = if levels.len() >= 2 {
        levels.clone()
    } else {
        nice_levels(zlo, zhi, 4)
    };
    for v in &bar_ticks {
        let y = y_of(*v);
        root.draw(&PathElement::new(
            vec![(x0, y), (x1 + pen.px(0.3 * pen.small), y)],
            BLACK.stroke_width(pen.w(0.5 * pen.line)),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            tick(v * zf, (zhi - zlo) * zf),
            (x1 + pen.px(0.5 * pen.small), y),
            tick_font.clone(),
        ))
        .map_err(err)?;
    }
    let label_font = pen
        .font(pen.text)
        .transform(FontTransform::Rotate270)
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    let lx = x1 + pen.px(0.6 * pen.small) + tick_w + pen.px(0.4 * pen.text);
    root.draw(&Text::new(zlabel, (lx, (top + bottom) / 2), label_font))
        .map_err(err)?;
    Ok(())
}

/// Draws a heat map to `out` (.png, .svg or .pdf) in the default format.
pub fn heatmap(h: &HeatMap, out: &Path) -> Result<(), String> {
    heatmap_as(h, out, &Format::default())
}

/// Draws a heat map to `out` in `fmt`.
pub fn heatmap_as(h: &HeatMap, out: &Path, fmt: &Format) -> Result<(), String> {
    super::figure_kind("--out", out)?;
    let r = h.raster(200)?;
    super::save(&Drawn { h, r }, out, fmt)
}

/// The SVG of a heat map (for tests and embedding).
pub fn heatmap_svg(h: &HeatMap, fmt: &Format) -> Result<String, String> {
    let r = h.raster(120)?;
    super::to_svg(&Drawn { h, r }, fmt)
}
