//! Figures: each kind (heat map, force traces, line chart, stacked charts, Pareto front, Sobol'
//! bars) is written as SVG, PDF and PNG from one drawing; the SVG's text lies inside the
//! canvas (text boxes from usvg's tree, as resvg and svg2pdf lay the text out); a heat map's
//! subtitle holds the fixed values of the other axes; the PDF parses back (rendered by
//! Poppler's `pdftoppm`) to the picture of the PNG.

mod common;

use common::{run_ok, TempDir};
use flapsweep::app::plot::{self, Format, HeatMap, Lines, Style, Trace};
use flapsweep::reduce::sensitivity::Estimate;
use flapsweep::table::ForceMap;
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// Every text box of the tree, in the canvas's coordinates.
fn text_boxes(tree: &usvg::Tree) -> Vec<(String, usvg::Rect)> {
    fn walk(g: &usvg::Group, out: &mut Vec<(String, usvg::Rect)>) {
        for n in g.children() {
            match n {
                usvg::Node::Group(g) => walk(g, out),
                usvg::Node::Text(t) => {
                    let s: String = t.chunks().iter().map(|c| c.text()).collect();
                    out.push((s, t.abs_bounding_box()));
                }
                _ => {}
            }
        }
    }
    let mut out = vec![];
    walk(tree.root(), &mut out);
    out
}

/// The PNG's pixels (RGBA).
fn pixels(png: &[u8]) -> (u32, u32, Vec<u8>) {
    let p = resvg::tiny_skia::Pixmap::decode_png(png).expect("a PNG");
    (p.width(), p.height(), p.data().to_vec())
}

