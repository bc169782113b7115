//! Calibration: the model's coefficients fitted to measured or CFD forces by linear
//! least squares, and the residual measured − model (SD02's wake-capture estimate, eq. 2 and
//! Fig. 4).
//!
//! The force is linear in each coefficient this module frees ([`FREE`]: the Dickinson form's
//! c0, c1, d0, d1 (docs/MODEL.md §6), C_rot of `rotational = "constant"` and the scale of
//! `rotational = "theory"` (§7, eq. 7.2), the rotational drag's C_rd (§7, eq. 7.4) and
//! `added_mass_scale` (§8)), so F(β) = F(0) + X β, where column j of the design matrix X is the
//! f64 reference model's force per unit of coefficient j, and F(0) the force with the free ones
//! at 0, each evaluated at the data's own sample times: all columns from one pass of the
//! element loop (`model::linear_sums`, the per-term forces), or where the span-moment collapse
//! holds one cheap evaluation per column. The columns are normalised,
//! X is factorised by SVD, and the solve reports the standard errors, the covariance and the
//! condition number. Linearity is checked on every fit: F(β̂) must equal F(0) + X β̂ to
//! round-off (at up to [`LINEARITY_SAMPLES`] samples), so a coefficient that stops being linear
//! is refused, not silently mis-fitted.

mod error;

pub use error::Error;

use crate::core::kinematics;
use crate::core::model::{self, Consts};
use crate::core::params::{Params, Rotational, Slot, Translational, VECTOR_KEYS};
use crate::core::real::Vec3;
use crate::io;
use crate::spec::Spec;
use nalgebra::{DMatrix, DVector};

/// The spec keys `--free` accepts: (key, the slots it frees). A vector key frees all its
/// components; a component key (`lift_coefficients[0]`) frees one.
pub const FREE: &[(&str, &[Slot])] = &[
    (
        "lift_coefficients",
        &[Slot::LiftCoefficient0, Slot::LiftCoefficient1],
    ),
    (
        "drag_coefficients",
        &[Slot::DragCoefficient0, Slot::DragCoefficient1],
    ),
    ("rotational_coefficient", &[Slot::RotationalCoefficient]),
    ("added_mass_scale", &[Slot::AddedMassScale]),
    (
        "rotational_drag_coefficient",
        &[Slot::RotationalDragCoefficient],
    ),
    ("rotational_theory_scale", &[Slot::RotationalTheoryScale]),
];

/// The header a forces CSV must have.
pub const HEADER: [&str; 4] = ["t_s", "fx_N", "fy_N", "fz_N"];

/// Singular-value ratio below which the design is taken as rank deficient (refused unless
/// `--ridge`), and above whose inverse a fit is reported as badly conditioned.
pub const RANK_TOLERANCE: f64 = 1e-10;
pub const ILL_CONDITIONED: f64 = 1e4;

/// The frame of the forces a fit reads, compares and reports (docs/MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// x_s forward, y_s left, z_s up: the model's own frame.
    StrokePlane,
    /// x horizontal in the direction of flight, y left, z vertical (up): the stroke-plane frame
    /// turned by the spec's stroke-plane angle β about y (`model::turn_xz`, docs/MODEL.md §2 and
    /// docs/frames.svg; the flight path's climb angle γ is measured from this horizontal).
    Lab,
}

impl Frame {
    /// `--forces-frame`'s names.
    pub const NAMES: [&'static str; 2] = ["stroke-plane", "lab"];

    pub fn parse(s: &str) -> Result<Frame, Error> {
        match s.trim() {
            "stroke-plane" => Ok(Frame::StrokePlane),
            "lab" => Ok(Frame::Lab),
            other => Err(Error::Invalid(format!(
                "--forces-frame {other}: allowed are {}",
                Frame::NAMES.join(", ")
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Frame::StrokePlane => Frame::NAMES[0],
            Frame::Lab => Frame::NAMES[1],
        }
    }

    /// A stroke-plane vector in this frame (β: `body.stroke_plane_angle_deg`).
    pub fn from_stroke_plane(self, beta_deg: f64, v: [f64; 3]) -> [f64; 3] {
        match self {
            Frame::StrokePlane => v,
            Frame::Lab => {
                let (x, z) = model::turn_xz(v[0], v[2], beta_deg);
                [x, v[1], z]
            }
        }
    }

    /// A vector of this frame in stroke-plane components.
    pub fn to_stroke_plane(self, beta_deg: f64, v: [f64; 3]) -> [f64; 3] {
        match self {
            Frame::StrokePlane => v,
            Frame::Lab => {
                let (x, z) = model::turn_xz(v[0], v[2], -beta_deg);
                [x, v[1], z]
            }
        }
    }
}

/// What a fit compares: the frame the data are given in (and the fit reports), and the force
/// components that least squares, K and the total r² use. Default: the stroke-plane frame, all
/// three components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Objective {
    pub frame: Frame,
    /// x, y, z.
    pub components: [bool; 3],
}

impl Default for Objective {
    fn default() -> Self {
        Objective {
            frame: Frame::StrokePlane,
            components: [true; 3],
        }
    }
}

/// Parses `--components x,z` (any of x, y, z, each once, at least one).
pub fn parse_components(list: &str) -> Result<[bool; 3], Error> {
    let mut out = [false; 3];
    for c in list.split(',').map(str::trim).filter(|c| !c.is_empty()) {
        let i = match c {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(Error::Invalid(format!(
                    "--components {list}: `{c}` is not a component; allowed are x, y, z (comma separated)"
                )))
            }
        };
        if out[i] {
            return Err(Error::Invalid(format!(
                "--components {list}: `{c}` is named twice"
            )));
        }
        out[i] = true;
    }
    if !out.iter().any(|&b| b) {
        return Err(Error::Invalid(format!(
            "--components {list}: names no component; allowed are x, y, z"
        )));
    }
    Ok(out)
}

impl Objective {
    /// The chosen components' names, `x,z`.
    pub fn component_names(&self) -> Vec<&'static str> {
        ["x", "y", "z"]
            .iter()
            .zip(self.components)
            .filter(|(_, b)| *b)
            .map(|(n, _)| *n)
            .collect()
    }

    /// K's definition over the chosen components, in words.
    pub fn k_definition(&self) -> String {
        let names = self.component_names();
        let sum =
            |f: &dyn Fn(&str) -> String| names.iter().map(|c| f(c)).collect::<Vec<_>>().join(" + ");
        let frame = match self.frame {
            Frame::StrokePlane => "stroke-plane frame (x_s forward, z_s up)".to_string(),
            Frame::Lab => {
                "lab frame (x horizontal in the direction of flight, z vertical; the stroke-plane frame turned by body.stroke_plane_angle_deg)".to_string()
            }
        };
        format!(
            "k_forces = ({})/({}), Δ = measured − model, {frame}",
            sum(&|c| format!("‖ΔF{c}‖₂")),
            sum(&|c| format!("‖F{c}‖₂"))
        )
    }
}

/// Measured forces: times and force vectors (stroke-plane frame), with the 1-based line of
/// each sample in `file`.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    pub file: String,
    pub t: Vec<f64>,
    pub f: Vec<[f64; 3]>,
    pub lines: Vec<usize>,
}

