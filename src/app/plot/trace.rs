//! Force traces over the wingbeat by component (SD02 Fig. 3): one column per trace, lift
//! above drag on one force scale per row, the downstroke shaded; the legend, the band's
//! included, above the panels, outside the data.

use super::{err, mesh, span_of, title_block, Area, AxisText, Figure, Format, Mark, Pen, Style};
use plotters::prelude::*;
use std::path::Path;

/// "Force over the wingbeat: hover.toml" from the trace's sidecar (the spec it was computed
/// from), else the CSV's name.
fn spec_title(path: &Path) -> String {
    let spec = std::fs::read_to_string(crate::io::sidecar_path(path))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|js| js["spec_source"].as_str().map(str::to_string))
        .filter(|s| !s.is_empty())
        .map(|s| {
            Path::new(&s)
                .file_name()
                .map_or(s.clone(), |n| n.to_string_lossy().to_string())
        });
    match spec {
        Some(s) => format!("Force over the wingbeat: {s}"),
        None => format!(
            "Force over the wingbeat: {}",
            path.file_stem()
                .map_or(String::new(), |s| s.to_string_lossy().to_string())
        ),
    }
}

/// A force trace read from `flapsweep trace`'s CSV.
#[derive(Clone, Debug)]
pub struct Trace {
    pub title: String,
    pub phase: Vec<f64>,
    pub phi: Vec<f64>,
    /// (translational, rotational, added mass, total) lift = z components.
    pub lift: [Vec<f64>; 4],
    /// … and drag: the horizontal component against the wing's motion.
    pub drag: [Vec<f64>; 4],
}

impl Trace {
    pub fn load(path: &Path) -> Result<Trace, String> {
        let mut rdr =
            csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(|h| h.split(" [").next().unwrap_or(h).trim().to_string())
            .collect();
        let col = |n: &str| {
            names.iter().position(|x| x == n).ok_or_else(|| {
                format!(
                    "{}: no column `{n}`; a force trace is the CSV that `flapsweep trace` writes",
                    path.display()
                )
            })
        };
        let want = [
            "phase", "phi", "trans_x", "trans_z", "rot_x", "rot_z", "added_x", "added_z",
            "force_x", "force_z",
        ];
        let idx: Vec<usize> = want.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
        let mut cols = vec![vec![]; want.len()];
        for (line, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            for (c, &i) in idx.iter().enumerate() {
                let v: f64 = rec.get(i).unwrap_or("").parse().map_err(|_| {
                    format!(
                        "{} line {}: `{}` is not a number",
                        path.display(),
                        line + 2,
                        want[c]
                    )
                })?;
                cols[c].push(v);
            }
        }
        let n = cols[0].len();
        if n < 3 {
            return Err(format!("{}: fewer than 3 samples", path.display()));
        }
        // Direction of the stroke from φ̇ (central differences, periodic), and which sign of x
        // the wing moves along for φ̇ > 0: the one against which translational drag acts.
        let phi = &cols[1];
        let dphi: Vec<f64> = (0..n)
            .map(|i| phi[(i + 1) % n] - phi[(i + n - 1) % n])
            .collect();
        let corr: f64 = (0..n).map(|i| cols[2][i] * dphi[i]).sum();
        let c = if corr > 0.0 { 1.0 } else { -1.0 };
        let drag = |xc: usize| -> Vec<f64> {
            (0..n)
                .map(|i| c * cols[xc][i] * if dphi[i] >= 0.0 { 1.0 } else { -1.0 })
                .collect()
        };
        Ok(Trace {
            title: spec_title(path),
            phase: cols[0].clone(),
            phi: cols[1].clone(),
            lift: [
                cols[3].clone(),
                cols[5].clone(),
                cols[7].clone(),
                cols[9].clone(),
            ],
            drag: [drag(2), drag(4), drag(6), drag(8)],
        })
    }
}

/// The colours of translational, rotational, added-mass and total force.
const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    BLACK,
];
const NAMES: [&str; 4] = ["translational", "rotational", "added mass", "total"];
const BAND: RGBColor = RGBColor(232, 232, 232);

