//! Figures: heat maps of force maps ([`heatmap`]), force traces over the wingbeat by component
//! ([`trace`], SD02 Fig. 3), line charts of the reproduced figures and of `fit --plot`
//! ([`lines`]), a reduced sweep's Pareto front ([`front`]) and Sobol' indices as bars
//! ([`bars`]); the `flapsweep plot` command ([`command`]).
//!
//! One pipeline for every figure: the drawing is laid out once by `plotters` onto its SVG
//! backend (text as text, lines as polylines, a heat map as one embedded image), in units of
//! 0.1 pt on a canvas of the figure's physical size; [`save`] writes that SVG as it is, renders
//! it to PNG with resvg (tiny-skia: anti-aliased, text shaped and kerned by rustybuzz) at
//! `--dpi`, or converts it to PDF with svg2pdf (vector, the font embedded) — the same tree for
//! both. Sizes are in millimetres (`--size 85x60`, or inches: `3.35x2.4in`); the default is a
//! single journal column, 85 mm wide, at 300 dpi.
//!
//! Text is set in a TrueType font loaded at run time: `$FLAPSWEEP_FONT`, else DejaVu Sans from
//! Debian's `fonts-dejavu-core` (`/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`), else the
//! first of a few other common places. Without a font a figure is an error that says which
//! package to install. Labels come from the label table ([`crate::core::labels`]): the papers'
//! symbols, with `_{…}` set as a subscript.

pub mod bars;
pub mod command;
pub mod front;
pub mod heatmap;
pub mod lines;
pub mod trace;

pub use bars::{sobol, SobolBars, SobolPanel};
pub use command::{run, PlotArgs};
pub use front::{front, Front};
pub use heatmap::{contour, heatmap, heatmap_as, HeatMap, Raster};
pub use lines::lines_as;
pub use lines::{lines, stacked, stacked_as, Lines, Series};
pub use trace::{traces, traces_as, Trace};

use plotters::coord::Shift;
use plotters::prelude::*;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const FONT_PLACES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Loads the font once and registers it as plotters' "sans-serif" (plotters measures text with
/// it to lay out the figure; resvg and svg2pdf set the text with the same file).
pub fn ensure_font() -> Result<&'static [u8], String> {
    static DONE: OnceLock<Result<&'static [u8], String>> = OnceLock::new();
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
                    return Ok(bytes);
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

/// The look of a figure: text sizes and line widths for a printed page or for slides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Style {
    /// A journal figure: 7 pt text, 0.8 pt lines, 85 mm (one column) wide by default.
    #[default]
    Paper,
    /// A slide: 16 pt text, 2 pt lines, 240 × 135 mm (16:9) by default.
    Slides,
}

/// How a figure is written: its size (default: by style and figure kind), the PNG's
/// resolution and the style.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Format {
    /// Width and height in millimetres.
    pub size_mm: Option<(f64, f64)>,
    /// Pixels per inch of a PNG.
    pub dpi: f64,
    pub style: Style,
}

impl Default for Format {
    fn default() -> Self {
        Format {
            size_mm: None,
            dpi: 300.0,
            style: Style::Paper,
        }
    }
}

/// The figure options every command that draws takes.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct FigureArgs {
    /// The figure's size, WIDTHxHEIGHT in millimetres (`85x60`) or in inches with `in`
    /// (`3.35x2.4in`). Default: 85 mm wide (one journal column) for --style paper, 240 mm for
    /// slides, the height by the figure's kind.
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Resolution of a PNG, pixels per inch (default 300; SVG and PDF are vector).
    #[arg(long, value_name = "DPI")]
    pub dpi: Option<f64>,
    /// paper (7 pt text, 0.8 pt lines) or slides (16 pt text, 2 pt lines).
    #[arg(long, value_enum, default_value_t = Style::Paper)]
    pub style: Style,
}