/// Parses a forces CSV (header `t_s,fx_N,fy_N,fz_N`, times strictly increasing). Every error
/// names the file, the line and the column.
pub fn parse_forces(text: &str, file: &str) -> Result<Samples, Error> {
    let mut s = Samples {
        file: file.to_string(),
        t: Vec::new(),
        f: Vec::new(),
        lines: Vec::new(),
    };
    let mut header_seen = false;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        let bad = |column, message| Error::Forces {
            file: file.to_string(),
            line: Some(line),
            column,
            message,
        };
        if !header_seen {
            if cells != HEADER {
                return Err(bad(
                    None,
                    format!(
                        "the header must be `{}` (time in s, force in N, stroke-plane frame), not `{l}`",
                        HEADER.join(",")
                    ),
                ));
            }
            header_seen = true;
            continue;
        }
        if cells.len() != HEADER.len() {
            return Err(bad(
                None,
                format!(
                    "{} values, expected {} ({})",
                    cells.len(),
                    HEADER.len(),
                    HEADER.join(",")
                ),
            ));
        }
        let mut v = [0.0; 4];
        for (c, cell) in cells.iter().enumerate() {
            let x: f64 = cell
                .parse()
                .map_err(|_| bad(Some(c + 1), format!("`{cell}` is not a number")))?;
            if !x.is_finite() {
                return Err(bad(Some(c + 1), format!("{cell} is not a finite number")));
            }
            v[c] = x;
        }
        if let (Some(&prev), Some(&pl)) = (s.t.last(), s.lines.last()) {
            if v[0] <= prev {
                return Err(bad(
                    Some(1),
                    format!(
                        "t = {} does not follow t = {prev} of line {pl}: times must increase strictly",
                        v[0]
                    ),
                ));
            }
        }
        s.t.push(v[0]);
        s.f.push([v[1], v[2], v[3]]);
        s.lines.push(line);
    }
    let whole = |message| Error::Forces {
        file: file.to_string(),
        line: None,
        column: None,
        message,
    };
    if !header_seen {
        return Err(whole(format!(
            "empty; expected the header `{}` and one line per sample",
            HEADER.join(",")
        )));
    }
    if s.t.is_empty() {
        return Err(whole("has a header but no samples".into()));
    }
    Ok(s)
}

/// Reads and parses a forces CSV.
pub fn read_forces(path: &std::path::Path) -> Result<Samples, Error> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| io::Error::Os {
        path: path.to_path_buf(),
        context: Some(format!("{file}: cannot read")),
        source,
    })?;
    parse_forces(&text, &file)
}

impl Samples {
    /// The samples with t0 ≤ t < t1 (half open, so that T1 = T0 + k/n takes exactly k
    /// wingbeats); the window must start inside the data.
    pub fn window(&self, t0: f64, t1: f64) -> Result<Samples, Error> {
        let (first, last) = (self.t[0], *self.t.last().unwrap());
        let (l0, l1) = (self.lines[0], *self.lines.last().unwrap());
        if !(t0.is_finite() && t1.is_finite()) {
            return Err(Error::Invalid(format!(
                "--window {t0},{t1}: T0 and T1 must be finite numbers (seconds)"
            )));
        }
        if t0.partial_cmp(&t1) != Some(std::cmp::Ordering::Less) {
            return Err(Error::Invalid(format!(
                "--window {t0},{t1}: T0 must be below T1 (seconds)"
            )));
        }
        if t0 < first || t1 > last {
            return Err(Error::Invalid(format!(
                "--window {t0},{t1} lies outside the data of {}: t runs from {first} s (line {l0}) to {last} s (line {l1})",
                self.file
            )));
        }
        let keep: Vec<usize> = (0..self.t.len())
            .filter(|&i| self.t[i] >= t0 && self.t[i] < t1)
            .collect();
        Ok(Samples {
            file: self.file.clone(),
            t: keep.iter().map(|&i| self.t[i]).collect(),
            f: keep.iter().map(|&i| self.f[i]).collect(),
            lines: keep.iter().map(|&i| self.lines[i]).collect(),
        })
    }
}

