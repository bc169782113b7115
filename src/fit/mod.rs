//! Calibration: the model's coefficients fitted to measured or CFD forces by linear
//! least squares, and the residual measured − model (SD02's wake-capture estimate, eq. 2 and
//! Fig. 4).
//!
//! The force is linear in each coefficient this module frees ([`FREE`]: the Dickinson form's
//! c0, c1, d0, d1 (docs/MODEL.md §6), C_rot of `rotational = "constant"` (§7) and
//! `added_mass_scale` (§8)), so F(β) = F(0) + X β, where column j of the design matrix X is the
//! f64 reference model's force with coefficient j at 1 and the other free ones at 0, minus the
//! fixed part F(0), each evaluated at the data's own sample times. The columns are normalised,
//! X is factorised by SVD, and the solve reports the standard errors, the covariance and the
//! condition number. Linearity is checked on every fit: F(β̂) must equal F(0) + X β̂ to
//! round-off, so a coefficient that stops being linear is refused, not silently mis-fitted.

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
];

/// The header a forces CSV must have.
pub const HEADER: [&str; 4] = ["t_s", "fx_N", "fy_N", "fz_N"];

/// Singular-value ratio below which the design is taken as rank deficient (refused unless
/// `--ridge`), and above whose inverse a fit is reported as badly conditioned.
pub const RANK_TOLERANCE: f64 = 1e-10;
pub const ILL_CONDITIONED: f64 = 1e6;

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
    /// The samples with t0 ≤ t ≤ t1; the window must lie inside the data.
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
            .filter(|&i| self.t[i] >= t0 && self.t[i] <= t1)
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
        _ => return Ok(()),
    };
    Err(Error::Invalid(format!(
        "--free {name}: the spec's model does not use it; set [model] {need}"
    )))
}

/// The model (f64 reference) at the sample times: per sample, the total force on the spec's
/// wings and its translational, rotational and added-mass parts.
pub fn model_terms(spec: &Spec, p: &Params<f64>, t: &[f64]) -> Vec<[Vec3<f64>; 4]> {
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
            ]
        })
        .collect()
}

fn forces(spec: &Spec, p: &Params<f64>, t: &[f64]) -> Vec<[f64; 3]> {
    model_terms(spec, p, t)
        .iter()
        .map(|v| [v[0].x, v[0].y, v[0].z])
        .collect()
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
    /// Per sample: the fitted (or, with nothing free, the spec's) model force.
    pub model: Vec<[f64; 3]>,
    /// Measured − model.
    pub residual: Vec<[f64; 3]>,
    /// 1 − SS_res/SS_tot per component (x, y, z) and over all three.
    pub r2: [f64; 3],
    pub r2_total: f64,
    /// (‖ΔFx‖₂ + ‖ΔFz‖₂)/(‖Fx‖₂ + ‖Fz‖₂), Δ = measured − model (QSM-insects' measure).
    pub k_forces: f64,
    pub n_samples: usize,
    /// Wingbeats the samples span (t_last − t_first) × frequency.
    pub cycles: f64,
    /// max |F(β̂) − (F(0) + X β̂)| over the force scale: the linearity check's round-off.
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

/// Fits the free coefficients of `spec` (one combination) to `data`. `free` empty: the
/// residual of the spec's own model. `ridge`: λ added to the normalised normal equations.
pub fn fit(spec: &Spec, data: &Samples, free: &[Slot], ridge: Option<f64>) -> Result<Fit, Error> {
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
    if let Some(l) = ridge {
        if !(l >= 0.0 && l.is_finite()) {
            return Err(Error::Invalid(format!(
                "--ridge {l}: must be a finite number ≥ 0"
            )));
        }
    }
    let mut p0 = base;
    for &s in free {
        p0[s] = 0.0;
    }
    let f0 = forces(spec, &p0, &data.t);
    let mut cols: Vec<Vec<[f64; 3]>> = Vec::with_capacity(m);
    for &s in free {
        let mut p = p0;
        p[s] = 1.0;
        let fj = forces(spec, &p, &data.t);
        cols.push(
            fj.iter()
                .zip(&f0)
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
                .collect(),
        );
    }
    let rows = 3 * n;
    let mut x = DMatrix::<f64>::zeros(rows, m);
    let mut y = DVector::<f64>::zeros(rows);
    for i in 0..n {
        for c in 0..3 {
            y[3 * i + c] = data.f[i][c] - f0[i][c];
            for j in 0..m {
                x[(3 * i + c, j)] = cols[j][i][c];
            }
        }
    }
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
                "badly conditioned (condition number {condition_number:.3e}): {}",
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
    let mut params = base;
    for (&s, &b) in free.iter().zip(&beta) {
        params[s] = b;
    }
    // Linearity: the model at β̂ against F(0) + X β̂.
    let model = forces(spec, &params, &data.t);
    let mut lin = 0.0f64;
    let mut force_scale = 0.0f64;
    for i in 0..n {
        for c in 0..3 {
            let mut lin_f = f0[i][c];
            let mut abs = f0[i][c].abs();
            for j in 0..m {
                lin_f += cols[j][i][c] * beta[j];
                abs += (cols[j][i][c] * beta[j]).abs();
            }
            lin = lin.max((model[i][c] - lin_f).abs());
            force_scale = force_scale.max(abs);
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
    let residual: Vec<[f64; 3]> = data
        .f
        .iter()
        .zip(&model)
        .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
        .collect();
    let mut r2 = [0.0; 3];
    let (mut res_all, mut tot_all) = (0.0, 0.0);
    let mut norms = [[0.0f64; 2]; 3];
    for c in 0..3 {
        let mean = data.f.iter().map(|v| v[c]).sum::<f64>() / n as f64;
        let res: f64 = residual.iter().map(|v| v[c] * v[c]).sum();
        let tot: f64 = data.f.iter().map(|v| (v[c] - mean).powi(2)).sum();
        r2[c] = if tot > 0.0 { 1.0 - res / tot } else { f64::NAN };
        res_all += res;
        tot_all += tot;
        norms[c] = [
            res.sqrt(),
            data.f.iter().map(|v| v[c] * v[c]).sum::<f64>().sqrt(),
        ];
    }
    let k_forces = (norms[0][0] + norms[2][0]) / (norms[0][1] + norms[2][1]);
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
/// translational, rotational and added-mass terms, and the residual measured − model.
pub fn traces_csv(spec: &Spec, data: &Samples, fit: &Fit) -> String {
    let mut out = String::from("t_s");
    for part in ["", "model_", "trans_", "rot_", "added_", "residual_"] {
        for c in ["fx_N", "fy_N", "fz_N"] {
            out.push_str(&format!(",{part}{c}"));
        }
    }
    out.push('\n');
    let terms = model_terms(spec, &fit.params, &data.t);
    for (i, &[_, tr, ro, ad]) in terms.iter().enumerate() {
        let mut row = vec![data.t[i]];
        row.extend(data.f[i]);
        row.extend(fit.model[i]);
        for v in [tr, ro, ad] {
            row.extend([v.x, v.y, v.z]);
        }
        row.extend(fit.residual[i]);
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}