impl FigureArgs {
    pub fn format(&self) -> Result<Format, String> {
        let dpi = self.dpi.unwrap_or(300.0);
        if !(30.0..=2400.0).contains(&dpi) {
            return Err(format!("--dpi {dpi}: must be 30 … 2400"));
        }
        let size_mm = self.size.as_deref().map(parse_size).transpose()?;
        Ok(Format {
            size_mm,
            dpi,
            style: self.style,
        })
    }
}

/// `85x60` (mm), `85x60mm` or `3.35x2.4in` as millimetres, each side 20 … 1000 mm.
pub fn parse_size(s: &str) -> Result<(f64, f64), String> {
    let t = s.trim().to_ascii_lowercase();
    let (body, per) = if let Some(b) = t.strip_suffix("in") {
        (b, 25.4)
    } else {
        (t.strip_suffix("mm").unwrap_or(&t), 1.0)
    };
    let bad = || {
        format!("--size {s}: give WIDTHxHEIGHT in millimetres (85x60) or inches (3.35x2.4in), each side 20 … 1000 mm")
    };
    let (w, h) = body.split_once(['x', '×']).ok_or_else(bad)?;
    let w: f64 = w.trim().parse().map_err(|_| bad())?;
    let h: f64 = h.trim().parse().map_err(|_| bad())?;
    let (w, h) = (w * per, h * per);
    if !(20.0..=1000.0).contains(&w) || !(20.0..=1000.0).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Drawing units per point: the SVG's user unit is 0.1 pt, so that plotters' integer
/// coordinates place lines to 1/720 inch.
pub const UNITS_PER_PT: f64 = 10.0;

/// Sizes of a style, in points, and the images a figure embeds (each drawn first as a
/// placeholder rectangle of a colour of its own, replaced by the image in [`save`]).
pub struct Pen {
    /// Body text (axis labels, legend).
    pub text: f64,
    /// Tick labels, subtitles.
    pub small: f64,
    /// The title.
    pub title: f64,
    /// Data lines.
    pub line: f64,
    pub style: Style,
    images: RefCell<Vec<Image>>,
}

/// An image embedded in the figure: its PNG bytes, width and height in pixels.
struct Image {
    png: Vec<u8>,
}

impl Pen {
    fn new(style: Style) -> Pen {
        let (text, small, title, line) = match style {
            Style::Paper => (7.0, 6.0, 8.0, 0.8),
            Style::Slides => (16.0, 14.0, 20.0, 2.0),
        };
        Pen {
            text,
            small,
            title,
            line,
            style,
            images: RefCell::new(vec![]),
        }
    }

    /// Points to drawing units.
    pub fn px(&self, pt: f64) -> i32 {
        (pt * UNITS_PER_PT).round() as i32
    }

    /// A line width in drawing units.
    pub fn w(&self, pt: f64) -> u32 {
        (pt * UNITS_PER_PT).round().max(1.0) as u32
    }

    /// The sans-serif font at `pt` points (plotters' size is the SVG font size × 1.24).
    pub fn font(&self, pt: f64) -> FontDesc<'static> {
        ("sans-serif", pt * UNITS_PER_PT * 1.24).into_font()
    }

    /// The fill colour of the placeholder of the next image, which is `png`.
    pub fn image(&self, png: Vec<u8>) -> RGBColor {
        let mut v = self.images.borrow_mut();
        v.push(Image { png });
        let k = v.len() - 1;
        RGBColor(1, 2, k as u8)
    }
}

/// One kind of figure: its default size and how it is drawn.
pub trait Figure {
    /// (width, height) in millimetres for `style`.
    fn size(&self, style: Style) -> (f64, f64);
    /// Draws on the whole canvas.
    fn draw(&self, root: &Area, pen: &Pen) -> Result<(), String>;
}

/// The canvas a figure is drawn on.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The width of a single journal column and of a slide, mm.
pub fn default_width(style: Style) -> f64 {
    match style {
        Style::Paper => 85.0,
        Style::Slides => 240.0,
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing the figure: {e:?}")
}

/// What a figure file is, by its name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Png,
    Svg,
    Pdf,
}