/// Parses `--free k1,k2,…` into slots (vector keys expand to their components), in order.
pub fn parse_free(list: &str) -> Result<Vec<Slot>, Error> {
    let mut out: Vec<Slot> = Vec::new();
    let known = || {
        let mut names: Vec<String> = Vec::new();
        for (k, slots) in FREE {
            names.push(k.to_string());
            if slots.len() > 1 {
                names.extend(slots.iter().map(|s| s.info().name.to_string()));
            }
        }
        names.join(", ")
    };
    for key in list.split(',').map(str::trim).filter(|k| !k.is_empty()) {
        let key = key.strip_prefix("model.").unwrap_or(key);
        let slots: Vec<Slot> = match FREE.iter().find(|(k, _)| *k == key) {
            Some((_, slots)) => slots.to_vec(),
            None => match FREE
                .iter()
                .flat_map(|(_, s)| s.iter())
                .find(|s| s.info().name == key)
            {
                Some(s) => vec![*s],
                None => {
                    return Err(Error::Invalid(format!(
                        "--free: unknown coefficient `{key}`; the model is linear in: {}",
                        known()
                    )))
                }
            },
        };
        for s in slots {
            if out.contains(&s) {
                return Err(Error::Invalid(format!(
                    "--free: `{}` is named twice (`{key}` frees it again)",
                    s.info().name
                )));
            }
            out.push(s);
        }
    }
    Ok(out)
}

/// Whether the spec's model uses a free slot (else its column would be zero).
fn check_used(p: &Params<f64>, s: Slot) -> Result<(), Error> {
    let name = s.info().name;
    let need = match s {
        Slot::LiftCoefficient0
        | Slot::LiftCoefficient1
        | Slot::DragCoefficient0
        | Slot::DragCoefficient1
            if p.option::<Translational>(Slot::Translational)
                != Some(Translational::DickinsonForm) =>
        {
            "translational = \"dickinson-form\""
        }
        Slot::RotationalCoefficient
            if p.option::<Rotational>(Slot::Rotational) != Some(Rotational::Constant) =>
        {
            "rotational = \"constant\""
        }
        Slot::AddedMassScale if !p.flag(Slot::AddedMass) => "added_mass = true",
        Slot::RotationalTheoryScale
            if p.option::<Rotational>(Slot::Rotational) != Some(Rotational::Theory) =>
        {
            "rotational = \"theory\""
        }
        _ => return Ok(()),
    };
    Err(Error::Invalid(format!(
        "--free {name}: the spec's model does not use it; set [model] {need}"
    )))
}

/// The model (f64 reference) at the sample times: per sample, the total force on the spec's
/// wings and its translational, rotational, added-mass and rotational-drag parts.
pub fn model_terms(spec: &Spec, p: &Params<f64>, t: &[f64]) -> Vec<[Vec3<f64>; 5]> {
    let elements = spec.elements();
    let mut k = Consts::new(p);
    k.collapse = model::collapse_for(&k, &elements);
    t.iter()
        .map(|&t| {
            let (_, w) = model::instant(p, &k, &spec.fourier, &elements, t);
            [
                w[0].force + w[1].force,
                w[0].trans + w[1].trans,
                w[0].rot + w[1].rot,
                w[0].added + w[1].added,
                w[0].rot_drag + w[1].rot_drag,
            ]
        })
        .collect()
}

/// The model (f64 reference) at the sample times split by linear coefficient, in one pass of
/// the element loop (`model::linear_sums`): per sample, the force in no coefficient and the
/// force per unit of each of `model::LINEAR`, stroke-plane vectors summed over the wings.
pub fn linear_terms(spec: &Spec, p: &Params<f64>, t: &[f64]) -> Vec<(Vec3<f64>, [Vec3<f64>; 8])> {
    use rayon::prelude::*;
    let elements = spec.elements();
    let k = Consts::new(p);
    let am_on = p.flag(Slot::AddedMass);
    t.par_iter()
        .map(|&t| {
            let w = model::pose(&kinematics::angles(p, &spec.fourier, t));
            let mut rest = Vec3::zero();
            let mut parts = [Vec3::zero(); 8];
            for mirror in [false, true].into_iter().take(k.wings) {
                let s = model::wing_section(&k, &w, mirror);
                let u_tip = model::tip(&k, &s).u;
                let l = model::linear_sums(&k, &s, u_tip, &elements, am_on);
                let v = |x: [f64; 2]| {
                    let f = w.chord * x[0] + w.normal * x[1];
                    if mirror {
                        model::mirrored(f)
                    } else {
                        f
                    }
                };
                rest = rest + v(l.rest);
                for (a, x) in parts.iter_mut().zip(l.parts) {
                    *a = *a + v(x);
                }
            }
            (rest, parts)
        })
        .collect()
}

/// The fixed force F(0) (the free coefficients at 0) and the design columns (the force per
/// unit of each free coefficient) at the sample times. Where the span-moment collapse holds,
/// each column is a model evaluation (O(samples) each); otherwise all come from one pass of
/// the element loop ([`linear_terms`]).
#[allow(clippy::type_complexity)]
fn design(
    spec: &Spec,
    p0: &Params<f64>,
    free: &[Slot],
    t: &[f64],
) -> (Vec<[f64; 3]>, Vec<Vec<[f64; 3]>>) {
    let elements = spec.elements();
    let k0 = Consts::new(p0);
    if model::collapse_for(&k0, &elements).is_some() {
        let f0 = forces(spec, p0, t);
        let cols = free
            .iter()
            .map(|&s| {
                let mut p = *p0;
                p[s] = 1.0;
                forces(spec, &p, t)
                    .iter()
                    .zip(&f0)
                    .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
                    .collect()
            })
            .collect();
        return (f0, cols);
    }
    let values = k0.linear_values();
    let index: Vec<usize> = free
        .iter()
        .map(|s| {
            model::LINEAR
                .iter()
                .position(|l| l == s)
                .expect("every free coefficient is linear")
        })
        .collect();
    let terms = linear_terms(spec, p0, t);
    let arr = |v: Vec3<f64>| [v.x, v.y, v.z];
    let f0 = terms
        .iter()
        .map(|(rest, parts)| {
            let mut f = *rest;
            for (j, part) in parts.iter().enumerate() {
                if !index.contains(&j) {
                    f = f + *part * values[j];
                }
            }
            arr(f)
        })
        .collect();
    let cols = index
        .iter()
        .map(|&j| terms.iter().map(|(_, parts)| arr(parts[j])).collect())
        .collect();
    (f0, cols)
}

