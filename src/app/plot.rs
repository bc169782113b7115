//! Figures: heat maps of force maps with contour lines and a colour bar, force traces over the
//! wingbeat by component (SD02 Fig. 3), a reduced sweep's Pareto front and Sobol' indices as
//! bars, as PNG or SVG through the `plotters` crate.
//!
//! Text is drawn with a TrueType font loaded at run time: `$FLAPSWEEP_FONT`, else DejaVu Sans
//! from Debian's `fonts-dejavu-core` (`/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`), else
//! the first of a few other common places. Without a font a figure is an error that says which
//! package to install.
//!
//! Heat maps are drawn from the map's multilinear interpolant on a fine raster (so the colours
//! and the contours are those `table query` answers), linear in both axes; contour lines are
//! marching squares on that raster at eight equally spaced levels, which the colour bar marks.

use crate::reduce::sensitivity::Estimate;
use crate::table::ForceMap;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const FONT_PLACES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers the font as plotters' "sans-serif" once.
pub fn ensure_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let mut places: Vec<PathBuf> = vec![];
        if let Ok(p) = std::env::var("FLAPSWEEP_FONT") {
            places.push(p.into());
        }
        places.extend(FONT_PLACES.iter().map(PathBuf::from));
        for p in &places {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(());
                }
            }
        }
        Err(format!(
            "no TrueType font for the figure's text: install Debian's fonts-dejavu-core (apt-get install fonts-dejavu-core) or set FLAPSWEEP_FONT to a .ttf file (looked in {})",
            places.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        ))
    })
    .clone()
}

/// Viridis, by anchors (close to matplotlib's values at 0, 1/8, …, 1), interpolated linearly.
pub fn viridis(t: f64) -> RGBColor {
    // The last interval is split at 7/8 → (0.478, 0.821, 0.318) for a smoother yellow end.
    const STOPS: [(f64, f64, f64); 10] = [
        (0.267, 0.005, 0.329),
        (0.283, 0.141, 0.458),
        (0.254, 0.265, 0.530),
        (0.207, 0.372, 0.553),
        (0.164, 0.471, 0.558),
        (0.128, 0.567, 0.551),
        (0.135, 0.659, 0.518),
        (0.267, 0.749, 0.441),
        (0.478, 0.821, 0.317),
        (0.993, 0.906, 0.144),
    ];
    let stops = &STOPS;
    let n = STOPS.len();
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (n - 1) as f64;
    let i = (x.floor() as usize).min(n - 2);
    let f = x - i as f64;
    let c = |a: f64, b: f64| ((a + f * (b - a)) * 255.0).round() as u8;
    RGBColor(
        c(stops[i].0, stops[i + 1].0),
        c(stops[i].1, stops[i + 1].1),
        c(stops[i].2, stops[i + 1].2),
    )
}

/// An axis label: "stroke amplitude (deg)" from `stroke_amplitude_deg` and its unit.
pub fn label(name: &str, unit: &str) -> String {
    let mut base = name.to_string();
    for suffix in [
        "_deg_s", "_deg", "_hz", "_m_s", "_kg_m3", "_m2_s", "_v", "_m",
    ] {
        if let Some(s) = base.strip_suffix(suffix) {
            base = s.to_string();
            break;
        }
    }
    let base = base.replace('_', " ");
    let unit = unit.replace("^2", "²").replace("^3", "³");
    if unit.is_empty() {
        base
    } else {
        format!("{base} ({unit})")
    }
}

/// Formats a tick value compactly.
fn tick(v: f64) -> String {
    // Round-off next to zero (a tick at −5.6e−17) is zero.
    if v.abs() < 1e-13 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing the figure: {e:?}")
}

/// What a heat map shows.
pub struct HeatMap<'a> {
    pub map: &'a ForceMap,
    pub x: &'a str,
    pub y: &'a str,
    pub z: &'a str,
    /// Values of the other axes.
    pub at: &'a [(String, f64)],
    pub title: Option<String>,
    /// Contour levels (default: 8 equally spaced).
    pub levels: Option<Vec<f64>>,
}

