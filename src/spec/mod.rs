//! The sweep spec (TOML): the wing, fluid, kinematics, body and model parameters, any of which
//! may be a sweep axis, plus resolution and sampling.
//!
//! A scalar slot (see [`crate::core::params`]) may be given as a single value, a list, `{ from, to,
//! steps }`, `{ from, to, step }`, or with `spacing = "log"`. Every error names the file, the
//! line and column, the key, the value and what is allowed.

use crate::core::kinematics::{self, FitReport, Fourier};
use crate::core::params::{self, Kind, Params, Slot};
use crate::core::wing::{AxisLine, Element, LeadingEdge, Planform, Wing};
use crate::sampling::pcg::unit_hash;
pub use crate::sampling::{Axis, Sampling};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml_edit::{ImDocument, Item, TableLike, Value};

pub mod output;
pub use output::Output;

/// The standard example: a 1,370,250-combination hover map of the robofly wing.
pub const HOVER_MAP: &str = include_str!("../../examples/hover-map.toml");

/// Upper bounds the engine accepts for the resolution.
pub const MAX_TIME_SAMPLES: usize = 65_536;
pub const MAX_BLADE_ELEMENTS: usize = 1024;
/// The most values one axis may have.
pub const MAX_AXIS_VALUES: u64 = 100_000_000;

/// A spec error: where it is, and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    pub file: String,
    /// 1-based line and column, when the error has a place in the file.
    pub line: Option<(usize, usize)>,
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for SpecError {}

/// A parsed spec.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Where it came from (a path, or `<built-in hover-map>`).
    pub source: String,
    /// The TOML text as given (stored in the output's metadata).
    pub text: String,
    pub wing: Wing,
    pub axis_line: Option<AxisLine>,
    /// A measured axis: the `x_le_m` column of `wing.csv` (never together with `axis_line`).
    pub leading_edge: Option<LeadingEdge>,
    /// Values of every slot that is not swept.
    pub base: Params<f64>,
    pub axes: Vec<Axis>,
    pub fourier: Fourier<f64>,
    /// Where `kinematics.fourier.csv` was fitted: the CSV and the fit's residuals, which the
    /// commands print (`app::cli::load_spec`).
    pub fourier_fit: Option<(PathBuf, FitReport)>,
    pub time_samples: usize,
    pub blade_elements: usize,
    pub sampling: Sampling,
    /// The `[output]` table: reductions of the sweep ([`output`]).
    pub output: Output,
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
    dir: PathBuf,
}

impl Ctx<'_> {
    fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.to_string(),
            line: span.map(|s| line_col(self.text, s.start)),
            message: message.into(),
        }
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The keys each section accepts besides its slots.
const WING_KEYS: &[&str] = &[
    "preset",
    "planform",
    "r1_hat",
    "r2_hat",
    "csv",
    "root_offset_m",
    "axis_line",
];
const KINEMATICS_KEYS: &[&str] = &["preset", "fourier"];
const SECTIONS: &[&str] = &[
    "wing",
    "fluid",
    "kinematics",
    "body",
    "model",
    "resolution",
    "sampling",
    "output",
];

/// Levenshtein distance, for "did you mean".
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(row[j]).min(cur)
            };
            prev = cur;
        }
    }
    row[b.len()]
}

fn suggest<'a>(key: &str, options: impl IntoIterator<Item = &'a str>) -> String {
    let options: Vec<&str> = options.into_iter().collect();
    let best = options.iter().map(|o| (distance(key, o), *o)).min();
    match best {
        Some((d, o)) if d <= 3.max(key.len() / 3) => return format!(" (did you mean `{o}`?)"),
        _ => {}
    }
    // A prefix of a longer name ("dickinson" → "dickinson1999").
    let lower = key.to_ascii_lowercase();
    match options
        .iter()
        .find(|o| lower.len() >= 3 && o.starts_with(&lower))
    {
        Some(o) => format!(" (did you mean `{o}`?)"),
        None => String::new(),
    }
}

/// The place of the key a `section.key …` message is about, for errors found after parsing
/// (the whole-vector kinematics checks). Body slots may sit in `[kinematics]` too.
fn span_of_message(root: &toml_edit::Table, message: &str) -> Option<Range<usize>> {
    let head = message.split([' ', ':']).next()?;
    let (sec, key) = head.split_once('.')?;
    for s in [sec, "kinematics"] {
        if let Some(t) = root.get(s).and_then(|i| i.as_table_like()) {
            if let Some((k, item)) = t.get_key_value(key) {
                return item.span().or(k.span());
            }
        }
    }
    // A value set by `kinematics.preset`.
    let t = root.get("kinematics").and_then(|i| i.as_table_like())?;
    t.get("preset").and_then(|i| i.span())
}

/// Slots a section accepts (body slots are also accepted in `[kinematics]`).
fn section_slots(section: &str) -> Vec<Slot> {
    Slot::ALL
        .iter()
        .copied()
        .filter(|s| {
            let sec = s.info().section;
            sec == section || (section == "kinematics" && sec == "body")
        })
        .collect()
}

impl Spec {
    /// Reads and parses a spec file; relative paths inside it are taken from its folder.
    pub fn load(path: &Path) -> Result<Spec, SpecError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError {
            file: file.clone(),
            line: None,
            message: format!("cannot read the spec: {e}"),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Spec::parse(&text, &file, &dir)
    }