/// Image kind by extension; a refusal names `flag`, the option that gave the figure's name.
pub fn figure_kind(flag: &str, out: &Path) -> Result<Kind, String> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Kind::Png),
        Some("svg") => Ok(Kind::Svg),
        Some("pdf") => Ok(Kind::Pdf),
        _ => Err(format!(
            "{flag} {}: the figure's name must end in .png, .svg or .pdf",
            out.display()
        )),
    }
}

/// The figure as SVG text: laid out by plotters, then finished (physical size, subscripts,
/// embedded images, round joins).
pub fn to_svg(fig: &dyn Figure, fmt: &Format) -> Result<String, String> {
    ensure_font()?;
    let (wmm, hmm) = fmt.size_mm.unwrap_or_else(|| fig.size(fmt.style));
    let units = |mm: f64| (mm / 25.4 * 72.0 * UNITS_PER_PT).round() as u32;
    let (w, h) = (units(wmm), units(hmm));
    let pen = Pen::new(fmt.style);
    let mut raw = String::new();
    {
        let root = SVGBackend::with_string(&mut raw, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root, &pen)?;
        root.present().map_err(err)?;
    }
    let svg = finish_svg(&raw, (wmm, hmm), &pen.images.borrow());
    Ok(svg)
}

/// Physical size on the root element, `_{…}` as subscripts, placeholders as images.
fn finish_svg(raw: &str, (wmm, hmm): (f64, f64), images: &[Image]) -> String {
    let mut s =
        String::with_capacity(raw.len() + images.iter().map(|i| i.png.len() * 2).sum::<usize>());
    let mut rest = raw;
    // The root element: width and height in mm (plotters wrote them in user units).
    if let Some(i) = rest.find("<svg ") {
        let end = rest[i..].find('>').map_or(rest.len(), |e| i + e);
        let tag = &rest[i..end];
        let vb = tag
            .split("viewBox=\"")
            .nth(1)
            .and_then(|t| t.split('"').next())
            .unwrap_or("0 0 1 1");
        s.push_str(&rest[..i]);
        s.push_str(&format!(
            "<svg width=\"{wmm:.2}mm\" height=\"{hmm:.2}mm\" viewBox=\"{vb}\" xmlns=\"http://www.w3.org/2000/svg\" font-family=\"sans-serif\""
        ));
        rest = &rest[end..];
    }
    for line in rest.split_inclusive('\n') {
        if line.starts_with("<rect ") && line.contains("fill=\"#0102") {
            if let Some(img) = image_element(line, images) {
                s.push_str(&img);
                continue;
            }
        }
        if let Some(l) = line.strip_prefix("<polyline ") {
            s.push_str("<polyline stroke-linejoin=\"round\" stroke-linecap=\"round\" ");
            s.push_str(l);
            continue;
        }
        s.push_str(line);
    }
    subscripts(&s)
}

/// The `<image>` that replaces a placeholder rectangle.
fn image_element(rect: &str, images: &[Image]) -> Option<String> {
    let attr = |name: &str| -> Option<&str> {
        rect.split(&format!(" {name}=\"")).nth(1)?.split('"').next()
    };
    let fill = attr("fill")?;
    let k = usize::from_str_radix(fill.get(5..7)?, 16).ok()?;
    let img = images.get(k)?;
    Some(format!(
        "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" href=\"data:image/png;base64,{}\"/>\n",
        attr("x")?,
        attr("y")?,
        attr("width")?,
        attr("height")?,
        base64(&img.png)
    ))
}

/// Standard base64 (RFC 4648) with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// `_{…}` in the text of `<text>` elements as a subscript `<tspan>` at 70 % of the text's size.
fn subscripts(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len());
    let mut size = "10".to_string();
    for line in svg.split_inclusive('\n') {
        if line.starts_with("<text ") {
            if let Some(v) = line
                .split(" font-size=\"")
                .nth(1)
                .and_then(|t| t.split('"').next())
            {
                size = v.to_string();
            }
            out.push_str(line);
            continue;
        }
        if !line.contains("_{") || line.starts_with('<') {
            out.push_str(line);
            continue;
        }
        let sub = size.parse::<f64>().unwrap_or(10.0) * 0.7;
        let mut rest = line;
        while let Some(i) = rest.find("_{") {
            out.push_str(&rest[..i]);
            let after = &rest[i + 2..];
            let j = after.find('}').unwrap_or(after.len());
            out.push_str(&format!(
                "<tspan baseline-shift=\"sub\" font-size=\"{sub:.1}\">{}</tspan>",
                &after[..j]
            ));
            rest = after.get(j + 1..).unwrap_or("");
        }
        out.push_str(rest);
    }
    out
}