/// Samples at which a fit checks the model at the fitted coefficients against F(0) + X β̂:
/// at most this many, spread evenly over the data.
pub const LINEARITY_SAMPLES: usize = 64;

fn forces(spec: &Spec, p: &Params<f64>, t: &[f64]) -> Vec<[f64; 3]> {
    model_terms(spec, p, t)
        .iter()
        .map(|v| [v[0].x, v[0].y, v[0].z])
        .collect()
}

/// Warnings for fitted values that are physically implausible, each naming the coefficient and
/// what it suggests: a negative added-mass scale, a rotational drag that feeds energy in
/// (C_rd < 0, docs/MODEL.md §7), a Dickinson-form C_D(90°) below C_D(0°) (§6).
pub fn implausible(p: &Params<f64>, free: &[Slot]) -> Vec<String> {
    let mut out = Vec::new();
    let freed = |s: Slot| free.contains(&s);
    if freed(Slot::AddedMassScale) && p[Slot::AddedMassScale] < 0.0 {
        out.push(format!(
            "added_mass_scale = {:.4} < 0: a negative added-mass force is unphysical; it is likely absorbing a force the model lacks (rotational drag: free rotational_drag_coefficient; wake capture) or a time offset between the data and the kinematics",
            p[Slot::AddedMassScale]
        ));
    }
    if freed(Slot::RotationalDragCoefficient) && p[Slot::RotationalDragCoefficient] < 0.0 {
        out.push(format!(
            "rotational_drag_coefficient = {:.4} < 0: the rotational drag feeds energy into the wing's rotation instead of damping it; it is likely fitting another unmodelled force",
            p[Slot::RotationalDragCoefficient]
        ));
    }
    let drag = [Slot::DragCoefficient0, Slot::DragCoefficient1];
    if drag.iter().any(|&s| freed(s))
        && p.option::<Translational>(Slot::Translational) == Some(Translational::DickinsonForm)
    {
        let cd = |deg: f64| {
            let (_, shape) = model::dickinson_shape(deg.to_radians());
            p[Slot::DragCoefficient0] + p[Slot::DragCoefficient1] * shape
        };
        let (c0, c90) = (cd(0.0), cd(90.0));
        if c90 < c0 {
            out.push(format!(
                "drag_coefficients give C_D(90°) = {c90:.4} below C_D(0°) = {c0:.4}: a plate broadside has more drag than edge-on; the data may not span enough angles of attack to separate d0 and d1"
            ));
        }
    }
    out
}

/// The warning for a `--window T0,T1` (half open: T0 ≤ t < T1) that is not a whole number of
/// wingbeats of `spec`, or `None`.
pub fn window_warning(spec: &Spec, t0: f64, t1: f64) -> Option<String> {
    let beats = (t1 - t0) / kinematics::period(&spec.base);
    let whole = beats.round();
    if whole >= 1.0 && (beats - whole).abs() <= 1e-6 * beats.max(1.0) {
        return None;
    }
    Some(format!(
        "--window {t0},{t1} spans {beats:.4} wingbeats, not a whole number: the fit weights the phases of the stroke unevenly"
    ))
}

/// A fit's result.
#[derive(Clone, Debug)]
pub struct Fit {
    pub free: Vec<Slot>,
    pub coefficients: Vec<f64>,
    pub standard_errors: Vec<f64>,
    pub covariance: Vec<Vec<f64>>,
    /// σ_max/σ_min of the column-normalised design matrix (1 with no free coefficient).
    pub condition_number: f64,
    pub ridge: Option<f64>,
    /// The parameter vector with the fitted coefficients.
    pub params: Params<f64>,
    /// Per sample: the fitted (or, with nothing free, the spec's) model force, F(0) + X β̂
    /// (equal to the model at β̂ to round-off: `linearity_error`).
    pub model: Vec<[f64; 3]>,
    /// Measured − model.
    pub residual: Vec<[f64; 3]>,
    /// 1 − SS_res/SS_tot per component (x, y, z) and over all three.
    pub r2: [f64; 3],
    pub r2_total: f64,
    /// Σ‖ΔF_c‖₂/Σ‖F_c‖₂ over the objective's components, in its frame (QSM-insects' measure
    /// with `--forces-frame lab --components x,z`): [`Objective::k_definition`].
    pub k_forces: f64,
    /// The frame of `model` and `residual` (the data's) and the components fitted.
    pub objective: Objective,
    pub n_samples: usize,
    /// Wingbeats the samples span (t_last − t_first) × frequency.
    pub cycles: f64,
    /// max |F(β̂) − (F(0) + X β̂)| over the force scale, at up to [`LINEARITY_SAMPLES`] samples
    /// spread over the data: the linearity check's round-off.
    pub linearity_error: f64,
    pub warnings: Vec<String>,
}