    /// The built-in hover map (`examples/hover-map.toml`).
    pub fn hover_map() -> Spec {
        Spec::parse(HOVER_MAP, "<built-in hover-map>", Path::new("."))
            .expect("the built-in spec parses")
    }

    /// Parses spec text. `file` names it in errors; `dir` resolves relative paths.
    pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Spec, SpecError> {
        let cx = Ctx {
            file,
            text,
            dir: dir.to_path_buf(),
        };
        let doc = ImDocument::parse(text.to_string()).map_err(|e| {
            // toml_edit's message may span lines ("invalid table header\nexpected `.`, `]`"):
            // keep the error to one line.
            let msg: Vec<&str> = e
                .message()
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            cx.err(e.span(), format!("malformed TOML: {}", msg.join("; ")))
        })?;
        let root = doc.as_table();
        for (key, item) in root.iter() {
            if item.as_table_like().is_none() && SECTIONS.contains(&key) {
                return Err(cx.err(
                    item.span().or(root.key(key).and_then(|k| k.span())),
                    format!(
                        "`{key}` must be a table ([{key}] and its keys below), not {}",
                        show(item)
                    ),
                ));
            }
            if item.as_table_like().is_none() || !SECTIONS.contains(&key) {
                let span = root.key(key).and_then(|k| k.span());
                return Err(cx.err(
                    span,
                    format!(
                        "unknown section `{key}`: allowed are [{}]{}",
                        SECTIONS.join("], ["),
                        suggest(key, SECTIONS.iter().copied())
                    ),
                ));
            }
        }
        let section = |name: &str| root.get(name).and_then(|i| i.as_table_like());

        let mut base = Params::<f64>::defaults();
        let mut axes: Vec<Axis> = Vec::new();

        // [wing]
        let (wing, axis_line, leading_edge) = parse_wing(&cx, section("wing"))?;
        // One source of the rotation axis: `[model] axis` (when written), `wing.axis_line` or
        // the `x_le_m` column of the wing CSV (docs/MODEL.md §3).
        if let Some((key, item)) = section("model").and_then(|t| t.get_key_value("axis")) {
            let other = match (&axis_line, &leading_edge) {
                (Some(_), _) => Some("wing.axis_line"),
                (_, Some(_)) => Some("the x_le_m column of wing.csv"),
                _ => None,
            };
            if let Some(other) = other {
                return Err(cx.err(
                    key.span().or(item.span()),
                    format!("model.axis and {other} both give the rotation axis: keep one (model.axis is a constant x̂0; {other} gives each blade element its own x̂0)"),
                ));
            }
        }
        base[Slot::WingLength] = wing.length_m;
        base[Slot::MeanChord] = wing.mean_chord_m;

        // [kinematics]: family and preset first, so that explicit keys override the preset.
        let mut fourier = Fourier::zero();
        let mut fourier_fit = None;
        if let Some(t) = section("kinematics") {
            if let Some((k, item)) = t.get_key_value("preset") {
                let name = str_value(&cx, "kinematics.preset", item)?;
                let pairs = kinematics::ch10_preset(&name).map_err(|m| {
                    cx.err(item.span().or(k.span()), format!("kinematics.preset: {m}"))
                })?;
                base[Slot::Family] = 0.0;
                for (slot, v) in pairs {
                    base[slot] = v;
                }
            }
            if let Some((_, item)) = t.get_key_value("fourier") {
                (fourier, fourier_fit) = parse_fourier(&cx, item)?;
            }
        }

        // Slots given by a key so far (a vector key and its component's key clash).
        let mut given: Vec<Slot> = Vec::new();
        for sec in ["fluid", "kinematics", "body", "model"] {
            let Some(t) = section(sec) else { continue };
            let slots = section_slots(sec);
            for (key, item) in t.iter() {
                let key_span = t.key(key).and_then(|k| k.span());
                if sec == "kinematics" && KINEMATICS_KEYS.contains(&key) {
                    continue;
                }
                if let Some((_, parts)) = params::VECTOR_KEYS
                    .iter()
                    .find(|(name, parts)| *name == key && parts[0].info().section == sec)
                {
                    let values = parse_vector(&cx, sec, key, parts, item)?;
                    for (&slot, v) in parts.iter().zip(values) {
                        if given.contains(&slot) {
                            return Err(cx.err(key_span, format!("`{key}` and `{}` are both given: give the vector or its components, not both", slot.info().name)));
                        }
                        given.push(slot);
                        base[slot] = v;
                    }
                    continue;
                }
                let Some(slot) = slots.iter().copied().find(|s| s.info().name == key) else {
                    let names = slots
                        .iter()
                        .map(|s| s.info().name)
                        .chain(if sec == "kinematics" {
                            KINEMATICS_KEYS.to_vec()
                        } else {
                            vec![]
                        })
                        .chain(
                            params::VECTOR_KEYS
                                .iter()
                                .filter(|(_, parts)| parts[0].info().section == sec)
                                .map(|(name, _)| *name),
                        );
                    return Err(cx.err(
                        key_span,
                        format!(
                            "unknown key `{sec}.{key}`{}; `flapsweep params` lists every key",
                            suggest(key, names)
                        ),
                    ));
                };
                if axes.iter().any(|a| a.slot == slot) || given.contains(&slot) {
                    return Err(cx.err(
                        key_span,
                        format!("`{key}` is given twice (or also by its vector key)"),
                    ));
                }
                given.push(slot);
                let axis = parse_slot(&cx, sec, slot, item)?;
                if axis.values.len() == 1 {
                    base[slot] = axis.values[0];
                } else {
                    axes.push(axis);
                }
            }
        }
        // The flight through the air is given once: in the lab frame (docs/MODEL.md §10), or
        // as stroke-plane components of the body velocity.
        for lab in [Slot::FlightSpeed, Slot::ClimbAngle] {
            let Some((key, item)) = section("fluid").and_then(|t| t.get_key_value(lab.info().name))
            else {
                continue;
            };
            for old in [Slot::BodyVelocityX, Slot::BodyVelocityZ] {
                if section("body").is_some_and(|t| t.contains_key(old.info().name)) {
                    return Err(cx.err(
                        key.span().or(item.span()),
                        format!(
                            "fluid.{} and body.{} both give the body's velocity through the air: give the flight in the lab frame (fluid.flight_speed_m_s, fluid.climb_angle_deg, with body.stroke_plane_angle_deg) or its stroke-plane components (body.body_velocity_x_m_s, body.body_velocity_z_m_s), not both",
                            lab.info().name,
                            old.info().name
                        ),
                    ));
                }
            }
        }
        // Wing size axes.
        if let Some(t) = section("wing") {
            for slot in [Slot::WingLength, Slot::MeanChord] {
                if let Some(item) = t.get(slot.info().name) {
                    let axis = parse_slot(&cx, "wing", slot, item)?;
                    if axis.values.len() == 1 {
                        base[slot] = axis.values[0];
                    } else {
                        axes.push(axis);
                    }
                }
            }
        }
        if base.choice(Slot::Family) == 4
            && fourier.terms == 0
            && !axes.iter().any(|a| a.slot == Slot::Family)
        {
            let span = section("kinematics")
                .and_then(|t| t.get("family"))
                .and_then(|i| i.span());
            return Err(cx.err(span, "kinematics.family = \"fourier\" needs `fourier = { csv = \"angles.csv\", terms = 4 }` or `fourier = { terms = N, phi_a0 = …, phi_a = […], phi_b = […], … }`"));
        }

        // The Dickinson-form coefficients do nothing under another set: refuse them there.
        let form = params::Translational::DickinsonForm as usize as f64;
        let form_possible = base[Slot::Translational] == form
            || axes
                .iter()
                .any(|a| a.slot == Slot::Translational && a.values.contains(&form));
        if !form_possible {
            if let Some(t) = section("model") {
                for (name, parts) in params::VECTOR_KEYS {
                    let keys = std::iter::once(name.to_string())
                        .chain(parts.iter().map(|s| s.info().name.to_string()));
                    for key in keys {
                        if let Some((k, _)) = t.get_key_value(&key) {
                            return Err(cx.err(k.span(), format!("model.{key} is used only with model.translational = \"dickinson-form\" (C_L = c0 + c1 sin(2.13α − 7.20°), C_D = d0 + d1 cos(2.04α − 9.82°)); this spec's set ignores it")));
                        }
                    }
                }
            }
        }

        // [resolution]
        let mut time_samples = 128usize;
        let mut blade_elements = 16usize;
        if let Some(t) = section("resolution") {
            for (key, item) in t.iter() {
                let span = item.span().or(t.key(key).and_then(|k| k.span()));
                let (target, max) = match key {
                    "time_samples" => (&mut time_samples, MAX_TIME_SAMPLES),
                    "blade_elements" => (&mut blade_elements, MAX_BLADE_ELEMENTS),
                    _ => {
                        return Err(cx.err(
                            t.key(key).and_then(|k| k.span()),
                            format!(
                                "unknown key `resolution.{key}`{}",
                                suggest(key, ["time_samples", "blade_elements"])
                            ),
                        ))
                    }
                };
                let v = item.as_integer().ok_or_else(|| {
                    cx.err(
                        span.clone(),
                        format!(
                            "resolution.{key} must be a whole number from 1 to {max}, not {}",
                            show(item)
                        ),
                    )
                })?;
                if v < 1 || v as usize > max {
                    return Err(cx.err(
                        span,
                        format!("resolution.{key} = {v} is out of range: must be from 1 to {max}"),
                    ));
                }
                *target = v as usize;
            }
        }

        // [sampling], [output]
        let sampling = parse_sampling(&cx, section("sampling"))?;
        let output = output::parse_output(&cx, section("output"))?;
        if let Sampling::Sobol { count, .. } = sampling {
            let span = section("sampling")
                .and_then(|t| t.get("mode"))
                .and_then(|i| i.span());
            if axes.len() > crate::sampling::sobol::MAX_DIMS {
                return Err(cx.err(span, format!(
                    "sampling.mode = \"sobol\" takes at most {} axes (the direction numbers shipped); this spec sweeps {}: use mode = \"random\"",
                    crate::sampling::sobol::MAX_DIMS,
                    axes.len()
                )));
            }
            if count > 1 << 32 {
                return Err(cx.err(span, format!("sampling.count = {count} is out of range for \"sobol\": at most 2³² points (the sequence uses 32-bit indices)")));
            }
        }
        if !matches!(sampling, Sampling::Grid) {
            for a in &axes {
                if a.log && a.lo() <= 0.0 {
                    return Err(cx.err(None, format!("{}: a log axis must stay above 0", a.name())));
                }
            }
        }

        // Whole-vector checks (family-specific), on the base and at each axis value.
        let sweep_err = |p: &Params<f64>, what: String| -> Result<(), SpecError> {
            kinematics::validate(p).map_err(|params::Invalid { message: m, .. }| {
                cx.err(
                    span_of_message(root, &m),
                    if what.is_empty() {
                        m
                    } else {
                        format!("{m} ({what})")
                    },
                )
            })
        };
        sweep_err(&base, String::new())?;
        for a in &axes {
            for v in &a.values {
                let mut p = base;
                p[a.slot] = *v;
                sweep_err(&p, format!("at {} = {}", a.name(), v))?;
            }
        }
        if matches!(sampling, Sampling::Grid)
            && axes
                .iter()
                .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))
                .is_none()
        {
            let sizes: Vec<String> = axes
                .iter()
                .map(|a| format!("{} ({})", a.name(), a.values.len()))
                .collect();
            return Err(cx.err(
                None,
                format!(
                    "the grid has more than 2⁶⁴ combinations ({}): sweep fewer values, or use [sampling] mode = \"random\" or \"sobol\" with a count",
                    sizes.join(" × ")
                ),
            ));
        }
        let spec = Spec {
            source: file.to_string(),
            text: text.to_string(),
            wing,
            axis_line,
            leading_edge,
            base,
            axes,
            fourier,
            fourier_fit,
            time_samples,
            blade_elements,
            sampling,
            output,
        };
        Ok(spec)
    }

    /// Number of combinations.
    pub fn combinations(&self) -> u64 {
        match self.sampling {
            // Saturating: a grid beyond 2⁶⁴ is refused by `parse`, and by any `--max-combinations`.
            Sampling::Grid => self
                .axes
                .iter()
                .fold(1u64, |n, a| n.saturating_mul(a.values.len() as u64)),
            Sampling::Random { count, .. } | Sampling::Sobol { count, .. } => count,
        }
    }

    /// The parameter vector of combination `index` (mixed radix for grids, last axis fastest).
    pub fn params(&self, index: u64) -> Params<f64> {
        let mut p = self.base;
        match self.sampling {
            Sampling::Grid => {
                let mut rest = index;
                for a in self.axes.iter().rev() {
                    let n = a.values.len() as u64;
                    p[a.slot] = a.values[(rest % n) as usize];
                    rest /= n;
                }
            }
            Sampling::Random { seed, .. } => {
                for (j, a) in self.axes.iter().enumerate() {
                    p[a.slot] = a.sample(unit_hash(seed, index, j as u64));
                }
            }
            Sampling::Sobol { seed, .. } => {
                for (j, a) in self.axes.iter().enumerate() {
                    p[a.slot] = a.sample(crate::sampling::sobol::point(index, j, seed));
                }
            }
        }
        p
    }

    /// The parameter vector of an explicit point: the base with each axis's slot set to the
    /// point's value for that axis (`point[j]` for axis j), e.g. a Saltelli design point
    /// already mapped by [`crate::sampling::Axis::sample`]. WGSL twin: `decode_point`.
    pub fn params_of_point(&self, point: &[f64]) -> Params<f64> {
        debug_assert_eq!(point.len(), self.axes.len());
        let mut p = self.base;
        for (a, v) in self.axes.iter().zip(point) {
            p[a.slot] = *v;
        }
        p
    }

    /// The blade-element table for this spec's wing and resolution.
    pub fn elements(&self) -> Vec<Element> {
        match &self.leading_edge {
            Some(le) => self
                .wing
                .elements_with_leading_edge(self.blade_elements, le),
            None => self
                .wing
                .elements(self.blade_elements, self.axis_line.as_ref()),
        }
    }
}