/// The usvg options: the figure's font as the sans-serif family, 72 user units per inch of
/// the root's physical size (so 1 mm in the SVG is 1 mm in the PDF).
pub fn usvg_options() -> Result<usvg::Options<'static>, String> {
    let bytes = ensure_font()?;
    let mut opt = usvg::Options {
        dpi: 72.0,
        ..Default::default()
    };
    let db = opt.fontdb_mut();
    db.load_font_data(bytes.to_vec());
    let family = db
        .faces()
        .next()
        .and_then(|f| f.families.first().map(|(n, _)| n.clone()))
        .ok_or("the figure's font holds no face")?;
    db.set_sans_serif_family(family.clone());
    opt.font_family = family;
    Ok(opt)
}

/// The SVG parsed as resvg and svg2pdf see it.
pub fn parse_svg(svg: &str) -> Result<usvg::Tree, String> {
    usvg::Tree::from_str(svg, &usvg_options()?).map_err(|e| format!("the figure's SVG: {e}"))
}

/// The figure rendered to PNG bytes at `dpi`.
pub fn png_of(tree: &usvg::Tree, dpi: f64) -> Result<Vec<u8>, String> {
    // The tree's size is in points (72 per inch, [`usvg_options`]).
    let scale = (dpi / 72.0) as f32;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).round() as u32,
        (size.height() * scale).round() as u32,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w.max(1), h.max(1))
        .ok_or_else(|| format!("a figure of {w} × {h} pixels"))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("encoding the PNG: {e}"))
}

/// The figure as a one-page PDF of its physical size, text as text with the font embedded.
pub fn pdf_of(tree: &usvg::Tree) -> Result<Vec<u8>, String> {
    svg2pdf::to_pdf(
        tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions::default(),
    )
    .map_err(|e| format!("writing the PDF: {e:?}"))
}

/// Writes `fig` to `out` (.png, .svg or .pdf by extension) through a temporary file renamed
/// into place, so a failed figure leaves nothing; `flag` names the option that gave `out`.
pub fn save_as(fig: &dyn Figure, out: &Path, fmt: &Format, flag: &str) -> Result<(), String> {
    let kind = figure_kind(flag, out)?;
    let svg = to_svg(fig, fmt)?;
    let bytes = match kind {
        Kind::Svg => svg.into_bytes(),
        Kind::Png => png_of(&parse_svg(&svg)?, fmt.dpi)?,
        Kind::Pdf => pdf_of(&parse_svg(&svg)?)?,
    };
    let temp = crate::io::temp_path(out);
    let result = std::fs::write(&temp, &bytes)
        .and_then(|_| std::fs::rename(&temp, out))
        .map_err(|e| format!("{flag} {}: {e}", out.display()));
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}

/// [`save_as`] with `--out` as the flag.
pub fn save(fig: &dyn Figure, out: &Path, fmt: &Format) -> Result<(), String> {
    save_as(fig, out, fmt, "--out")
}

// ---------------------------------------------------------------------------------------------
// Shared drawing pieces.

/// Viridis, by anchors (close to matplotlib's values at 0, 1/8, …, 1), interpolated linearly.
pub fn viridis(t: f64) -> RGBColor {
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
        c(STOPS[i].0, STOPS[i + 1].0),
        c(STOPS[i].1, STOPS[i + 1].1),
        c(STOPS[i].2, STOPS[i + 1].2),
    )
}