/// The raster of a heat map: x values, y values, z[j][i] (row j = y).
pub struct Raster {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub z: Vec<Vec<f64>>,
}

impl HeatMap<'_> {
    pub fn raster(&self, n: usize) -> Result<Raster, String> {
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
        let zc = m.column_index(self.z)?;
        let mut at: Vec<(String, f64)> = self
            .at
            .iter()
            .filter(|(n, _)| n != self.x && n != self.y)
            .cloned()
            .collect();
        at.push((self.x.to_string(), m.axes[kx].lo()));
        at.push((self.y.to_string(), m.axes[ky].lo()));
        let base = m.point_from(&at)?;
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

fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    h: &HeatMap,
    r: &Raster,
) -> Result<(), String> {
    let m = h.map;
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let (main, bar) = root.split_horizontally(w as i32 - 150);
    let ax = &m.axes[m.axis_index(h.x)?];
    let ay = &m.axes[m.axis_index(h.y)?];
    let zcol = &m.columns[m.column_index(h.z)?];
    let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in r.z.iter().flatten() {
        zlo = zlo.min(*v);
        zhi = zhi.max(*v);
    }
    if zhi <= zlo {
        zhi = zlo + 1.0;
    }
    let levels = h
        .levels
        .clone()
        .unwrap_or_else(|| (1..9).map(|k| zlo + k as f64 / 9.0 * (zhi - zlo)).collect());
    let mut chart = ChartBuilder::on(&main)
        .caption(
            h.title.clone().unwrap_or_else(|| label(&zcol.0, &zcol.1)),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(ax.lo()..ax.hi(), ay.lo()..ay.hi())
        .map_err(err)?;
    let (nx, ny) = (r.xs.len(), r.ys.len());
    let cell = |v: &[f64], i: usize| -> (f64, f64) {
        let a = if i == 0 {
            v[0]
        } else {
            0.5 * (v[i - 1] + v[i])
        };
        let b = if i + 1 == v.len() {
            v[i]
        } else {
            0.5 * (v[i] + v[i + 1])
        };
        (a, b)
    };
    chart
        .draw_series((0..ny).flat_map(|j| {
            (0..nx).map(move |i| {
                let (x0, x1) = cell(&r.xs, i);
                let (y0, y1) = cell(&r.ys, j);
                Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    viridis((r.z[j][i] - zlo) / (zhi - zlo)).filled(),
                )
            })
        }))
        .map_err(err)?;
    for c in &levels {
        let segs = contour(r, *c);
        chart
            .draw_series(
                segs.into_iter()
                    .map(|s| PathElement::new(vec![s[0], s[1]], BLACK.mix(0.8).stroke_width(1))),
            )
            .map_err(err)?;
    }
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(label(&ax.name, &ax.unit))
        .y_desc(label(&ay.name, &ay.unit))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .axis_desc_style(("sans-serif", 17))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(46)
        .margin_bottom(60)
        .margin_right(8)
        .y_label_area_size(95)
        .build_cartesian_2d(0.0..1.0, zlo..zhi)
        .map_err(err)?;
    let steps = 200;
    cb.draw_series((0..steps).map(|k| {
        let a = zlo + k as f64 / steps as f64 * (zhi - zlo);
        let b = zlo + (k + 1) as f64 / steps as f64 * (zhi - zlo);
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(err)?;
    cb.draw_series(
        levels
            .iter()
            .map(|c| PathElement::new(vec![(0.0, *c), (1.0, *c)], BLACK.stroke_width(1))),
    )
    .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label(&zcol.0, &zcol.1))
        .y_label_formatter(&|v| tick(*v))
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Image kind by extension.
fn kind(out: &Path) -> Result<&'static str, String> {
    figure_kind("--out", out)
}

/// Image kind by extension; a refusal names `flag`, the option that gave the figure's name.
pub fn figure_kind(flag: &str, out: &Path) -> Result<&'static str, String> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok("png"),
        Some("svg") => Ok("svg"),
        _ => Err(format!(
            "{flag} {}: the figure's name must end in .png or .svg",
            out.display()
        )),
    }
}