fn show(item: &Item) -> String {
    match item {
        Item::Value(v) => v.to_string().trim().to_string(),
        _ => item.type_name().to_string(),
    }
}

fn str_value(cx: &Ctx, key: &str, item: &Item) -> Result<String, SpecError> {
    item.as_str().map(str::to_string).ok_or_else(|| {
        cx.err(
            item.span(),
            format!("{key} must be a string, not {}", show(item)),
        )
    })
}

fn num_value(cx: &Ctx, key: &str, v: &Value) -> Result<f64, SpecError> {
    match v {
        Value::Integer(i) => Ok(*i.value() as f64),
        Value::Float(f) => Ok(*f.value()),
        _ => Err(cx.err(
            v.span(),
            format!("{key} must be a number, not {}", v.to_string().trim()),
        )),
    }
}

/// [`params::check`], with the allowed range added where its message lacks one (NaN, ±∞).
fn check(slot: Slot, x: f64) -> Result<(), String> {
    params::check(slot, x).map_err(|params::Invalid { message: m, .. }| {
        if m.contains("must be") {
            return m;
        }
        match slot.info().kind {
            Kind::Real { .. } => format!("{m}; allowed: {}", allowed_text(slot)),
            _ => m,
        }
    })
}

/// What a slot accepts, in words: "> 0 Hz", "0 … 360 deg", "one of …".
fn allowed_text(s: Slot) -> String {
    let i = s.info();
    match i.kind {
        Kind::Choice(names) => format!("one of \"{}\"", names.join("\", \"")),
        Kind::Bool => "true or false".into(),
        Kind::Real { min, max } => match (min.is_finite(), max.is_finite()) {
            (true, true) => format!("{min} … {max} {}", i.unit),
            (true, false) if min > 0.0 && min < 1e-300 => format!("> 0 {}", i.unit),
            (true, false) => format!("≥ {min} {}", i.unit),
            _ => format!("any value in {}", i.unit),
        },
    }
    .trim_end()
    .to_string()
}