/// A round step near `span / n`: 1, 2, 2.5 or 5 × 10^k.
pub fn nice_step(span: f64, n: usize) -> f64 {
    let raw = (span / n.max(1) as f64).abs().max(1e-300);
    let p = 10f64.powf(raw.log10().floor());
    let f = raw / p;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * p
}

/// `k` steps of a [`nice_step`] `step` as the double nearest the decimal it names (3 × 0.2 is
/// 0.6, not 0.6000000000000001): the step is s·10^e with s a whole number of two digits.
fn times_step(k: i64, step: f64) -> f64 {
    let e = step.log10().floor() as i32 - 1;
    let s = (step / 10f64.powi(e)).round();
    let n = k as f64 * s;
    if e >= 0 {
        n * 10f64.powi(e)
    } else {
        n / 10f64.powi(-e)
    }
}

/// Round levels strictly inside (lo, hi), about `n` of them.
pub fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return vec![];
    }
    let step = nice_step(hi - lo, n + 1);
    let mut k = (lo / step).floor() as i64 + 1;
    let mut out = vec![];
    while (k as f64) * step < hi && out.len() < 4 * n + 4 {
        let v = times_step(k, step);
        if v > lo {
            out.push(if v.abs() < 1e-9 * step { 0.0 } else { v });
        }
        k += 1;
    }
    out
}

/// `deg` → `°`, `m^2/s` → `m²/s`.
pub fn unit_text(unit: &str) -> String {
    let u = unit.replace("^2", "²").replace("^3", "³");
    match u.as_str() {
        "deg" => "°".into(),
        _ => u.replace("deg", "°"),
    }
}

/// An axis's text: what it shows (a plain name and the papers' symbol) and its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisText {
    pub text: String,
    pub unit: String,
}

impl AxisText {
    /// From the label table for a parameter or quantity name; else the name in words with
    /// `unit`.
    pub fn of(name: &str, unit: &str) -> AxisText {
        match crate::core::labels::of(name) {
            Some(l) if l.symbol.is_empty() => AxisText {
                text: l.name,
                unit: l.unit.into(),
            },
            Some(l) => AxisText {
                text: format!("{} {}", l.name, l.symbol),
                unit: l.unit.into(),
            },
            None => AxisText {
                text: name.replace('_', " "),
                unit: unit.into(),
            },
        }
    }

    /// The symbol alone (a legend or a subtitle), else the text.
    pub fn symbol_of(name: &str) -> String {
        match crate::core::labels::of(name) {
            Some(l) if !l.symbol.is_empty() => l.symbol.to_string(),
            _ => name.replace('_', " "),
        }
    }

    /// From a written label, `lift (N)`: the unit is the last parenthesis.
    pub fn parse(label: &str) -> AxisText {
        let t = label.trim_end();
        if let (Some(i), true) = (t.rfind(" ("), t.ends_with(')')) {
            return AxisText {
                text: t[..i].to_string(),
                unit: t[i + 2..t.len() - 1].to_string(),
            };
        }
        AxisText {
            text: t.to_string(),
            unit: String::new(),
        }
    }