/// Functions drawing a figure on the PNG and the SVG backend.
type DrawPng<'a> = &'a dyn for<'x> Fn(DrawingArea<BitMapBackend<'x>, Shift>) -> Result<(), String>;
type DrawSvg<'a> = &'a dyn for<'x> Fn(DrawingArea<SVGBackend<'x>, Shift>) -> Result<(), String>;

/// Renders through a temporary file and renames into place, so a failed figure leaves nothing.
fn render(
    out: &Path,
    size: (u32, u32),
    draw_png: DrawPng,
    draw_svg: DrawSvg,
) -> Result<(), String> {
    ensure_font()?;
    let k = kind(out)?;
    let temp = crate::io::temp_path(out);
    let temp = temp.with_extension(k);
    let result = if k == "png" {
        let root = BitMapBackend::new(&temp, size).into_drawing_area();
        draw_png(root)
    } else {
        let root = SVGBackend::new(&temp, size).into_drawing_area();
        draw_svg(root)
    };
    match result.and_then(|_| {
        std::fs::rename(&temp, out).map_err(|e| format!("--out {}: {e}", out.display()))
    }) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

/// Draws a heat map to `out` (.png or .svg).
pub fn heatmap(h: &HeatMap, out: &Path) -> Result<(), String> {
    let svg = kind(out)? == "svg";
    let r = h.raster(if svg { 90 } else { 240 })?;
    render(
        out,
        (900, 700),
        &|root| draw_heatmap(root, h, &r),
        &|root| draw_heatmap(root, h, &r),
    )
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
            title: path
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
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

fn draw_traces<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    traces: &[Trace],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let rows = root.split_evenly((2, traces.len()));
    let names = ["translational", "rotational", "added mass", "total"];
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        BLACK,
    ];
    // One force scale per row, shared by the columns, like SD02 Fig. 3.
    let range = |f: &dyn Fn(&Trace) -> &[Vec<f64>; 4]| {
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for t in traces {
            for s in f(t) {
                for v in s {
                    lo = lo.min(*v);
                    hi = hi.max(*v);
                }
            }
        }
        let pad = 0.08 * (hi - lo).max(1e-300);
        (lo - pad, hi + pad)
    };
    let (llo, lhi) = range(&|t| &t.lift);
    let (dlo, dhi) = range(&|t| &t.drag);
    for (r, area) in rows.iter().enumerate() {
        let c = r % traces.len();
        let row = r / traces.len();
        let t = &traces[c];
        let (lo, hi, which, q) = if row == 0 {
            (llo, lhi, &t.lift, "lift")
        } else {
            (dlo, dhi, &t.drag, "drag")
        };
        let mut chart = ChartBuilder::on(area)
            .caption(
                if row == 0 {
                    t.title.clone()
                } else {
                    String::new()
                },
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(if row == 1 { 44 } else { 20 })
            .y_label_area_size(if c == 0 { 72 } else { 40 })
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(err)?;
        // The half-stroke in which φ decreases (the downstroke, φ > 0 being behind mid-stroke) shaded.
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
        chart
            .draw_series(bands.iter().map(|(a, b)| {
                Rectangle::new([(*a, lo), (*b, hi)], RGBColor(235, 235, 235).filled())
            }))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (1.0, 0.0)],
                BLACK.mix(0.5).stroke_width(1),
            )))
            .map_err(err)?;
        for (k, s) in which.iter().enumerate() {
            let style = colours[k].stroke_width(if k == 3 { 3 } else { 2 });
            let series = chart
                .draw_series(LineSeries::new(
                    t.phase.iter().copied().zip(s.iter().copied()),
                    style,
                ))
                .map_err(err)?;
            if c == 0 && row == 0 {
                series
                    .label(names[k])
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
            }
        }
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(if row == 1 {
                "time (fraction of the wingbeat)"
            } else {
                ""
            })
            .y_desc(if c == 0 {
                format!("{q} (N)")
            } else {
                String::new()
            })
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        if c == 0 && row == 0 {
            legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The legend every figure draws: a white, framed box at `at`, labels `size` px high.
fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
    size: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(at)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", size))
        .draw()
        .map_err(err)
}