/// Writes the figure as .svg, .pdf and .png with `draw` and checks each.
fn check_all_formats(d: &TempDir, stem: &str, draw: &dyn Fn(&Path, &Format) -> Result<(), String>) {
    let fmt = Format::default();
    let files: Vec<PathBuf> = ["svg", "pdf", "png"]
        .iter()
        .map(|e| d.join(&format!("{stem}.{e}")))
        .collect();
    for f in &files {
        draw(f, &fmt).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
    // SVG: vector (no rectangle per raster cell), text as text, every text box inside.
    let svg = std::fs::read_to_string(&files[0]).unwrap();
    assert!(svg.contains("<text"), "{stem}: text is text");
    assert!(
        svg.matches("<rect").count() < 400,
        "{stem}: {} rectangles",
        svg.matches("<rect").count()
    );
    assert!(
        svg.contains("width=\"85.00mm\""),
        "{stem}: a single column wide"
    );
    let tree = plot::parse_svg(&svg).unwrap();
    let size = tree.size();
    let boxes = text_boxes(&tree);
    assert!(boxes.len() >= 5, "{stem}: {} texts", boxes.len());
    for (text, b) in &boxes {
        assert!(
            b.left() >= 0.0
                && b.top() >= 0.0
                && b.right() <= size.width()
                && b.bottom() <= size.height(),
            "{stem}: `{text}` at {b:?} leaves the canvas {size:?}"
        );
    }
    // PNG: 85 mm at 300 dpi, anti-aliased (grey levels between the lines and the paper).
    let (w, h, px) = pixels(&std::fs::read(&files[2]).unwrap());
    assert_eq!(w, (85.0f64 / 25.4 * 300.0).round() as u32, "{stem}");
    let mut levels = std::collections::BTreeSet::new();
    for p in px.chunks(4) {
        levels.insert(p[0]);
    }
    assert!(levels.len() > 50, "{stem}: {} grey levels", levels.len());
    // PDF: parses back, and Poppler's picture of it is the PNG's (both at 72 dpi).
    let pdf = std::fs::read(&files[1]).unwrap();
    assert!(pdf.starts_with(b"%PDF-"), "{stem}");
    let prefix = d.join(&format!("{stem}-poppler"));
    let o = std::process::Command::new("pdftoppm")
        .args(["-png", "-r", "72", "-singlefile"])
        .arg(&files[1])
        .arg(&prefix)
        .output()
        .expect("pdftoppm (Debian's poppler-utils, which .ci/test installs) renders the PDF");
    assert!(
        o.status.success(),
        "{stem}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (pw, ph, pp) = pixels(&std::fs::read(prefix.with_extension("png")).unwrap());
    let ours = plot::png_of(&tree, 72.0).unwrap();
    let (ow, oh, op) = pixels(&ours);
    assert!(
        pw.abs_diff(ow) <= 1 && ph.abs_diff(oh) <= 1,
        "{stem}: {pw}×{ph} against {ow}×{oh}"
    );
    let (mut diff, mut n, mut inked) = (0u64, 0u64, 0u64);
    for y in 0..ph.min(oh) {
        for x in 0..pw.min(ow) {
            let (a, b) = (((y * pw + x) * 4) as usize, ((y * ow + x) * 4) as usize);
            for c in 0..3 {
                diff += pp[a + c].abs_diff(op[b + c]) as u64;
            }
            if pp[a] < 128 {
                inked += 1;
            }
            n += 3;
        }
    }
    let mean = diff as f64 / n as f64;
    assert!(inked > 100, "{stem}: the PDF's page is blank");
    assert!(
        mean < 12.0,
        "{stem}: the PDF's picture differs from the PNG's by {mean} per channel"
    );
    let _ = h;
}

fn map(d: &TempDir) -> ForceMap {
    std::fs::write(
        d.join("s.toml"),
        common::small_spec(5, 4).replace(
            "added_mass = true",
            "added_mass = true\naxis = [0.0, 0.25, 0.5]",
        ),
    )
    .unwrap();
    run_ok(d.path(), &["sweep", "s.toml", "-q", "--out", "map.npy"]);
    ForceMap::load(&d.join("map.npy")).unwrap()
}

#[test]
fn a_heat_map_in_every_format_says_which_slice_it_shows() {
    let d = TempDir::new("fig-heat");
    let m = map(&d);
    let at = vec![("axis".to_string(), 0.25)];
    let h = HeatMap {
        map: &m,
        x: "stroke_amplitude_deg",
        y: "alpha_mid_deg",
        z: "lift_mean",
        at: &at,
        title: None,
        levels: None,
    };
    let sub = h.subtitle().unwrap();
    assert!(sub.starts_with("at x̂_{0} = 0.25 chord; "), "{sub}");
    assert!(
        sub.contains("interpolated (multilinear) between the 5 × 4 nodes"),
        "{sub}"
    );
    check_all_formats(&d, "heat", &|p, f| plot::heatmap_as(&h, p, f));
    let svg = std::fs::read_to_string(d.join("heat.svg")).unwrap();
    // The subtitle, the symbols as subscripts, one embedded image for the colours, and an SVG
    // of kilobytes, not of one rectangle per raster cell.
    assert!(
        svg.contains("x̂<tspan baseline-shift=\"sub\""),
        "the fixed x̂0 in the subtitle"
    );
    assert!(svg.contains("= 0.25 chord; interpolated"));
    assert!(
        svg.contains("α<tspan baseline-shift=\"sub\""),
        "α_mid on the y axis"
    );
    assert!(
        svg.contains("mean lift L̄ (mN)"),
        "SI prefix on the colour bar"
    );
    assert!(
        svg.matches("<image").count() == 2,
        "the map and the colour bar"
    );
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
    // Another slice says so.
    let at = vec![("axis".to_string(), 0.5)];
    let h2 = HeatMap { at: &at, ..h };
    assert!(h2.subtitle().unwrap().starts_with("at x̂_{0} = 0.5 chord; "));
    // Outside the map: refused with the axis's range, not pointing at an option plot lacks.
    let at = vec![("axis".to_string(), 0.9)];
    let e = HeatMap { at: &at, ..h2 }.subtitle().unwrap_err();
    assert!(
        e.contains("--at axis=0.9: outside the map") && !e.contains("--clamp"),
        "{e}"
    );
}

fn trace() -> Trace {
    let n = 100;
    let phase: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let tau = std::f64::consts::TAU;
    let phi = phase.iter().map(|p| (tau * p).cos()).collect();
    let s = |a: f64, k: f64| {
        phase
            .iter()
            .map(|p| a * (k * tau * p).sin().abs())
            .collect::<Vec<_>>()
    };
    Trace {
        title: "Force over the wingbeat: hover.toml".into(),
        phase: phase.clone(),
        phi,
        lift: [s(2e-5, 1.0), s(5e-6, 2.0), s(-1e-6, 3.0), s(2.4e-5, 1.0)],
        drag: [s(3e-5, 1.0), s(2e-6, 2.0), s(1e-6, 3.0), s(3.3e-5, 1.0)],
    }
}

#[test]
fn force_traces_in_every_format_name_the_band_and_the_spec() {
    let d = TempDir::new("fig-trace");
    let t = [trace()];
    check_all_formats(&d, "trace", &|p, f| plot::traces_as(&t, p, f));
    let svg = std::fs::read_to_string(d.join("trace.svg")).unwrap();
    for s in [
        "hover.toml",
        "downstroke",
        "translational",
        "total",
        "lift (µN)",
    ] {
        assert!(svg.contains(s), "the trace figure lacks `{s}`");
    }
    // The legend stands above the panels: every legend text is above every tick label.
    let tree = plot::parse_svg(&svg).unwrap();
    let boxes = text_boxes(&tree);
    let legend_bottom = boxes
        .iter()
        .filter(|(s, _)| s == "downstroke" || s == "total")
        .map(|(_, b)| b.bottom())
        .fold(0.0f32, f32::max);
    let first_tick = boxes
        .iter()
        .filter(|(s, _)| {
            s.chars()
                .all(|c| c.is_ascii_digit() || c == '.' || c == '−')
        })
        .map(|(_, b)| b.top())
        .fold(f32::INFINITY, f32::min);
    assert!(
        legend_bottom < first_tick,
        "{legend_bottom} against {first_tick}"
    );
}

fn series() -> Lines<'static> {
    Lines {
        title: "Lift against stroke amplitude",
        x_label: "stroke amplitude Φ (deg)",
        y_label: "lift (N)",
        series: vec![
            (
                "model".into(),
                (0..20)
                    .map(|i| (60.0 + 6.0 * i as f64, 1e-3 * (i as f64).sqrt()))
                    .collect(),
                RGBColor(31, 119, 180),
                false,
                false,
            ),
            (
                "paper".into(),
                (0..5)
                    .map(|i| (60.0 + 30.0 * i as f64, 1e-3 * (4.0 * i as f64).sqrt()))
                    .collect(),
                RGBColor(0, 0, 0),
                false,
                true,
            ),
        ],
    }
}

#[test]
fn line_charts_and_stacked_charts_in_every_format() {
    let d = TempDir::new("fig-lines");
    check_all_formats(&d, "lines", &|p, f| {
        let l = series();
        plot::lines::lines_as(&l, p, f)
    });
    let svg = std::fs::read_to_string(d.join("lines.svg")).unwrap();
    assert!(
        svg.contains("lift (mN)") && svg.contains("(°)"),
        "SI prefix and degrees"
    );
    let tree = plot::parse_svg(&svg).unwrap();
    for (s, _) in text_boxes(&tree) {
        let number = s.starts_with(|c: char| c.is_ascii_digit() || c == '−');
        assert!(!(number && s.contains('e')), "an e-notation tick: {s}");
    }
    check_all_formats(&d, "stacked", &|p, f| {
        plot::stacked_as(&[series(), series()], p, f, "--plot")
    });
    // An axis title longer than the plot's height (CH10 Fig. 7's torque axis) is set smaller
    // and stays on the canvas.
    check_all_formats(&d, "long-title", &|p, f| {
        let mut l = series();
        l.y_label = "stroke-averaged flapping counter-torque about the body's rotation axis (N m)";
        plot::lines::lines_as(&l, p, f)
    });
}

#[test]
fn a_front_in_every_format_is_drawn_over_its_designs_even_of_one_point() {
    let d = TempDir::new("fig-front");
    let sample: Vec<(f64, f64)> = (0..200)
        .map(|i| {
            let x = 1e-6 * (1.0 + (i % 20) as f64);
            (
                x,
                2e-5 * (x / 2e-5).sqrt() * (0.5 + 0.5 * ((i / 20) as f64 / 10.0)),
            )
        })
        .collect();
    let front: Vec<(f64, f64)> = (0..20).map(|i| sample[180 + i]).collect();
    let f = plot::Front {
        title: "Pareto front: most mean lift L̄ for least mean power P̄",
        x_label: "mean power P̄ (W)",
        y_label: "mean lift L̄ (N)",
        front: &front,
        sample: &sample,
        sample_label: "kept designs",
    };
    check_all_formats(&d, "front", &|p, fm| plot::front::save_front(&f, p, fm));
    let svg = std::fs::read_to_string(d.join("front.svg")).unwrap();
    assert!(svg.contains("mean power P̄ (µW)") && svg.contains("Pareto front (20 designs)"));
    // The sample under the front: every grey dot before the first red one.
    let (grey, red) = (svg.find("#AAAAAA").unwrap(), svg.find("#C81E1E").unwrap());
    assert!(grey < red);
    // One design: a span around it, distinct tick labels.
    let one = [(2e-6, 1.5e-5)];
    let f1 = plot::Front {
        front: &one,
        sample: &[],
        ..f
    };
    plot::front::save_front(&f1, &d.join("one.svg"), &Format::default()).unwrap();
    let tree = plot::parse_svg(&std::fs::read_to_string(d.join("one.svg")).unwrap()).unwrap();
    let ticks: Vec<String> = text_boxes(&tree)
        .into_iter()
        .map(|(s, _)| s)
        .filter(|s| {
            s.chars()
                .all(|c| c.is_ascii_digit() || c == '.' || c == '−')
        })
        .collect();
    let distinct: std::collections::BTreeSet<&String> = ticks.iter().collect();
    assert!(
        ticks.len() >= 4 && distinct.len() == ticks.len(),
        "{ticks:?}"
    );
}

#[test]
fn sobol_bars_in_every_format_label_the_parameters_by_symbol() {
    let d = TempDir::new("fig-bars");
    let e = |v: f64| Estimate {
        value: v,
        low: v - 0.05,
        high: v + 0.05,
    };
    let first = [e(0.6), e(0.2), e(0.05)];
    let total = [e(0.7), e(0.3), e(0.1)];
    let panels = [
        plot::SobolPanel {
            output: "lift_mean",
            first: &first,
            total: &total,
        },
        plot::SobolPanel {
            output: "power_mean",
            first: &total,
            total: &total,
        },
    ];
    let params = [
        "stroke_amplitude_deg",
        "alpha_mid_deg",
        "rotation_shape_c_eta",
    ];
    let b = plot::SobolBars {
        title: "Sobol' indices",
        parameters: &params,
        panels: &panels,
    };
    check_all_formats(&d, "bars", &|p, f| plot::bars::sobol_as(&b, p, f, "--plot"));
    let svg = std::fs::read_to_string(d.join("bars.svg")).unwrap();
    for s in ["Φ", "α<tspan", "C<tspan", "mean lift L̄", "mean power P̄"] {
        assert!(svg.contains(s), "the bars lack `{s}`");
    }
}

#[test]
fn slides_and_a_chosen_size_set_the_canvas() {
    let d = TempDir::new("fig-size");
    let l = series();
    let fmt = Format {
        size_mm: Some((120.0, 80.0)),
        dpi: 150.0,
        style: Style::Slides,
    };
    plot::lines::lines_as(&l, &d.join("s.png"), &fmt).unwrap();
    let (w, h, _) = pixels(&std::fs::read(d.join("s.png")).unwrap());
    let px = |mm: f64| (mm / 25.4 * 150.0).round() as u32;
    assert_eq!((w, h), (px(120.0), px(80.0)));
    let svg = plot::lines::lines_svg(&l, &fmt).unwrap();
    assert!(svg.contains("width=\"120.00mm\" height=\"80.00mm\""));
    // Slides' text is larger: 16 pt against 7 pt.
    let paper = plot::lines::lines_svg(&l, &Format::default()).unwrap();
    let size = |s: &str| -> f64 {
        s.split("font-size=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(size(&svg) > 2.0 * size(&paper));
    assert!(plot::parse_size("3x2in").is_ok() && plot::parse_size("2x2").is_err());
}