    /// The label over values up to `max_abs`, and the factor the ticks are multiplied by: an SI
    /// prefix on a unit that takes one (`12 µN` reads `12` on an axis in µN), else ×10ⁿ when
    /// the numbers would need an exponent.
    pub fn scaled(&self, max_abs: f64) -> (String, f64) {
        const PREFIXED: &[&str] = &["N", "N m", "W", "m", "V", "Hz", "m/s", "s", "J"];
        let e = if max_abs > 0.0 && max_abs.is_finite() {
            max_abs.log10().floor() as i32
        } else {
            0
        };
        let unit = unit_text(&self.unit);
        if PREFIXED.contains(&self.unit.as_str()) {
            let e3 = (e.div_euclid(3) * 3).clamp(-12, 9);
            let prefix = match e3 {
                -12 => "p",
                -9 => "n",
                -6 => "µ",
                -3 => "m",
                3 => "k",
                6 => "M",
                9 => "G",
                _ => "",
            };
            return (format!("{} ({prefix}{unit})", self.text), 10f64.powi(-e3));
        }
        let (factor, times) = if (-3..5).contains(&e) {
            (1.0, String::new())
        } else {
            (10f64.powi(-e), format!("×10{}", superscript(e)))
        };
        let inside = [times, unit]
            .into_iter()
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        if inside.is_empty() {
            (self.text.clone(), factor)
        } else {
            (format!("{} ({inside})", self.text), factor)
        }
    }
}

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// A tick's text: `v` (already scaled) to the digits its axis's `span` needs, with a true
/// minus sign and no trailing zeros.
pub fn tick(v: f64, span: f64) -> String {
    let step = nice_step(span.abs(), 5);
    if v.abs() < 1e-9 * step.max(1e-300) {
        return "0".into();
    }
    let decimals = (-(step.log10().floor()) as i32 + 1).clamp(0, 8) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// Text broken into lines no wider than `width` drawing units, at spaces.
pub fn wrap(root: &Area, text: &str, font: &FontDesc, width: i32) -> Vec<String> {
    let style: TextStyle = font.clone().into();
    let fits = |s: &str| {
        root.estimate_text_size(s, &style)
            .map_or(true, |(w, _)| w as i32 <= width)
    };
    let mut lines: Vec<String> = vec![];
    for para in text.split('\n') {
        let mut cur = String::new();
        for word in para.split(' ') {
            let trial = if cur.is_empty() {
                word.to_string()
            } else {
                format!("{cur} {word}")
            };
            if fits(&trial) || cur.is_empty() {
                cur = trial;
            } else {
                lines.push(std::mem::replace(&mut cur, word.to_string()));
            }
        }
        lines.push(cur);
    }
    lines
}

/// Draws a title (and smaller subtitle lines) centred at the top of `root`, wrapped to its
/// width; returns the area below.
pub fn title_block<'a>(
    root: &Area<'a>,
    pen: &Pen,
    title: &str,
    subtitle: &str,
) -> Result<Area<'a>, String> {
    let (w, _) = root.dim_in_pixel();
    let width = w as i32 - 2 * pen.px(pen.text);
    let mut y = pen.px(0.5 * pen.text);
    let draw = |text: &str, pt: f64, y: &mut i32| -> Result<(), String> {
        let font = pen.font(pt);
        for line in wrap(root, text, &font, width) {
            if line.is_empty() {
                continue;
            }
            let style = font
                .clone()
                .color(&BLACK)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Top,
                ));
            root.draw(&Text::new(line, (w as i32 / 2, *y), style))
                .map_err(err)?;
            *y += pen.px(1.25 * pt);
        }
        Ok(())
    };
    if !title.is_empty() {
        draw(title, pen.title, &mut y)?;
    }
    if !subtitle.is_empty() {
        y += pen.px(0.15 * pen.small);
        draw(subtitle, pen.small, &mut y)?;
    }
    let (_, below) = root.split_vertically(y + pen.px(0.3 * pen.text));
    Ok(below)
}

/// What a legend entry shows beside its text.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// A line of this colour and width (pt), dashed or not.
    Line(RGBColor, f64, bool),
    /// A dot of this radius (pt).
    Dot(RGBColor, f64),
    /// A filled box (a band, a bar).
    Box(RGBColor),
}