/// Draws force traces (one column per trace, lift above drag) to `out`.
pub fn traces(traces: &[Trace], out: &Path) -> Result<(), String> {
    if traces.is_empty() {
        return Err("no trace to plot".into());
    }
    let size = (60 + 480 * traces.len() as u32, 640);
    render(out, size, &|root| draw_traces(root, traces), &|root| {
        draw_traces(root, traces)
    })
}

/// One series of a line chart: (name, points, colour, dashed, markers only).
pub type Series = (String, Vec<(f64, f64)>, RGBColor, bool, bool);

/// Generic line chart: several named (x, y) series, for the reproduced figures.
pub struct Lines<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

/// The x–y chart of [`draw_lines`] and [`draw_front`]: title, labelled axes with [`tick`]
/// labels, and ranges that hold `points` with a margin of `pad` (fractions of each span).
fn xy_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    (title, x_label, y_label): (&str, &str, &str),
    points: impl Iterator<Item = (f64, f64)>,
    (pad_x, pad_y): (f64, f64),
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    root.fill(&WHITE).map_err(err)?;
    let (mut xlo, mut xhi, mut ylo, mut yhi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points {
        xlo = xlo.min(x);
        xhi = xhi.max(x);
        ylo = ylo.min(y);
        yhi = yhi.max(y);
    }
    let px = pad_x * (xhi - xlo).max(1e-300);
    let py = pad_y * (yhi - ylo).max(1e-300);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(xlo - px..xhi + px, ylo - py..yhi + py)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, l: &Lines) -> Result<(), String> {
    let points = l.series.iter().flat_map(|(_, pts, ..)| pts.iter().copied());
    let mut chart = xy_chart(&root, (l.title, l.x_label, l.y_label), points, (0.03, 0.06))?;
    for (name, pts, colour, dashed, markers) in &l.series {
        let colour = *colour;
        let s = if *markers {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))
                .map_err(err)?
        } else if *dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    8,
                    5,
                    colour.stroke_width(2),
                ))
                .map_err(err)?
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(err)?
        };
        if !name.is_empty() {
            let m = *markers;
            s.label(name.clone()).legend(move |(x, y)| {
                if m {
                    PathElement::new(vec![(x + 8, y), (x + 10, y)], colour.stroke_width(6))
                } else {
                    PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                }
            });
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
    root.present().map_err(err)?;
    Ok(())
}

fn draw_stacked<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Lines],
) -> Result<(), String> {
    for (area, l) in root.split_evenly((panels.len(), 1)).into_iter().zip(panels) {
        draw_lines(area, l)?;
    }
    Ok(())
}

/// Draws line charts stacked top to bottom to `out` (the panels of `fit --plot`).
pub fn stacked(panels: &[Lines], out: &Path) -> Result<(), String> {
    let size = (900, 300 * panels.len().max(1) as u32);
    render(out, size, &|root| draw_stacked(root, panels), &|root| {
        draw_stacked(root, panels)
    })
}

/// Draws a line chart to `out`.
pub fn lines(l: &Lines, out: &Path) -> Result<(), String> {
    render(out, (900, 620), &|root| draw_lines(root, l), &|root| {
        draw_lines(root, l)
    })
}

/// A 2-objective Pareto front (red, joined) over the sample it was chosen from (grey, in the
/// legend as `sample_label`; none drawn when empty), as (x, y) points.
pub struct Front<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub front: &'a [(f64, f64)],
    pub sample: &'a [(f64, f64)],
    pub sample_label: &'a str,
}