/// The slots' spec names, comma separated.
fn names(free: &[Slot]) -> String {
    free.iter()
        .map(|s| s.info().name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Names the coefficients along a null direction v of the normalised design.
fn inseparable(free: &[Slot], v: &[f64]) -> String {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let big: Vec<usize> = idx.into_iter().filter(|&i| v[i].abs() >= 0.1).collect();
    let names: Vec<&str> = big.iter().map(|&i| free[i].info().name).collect();
    let combo: Vec<String> = big
        .iter()
        .map(|&i| format!("{:+.3}·{}", v[i], free[i].info().name))
        .collect();
    let who = match names.len() {
        0 | 1 => format!("{} has no effect", names.first().copied().unwrap_or("?")),
        2 => format!("{} and {} are not separable", names[0], names[1]),
        _ => format!(
            "{} and {} are not separable",
            names[..names.len() - 1].join(", "),
            names[names.len() - 1]
        ),
    };
    format!(
        "{who} with these kinematics (normalised design columns nearly dependent: {} ≈ 0)",
        combo.join(" ")
    )
}

/// Fits the free coefficients of `spec` (one combination) to `data` (stroke-plane forces, all
/// three components). `free` empty: the residual of the spec's own model. `ridge`: λ added to
/// the normalised normal equations.
pub fn fit(spec: &Spec, data: &Samples, free: &[Slot], ridge: Option<f64>) -> Result<Fit, Error> {
    fit_with(spec, data, free, ridge, Objective::default())
}

/// [`fit`] with `data` given in `objective.frame`, least squares (and K, the total r²) over
/// `objective.components`.
pub fn fit_with(
    spec: &Spec,
    data: &Samples,
    free: &[Slot],
    ridge: Option<f64>,
    objective: Objective,
) -> Result<Fit, Error> {
    check_ridge(ridge)?;
    let prep = prepare(spec, data, free, objective)?;
    let sol = solve(&prep.x, &prep.y, free, ridge)?;
    finish(spec, data, free, ridge, objective, &prep, sol)
}

fn check_ridge(ridge: Option<f64>) -> Result<(), Error> {
    if let Some(l) = ridge {
        if !(l >= 0.0 && l.is_finite()) {
            return Err(Error::Invalid(format!(
                "--ridge {l}: must be a finite number ≥ 0"
            )));
        }
    }
    Ok(())
}

/// One run of a joint fit ([`fit_joint`]): its spec (one combination), its data (in the
/// objective's frame) and the weight of its rows in the least squares.
#[derive(Clone, Copy, Debug)]
pub struct Case<'a> {
    pub spec: &'a Spec,
    pub data: &'a Samples,
    pub weight: f64,
}

/// A joint fit: one set of coefficients for several runs, each run's fit at them (its own
/// model, residual, r² and K), and the total K and r² over all runs.
#[derive(Clone, Debug)]
pub struct Joint {
    pub cases: Vec<Fit>,
    pub weights: Vec<f64>,
    /// Each run's spec and forces file, as named.
    pub sources: Vec<(String, String)>,
    /// K over all the runs' samples: Σ_c ‖ΔF_c‖₂ / Σ_c ‖F_c‖₂ over the chosen components, each
    /// norm taken over every run's samples.
    pub k_forces: f64,
    /// 1 − Σ SS_res / Σ SS_tot over the runs and the chosen components (each run about its own
    /// mean).
    pub r2_total: f64,
    /// The fit's warnings, each once.
    pub warnings: Vec<String>,
}

/// Fits one set of the free coefficients to several runs at once (different kinematics, wings
/// or flight speeds): the runs' least-squares rows stacked, run i's scaled by √w_i, and solved
/// as one design. Every run's spec must use every free coefficient.
pub fn fit_joint(
    cases: &[Case],
    free: &[Slot],
    ridge: Option<f64>,
    objective: Objective,
) -> Result<Joint, Error> {
    check_ridge(ridge)?;
    if cases.is_empty() {
        return Err(Error::Invalid(
            "--case: a joint fit needs at least one run".into(),
        ));
    }
    for (i, c) in cases.iter().enumerate() {
        if !(c.weight > 0.0 && c.weight.is_finite()) {
            return Err(Error::Invalid(format!(
                "--weights: the weight of run {} ({}) is {}; weights must be finite numbers > 0",
                i + 1,
                c.spec.source,
                c.weight
            )));
        }
    }
    let preps = cases
        .iter()
        .map(|c| prepare(c.spec, c.data, free, objective))
        .collect::<Result<Vec<_>, _>>()?;
    let rows: usize = preps.iter().map(|p| p.x.nrows()).sum();
    let m = free.len();
    let mut x = DMatrix::<f64>::zeros(rows, m);
    let mut y = DVector::<f64>::zeros(rows);
    let mut at = 0;
    for (p, c) in preps.iter().zip(cases) {
        let w = c.weight.sqrt();
        let r = p.x.nrows();
        x.rows_mut(at, r).copy_from(&(&p.x * w));
        y.rows_mut(at, r).copy_from(&(&p.y * w));
        at += r;
    }
    let sol = solve(&x, &y, free, ridge)?;
    let fits = cases
        .iter()
        .zip(&preps)
        .map(|(c, p)| finish(c.spec, c.data, free, ridge, objective, p, sol.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let (mut res, mut tot) = (0.0, 0.0);
    let (mut dn, mut fnorm) = ([0.0f64; 3], [0.0f64; 3]);
    for (f, c) in fits.iter().zip(cases) {
        let n = c.data.t.len() as f64;
        for k in 0..3 {
            if !objective.components[k] {
                continue;
            }
            let mean = c.data.f.iter().map(|v| v[k]).sum::<f64>() / n;
            res += f.residual.iter().map(|v| v[k] * v[k]).sum::<f64>();
            tot += c.data.f.iter().map(|v| (v[k] - mean).powi(2)).sum::<f64>();
            dn[k] += f.residual.iter().map(|v| v[k] * v[k]).sum::<f64>();
            fnorm[k] += c.data.f.iter().map(|v| v[k] * v[k]).sum::<f64>();
        }
    }
    let k_forces =
        dn.iter().map(|v| v.sqrt()).sum::<f64>() / fnorm.iter().map(|v| v.sqrt()).sum::<f64>();
    let mut warnings: Vec<String> = Vec::new();
    for w in fits.iter().flat_map(|f| f.warnings.iter()) {
        if !warnings.contains(w) {
            warnings.push(w.clone());
        }
    }
    Ok(Joint {
        weights: cases.iter().map(|c| c.weight).collect(),
        sources: cases
            .iter()
            .map(|c| (c.spec.source.to_string(), c.data.file.clone()))
            .collect(),
        cases: fits,
        k_forces,
        r2_total: if tot > 0.0 { 1.0 - res / tot } else { f64::NAN },
        warnings,
    })
}

impl Joint {
    /// The JSON report: the shared coefficients (as a single fit reports them), the total K and
    /// r², and per run its spec, data, weight, K and r².
    pub fn report(&self) -> serde_json::Value {
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        let first = &self.cases[0];
        let mut r = first.report();
        r["format"] = serde_json::json!("flapsweep fit (joint)");
        r["k_forces"] = num(self.k_forces);
        r["r2"] = serde_json::json!({ "total": num(self.r2_total) });
        r["warnings"] = serde_json::json!(self.warnings);
        r["n_samples"] = serde_json::json!(self.cases.iter().map(|f| f.n_samples).sum::<usize>());
        r.as_object_mut().unwrap().remove("cycles");
        r["cases"] = serde_json::Value::Array(
            self.cases
                .iter()
                .zip(&self.weights)
                .zip(&self.sources)
                .map(|((f, w), (spec, forces))| {
                    serde_json::json!({
                        "spec": spec,
                        "forces": forces,
                        "weight": w,
                        "n_samples": f.n_samples,
                        "cycles": f.cycles,
                        "k_forces": num(f.k_forces),
                        "r2": { "fx": num(f.r2[0]), "fy": num(f.r2[1]), "fz": num(f.r2[2]), "total": num(f.r2_total) },
                    })
                })
                .collect(),
        );
        r
    }
}

/// One case's design, checked: F(0) and the columns (stroke-plane), and the least-squares rows
/// (in the objective's frame and components).
struct Prepared {
    f0: Vec<[f64; 3]>,
    cols: Vec<Vec<[f64; 3]>>,
    x: DMatrix<f64>,
    y: DVector<f64>,
}

fn prepare(
    spec: &Spec,
    data: &Samples,
    free: &[Slot],
    objective: Objective,
) -> Result<Prepared, Error> {
    if spec.combinations() != 1 || !spec.axes.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: sweeps {} parameter(s); a fit needs one combination: give single values",
            spec.source,
            spec.axes.len()
        )));
    }
    let base = spec.base;
    for &s in free {
        check_used(&base, s)?;
    }
    let (n, m) = (data.t.len(), free.len());
    if n < m.max(1) {
        return Err(Error::Invalid(format!(
            "{}: lines {}–{} hold {n} sample(s), fewer than the {m} free coefficient(s) ({})",
            data.file,
            data.lines[0],
            data.lines[n - 1],
            names(free)
        )));
    }
    let mut p0 = base;
    for &s in free {
        p0[s] = 0.0;
    }
    let (f0, cols) = design(spec, &p0, free, &data.t);
    // F(0) and the columns in the data's frame (a rotation: linear), the chosen components.
    let tilt = base[Slot::StrokePlaneAngle];
    let frame = objective.frame;
    let f0_frame: Vec<[f64; 3]> = f0
        .iter()
        .map(|v| frame.from_stroke_plane(tilt, *v))
        .collect();
    let cols_frame: Vec<Vec<[f64; 3]>> = cols
        .iter()
        .map(|c| {
            c.iter()
                .map(|v| frame.from_stroke_plane(tilt, *v))
                .collect()
        })
        .collect();
    let comps: Vec<usize> = (0..3).filter(|&c| objective.components[c]).collect();
    let nc = comps.len();
    if nc == 0 {
        return Err(Error::Invalid("--components: names no component".into()));
    }
    let rows = nc * n;
    let mut x = DMatrix::<f64>::zeros(rows, m);
    let mut y = DVector::<f64>::zeros(rows);
    for i in 0..n {
        for (r, &c) in comps.iter().enumerate() {
            y[nc * i + r] = data.f[i][c] - f0_frame[i][c];
            for j in 0..m {
                x[(nc * i + r, j)] = cols_frame[j][i][c];
            }
        }
    }
    Ok(Prepared { f0, cols, x, y })
}