/// Draws legend entries in rows across the top of `area` (outside the data) and returns the
/// area below them.
pub fn legend_row<'a>(
    area: &Area<'a>,
    pen: &Pen,
    entries: &[(Mark, String)],
) -> Result<Area<'a>, String> {
    if entries.is_empty() {
        return Ok(area.clone());
    }
    let font = pen.font(pen.small);
    let (w, _) = area.dim_in_pixel();
    let (key, gap, pad) = (
        pen.px(2.2 * pen.small),
        pen.px(0.5 * pen.small),
        pen.px(1.2 * pen.small),
    );
    let row_h = pen.px(1.35 * pen.small);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(_, t)| {
            area.estimate_text_size(t, &font.clone().into())
                .map_or(0, |(w, _)| w as i32)
        })
        .collect();
    // Rows of entries that fit the width, each row centred.
    let mut rows: Vec<Vec<usize>> = vec![vec![]];
    let mut used = 0;
    for (i, tw) in widths.iter().enumerate() {
        let need = key + gap + tw + pad;
        if used + need > w as i32 && !rows.last().unwrap().is_empty() {
            rows.push(vec![]);
            used = 0;
        }
        rows.last_mut().unwrap().push(i);
        used += need;
    }
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row
            .iter()
            .map(|&i| key + gap + widths[i] + pad)
            .sum::<i32>()
            - pad;
        let mut x = (w as i32 - total).max(0) / 2;
        let y = r as i32 * row_h + row_h / 2;
        for &i in row {
            let (mark, text) = &entries[i];
            match *mark {
                Mark::Line(c, width, dashed) => {
                    let style = c.stroke_width(pen.w(width));
                    if dashed {
                        let seg = key / 5;
                        for k in [0, 2, 4] {
                            area.draw(&PathElement::new(
                                vec![(x + k * seg, y), (x + (k + 1) * seg, y)],
                                style,
                            ))
                            .map_err(err)?;
                        }
                    } else {
                        area.draw(&PathElement::new(vec![(x, y), (x + key, y)], style))
                            .map_err(err)?;
                    }
                }
                Mark::Dot(c, r) => {
                    area.draw(&Circle::new((x + key / 2, y), pen.px(r), c.filled()))
                        .map_err(err)?;
                }
                Mark::Box(c) => {
                    let hh = pen.px(0.4 * pen.small);
                    area.draw(&Rectangle::new(
                        [(x + key / 6, y - hh), (x + key - key / 6, y + hh)],
                        c.filled(),
                    ))
                    .map_err(err)?;
                }
            }
            let style = font
                .clone()
                .color(&BLACK)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                ));
            area.draw(&Text::new(text.clone(), (x + key + gap, y), style))
                .map_err(err)?;
            x += key + gap + widths[i] + pad;
        }
    }
    let (_, below) = area.split_vertically(rows.len() as i32 * row_h + pen.px(0.3 * pen.small));
    Ok(below)
}

/// The smallest and largest of `v`, widened to a span when they are equal (a front of one
/// design; a constant series) and padded by `pad` of the span each side.
pub fn span_of(v: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - d, hi + d);
    }
    let p = pad * (hi - lo);
    (lo - p, hi + p)
}

/// An x–y chart of a line or scatter figure on `area`: the shared margins and label areas, both
/// axes titled from `x_label`/`y_label` in their scaled units ([`AxisText::scaled`]), and [`mesh`].
pub fn xy_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    pen: &Pen,
    (xlo, xhi): (f64, f64),
    (ylo, yhi): (f64, f64),
    x_label: &str,
    y_label: &str,
) -> Result<
    ChartContext<
        'a,
        SVGBackend<'b>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    String,
> {
    let mut chart = ChartBuilder::on(area)
        .margin_left(pen.px(0.6 * pen.text))
        .margin_right(pen.px(1.0 * pen.text))
        .margin_top(pen.px(0.3 * pen.text))
        .x_label_area_size(pen.px(2.9 * pen.text))
        .y_label_area_size(pen.px(4.6 * pen.text))
        .build_cartesian_2d(xlo..xhi, ylo..yhi)
        .map_err(err)?;
    let (xl, xf) = AxisText::parse(x_label).scaled(xlo.abs().max(xhi.abs()));
    let (yl, yf) = AxisText::parse(y_label).scaled(ylo.abs().max(yhi.abs()));
    mesh(
        &mut chart,
        pen,
        Some((&xl, xf, xhi - xlo)),
        Some((&yl, yf, yhi - ylo)),
        true,
    )?;
    Ok(chart)
}