fn draw_front<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Front) -> Result<(), String> {
    let points = f.sample.iter().chain(f.front).copied();
    let mut chart = xy_chart(&root, (f.title, f.x_label, f.y_label), points, (0.03, 0.05))?;
    let grey = RGBColor(175, 175, 175);
    if !f.sample.is_empty() {
        chart
            .draw_series(f.sample.iter().map(|p| Circle::new(*p, 2, grey.filled())))
            .map_err(err)?
            .label(f.sample_label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, grey.filled()));
    }
    let red = RGBColor(200, 30, 30);
    let mut line = f.front.to_vec();
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(line, red.stroke_width(2)))
        .map_err(err)?;
    chart
        .draw_series(f.front.iter().map(|p| Circle::new(*p, 4, red.filled())))
        .map_err(err)?
        .label("Pareto front")
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, red.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Draws a Pareto front over its sample to `out` (.png or .svg).
pub fn front(f: &Front, out: &Path) -> Result<(), String> {
    render(out, (900, 620), &|root| draw_front(root, f), &|root| {
        draw_front(root, f)
    })
}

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
        tick(*v)
    }
}

fn draw_sobol<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    b: &SobolBars,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(b.title, ("sans-serif", 20)).map_err(err)?;
    let d = b.parameters.len();
    let areas = root.split_evenly((b.panels.len(), 1));
    for (area, p) in areas.iter().zip(b.panels) {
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
        let mut chart = ChartBuilder::on(area)
            .caption(p.output, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(Slots((0.0..d as f64).into(), d), lo - pad..hi + pad)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(225, 225, 225))
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                b.parameters.get(i).map_or(String::new(), |n| n.to_string())
            })
            .x_label_style(("sans-serif", 12))
            .y_desc("Sobol' index")
            .draw()
            .map_err(err)?;
        for (k, (est, colour, name)) in [(p.first, S1_COLOUR, "S1"), (p.total, ST_COLOUR, "ST")]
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
                .map_err(err)?
                .label(name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                });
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
                        .map(|pts| PathElement::new(pts, BLACK.stroke_width(1))),
                )
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (d as f64, 0.0)],
                BLACK.mix(0.6),
            )))
            .map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draws Sobol' indices as bars with their 95 % intervals to `out` (.png or .svg); `flag` names
/// the option that gave `out`, for a refused name.
pub fn sobol(b: &SobolBars, out: &Path, flag: &str) -> Result<(), String> {
    figure_kind(flag, out)?;
    let height = 70 + 300 * b.panels.len().max(1) as u32;
    render(out, (900, height), &|root| draw_sobol(root, b), &|root| {
        draw_sobol(root, b)
    })
}

// ---------------------------------------------------------------------------------------------
// The `flapsweep plot` command.

/// At most this many kept rows are drawn under a front (every k-th row beyond it).
const MAX_SAMPLE: usize = 20_000;

/// A CSV opened past its header, the header's names without their ` [unit]`, and its labels.
type CsvHead = (csv::Reader<std::fs::File>, Vec<String>, Vec<String>);

/// Opens a CSV and reads its header.
fn csv_header(path: &Path) -> Result<CsvHead, String> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let labels: Vec<String> = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let names = labels
        .iter()
        .map(|h| h.split(" [").next().unwrap_or(h).trim().to_string())
        .collect();
    Ok((rdr, names, labels))
}

/// Whether a CSV is a reduced sweep's `pareto.csv`: it has `max:`/`min:` objective columns.
fn is_front_csv(path: &Path) -> bool {
    csv_header(path).is_ok_and(|(_, names, _)| names.iter().any(|n| objective(n).is_some()))
}

/// `max:EXPR` / `min:EXPR` as (maximize, EXPR).
fn objective(column: &str) -> Option<(bool, &str)> {
    column
        .strip_prefix("max:")
        .map(|e| (true, e))
        .or_else(|| column.strip_prefix("min:").map(|e| (false, e)))
}

/// The rows of a CSV as numbers, each line's error naming the file and line.
fn csv_rows(
    mut rdr: csv::Reader<std::fs::File>,
    path: &Path,
    mut each: impl FnMut(&[f64]),
) -> Result<(), String> {
    let mut row = Vec::new();
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        row.clear();
        for (c, f) in rec.iter().enumerate() {
            row.push(f.trim().parse::<f64>().map_err(|_| {
                format!(
                    "{} line {}, column {}: `{f}` is not a number",
                    path.display(),
                    line + 2,
                    c + 1
                )
            })?);
        }
        each(&row);
    }
    Ok(())
}