/// The least-squares solution of a design.
#[derive(Clone)]
struct Solution {
    beta: Vec<f64>,
    cov: Vec<Vec<f64>>,
    condition_number: f64,
    warnings: Vec<String>,
}

fn solve(
    x: &DMatrix<f64>,
    y: &DVector<f64>,
    free: &[Slot],
    ridge: Option<f64>,
) -> Result<Solution, Error> {
    let (rows, m) = (x.nrows(), free.len());
    let (x, y) = (x.clone(), y.clone());
    let mut warnings = Vec::new();
    let mut beta = vec![0.0; m];
    let mut cov = vec![vec![0.0; m]; m];
    let mut condition_number = 1.0;
    if m > 0 {
        let scale: Vec<f64> = (0..m).map(|j| x.column(j).norm()).collect();
        for (j, &s) in scale.iter().enumerate() {
            if s == 0.0 {
                return Err(Error::Inseparable(format!(
                    "{} has no effect on the force with these kinematics: its design column is zero",
                    free[j].info().name
                )));
            }
        }
        let mut xs = x.clone();
        for (j, s) in scale.iter().enumerate() {
            xs.column_mut(j).scale_mut(1.0 / s);
        }
        let svd = xs.clone().svd(true, true);
        let (u, vt) = (svd.u.as_ref().unwrap(), svd.v_t.as_ref().unwrap());
        let sv = &svd.singular_values;
        let (mut imin, mut smax) = (0usize, 0.0f64);
        for i in 0..sv.len() {
            smax = smax.max(sv[i]);
            if sv[i] < sv[imin] {
                imin = i;
            }
        }
        let smin = sv[imin];
        condition_number = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        let null: Vec<f64> = vt.row(imin).iter().copied().collect();
        if smin <= RANK_TOLERANCE * smax && ridge.is_none() {
            return Err(Error::Inseparable(format!(
                "{} (condition number {condition_number:.3e}): the fit is rank deficient; free fewer coefficients, use kinematics that separate them, or regularise with --ridge λ",
                inseparable(free, &null)
            )));
        }
        if condition_number > ILL_CONDITIONED {
            warnings.push(format!(
                "badly conditioned (condition number {condition_number:.3e} > {ILL_CONDITIONED:.0e}): {}; the standard errors are large and the coefficients trade off against each other",
                inseparable(free, &null)
            ));
        }
        // No ridge: β_s = V Σ⁻¹ Uᵀ y, Var(β_s) = s² V Σ⁻² Vᵀ. Ridge λ: the normal equations
        // (X_sᵀX_s + λI) β_s = X_sᵀ y, Var(β_s) = s² A⁻¹ X_sᵀX_s A⁻¹ with A = X_sᵀX_s + λI.
        let mut bs = vec![0.0; m];
        let mut cov_s = DMatrix::<f64>::zeros(m, m);
        match ridge {
            None => {
                let uty = u.transpose() * &y;
                for (j, b) in bs.iter_mut().enumerate() {
                    for i in 0..sv.len() {
                        *b += vt[(i, j)] * uty[i] / sv[i];
                    }
                }
                for a in 0..m {
                    for b in 0..m {
                        for i in 0..sv.len() {
                            cov_s[(a, b)] += vt[(i, a)] * vt[(i, b)] / (sv[i] * sv[i]);
                        }
                    }
                }
            }
            Some(lambda) => {
                let xtx = xs.transpose() * &xs;
                let a = &xtx + DMatrix::<f64>::identity(m, m) * lambda;
                let inv = a.try_inverse().ok_or_else(|| {
                    Error::Inseparable(format!(
                        "--ridge {lambda}: the regularised system is singular; use a larger λ"
                    ))
                })?;
                let b = &inv * (xs.transpose() * &y);
                bs.copy_from_slice(b.as_slice());
                cov_s = &inv * xtx * &inv;
            }
        }
        for j in 0..m {
            beta[j] = bs[j] / scale[j];
        }
        let fit = &x * DVector::from_column_slice(&beta);
        let ss: f64 = (&y - &fit).norm_squared();
        let dof = rows.saturating_sub(m);
        let s2 = if dof > 0 { ss / dof as f64 } else { f64::NAN };
        for a in 0..m {
            for b in 0..m {
                cov[a][b] = s2 * cov_s[(a, b)] / (scale[a] * scale[b]);
            }
        }
    }
    Ok(Solution {
        beta,
        cov,
        condition_number,
        warnings,
    })
}