/// Axis styling every chart shares: no grid but light lines for `grid`, ticks outside, tick
/// labels from [`tick`] in the axis's scaled units, axis titles with units.
#[allow(clippy::too_many_arguments)]
pub fn mesh<'a, 'b, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>,
    pen: &Pen,
    x: Option<(&str, f64, f64)>,
    y: Option<(&str, f64, f64)>,
    grid: bool,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>
        + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>
        + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let xs = x.map_or((String::new(), 1.0, 1.0), |(l, f, s)| (l.to_string(), f, s));
    let ys = y.map_or((String::new(), 1.0, 1.0), |(l, f, s)| (l.to_string(), f, s));
    let xf = move |v: &f64| tick(v * xs.1, xs.2 * xs.1);
    let yf = move |v: &f64| tick(v * ys.1, ys.2 * ys.1);
    let n = if pen.style == Style::Paper { 5 } else { 7 };
    // An axis title longer than its side of the plot is set smaller, so that it stays on the
    // canvas (a rotated y title is centred on the plot's height).
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let desc = fitting(pen, &xs.0, pen.text, pw).min(fitting(pen, &ys.0, pen.text, ph));
    let mut m = chart.configure_mesh();
    m.x_labels(n)
        .y_labels(n)
        .x_desc(xs.0.clone())
        .y_desc(ys.0.clone())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .axis_style(BLACK.stroke_width(pen.w(0.6 * pen.line)))
        .axis_desc_style(pen.font(desc))
        .label_style(pen.font(pen.small))
        .set_all_tick_mark_size(pen.px(0.35 * pen.small));
    if grid {
        m.light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(228, 228, 228).stroke_width(pen.w(0.4 * pen.line)));
    } else {
        m.disable_mesh();
    }
    if x.is_none() {
        m.disable_x_axis();
    }
    if y.is_none() {
        m.disable_y_axis();
    }
    m.draw().map_err(err)
}

/// The size (pt), at most `pt`, at which `text` is no longer than `room` drawing units.
fn fitting(pen: &Pen, text: &str, pt: f64, room: u32) -> f64 {
    match pen.font(pt).box_size(text) {
        Ok((w, _)) if w > room && w > 0 => pt * room as f64 / w as f64,
        _ => pt,
    }
}

/// A PNG of `w` × `h` pixels coloured by `colour(i, j)` (row `j` = 0 at the top).
pub fn png_image(w: u32, h: u32, colour: impl Fn(u32, u32) -> RGBColor) -> Result<Vec<u8>, String> {
    let mut p = resvg::tiny_skia::Pixmap::new(w, h).ok_or("an empty image")?;
    let data = p.data_mut();
    for j in 0..h {
        for i in 0..w {
            let c = colour(i, j);
            let k = 4 * (j * w + i) as usize;
            data[k..k + 4].copy_from_slice(&[c.0, c.1, c.2, 255]);
        }
    }
    p.encode_png()
        .map_err(|e| format!("encoding an image: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_levels_ticks_and_prefixes() {
        assert_eq!(parse_size("85x60").unwrap(), (85.0, 60.0));
        let (w, h) = parse_size("3.35x2.4in").unwrap();
        assert!((w - 85.09).abs() < 1e-9 && (h - 60.96).abs() < 1e-9);
        assert!(parse_size("5x60").unwrap_err().contains("--size 5x60"));
        assert_eq!(nice_levels(0.13, 0.87, 5), vec![0.2, 0.4, 0.6, 0.8]);
        assert_eq!(tick(-1.5, 4.0), "−1.5");
        assert_eq!(tick(12.0, 10.0), "12");
        let (l, f) = AxisText::of("lift_mean", "").scaled(1.2e-5);
        assert_eq!((l.as_str(), f), ("mean lift L̄ (µN)", 1e6));
        let (l, f) = AxisText::of("stroke_amplitude_deg", "").scaled(140.0);
        assert_eq!((l.as_str(), f), ("stroke amplitude Φ (°)", 1.0));
        let (l, f) = AxisText::of("reynolds", "").scaled(2.0e4);
        assert_eq!((l.as_str(), f), ("Reynolds number Re", 1.0));
        let (l, f) = AxisText::of("reynolds", "").scaled(2.0e5);
        assert_eq!((l.as_str(), f), ("Reynolds number Re (×10⁵)", 1e-5));
        assert_eq!(base64(b"flaps"), "ZmxhcHM=");
    }
}