/// The phases of the half-strokes in which φ decreases (the downstroke, φ > 0 being behind
/// mid-stroke).
fn downstrokes(t: &Trace) -> Vec<(f64, f64)> {
    let n = t.phase.len();
    let mut bands = vec![];
    let mut start = None;
    for i in 0..n {
        let d = t.phi[(i + 1) % n] - t.phi[(i + n - 1) % n];
        match (d < 0.0, start) {
            (true, None) => start = Some(t.phase[i]),
            (false, Some(s)) => {
                bands.push((s, t.phase[i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        bands.push((s, 1.0));
    }
    bands
}

struct Traces<'a>(&'a [Trace]);

impl Figure for Traces<'_> {
    fn size(&self, style: Style) -> (f64, f64) {
        let n = self.0.len() as f64;
        match style {
            Style::Paper if n <= 1.0 => (85.0, 95.0),
            // A double column (174 mm) for two or more traces.
            Style::Paper => (174.0, 95.0),
            Style::Slides => (240.0, 135.0),
        }
    }

    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String> {
        let traces = self.0;
        let title = if traces.len() == 1 {
            traces[0].title.clone()
        } else {
            "Force over the wingbeat by component".to_string()
        };
        let body = title_block(root, pen, &title, "")?;
        let mut entries: Vec<(Mark, String)> = (0..4)
            .map(|k| {
                (
                    Mark::Line(COLOURS[k], if k == 3 { 1.6 } else { 1.0 } * pen.line, false),
                    NAMES[k].to_string(),
                )
            })
            .collect();
        entries.push((Mark::Box(BAND), "downstroke".into()));
        let body = super::legend_row(&body, pen, &entries)?;
        let (llo, lhi) = span_of(
            traces
                .iter()
                .flat_map(|t| t.lift.iter().flatten().copied())
                .chain([0.0]),
            0.06,
        );
        let (dlo, dhi) = span_of(
            traces
                .iter()
                .flat_map(|t| t.drag.iter().flatten().copied())
                .chain([0.0]),
            0.06,
        );
        let cells = body.split_evenly((2, traces.len()));
        for (r, area) in cells.iter().enumerate() {
            let c = r % traces.len();
            let row = r / traces.len();
            let t = &traces[c];
            let (lo, hi, which, q) = if row == 0 {
                (llo, lhi, &t.lift, "lift")
            } else {
                (dlo, dhi, &t.drag, "drag")
            };
            let mut b = ChartBuilder::on(area);
            b.margin_left(pen.px(0.6 * pen.text));
            if traces.len() > 1 && row == 0 {
                b.caption(t.title.clone(), pen.font(pen.text));
            }
            let mut chart = b
                .margin_right(pen.px(0.8 * pen.text))
                .margin_top(pen.px(0.4 * pen.text))
                .x_label_area_size(pen.px(if row == 1 { 2.9 } else { 1.6 } * pen.text))
                .y_label_area_size(pen.px(4.6 * pen.text))
                .build_cartesian_2d(0.0..1.0, lo..hi)
                .map_err(err)?;
            chart
                .draw_series(
                    downstrokes(t)
                        .into_iter()
                        .map(|(a, b)| Rectangle::new([(a, lo), (b, hi)], BAND.filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (1.0, 0.0)],
                    BLACK.mix(0.5).stroke_width(pen.w(0.4 * pen.line)),
                )))
                .map_err(err)?;
            for (k, s) in which.iter().enumerate() {
                let style =
                    COLOURS[k].stroke_width(pen.w(if k == 3 { 1.6 } else { 1.0 } * pen.line));
                chart
                    .draw_series(LineSeries::new(
                        t.phase.iter().copied().zip(s.iter().copied()),
                        style,
                    ))
                    .map_err(err)?;
            }
            let (yl, yf) = AxisText {
                text: q.into(),
                unit: "N".into(),
            }
            .scaled(lo.abs().max(hi.abs()));
            let xl = "time t/T (fraction of the wingbeat)";
            mesh(
                &mut chart,
                pen,
                Some((if row == 1 { xl } else { "" }, 1.0, 1.0)),
                Some((if c == 0 { yl.as_str() } else { "" }, yf, hi - lo)),
                false,
            )?;
        }
        Ok(())
    }
}

/// Draws force traces (one column per trace, lift above drag) to `out` in the default format.
pub fn traces(traces: &[Trace], out: &Path) -> Result<(), String> {
    traces_as(traces, out, &Format::default())
}

/// Draws force traces to `out` in `fmt`.
pub fn traces_as(traces: &[Trace], out: &Path, fmt: &Format) -> Result<(), String> {
    if traces.is_empty() {
        return Err("no trace to plot".into());
    }
    super::save(&Traces(traces), out, fmt)
}

/// The SVG of force traces.
pub fn traces_svg(traces: &[Trace], fmt: &Format) -> Result<String, String> {
    super::to_svg(&Traces(traces), fmt)
}
