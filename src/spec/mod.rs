//! The sweep spec (TOML): the wing, fluid, kinematics, body and model parameters, any of which
//! may be a sweep axis, plus resolution and sampling.
//!
//! A scalar slot (see [`crate::core::params`]) may be given as a single value, a list, `{ from, to,
//! steps }`, `{ from, to, step }`, or with `spacing = "log"` (`values`); the other keys are in
//! one table ([`keys`]). Each section has its parser (`wing`, `kinematics`, `slots`,
//! `resolution`, `sampling`, [`output`]) over the document of `document`. Every error names the
//! file, the line and column, the key, the value and what is allowed.

use crate::core::kinematics::{FitReport, Fourier};
use crate::core::params::{Params, Slot};
use crate::core::row::RowLayout;
use crate::core::wing::{AxisLine, Element, LeadingEdge, Wing};
use crate::sampling::pcg::unit_hash;
pub use crate::sampling::{Axis, Sampling};
use document::{section, Ctx};
use std::fmt;
use std::path::{Path, PathBuf};

mod document;
pub mod keys;
mod kinematics;
pub mod output;
mod resolution;
mod sampling;
mod slots;
mod values;
mod wing;

pub use keys::{key_reference, slot_reference};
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
    /// `body.drag_area_m2`: the body's drag area S_b (m²), whose drag ½ ρ V² S_b `trim` names
    /// `body_drag`.
    pub body_drag_area_m2: f64,
    /// The `[output]` table, as written: the reductions of the sweep ([`output`]; checked by
    /// `crate::reduce`).
    pub output: Output,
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

    /// Parses spec text. `file` names it in errors; `dir` resolves relative paths. The
    /// sections are read in this order (so a spec with several errors reports the first).
    pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Spec, SpecError> {
        let cx = Ctx {
            file,
            text,
            dir: dir.to_path_buf(),
        };
        let doc = cx.document()?;
        let root = doc.as_table();

        let wing = wing::parse(&cx, section(root, "wing"))?;
        wing::check_one_axis(&cx, section(root, "model"), &wing)?;
        let (wing, axis_line, leading_edge) = wing;
        let mut base = Params::<f64>::defaults();
        base[Slot::WingLength] = wing.length_m;
        base[Slot::MeanChord] = wing.mean_chord_m;
        // The preset first, so that the slots override it.
        let (fourier, fourier_fit) =
            kinematics::parse(&cx, section(root, "kinematics"), &mut base)?;
        let axes = slots::parse(&cx, root, &mut base)?;
        kinematics::check_family(&cx, section(root, "kinematics"), &base, &fourier, &axes)?;
        slots::check_dickinson_form(&cx, root, &base, &axes)?;
        let (time_samples, blade_elements) = resolution::parse(&cx, section(root, "resolution"))?;
        let sampling = sampling::parse(&cx, section(root, "sampling"))?;
        let output = output::parse(&cx, section(root, "output"));
        let body_drag_area_m2 = slots::drag_area(&cx, section(root, "body"))?;
        sampling::check_axes(&cx, section(root, "sampling"), sampling, &axes)?;
        kinematics::check_vectors(&cx, root, &base, &axes)?;
        sampling::grid_size(&cx, sampling, &axes)?;
        Ok(Spec {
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
            body_drag_area_m2,
            output,
        })
    }

    /// The layout of this spec's rows: its axes, the quantities, `valid`.
    pub fn layout(&self) -> RowLayout {
        RowLayout::new(self.axes.len())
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