/// A case's [`Fit`] at the solution: the fitted model, the linearity check, the residual, r²
/// and K.
fn finish(
    spec: &Spec,
    data: &Samples,
    free: &[Slot],
    ridge: Option<f64>,
    objective: Objective,
    prep: &Prepared,
    sol: Solution,
) -> Result<Fit, Error> {
    let base = spec.base;
    let (n, m) = (data.t.len(), free.len());
    let (f0, cols) = (&prep.f0, &prep.cols);
    let Solution {
        beta,
        cov,
        condition_number,
        mut warnings,
    } = sol;
    let tilt = base[Slot::StrokePlaneAngle];
    let frame = objective.frame;
    let comps: Vec<usize> = (0..3).filter(|&c| objective.components[c]).collect();
    let mut params = base;
    for (&s, &b) in free.iter().zip(&beta) {
        params[s] = b;
    }
    // The fitted model F(0) + X β̂ at every sample, and linearity: the model itself at β̂
    // against it, at up to LINEARITY_SAMPLES samples spread over the data.
    let mut model = vec![[0.0; 3]; n];
    let mut force_scale = 0.0f64;
    for i in 0..n {
        for c in 0..3 {
            let mut lin_f = f0[i][c];
            let mut abs = f0[i][c].abs();
            for j in 0..m {
                lin_f += cols[j][i][c] * beta[j];
                abs += (cols[j][i][c] * beta[j]).abs();
            }
            model[i][c] = lin_f;
            force_scale = force_scale.max(abs);
        }
    }
    let step = n.div_ceil(LINEARITY_SAMPLES).max(1);
    let checked: Vec<usize> = (0..n).step_by(step).chain([n - 1]).collect();
    let t_checked: Vec<f64> = checked.iter().map(|&i| data.t[i]).collect();
    let mut lin = 0.0f64;
    for (&i, f) in checked.iter().zip(forces(spec, &params, &t_checked)) {
        for c in 0..3 {
            lin = lin.max((f[c] - model[i][c]).abs());
        }
    }
    let linearity_error = if force_scale > 0.0 {
        lin / force_scale
    } else {
        0.0
    };
    if linearity_error > 1e-9 {
        return Err(Error::NotLinear {
            free: free.to_vec(),
            linearity_error,
        });
    }
    // From here on the model is in the data's frame.
    let model: Vec<[f64; 3]> = model
        .iter()
        .map(|v| frame.from_stroke_plane(tilt, *v))
        .collect();
    let residual: Vec<[f64; 3]> = data
        .f
        .iter()
        .zip(&model)
        .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
        .collect();
    warnings.extend(implausible(&params, free));
    let mut r2 = [0.0; 3];
    let (mut res_all, mut tot_all) = (0.0, 0.0);
    let mut norms = [[0.0f64; 2]; 3];
    for c in 0..3 {
        let mean = data.f.iter().map(|v| v[c]).sum::<f64>() / n as f64;
        let res: f64 = residual.iter().map(|v| v[c] * v[c]).sum();
        let tot: f64 = data.f.iter().map(|v| (v[c] - mean).powi(2)).sum();
        r2[c] = if tot > 0.0 { 1.0 - res / tot } else { f64::NAN };
        if objective.components[c] {
            res_all += res;
            tot_all += tot;
        }
        norms[c] = [
            res.sqrt(),
            data.f.iter().map(|v| v[c] * v[c]).sum::<f64>().sqrt(),
        ];
    }
    let k_num: f64 = comps.iter().map(|&c| norms[c][0]).sum();
    let k_den: f64 = comps.iter().map(|&c| norms[c][1]).sum();
    let k_forces = k_num / k_den;
    let freq = 1.0 / kinematics::period(&base);
    let standard_errors: Vec<f64> = (0..m).map(|j| cov[j][j].max(0.0).sqrt()).collect();
    // Overflow (forces near the largest double square to ∞): refused, not reported as a fit.
    let finite = beta.iter().chain(&standard_errors).all(|v| v.is_finite())
        && model.iter().flatten().all(|v| v.is_finite())
        && res_all.is_finite()
        && tot_all.is_finite();
    if !finite {
        let peak = data.f.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        return Err(Error::Invalid(format!(
            "{}: the fit overflows (a coefficient, its standard error or a sum of squares is not finite): the forces reach {peak:e} N, and their squares must stay below about 1.8e308; check the units (forces in N)",
            data.file
        )));
    }
    Ok(Fit {
        free: free.to_vec(),
        coefficients: beta,
        standard_errors,
        covariance: cov,
        condition_number,
        ridge,
        params,
        model,
        residual,
        r2,
        r2_total: if tot_all > 0.0 {
            1.0 - res_all / tot_all
        } else {
            f64::NAN
        },
        k_forces,
        objective,
        n_samples: n,
        cycles: (data.t[n - 1] - data.t[0]) * freq,
        linearity_error,
        warnings,
    })
}