/// One slot's value(s).
fn parse_slot(cx: &Ctx, sec: &str, slot: Slot, item: &Item) -> Result<Axis, SpecError> {
    let info = slot.info();
    let key = format!("{sec}.{}", info.name);
    let Some(value) = item.as_value() else {
        return Err(cx.err(
            item.span(),
            format!("{key} must be a value, a list or {{ from, to, steps }}, not a table"),
        ));
    };
    let one = |v: &Value| -> Result<f64, SpecError> {
        let x = match info.kind {
            Kind::Real { .. } => num_value(cx, &key, v)?,
            Kind::Choice(names) => {
                let s = v.as_str().ok_or_else(|| {
                    cx.err(
                        v.span(),
                        format!(
                            "{key} must be one of \"{}\", not {}",
                            names.join("\", \""),
                            v.to_string().trim()
                        ),
                    )
                })?;
                names.iter().position(|n| *n == s).ok_or_else(|| {
                    cx.err(
                        v.span(),
                        format!(
                            "{key} = \"{s}\" is unknown: choose one of \"{}\"{}",
                            names.join("\", \""),
                            suggest(s, names.iter().copied())
                        ),
                    )
                })? as f64
            }
            Kind::Bool => v.as_bool().ok_or_else(|| {
                cx.err(
                    v.span(),
                    format!("{key} must be true or false, not {}", v.to_string().trim()),
                )
            })? as u8 as f64,
        };
        check(slot, x).map_err(|m| cx.err(v.span(), m))?;
        Ok(x)
    };
    let span = value.span();
    let (values, log, continuous) = match value {
        Value::Array(arr) => {
            if arr.is_empty() {
                return Err(cx.err(
                    span,
                    format!("{key} = [] is empty: give at least one value"),
                ));
            }
            let values = arr.iter().map(one).collect::<Result<Vec<_>, _>>()?;
            (values, false, false)
        }
        Value::InlineTable(t) => {
            if !matches!(info.kind, Kind::Real { .. }) {
                return Err(cx.err(
                    span,
                    format!("{key} is categorical: give a value or a list, not a range"),
                ));
            }
            parse_range(cx, &key, slot, t)?
        }
        v => (vec![one(v)?], false, false),
    };
    Ok(Axis {
        slot,
        values,
        log,
        continuous,
    })
}