/// `flapsweep plot pareto.csv`: the 2-objective front of a reduced sweep, over the kept rows it
/// was chosen from when the sweep had `--keep` (`kept.csv`, beside it), else alone.
fn plot_front(a: &PlotArgs) -> Result<(), String> {
    let path = &a.input[0];
    if a.input.len() != 1 || a.z.is_some() || !a.at.is_empty() {
        return Err(format!(
            "{}: a front takes one pareto.csv and --x/--y (its objectives); --z and --at are for a heat map",
            path.display()
        ));
    }
    let (rdr, names, labels) = csv_header(path)?;
    let objectives: Vec<usize> = (0..names.len())
        .filter(|&c| objective(&names[c]).is_some())
        .collect();
    let listed = || {
        objectives
            .iter()
            .map(|&c| names[c].as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if objectives.len() != 2 {
        return Err(format!(
            "{}: a front of {} objectives ({}); plot draws 2-objective fronts (sweep with --pareto \"max:a,min:b\")",
            path.display(),
            objectives.len(),
            listed()
        ));
    }
    // --x/--y: an objective as in the header (`max:lift_mean`) or its expression (`lift_mean`).
    let pick = |flag: &str, given: &Option<String>, default: usize| -> Result<usize, String> {
        let Some(g) = given else {
            return Ok(objectives[default]);
        };
        objectives
            .iter()
            .copied()
            .find(|&c| names[c] == g.trim() || objective(&names[c]).unwrap().1 == g.trim())
            .ok_or_else(|| {
                format!(
                    "{flag} {g}: not an objective of {}; its objectives are {}",
                    path.display(),
                    listed()
                )
            })
    };
    let (xc, yc) = (pick("--x", &a.x, 0)?, pick("--y", &a.y, 1)?);
    if xc == yc {
        return Err(format!(
            "--x and --y both name {}; give the two objectives",
            names[xc]
        ));
    }
    // An axis label: a column's label with its unit when the objective is one column.
    let axis = |c: usize| {
        let (max, e) = objective(&names[c]).unwrap();
        let base = names
            .iter()
            .position(|n| n == e)
            .map_or(e.to_string(), |k| {
                let unit = labels[k]
                    .split_once(" [")
                    .map_or("", |(_, u)| u.trim_end_matches(']'));
                label(e, unit)
            });
        format!("{base}, {}", if max { "maximized" } else { "minimized" })
    };
    let mut front = Vec::new();
    csv_rows(rdr, path, |r| front.push((r[xc], r[yc])))?;
    if front.is_empty() {
        return Err(format!("{}: the front has no points", path.display()));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let (sample, note) = kept_sample(
        dir,
        &[
            objective(&names[xc]).unwrap().1,
            objective(&names[yc]).unwrap().1,
        ],
    )?;
    let sample_label = format!("kept designs ({note})");
    let title = a.title.clone().unwrap_or_else(|| {
        format!(
            "Pareto front: {} against {} ({} points)",
            names[yc],
            names[xc],
            front.len()
        )
    });
    self::front(
        &Front {
            title: &title,
            x_label: &axis(xc),
            y_label: &axis(yc),
            front: &front,
            sample: &sample,
            sample_label: &sample_label,
        },
        &a.out,
    )?;
    if sample.is_empty() {
        println!("the front alone: {note}");
    } else {
        println!("over {note} of {}", dir.join("kept.csv").display());
    }
    Ok(())
}

/// The objectives `exprs` on the kept rows of the reduced sweep in `dir`, at most
/// [`MAX_SAMPLE`] of them, and a note saying what was drawn. Empty, with the reason, when the
/// sweep had no `--keep` (then no rows but the front's are stored).
fn kept_sample(dir: &Path, exprs: &[&str]) -> Result<(Vec<(f64, f64)>, String), String> {
    let kept = dir.join("kept.csv");
    let record = dir.join("reductions.json");
    let keep: Option<serde_json::Value> = std::fs::read_to_string(&record)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .map(|js| js["request"]["keep"].clone())
        .filter(|k| !k.is_null());
    let (Some(_), true) = (&keep, kept.is_file()) else {
        return Ok((
            vec![],
            format!(
                "{} holds no kept rows from this run (kept.csv and reductions.json with a --keep); a sweep stores the rows a front is chosen from only with --keep",
                dir.display()
            ),
        ));
    };
    let (rdr, names, _) = csv_header(&kept)?;
    let compiled = exprs
        .iter()
        .map(|e| {
            crate::reduce::expr::Expr::compile(e, &names, crate::reduce::expr::Type::Number)
                .map_err(|m| format!("{}: objective `{e}`: {m}", kept.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut all = Vec::new();
    csv_rows(rdr, &kept, |r| {
        let p = (compiled[0].eval(r), compiled[1].eval(r));
        if p.0.is_finite() && p.1.is_finite() {
            all.push(p);
        }
    })?;
    let n = all.len();
    let step = n.div_ceil(MAX_SAMPLE).max(1);
    let sample: Vec<(f64, f64)> = all.into_iter().step_by(step).collect();
    let note = if step > 1 {
        format!("every {step}th of {n} kept rows")
    } else {
        format!("all {n} kept rows")
    };
    Ok((sample, note))
}

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
flapsweep plot map.npy --x stroke_amplitude_deg --y alpha_mid_deg --z lift_mean --out lift.png\n  \
flapsweep plot hover.csv --out trace.svg\n  \
flapsweep plot answers/pareto.csv --x min:power_mean --y max:lift_mean --out front.png\n\n\
A pareto.csv (from `sweep --pareto` with two objectives) is drawn as the front in red over the \
designs it was chosen from in grey. Only the kept rows are stored with the front: when the \
sweep had --keep, its kept.csv beside pareto.csv is that sample (at most 20,000 of its rows are \
drawn); without --keep no dominated designs are stored and the front is drawn alone.")]
pub struct PlotArgs {
    /// A force map (.npy + .json, or a .zarr store, from `sweep`) for a heat map; one or more traces (.csv from
    /// `trace`) for force traces by component; or a reduced sweep's pareto.csv for its front.
    #[arg(required = true)]
    pub input: Vec<PathBuf>,
    /// Heat map: the axis along x. Front: the objective along x, as in pareto.csv's header
    /// (`min:power_mean`) or without its `max:`/`min:` (default: the first objective).
    #[arg(long)]
    pub x: Option<String>,
    /// Heat map: the axis along y. Front: the objective along y (default: the second).
    #[arg(long)]
    pub y: Option<String>,
    /// Heat map: the quantity shown in colour (e.g. lift_mean).
    #[arg(long)]
    pub z: Option<String>,
    /// Heat map: values of the map's other axes, `name=value,…`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub at: Vec<String>,
    /// The figure's title.
    #[arg(long)]
    pub title: Option<String>,
    /// The figure: .png or .svg.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: PlotArgs) -> Result<(), String> {
    kind(&a.out)?;
    if is_front_csv(&a.input[0]) {
        plot_front(&a)?;
        println!("wrote {}", a.out.display());
        return Ok(());
    }
    let is_map = crate::io::zarr::is_store(&a.input[0])
        || a.input[0]
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_map {
        if a.input.len() != 1 {
            return Err("a heat map takes one force map".into());
        }
        let (Some(x), Some(y), Some(z)) = (&a.x, &a.y, &a.z) else {
            return Err("a heat map needs --x AXIS --y AXIS --z QUANTITY".into());
        };
        let map = ForceMap::load(&a.input[0])?;
        let at = crate::table::parse_assignments("--at", &a.at, Some(&map))?;
        heatmap(
            &HeatMap {
                map: &map,
                x,
                y,
                z,
                at: &at,
                title: a.title.clone(),
                levels: None,
            },
            &a.out,
        )?;
    } else {
        let mut ts = a
            .input
            .iter()
            .map(|p| Trace::load(p))
            .collect::<Result<Vec<_>, _>>()?;
        if let (Some(t), 1) = (&a.title, ts.len()) {
            ts[0].title = t.clone();
        }
        traces(&ts, &a.out)?;
    }
    println!("wrote {}", a.out.display());
    Ok(())
}