impl Fit {
    /// `(key, value)` pairs keyed by spec key: a vector key whose components are all free is
    /// one list, otherwise each free component has its own key (`f` picks the value).
    fn keyed(&self, f: &[f64]) -> serde_json::Map<String, serde_json::Value> {
        let mut out = serde_json::Map::new();
        let mut done: Vec<Slot> = Vec::new();
        for (i, &s) in self.free.iter().enumerate() {
            if done.contains(&s) {
                continue;
            }
            if let Some((name, parts)) = VECTOR_KEYS.iter().find(|(_, p)| p.contains(&s)) {
                if parts.iter().all(|p| self.free.contains(p)) {
                    let v: Vec<f64> = parts
                        .iter()
                        .map(|p| f[self.free.iter().position(|q| q == p).unwrap()])
                        .collect();
                    out.insert(name.to_string(), serde_json::json!(v));
                    done.extend(parts.iter());
                    continue;
                }
            }
            out.insert(s.info().name.to_string(), serde_json::json!(f[i]));
            done.push(s);
        }
        out
    }

    /// The JSON report.
    pub fn report(&self) -> serde_json::Value {
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        serde_json::json!({
            "format": "flapsweep fit",
            "coefficients": self.keyed(&self.coefficients),
            "standard_errors": self.keyed(&self.standard_errors),
            "covariance": {
                "order": self.free.iter().map(|s| s.info().name).collect::<Vec<_>>(),
                "matrix": self.covariance,
            },
            "condition_number": num(self.condition_number),
            "ridge": self.ridge,
            "k_forces": num(self.k_forces),
            "k_forces_definition": self.objective.k_definition(),
            "forces_frame": self.objective.frame.name(),
            "components": self.objective.component_names(),
            "r2": { "fx": num(self.r2[0]), "fy": num(self.r2[1]), "fz": num(self.r2[2]), "total": num(self.r2_total) },
            "n_samples": self.n_samples,
            "cycles": self.cycles,
            "linearity_error": self.linearity_error,
            "warnings": self.warnings,
            "spec_snippet": self.snippet(),
        })
    }

    /// The fitted coefficients as a `[model]` snippet to paste into a spec.
    pub fn snippet(&self) -> String {
        let mut out = String::from("[model]\n");
        let p = &self.params;
        if self
            .free
            .iter()
            .any(|s| VECTOR_KEYS.iter().any(|(_, parts)| parts.contains(s)))
        {
            out.push_str("translational = \"dickinson-form\"\n");
        }
        let mut done: Vec<Slot> = Vec::new();
        for &s in &self.free {
            if done.contains(&s) {
                continue;
            }
            if let Some((name, parts)) = VECTOR_KEYS.iter().find(|(_, q)| q.contains(&s)) {
                let v: Vec<String> = parts.iter().map(|q| format!("{}", p[*q])).collect();
                out.push_str(&format!("{name} = [{}]\n", v.join(", ")));
                done.extend(parts.iter());
            } else {
                if s == Slot::RotationalCoefficient {
                    out.push_str("rotational = \"constant\"\n");
                }
                out.push_str(&format!("{} = {}\n", s.info().name, p[s]));
                done.push(s);
            }
        }
        out
    }
}

/// The traces CSV of a fit: per sample the time, the measured force, the model force, its
/// translational, rotational, added-mass and rotational-drag terms, and the residual measured −
/// model, in the stroke-plane frame (`fx_N`, …); then the measured force, the model and the
/// residual in the lab frame (`lab_fx_N`, …: x horizontal in the direction of flight, z
/// vertical, docs/MODEL.md §2), whichever frame the data were given in.
pub fn traces_csv(spec: &Spec, data: &Samples, fit: &Fit) -> String {
    let mut out = String::from("t_s");
    for part in [
        "",
        "model_",
        "trans_",
        "rot_",
        "added_",
        "rotdrag_",
        "residual_",
        "lab_",
        "lab_model_",
        "lab_residual_",
    ] {
        for c in ["fx_N", "fy_N", "fz_N"] {
            out.push_str(&format!(",{part}{c}"));
        }
    }
    out.push('\n');
    let tilt = spec.base[Slot::StrokePlaneAngle];
    let frame = fit.objective.frame;
    let sp = |v: [f64; 3]| frame.to_stroke_plane(tilt, v);
    let lab = |v: [f64; 3]| Frame::Lab.from_stroke_plane(tilt, sp(v));
    let terms = model_terms(spec, &fit.params, &data.t);
    for (i, &[_, tr, ro, ad, rd]) in terms.iter().enumerate() {
        let mut row = vec![data.t[i]];
        row.extend(sp(data.f[i]));
        row.extend(sp(fit.model[i]));
        for v in [tr, ro, ad, rd] {
            row.extend([v.x, v.y, v.z]);
        }
        row.extend(sp(fit.residual[i]));
        row.extend(lab(data.f[i]));
        row.extend(lab(fit.model[i]));
        row.extend(lab(fit.residual[i]));
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}