/// A vector key (`lift_coefficients = [c0, c1]`, [`params::VECTOR_KEYS`]): exactly one number
/// per component. A list of axis values is a component's own key (`"lift_coefficients[0]"`).
fn parse_vector(
    cx: &Ctx,
    sec: &str,
    key: &str,
    parts: &[Slot],
    item: &Item,
) -> Result<Vec<f64>, SpecError> {
    let n = parts.len();
    let sweep_hint = format!(
        "to sweep a component, give it its own key, e.g. `\"{}\" = [0.1, 0.2, 0.3]`",
        parts[0].info().name
    );
    let arr = item.as_value().and_then(Value::as_array).ok_or_else(|| {
        cx.err(
            item.span(),
            format!(
                "{sec}.{key} must be a list of {n} numbers [{}], not {}; {sweep_hint}",
                (0..n)
                    .map(|i| format!("x{i}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                show(item)
            ),
        )
    })?;
    if arr.len() != n {
        return Err(cx.err(
            item.span(),
            format!(
                "{sec}.{key} takes exactly {n} numbers (the vector), not {}; {sweep_hint}",
                arr.len()
            ),
        ));
    }
    parts
        .iter()
        .zip(arr.iter())
        .map(|(&slot, v)| {
            let comp = format!("{sec}.{}", slot.info().name);
            let x = match v {
                Value::Integer(_) | Value::Float(_) => num_value(cx, &comp, v)?,
                _ => {
                    return Err(cx.err(
                        v.span(),
                        format!(
                            "{comp} (in {sec}.{key}) must be one number, not {}; {sweep_hint}",
                            v.to_string().trim()
                        ),
                    ))
                }
            };
            check(slot, x).map_err(|m| cx.err(v.span(), m))?;
            Ok(x)
        })
        .collect()
}

/// `{ from, to, steps }`, `{ from, to, step }`, optionally `spacing = "log"`.
fn parse_range(
    cx: &Ctx,
    key: &str,
    slot: Slot,
    t: &toml_edit::InlineTable,
) -> Result<(Vec<f64>, bool, bool), SpecError> {
    let span = t.span();
    for (k, v) in t.iter() {
        if !["from", "to", "steps", "step", "spacing"].contains(&k) {
            return Err(cx.err(
                v.span().or(span.clone()),
                format!(
                    "unknown key `{k}` in {key}{}",
                    suggest(k, ["from", "to", "steps", "step", "spacing"])
                ),
            ));
        }
    }
    let get = |k: &str| -> Result<Option<f64>, SpecError> {
        t.get(k)
            .map(|v| num_value(cx, &format!("{key}.{k}"), v))
            .transpose()
    };
    let from =
        get("from")?.ok_or_else(|| cx.err(span.clone(), format!("{key}: a range needs `from`")))?;
    let to =
        get("to")?.ok_or_else(|| cx.err(span.clone(), format!("{key}: a range needs `to`")))?;
    let log = match t.get("spacing") {
        None => false,
        Some(v) => match v.as_str() {
            Some("linear") => false,
            Some("log") => true,
            _ => {
                return Err(cx.err(
                    v.span(),
                    format!(
                        "{key}.spacing must be \"linear\" or \"log\", not {}",
                        v.to_string().trim()
                    ),
                ))
            }
        },
    };
    for (name, x) in [("from", from), ("to", to)] {
        check(slot, x).map_err(|m| cx.err(span.clone(), format!("{m} (in `{name}`)")))?;
    }
    if log && (from <= 0.0 || to <= 0.0) {
        return Err(cx.err(
            span,
            format!("{key}: a log axis must stay above 0, but it runs from {from} to {to}"),
        ));
    }
    let values = match (t.get("steps"), t.get("step")) {
        (Some(_), Some(_)) => {
            return Err(cx.err(span, format!("{key}: give `steps` or `step`, not both")))
        }
        (Some(v), None) => {
            let n = v.as_integer().ok_or_else(|| {
                cx.err(
                    v.span(),
                    format!(
                        "{key}.steps must be a whole number ≥ 1, not {}",
                        v.to_string().trim()
                    ),
                )
            })?;
            if n < 1 {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = {n} is out of range: must be ≥ 1"),
                ));
            }
            if n == 1 && from != to {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = 1 but from ≠ to: use steps ≥ 2, or a single value"),
                ));
            }
            if n as u64 > MAX_AXIS_VALUES {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = {n} is out of range: one axis may have at most {MAX_AXIS_VALUES} values (10⁸)"),
                ));
            }
            let n = n as usize;
            (0..n)
                .map(|i| {
                    let f = if n == 1 {
                        0.0
                    } else {
                        i as f64 / (n - 1) as f64
                    };
                    if i == n - 1 {
                        to
                    } else if log {
                        (from.ln() + (to.ln() - from.ln()) * f).exp()
                    } else {
                        from + (to - from) * f
                    }
                })
                .collect::<Vec<_>>()
        }
        (None, Some(v)) => {
            if log {
                return Err(cx.err(
                    v.span(),
                    format!("{key}: a log axis takes `steps`, not `step`"),
                ));
            }
            let step = num_value(cx, &format!("{key}.step"), v)?;
            if step == 0.0 || !step.is_finite() {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.step = {step} must be a finite non-zero number"),
                ));
            }
            if (to - from) * step < 0.0 {
                return Err(cx.err(v.span(), format!("{key}: from = {from}, to = {to} with step = {step} never reaches `to`: the step must have the sign of to − from")));
            }
            let n = ((to - from) / step + 1e-9).floor() as u64 + 1;
            if n > MAX_AXIS_VALUES {
                return Err(cx.err(
                    v.span(),
                    format!("{key}: {n} steps is more than one axis may have (10⁸)"),
                ));
            }
            (0..n).map(|i| from + step * i as f64).collect()
        }
        (None, None) => return Err(cx.err(span, format!("{key}: a range needs `steps` or `step`"))),
    };
    Ok((values, log, true))
}

/// The wing, its axis line and its measured axis (`x_le_m` column), if given.
type WingAndAxis = (Wing, Option<AxisLine>, Option<LeadingEdge>);

fn parse_wing(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<WingAndAxis, SpecError> {
    let Some(t) = t else {
        return Ok((Wing::preset("robofly").expect("preset"), None, None));
    };
    let span_of = |k: &str| {
        t.get(k)
            .and_then(|i| i.span())
            .or(t.key(k).and_then(|k| k.span()))
    };
    for (key, _) in t.iter() {
        if !WING_KEYS.contains(&key) && key != "length_m" && key != "mean_chord_m" {
            let all = WING_KEYS
                .iter()
                .copied()
                .chain(["length_m", "mean_chord_m"]);
            return Err(cx.err(
                t.key(key).and_then(|k| k.span()),
                format!(
                    "unknown key `wing.{key}`{}; allowed are {}",
                    suggest(key, all),
                    WING_KEYS.join(", ") + ", length_m, mean_chord_m"
                ),
            ));
        }
    }
    let num = |k: &str| -> Result<Option<f64>, SpecError> {
        match t.get(k) {
            None => Ok(None),
            Some(item) => match item.as_value() {
                Some(v) => num_value(cx, &format!("wing.{k}"), v).map(Some),
                None => Err(cx.err(item.span(), format!("wing.{k} must be a number"))),
            },
        }
    };
    let mut leading_edge = None;
    let mut wing = match (t.get("preset"), t.get("planform"), t.get("csv")) {
        (Some(p), None, None) => {
            let name = str_value(cx, "wing.preset", p)?;
            Wing::preset(&name).map_err(|m| cx.err(p.span(), format!("wing.preset: {m}")))?
        }
        (None, _, Some(c)) => {
            let rel = str_value(cx, "wing.csv", c)?;
            let path = cx.dir.join(&rel);
            let (w, le) =
                Wing::read_csv(&path).map_err(|m| cx.err(c.span(), format!("wing.csv: {m}")))?;
            // The table fixes the size: R, c̄ (and x_le) are not stretched by the slots.
            for key in ["length_m", "mean_chord_m"] {
                if t.contains_key(key) {
                    return Err(cx.err(
                        t.key(key).and_then(|k| k.span()),
                        format!(
                            "wing.{key} cannot be given with wing.csv: a tabulated wing's size is its table's (R = {} m, c̄ = S/R = {} m from {rel}); scale the r, chord and x_le columns of the file instead",
                            w.length_m, w.mean_chord_m
                        ),
                    ));
                }
            }
            if le.is_some() && t.contains_key("axis_line") {
                return Err(cx.err(
                    t.key("axis_line").and_then(|k| k.span()),
                    format!("wing.axis_line and the x_le_m column of wing.csv ({rel}) both give the rotation axis: keep one"),
                ));
            }
            leading_edge = le;
            w
        }
        (None, Some(p), None) => {
            let kind = str_value(cx, "wing.planform", p)?;
            let planform = match kind.as_str() {
                "rectangular" => Planform::Rectangular,
                "elliptic" => Planform::Elliptic,
                "beta" => Planform::Beta {
                    r1_hat: num("r1_hat")?
                        .ok_or_else(|| cx.err(p.span(), "wing.planform = \"beta\" needs wing.r1_hat (a fraction of the wing length, 0 … 1)"))?,
                    r2_hat: num("r2_hat")?
                        .ok_or_else(|| cx.err(p.span(), "wing.planform = \"beta\" needs wing.r2_hat (a fraction of the wing length, 0 … 1)"))?,
                },
                other => {
                    return Err(cx.err(p.span(), format!("wing.planform = \"{other}\" is unknown: choose \"rectangular\", \"elliptic\" or \"beta\" (or give `csv` for a tabulated chord, or `preset`){}", suggest(other, ["rectangular", "elliptic", "beta"]))));
                }
            };
            let length = first_value(cx, t, "length_m")?.ok_or_else(|| {
                cx.err(
                    p.span(),
                    format!(
                        "wing.planform = \"{kind}\" needs wing.length_m (the wing length R, > 0 m)"
                    ),
                )
            })?;
            let chord = first_value(cx, t, "mean_chord_m")?.ok_or_else(|| {
                cx.err(
                    p.span(),
                    format!("wing.planform = \"{kind}\" needs wing.mean_chord_m (the mean chord S/R, > 0 m)"),
                )
            })?;
            Wing {
                name: kind.clone(),
                planform,
                length_m: length,
                mean_chord_m: chord,
                root_offset_m: 0.0,
            }
        }
        (None, None, None) => Wing::preset("robofly").expect("preset"),
        _ => {
            return Err(cx.err(
                t.iter().next().and_then(|(k, _)| span_of(k)),
                "wing: give one of `preset`, `planform` or `csv`",
            ))
        }
    };
    if let Some(off) = num("root_offset_m")? {
        wing.root_offset_m = off;
    }
    wing.validate()
        .map_err(|m| cx.err(None, format!("wing: {m}")))?;
    let axis_line = match t.get("axis_line") {
        None => None,
        Some(item) => {
            let tl = item.as_table_like().ok_or_else(|| {
                cx.err(
                    item.span(),
                    "wing.axis_line must be { angle_deg = …, point_m = [x, y] }",
                )
            })?;
            let angle = tl
                .get("angle_deg")
                .and_then(|v| v.as_value())
                .map(|v| num_value(cx, "wing.axis_line.angle_deg", v))
                .transpose()?
                .unwrap_or(0.0);
            let point = match tl.get("point_m").and_then(|v| v.as_array()) {
                Some(a) if a.len() == 2 => [
                    num_value(cx, "wing.axis_line.point_m", a.get(0).unwrap())?,
                    num_value(cx, "wing.axis_line.point_m", a.get(1).unwrap())?,
                ],
                _ => {
                    return Err(cx.err(
                        item.span(),
                        "wing.axis_line.point_m must be [x, y] in metres",
                    ))
                }
            };
            if !(angle.is_finite() && angle.abs() < 90.0) {
                return Err(cx.err(item.span(), format!("wing.axis_line.angle_deg = {angle} is out of range: must be between −90 and 90")));
            }
            Some(AxisLine {
                angle_deg: angle,
                point_m: point,
            })
        }
    };
    Ok((wing, axis_line, leading_edge))
}

/// The first value of a possibly-swept wing size key (the planform is built at that size).
fn first_value(cx: &Ctx, t: &dyn TableLike, key: &str) -> Result<Option<f64>, SpecError> {
    match t.get(key) {
        None => Ok(None),
        Some(item) => {
            let slot = if key == "length_m" {
                Slot::WingLength
            } else {
                Slot::MeanChord
            };
            Ok(Some(parse_slot(cx, "wing", slot, item)?.values[0]))
        }
    }
}

/// `kinematics.fourier`: coefficients, or a fit to a CSV (with its residuals).
#[allow(clippy::type_complexity)]
fn parse_fourier(
    cx: &Ctx,
    item: &Item,
) -> Result<(Fourier<f64>, Option<(PathBuf, FitReport)>), SpecError> {
    let t = item
        .as_table_like()
        .ok_or_else(|| cx.err(item.span(), "kinematics.fourier must be a table"))?;
    let terms = match t.get("terms") {
        None => 4,
        Some(v) => match v.as_integer() {
            Some(n) if n >= 1 && n as usize <= kinematics::MAX_FOURIER_TERMS => n as usize,
            _ => {
                return Err(cx.err(
                    v.span(),
                    format!(
                        "kinematics.fourier.terms must be a whole number from 1 to {}",
                        kinematics::MAX_FOURIER_TERMS
                    ),
                ))
            }
        },
    };
    if let Some(c) = t.get("csv") {
        let rel = str_value(cx, "kinematics.fourier.csv", c)?;
        let path = cx.dir.join(rel);
        let (fit, report) = Fourier::fit_csv(&path, terms)
            .map_err(|m| cx.err(c.span(), format!("kinematics.fourier.csv: {m}")))?;
        return Ok((fit, Some((path, report))));
    }
    // Coefficients in degrees: phi_a0, phi_a = [...], phi_b = [...], likewise theta_, psi_.
    let mut f = Fourier::zero();
    f.terms = terms;
    for (key, v) in t.iter() {
        let ok = key == "terms"
            || ["phi", "theta", "psi"].iter().any(|a| {
                [format!("{a}_a0"), format!("{a}_a"), format!("{a}_b")].contains(&key.to_string())
            });
        if !ok {
            return Err(cx.err(v.span(), format!("unknown key `kinematics.fourier.{key}`: allowed are terms, csv, phi_a0, phi_a, phi_b (and theta_…, psi_…), in degrees")));
        }
    }
    for (name, series) in [
        ("phi", &mut f.phi),
        ("theta", &mut f.theta),
        ("psi", &mut f.psi),
    ] {
        if let Some(v) = t.get(&format!("{name}_a0")).and_then(|i| i.as_value()) {
            series.a0 = num_value(cx, &format!("kinematics.fourier.{name}_a0"), v)?.to_radians();
        }
        for (suffix, out) in [("a", &mut series.a), ("b", &mut series.b)] {
            if let Some(item) = t.get(&format!("{name}_{suffix}")) {
                let arr = item.as_array().ok_or_else(|| {
                    cx.err(
                        item.span(),
                        format!(
                            "kinematics.fourier.{name}_{suffix} must be a list of {terms} numbers"
                        ),
                    )
                })?;
                if arr.len() > terms {
                    return Err(cx.err(
                        item.span(),
                        format!(
                            "kinematics.fourier.{name}_{suffix} has {} numbers but terms = {terms}",
                            arr.len()
                        ),
                    ));
                }
                for (i, v) in arr.iter().enumerate() {
                    out[i] = num_value(cx, &format!("kinematics.fourier.{name}_{suffix}"), v)?
                        .to_radians();
                }
            }
        }
    }
    Ok((f, None))
}

fn parse_sampling(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<Sampling, SpecError> {
    let Some(t) = t else {
        return Ok(Sampling::Grid);
    };
    for (key, v) in t.iter() {
        if !["mode", "count", "seed"].contains(&key) {
            return Err(cx.err(
                v.span().or(t.key(key).and_then(|k| k.span())),
                format!(
                    "unknown key `sampling.{key}`{}",
                    suggest(key, ["mode", "count", "seed"])
                ),
            ));
        }
    }
    let mode = match t.get("mode") {
        None => "grid".to_string(),
        Some(m) => str_value(cx, "sampling.mode", m)?,
    };
    let int = |k: &str, default: Option<u64>| -> Result<u64, SpecError> {
        match t.get(k) {
            None => default.ok_or_else(|| {
                cx.err(
                    t.get("mode").and_then(|m| m.span()),
                    format!(
                        "sampling.mode = \"{mode}\" needs sampling.{k} (a whole number ≥ 1: how many points)"
                    ),
                )
            }),
            Some(v) => match v.as_integer() {
                Some(n) if n >= 0 && (k != "count" || n >= 1) => Ok(n as u64),
                _ => Err(cx.err(
                    v.span(),
                    format!(
                        "sampling.{k} must be a whole number{}",
                        if k == "count" { " ≥ 1" } else { " ≥ 0" }
                    ),
                )),
            },
        }
    };
    match mode.as_str() {
        "grid" => Ok(Sampling::Grid),
        "random" => Ok(Sampling::Random { count: int("count", None)?, seed: int("seed", Some(0))? }),
        "sobol" => Ok(Sampling::Sobol { count: int("count", None)?, seed: int("seed", Some(0))? }),
        other => Err(cx.err(t.get("mode").and_then(|m| m.span()), format!("sampling.mode = \"{other}\" is unknown: choose \"grid\", \"random\" or \"sobol\"{}", suggest(other, ["grid", "random", "sobol"])))),
    }
}

/// The names of the parameter slots, for `--help` and docs: `section.key (unit): doc`.
pub fn slot_reference() -> String {
    let mut out = String::new();
    for (name, parts) in params::VECTOR_KEYS {
        let keys: Vec<&str> = parts.iter().map(|s| s.info().name).collect();
        out.push_str(&format!(
            "  [{}] {name} = [{}]  (vector key: a list of {} numbers; sweep a component by its own key, e.g. \"{}\" = [0.1, 0.2])\n",
            parts[0].info().section,
            parts.iter().map(|s| default_text(*s)).collect::<Vec<_>>().join(", "),
            parts.len(),
            keys[0]
        ));
    }
    for s in Slot::ALL {
        let i = s.info();
        let allowed = match i.kind {
            Kind::Choice(names) => format!("one of \"{}\"", names.join("\", \"")),
            Kind::Bool => "true or false".into(),
            Kind::Real { min, max } => match (min.is_finite(), max.is_finite()) {
                (true, true) => format!("{min} … {max} {}", i.unit),
                (true, false) if min > 0.0 && min < 1e-300 => format!("> 0 {}", i.unit),
                (true, false) => format!("≥ {min} {}", i.unit),
                _ => i.unit.to_string(),
            },
        };
        out.push_str(&format!(
            "  [{}] {} = {}  ({allowed}) {}\n",
            i.section,
            i.name,
            default_text(*s),
            i.doc
        ));
    }
    out
}

fn default_text(s: Slot) -> String {
    let i = s.info();
    match i.kind {
        Kind::Choice(names) => format!("\"{}\"", names[i.default as usize]),
        Kind::Bool => (i.default != 0.0).to_string(),
        _ => format!("{}", i.default),
    }
}
