//! Wing geometry: planforms, morphology and blade-element quadrature.
//!
//! Conventions (docs/MODEL.md §3):
//! - the spanwise coordinate `r` is measured from the flapping axis (the hinge), in metres;
//! - the leading edge is the straight line `y = 0` along the span and the chord extends to
//!   `y = −c(r)`, so the trailing edge is at negative `y`;
//! - wing length `R` (hinge to tip), area `S = ∫c dr`, mean chord `c̄ = S/R` (SD02);
//! - non-dimensional `r̂ = r/R`, `ĉ = c/c̄`, so that `∫ĉ dr̂ = 1`;
//! - Ellington (1984) moments of area `r̂k(S) = (∫ r̂^k ĉ dr̂)^(1/k)`; SD02 eq. 4 uses `r̂2²(S)`,
//!   the added mass (SD02 eq. 3) and rotational force (SD02 eq. 12) use `∫ĉ² dr̂` and `∫r̂ĉ² dr̂`.
//!
//! The chord between the hinge and `root_offset_m` is zero; the wing occupies `[root, R]`.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Chord distribution. Spanwise coordinate `r` is measured from the flapping axis (hinge), metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Planform {
    /// Constant chord `c = c̄ R / (R − root)` between `root_offset_m` and `R`.
    Rectangular,
    /// Half-ellipse chord `c ∝ sqrt(1 − ((r − r_mid)/h)²)` over `[root, R]`, `h` the half span
    /// of the occupied interval and `r_mid` its middle.
    Elliptic,
    /// Ellington (1984) beta distribution of chord over `[root_hat, 1]` mapped to `s ∈ [0, 1]`:
    /// `ĉ ∝ s^(p−1) (1 − s)^(q−1)` with `p = r̂1 [r̂1(1 − r̂1)/(r̂2² − r̂1²) − 1]`,
    /// `q = p (1 − r̂1)/r̂1`. With zero root offset `r̂1`, `r̂2` are the wing's moments of area;
    /// with a root offset they are the moments in the mapped variable `s`.
    Beta { r1_hat: f64, r2_hat: f64 },
    /// `(r_m, chord_m)` knots, strictly increasing `r`, chord ≥ 0; linear between knots and zero
    /// outside the first and last knot.
    PiecewiseLinear(Vec<[f64; 2]>),
}

/// A wing: planform shape plus its dimensions.
///
/// For `Rectangular`, `Elliptic` and `Beta` the fields `length_m`, `mean_chord_m` and
/// `root_offset_m` set the scale. For `PiecewiseLinear` the knots are authoritative: `length_m`
/// is the last knot's `r`, `root_offset_m` the first knot's `r` and `mean_chord_m = S/R`; build
/// such a wing with [`Wing::piecewise_linear`] (or [`Wing::from_csv`]), which computes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wing {
    pub name: String,
    pub planform: Planform,
    /// R: hinge to tip, metres.
    pub length_m: f64,
    /// c̄ = S / R, metres.
    pub mean_chord_m: f64,
    /// The wing starts at this `r` (chord 0 inside it), metres.
    pub root_offset_m: f64,
}

/// A straight rotation axis in the wing plane.
///
/// It passes through `point_m = (x spanwise, y chordwise)` at `angle_deg` from the span direction;
/// a positive angle means the axis moves toward the trailing edge (more negative `y`) with
/// increasing `r`: `y_axis(r) = y_p − tan(angle) (r − x_p)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisLine {
    pub angle_deg: f64,
    pub point_m: [f64; 2],
}

/// A measured rotation axis: the leading edge's distance `x_LE(r)` ahead of the rotation axis at
/// each span station (the `x_le_m` column of a wing CSV), linear between the knots like the chord.
/// Each element then has `x̂0(r) = x_LE(r)/c(r)` (docs/MODEL.md §3, §9).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeadingEdge {
    /// `(r_m, x_le_m)` knots, at the chord table's stations.
    pub knots: Vec<[f64; 2]>,
}

/// One blade element (a quadrature node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    /// Node position `r̂ = r/R`.
    pub r_hat: f64,
    /// Weight in `r̂`: `Σ w_hat f(r̂) ≈ ∫ f dr̂`.
    pub w_hat: f64,
    /// `ĉ = c/c̄` at the node.
    pub c_hat: f64,
    /// Per-element axis position `x̂0(r) = (y_LE − y_axis(r))/c(r)` (MFI eq. 8), `0` leading edge,
    /// `1` trailing edge. `NaN` when neither an [`AxisLine`] nor a [`LeadingEdge`] was given: the
    /// model then uses the constant `Slot::Axis`. Where the chord is exactly zero it is `0.0`
    /// (the element carries no force).
    pub x0_hat: f64,
}

/// Morphological parameters of a wing (Ellington 1984; SD02; MFI eq. 5–9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Morphology {
    /// R, hinge to tip.
    pub length_m: f64,
    /// S = ∫ c dr.
    pub area_m2: f64,
    /// c̄ = S / R.
    pub mean_chord_m: f64,
    /// Ellington's aspect ratio of the wing pair, `2R²/S = 2R/c̄` (SD02: 7.5 for Robofly).
    pub aspect_ratio: f64,
    /// r̂1 = ∫ r̂ ĉ dr̂.
    pub r1_hat: f64,
    /// r̂2 = (∫ r̂² ĉ dr̂)^(1/2).
    pub r2_hat: f64,
    /// r̂3 = (∫ r̂³ ĉ dr̂)^(1/3).
    pub r3_hat: f64,
    /// ∫ ĉ² dr̂ (added mass, SD02 eq. 3).
    pub c2_hat: f64,
    /// ∫ r̂ ĉ² dr̂ (added mass and rotational force, SD02 eq. 3 and 12).
    pub rc2_hat: f64,
    /// I = ∫ c r² dr about the flapping axis (MFI eq. 5–6).
    pub second_moment_m4: f64,
    /// Centre of area `(∫ c r dr / S, −∫ c²/2 dr / S)` in the wing plane (MFI, text after Fig. 6).
    pub centre_of_area_m: [f64; 2],
    /// Where the wing starts, metres from the hinge.
    pub root_offset_m: f64,
}

/// Names accepted by [`Wing::preset`].
pub const PRESETS: &[&str] = &["robofly", "mfi", "drosophila"];

/// Order of the endpoint-clustering map used for the `Beta` planform's elements (see
/// [`Wing::elements`]).
const BETA_MAP_ORDER: usize = 3;

impl AxisLine {
    /// An axis at `angle_deg` through `point_m`.
    pub fn new(angle_deg: f64, point_m: [f64; 2]) -> AxisLine {
        AxisLine { angle_deg, point_m }
    }

    /// The axis through two points of the wing plane (with different `x`).
    pub fn through(a: [f64; 2], b: [f64; 2]) -> AxisLine {
        let slope = (b[1] - a[1]) / (b[0] - a[0]);
        AxisLine {
            angle_deg: (-slope).atan().to_degrees(),
            point_m: a,
        }
    }

    /// `y` of the axis at span station `r_m`.
    pub fn y_m(&self, r_m: f64) -> f64 {
        self.point_m[1] - self.angle_deg.to_radians().tan() * (r_m - self.point_m[0])
    }

    /// The angle must be finite and strictly inside (−90°, 90°), the point finite.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.angle_deg.is_finite() && self.angle_deg.abs() < 90.0) {
            return Err(format!(
                "axis angle_deg = {} must be a finite number in (-90, 90) degrees",
                self.angle_deg
            ));
        }
        if !self.point_m.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "axis point_m = {:?} must be finite (metres)",
                self.point_m
            ));
        }
        Ok(())
    }
}

impl LeadingEdge {
    /// `x_LE` at span station `r_m`, interpolated linearly between the knots.
    pub fn x_le_m(&self, r_m: f64) -> f64 {
        pl_chord(&self.knots, r_m)
    }
}

impl Wing {
    /// A wing with a given planform and scale; checked with [`Wing::validate`]. For a
    /// `PiecewiseLinear` planform the scale comes from the knots (use [`Wing::piecewise_linear`]).
    pub fn new(
        name: &str,
        planform: Planform,
        length_m: f64,
        mean_chord_m: f64,
        root_offset_m: f64,
    ) -> Result<Wing, String> {
        if let Planform::PiecewiseLinear(knots) = planform {
            return Wing::piecewise_linear(name, knots);
        }
        let w = Wing {
            name: name.to_string(),
            planform,
            length_m,
            mean_chord_m,
            root_offset_m,
        };
        w.validate()?;
        Ok(w)
    }

    /// A tabulated wing: `R`, root offset and `c̄ = S/R` are computed from the `(r_m, chord_m)`
    /// knots, then the wing is validated.
    pub fn piecewise_linear(name: &str, knots: Vec<[f64; 2]>) -> Result<Wing, String> {
        let (root, tip) = match (knots.first(), knots.last()) {
            (Some(a), Some(b)) => (a[0], b[0]),
            _ => (f64::NAN, f64::NAN),
        };
        let area = pl_area(&knots);
        let w = Wing {
            name: name.to_string(),
            planform: Planform::PiecewiseLinear(knots),
            length_m: tip,
            mean_chord_m: area / tip,
            root_offset_m: root,
        };
        w.validate()?;
        Ok(w)
    }

    /// A named preset: `"robofly"`, `"mfi"` or `"drosophila"`.
    ///
    /// - `robofly` — SD02 Methods: R = 0.25 m, c̄ = 0.067 m (aspect ratio of the wing pair
    ///   2R/c̄ = 7.46, "7.5" in SD02), a scaled Drosophila planform. SD02 does not give r̂1, r̂2:
    ///   the Beta planform with r̂1 = 0.49, r̂2 = 0.55 is our choice for a Drosophila-like wing
    ///   (r̂2 from Ellington's 1984 correlation r̂2 ≈ 0.929 r̂1^0.732 = 0.551). No root offset.
    /// - `mfi` — MFI eq. 9 with the sign fix of docs/MODEL.md §14: c = 0.4 r + 0.8 mm for
    ///   3 ≤ r < 8 mm and c = −(4/3) r + 44/3 mm for 8 ≤ r ≤ 11 mm, i.e. knots
    ///   (3, 2), (8, 4), (11, 0) mm; R = 11 mm, root offset 3 mm, S = 21 mm².
    /// - `drosophila` — R = 2.5 mm (Drosophila melanogaster wing length as used for the Robofly
    ///   scaling, Dickinson et al. 1999), the robofly Beta planform scaled to c̄ = 2R/7.5 ≈
    ///   0.667 mm. The morphology of Cheng et al. 2009 used by CH10 is not among our sources.
    pub fn preset(name: &str) -> Result<Wing, String> {
        let beta = Planform::Beta {
            r1_hat: 0.49,
            r2_hat: 0.55,
        };
        match name.trim().to_ascii_lowercase().as_str() {
            "robofly" => Wing::new("robofly", beta, 0.25, 0.067, 0.0),
            "mfi" => Wing::piecewise_linear(
                "mfi",
                vec![[3.0e-3, 2.0e-3], [8.0e-3, 4.0e-3], [11.0e-3, 0.0]],
            ),
            "drosophila" => Wing::new("drosophila", beta, 2.5e-3, 2.0 * 2.5e-3 / 7.5, 0.0),
            _ => Err(format!(
                "unknown wing preset \"{name}\": valid names are {}",
                PRESETS.join(", ")
            )),
        }
    }

    /// Reads a tabulated chord from a CSV file with the header `r_m,chord_m` (or
    /// `r_mm,chord_mm`, scaled by 1e-3); see [`Wing::read_csv`]. An `x_le` column, if present,
    /// is read and checked but not returned.
    pub fn from_csv(path: &Path) -> Result<Wing, String> {
        Wing::read_csv(path).map(|(w, _)| w)
    }

    /// Reads a tabulated wing: the header `r_m,chord_m` or `r_m,chord_m,x_le_m` (or the same
    /// in mm, `r_mm,chord_mm[,x_le_mm]`, scaled by 1e-3; one unit for every column). `x_le` is
    /// the leading edge's distance ahead of the rotation axis at each station (docs/MODEL.md §3),
    /// any sign. Lines starting with `#` and blank lines are skipped. The wing is named after
    /// the file stem and becomes `PiecewiseLinear`.
    pub fn read_csv(path: &Path) -> Result<(Wing, Option<LeadingEdge>), String> {
        let file = path.display();
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
        let mut header: Option<(f64, usize)> = None;
        let mut knots: Vec<[f64; 2]> = Vec::new();
        let mut x_le: Vec<[f64; 2]> = Vec::new();
        let cols = ["r", "chord", "x_le"];
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.trim().trim_start_matches('\u{feff}');
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let Some((s, width)) = header else {
                let names: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
                header = match names.iter().map(String::as_str).collect::<Vec<_>>()[..] {
                    ["r_m", "chord_m"] => Some((1.0, 2)),
                    ["r_m", "chord_m", "x_le_m"] => Some((1.0, 3)),
                    ["r_mm", "chord_mm"] => Some((1.0e-3, 2)),
                    ["r_mm", "chord_mm", "x_le_mm"] => Some((1.0e-3, 3)),
                    _ => {
                        return Err(format!(
                            "{file}: line {line_no}: header must be `r_m,chord_m` or \
                             `r_mm,chord_mm`, optionally with a third column `x_le_m` \
                             (`x_le_mm`) in the same unit, found `{line}`"
                        ))
                    }
                };
                continue;
            };
            if fields.len() != width {
                return Err(format!(
                    "{file}: line {line_no}: expected {width} columns ({}), found {}: `{line}`",
                    cols[..width].join(", "),
                    fields.len()
                ));
            }
            let mut v = [0.0; 3];
            for (k, (f, col)) in fields.iter().zip(cols).enumerate() {
                v[k] = match f.parse::<f64>() {
                    Ok(x) if x.is_finite() => x * s,
                    _ => {
                        return Err(format!(
                            "{file}: line {line_no}: {col} `{f}` is not a finite number"
                        ))
                    }
                };
            }
            if v[1] < 0.0 {
                return Err(format!(
                    "{file}: line {line_no}: chord {} must be ≥ 0",
                    fields[1]
                ));
            }
            if let Some(prev) = knots.last() {
                if v[0] <= prev[0] {
                    return Err(format!(
                        "{file}: line {line_no}: r {} must be greater than the previous row's",
                        fields[0]
                    ));
                }
            }
            knots.push([v[0], v[1]]);
            if width == 3 {
                x_le.push([v[0], v[2]]);
            }
        }
        let Some((_, width)) = header else {
            return Err(format!(
                "{file}: no header line `r_m,chord_m` or `r_mm,chord_mm`"
            ));
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let wing = Wing::piecewise_linear(&name, knots).map_err(|e| format!("{file}: {e}"))?;
        Ok((wing, (width == 3).then_some(LeadingEdge { knots: x_le })))
    }

    /// Checks every field; messages name the field and its allowed range. Never panics.
    pub fn validate(&self) -> Result<(), String> {
        let who = format!("wing \"{}\"", self.name);
        let (r, cbar, root) = (self.length_m, self.mean_chord_m, self.root_offset_m);
        if let Planform::PiecewiseLinear(knots) = &self.planform {
            validate_knots(&who, knots)?;
        }
        if !(r.is_finite() && r > 0.0) {
            return Err(format!(
                "{who}: length_m = {r} must be a finite number > 0 (metres)"
            ));
        }
        if !(cbar.is_finite() && cbar > 0.0) {
            return Err(format!(
                "{who}: mean_chord_m = {cbar} must be a finite number > 0 (metres)"
            ));
        }
        if !(root.is_finite() && (0.0..r).contains(&root)) {
            return Err(format!(
                "{who}: root_offset_m = {root} must be ≥ 0 and < length_m = {r} (metres)"
            ));
        }
        match &self.planform {
            Planform::Rectangular | Planform::Elliptic => {}
            Planform::Beta { r1_hat, r2_hat } => {
                let (r1, r2) = (*r1_hat, *r2_hat);
                if !(r1.is_finite() && r1 > 0.0 && r1 < 1.0) {
                    return Err(format!(
                        "{who}: planform Beta r1_hat = {r1} must be in (0, 1)"
                    ));
                }
                if !(r2.is_finite() && r2 > r1 && r2 * r2 < r1) {
                    return Err(format!(
                        "{who}: planform Beta r2_hat = {r2} must be in (r1_hat, sqrt(r1_hat)) = \
                         ({r1}, {:.6})",
                        r1.sqrt()
                    ));
                }
                let (p, q) = beta_pq(r1, r2);
                if !(p > 0.5 && q > 0.5) {
                    return Err(format!(
                        "{who}: planform Beta (r1_hat, r2_hat) = ({r1}, {r2}) gives exponents \
                         p = {p:.4}, q = {q:.4}; both must be > 0.5 so that ∫ĉ² dr̂ is finite \
                         (lower r2_hat toward r1_hat)"
                    ));
                }
            }
            Planform::PiecewiseLinear(knots) => {
                let (first, last, area) = (knots[0][0], knots[knots.len() - 1][0], pl_area(knots));
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(f64::MIN_POSITIVE);
                if !close(r, last) {
                    return Err(format!(
                        "{who}: length_m = {r} must equal the last knot's r = {last} \
                         (build the wing with Wing::piecewise_linear)"
                    ));
                }
                if !close(root, first) {
                    return Err(format!(
                        "{who}: root_offset_m = {root} must equal the first knot's r = {first} \
                         (build the wing with Wing::piecewise_linear)"
                    ));
                }
                if !close(cbar, area / last) {
                    return Err(format!(
                        "{who}: mean_chord_m = {cbar} must equal S/R = {} from the knots \
                         (build the wing with Wing::piecewise_linear)",
                        area / last
                    ));
                }
            }
        }
        Ok(())
    }

    /// `root_offset / R`.
    fn root_hat(&self) -> f64 {
        self.root_offset_m / self.length_m
    }

    /// Chord `c(r)` in metres, 0 outside `[root, R]`. For a Beta planform with `p < 1` (or
    /// `q < 1`) the chord is infinite at the root (tip) itself, though integrable.
    pub fn chord_m(&self, r_m: f64) -> f64 {
        let (r, root) = (self.length_m, self.root_offset_m);
        if let Planform::PiecewiseLinear(k) = &self.planform {
            return pl_chord(k, r_m);
        }
        if !(r_m >= root && r_m <= r) {
            return 0.0;
        }
        let span = r - root;
        match &self.planform {
            Planform::Rectangular => self.mean_chord_m * r / span,
            Planform::Elliptic => {
                let u = (2.0 * (r_m - root) / span - 1.0).clamp(-1.0, 1.0);
                self.elliptic_max_chord() * (1.0 - u * u).sqrt()
            }
            Planform::Beta { r1_hat, r2_hat } => {
                let s = ((r_m - root) / span).clamp(0.0, 1.0);
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                self.mean_chord_m * beta_pdf(s, 1.0 - s, p, q) / (1.0 - self.root_hat())
            }
            Planform::PiecewiseLinear(_) => unreachable!(),
        }
    }

    /// Maximum chord of the elliptic planform: `S = c_max π (R − root)/4`.
    fn elliptic_max_chord(&self) -> f64 {
        4.0 * self.mean_chord_m * self.length_m
            / (std::f64::consts::PI * (self.length_m - self.root_offset_m))
    }

    /// Morphological parameters. Exact (closed form) for Beta and Rectangular, exact to
    /// round-off for piecewise-linear (Gauss–Legendre, 3 nodes per segment, exact to degree 5),
    /// spectrally accurate (to round-off) for Elliptic.
    pub fn morphology(&self) -> Morphology {
        let m = self.raw_moments();
        let r = self.length_m;
        let area = m.s[0];
        let cbar = area / r;
        Morphology {
            length_m: r,
            area_m2: area,
            mean_chord_m: cbar,
            aspect_ratio: 2.0 * r * r / area,
            r1_hat: m.s[1] / (r * area),
            r2_hat: (m.s[2] / (r * r * area)).sqrt(),
            r3_hat: (m.s[3] / (r * r * r * area)).cbrt(),
            c2_hat: m.q[0] / (cbar * cbar * r),
            rc2_hat: m.q[1] / (cbar * cbar * r * r),
            second_moment_m4: m.s[2],
            centre_of_area_m: [m.s[1] / area, -0.5 * m.q[0] / area],
            root_offset_m: self.root_offset_m,
        }
    }

    /// Dimensional moments `∫ c r^k dr` (k = 0..3) and `∫ c² r^k dr` (k = 0, 1).
    fn raw_moments(&self) -> Moments {
        match &self.planform {
            Planform::Beta { r1_hat, r2_hat } => {
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                beta_moments(p, q, self.root_hat(), self.length_m, self.mean_chord_m)
            }
            Planform::PiecewiseLinear(k) => {
                let counts = vec![3; k.len().saturating_sub(1)];
                Moments::from_nodes(&pl_nodes(k, &counts))
            }
            Planform::Rectangular => Moments::from_nodes(&self.nodes_m(4)),
            Planform::Elliptic => Moments::from_nodes(&self.nodes_m(96)),
        }
    }

    /// The same non-dimensional shape with a new `R` and `c̄` (the root offset scales with `R`).
    pub fn scaled(&self, length_m: f64, mean_chord_m: f64) -> Wing {
        let kr = length_m / self.length_m;
        let planform = match &self.planform {
            Planform::PiecewiseLinear(k) => {
                let kc = mean_chord_m / (pl_area(k) / self.length_m);
                Planform::PiecewiseLinear(k.iter().map(|&[r, c]| [r * kr, c * kc]).collect())
            }
            other => other.clone(),
        };
        Wing {
            name: self.name.clone(),
            planform,
            length_m,
            mean_chord_m,
            root_offset_m: self.root_offset_m * kr,
        }
    }

    /// `n` blade elements (quadrature nodes) over `[root, R]`; an empty vector for `n = 0`.
    ///
    /// Rules:
    /// - `Rectangular`: Gauss–Legendre (GL) on `[root, R]`.
    /// - `Elliptic`: GL in θ with `r = r_mid − h cos θ`, θ ∈ [0, π]; then `c dr ∝ sin²θ dθ` is
    ///   smooth and the rule converges spectrally (plain GL only as `n^−3`).
    /// - `Beta`: GL in `t ∈ [0, 1]` with `s = ψ(t)`, `ψ' ∝ t²(1 − t)²` (the quintic smoothstep,
    ///   which clusters nodes as `t³` at both ends); an endpoint factor `s^a` becomes
    ///   `t^(3a+2)`, so the error falls as `n^−6p` (with `p ≤ q`) instead of `n^−2p` for plain GL
    ///   (`∫ĉ²` as `n^−6(2p−1)`). See the convergence test for the table.
    /// - `PiecewiseLinear`: the nodes are shared among the segments in proportion to their
    ///   length, at least one each, GL on every segment, so an integrand polynomial in `r` of
    ///   degree ≤ 2k − 1 on a segment with `k` nodes is exact. If `n` is smaller than the number
    ///   of segments, `n` equal strips over `[root, R]` are used instead, each a node at its
    ///   middle carrying the strip's mean chord (so the area is still exact).
    ///
    /// `Σ w_hat c_hat = S/(R c̄) = 1` to round-off for piecewise-linear, rectangular and
    /// elliptic wings. With an `axis`, each element gets `x̂0(r) = −y_axis(r)/c(r)` (MFI eq. 8).
    pub fn elements(&self, n: usize, axis: Option<&AxisLine>) -> Vec<Element> {
        match axis {
            None => self.elements_by(n, None),
            Some(a) => self.elements_by(n, Some(&|r| -a.y_m(r))),
        }
    }

    /// [`Wing::elements`] with a measured axis: each element gets `x̂0(r) = x_LE(r)/c(r)`, with
    /// `x_LE` and `c` interpolated between the same knots (a straight `x_LE(r) = −y_axis(r)` gives
    /// the elements of that [`AxisLine`]).
    pub fn elements_with_leading_edge(&self, n: usize, le: &LeadingEdge) -> Vec<Element> {
        self.elements_by(n, Some(&|r| le.x_le_m(r)))
    }

    /// The elements, with `x̂0 = x_le(r)/c` where `x_le` (the leading edge ahead of the axis) is
    /// given, else `NaN`.
    fn elements_by(&self, n: usize, x_le: Option<&dyn Fn(f64) -> f64>) -> Vec<Element> {
        let (r, cbar) = (self.length_m, self.mean_chord_m);
        self.nodes_m(n)
            .into_iter()
            .map(|(rm, wm, cm)| Element {
                r_hat: rm / r,
                w_hat: wm / r,
                c_hat: cm / cbar,
                x0_hat: match x_le {
                    None => f64::NAN,
                    Some(_) if cm == 0.0 => 0.0,
                    Some(f) => f(rm) / cm,
                },
            })
            .collect()
    }

    /// Quadrature nodes `(r, weight, chord)` in metres (see [`Wing::elements`] for the rules).
    fn nodes_m(&self, n: usize) -> Vec<(f64, f64, f64)> {
        if n == 0 {
            return Vec::new();
        }
        let (r, root) = (self.length_m, self.root_offset_m);
        let span = r - root;
        match &self.planform {
            Planform::Rectangular => {
                let c = self.chord_m(0.5 * (root + r));
                gl_on(n, root, r)
                    .into_iter()
                    .map(|(x, w)| (x, w, c))
                    .collect()
            }
            Planform::Elliptic => {
                let (h, mid, cmax) = (0.5 * span, 0.5 * (root + r), self.elliptic_max_chord());
                gl_on(n, 0.0, std::f64::consts::PI)
                    .into_iter()
                    .map(|(th, w)| (mid - h * th.cos(), w * h * th.sin(), cmax * th.sin()))
                    .collect()
            }
            Planform::Beta { r1_hat, r2_hat } => {
                let (p, q) = beta_pq(*r1_hat, *r2_hat);
                self.beta_nodes(n, BETA_MAP_ORDER, p, q)
            }
            Planform::PiecewiseLinear(k) => {
                let segs: Vec<f64> = k.windows(2).map(|w| (w[1][0] - w[0][0]).max(0.0)).collect();
                let live = segs.iter().filter(|&&l| l > 0.0).count();
                if live == 0 {
                    return Vec::new();
                }
                if n < live {
                    let (a, b) = (k[0][0], k[k.len() - 1][0]);
                    let h = (b - a) / n as f64;
                    return (0..n)
                        .map(|i| {
                            let x0 = a + i as f64 * h;
                            (x0 + 0.5 * h, h, pl_area_between(k, x0, x0 + h) / h)
                        })
                        .collect();
                }
                pl_nodes(k, &share_nodes(&segs, n))
            }
        }
    }

    /// Beta-planform nodes: GL in `t`, `s = ψ_m(t)` (see [`smooth_map`]), `m = 1` is plain GL.
    fn beta_nodes(&self, n: usize, m: usize, p: f64, q: f64) -> Vec<(f64, f64, f64)> {
        let (root, span) = (self.root_offset_m, self.length_m - self.root_offset_m);
        let scale = self.mean_chord_m * self.length_m / span; // c = c̄ f(s) / (1 − root_hat)
        gl_on(n, 0.0, 1.0)
            .into_iter()
            .map(|(t, w)| {
                let (s, s1) = (smooth_map(t, m), smooth_map(1.0 - t, m));
                let ds = smooth_map_deriv(t, m) * w;
                (root + span * s, span * ds, scale * beta_pdf(s, s1, p, q))
            })
            .collect()
    }

    /// MFI's pseudo area moment (MFI eq. 8), `Ĩ = ∫ (¾ − x̂0(r)) c(r)² r dr`, in m⁴, for a
    /// rotation axis `axis`. Since `x̂0 c² = −y_axis(r) c`, it is
    /// `¾ ∫c² r dr + ∫ y_axis(r) c r dr`, evaluated exactly from the moments of area.
    pub fn pseudo_area_moment_m4(&self, axis: &AxisLine) -> f64 {
        let m = self.raw_moments();
        let k = axis.angle_deg.to_radians().tan();
        let b = axis.point_m[1] + k * axis.point_m[0]; // y_axis(r) = b − k r
        0.75 * m.q[1] + b * m.s[1] - k * m.s[2]
    }
}

/// Dimensional moments of a planform.
struct Moments {
    /// `∫ c r^k dr`, k = 0..3.
    s: [f64; 4],
    /// `∫ c² r^k dr`, k = 0, 1.
    q: [f64; 2],
}

impl Moments {
    fn from_nodes(nodes: &[(f64, f64, f64)]) -> Moments {
        let mut m = Moments {
            s: [0.0; 4],
            q: [0.0; 2],
        };
        for &(r, w, c) in nodes {
            let mut rk = w * c;
            for s in m.s.iter_mut() {
                *s += rk;
                rk *= r;
            }
            m.q[0] += w * c * c;
            m.q[1] += w * c * c * r;
        }
        m
    }
}

/// Ellington (1984) beta exponents from the first two moments:
/// `p = r̂1 [r̂1(1−r̂1)/(r̂2²−r̂1²) − 1]`, `q = p (1 − r̂1)/r̂1`.
fn beta_pq(r1: f64, r2: f64) -> (f64, f64) {
    let p = r1 * (r1 * (1.0 - r1) / (r2 * r2 - r1 * r1) - 1.0);
    (p, p * (1.0 - r1) / r1)
}

/// Beta density `s^(p−1) (1−s)^(q−1) / B(p, q)`, given `s` and `1 − s` separately for accuracy.
fn beta_pdf(s: f64, s1: f64, p: f64, q: f64) -> f64 {
    let pow = |x: f64, e: f64| if e == 0.0 { 1.0 } else { x.powf(e) };
    pow(s, p - 1.0) * pow(s1, q - 1.0) * (-ln_beta(p, q)).exp()
}

/// Closed-form moments of the Beta planform on `[a, 1]` (in `r̂`), `L = 1 − a`, `s = (r̂ − a)/L`,
/// `ĉ = f(s)/L` with `f` the beta(p, q) density:
/// `∫ c r^k dr = c̄ R^(k+1) E_f[(a + L s)^k]`, and with `∫ f² s^j ds = B(2p−1, 2q−1)/B(p,q)²
/// · E_{beta(2p−1, 2q−1)}[s^j]`, `∫ c² r^k dr = c̄² R^(k+1)/L ∫ f² (a + L s)^k ds`.
fn beta_moments(p: f64, q: f64, a: f64, r: f64, cbar: f64) -> Moments {
    let l = 1.0 - a;
    // E[(a + L s)^k] for s ~ beta(p, q), k = 0..3, from the raw moments E[s^j].
    let poly = |p: f64, q: f64, k: usize| -> f64 {
        let mut es = [1.0; 4];
        for j in 1..4 {
            es[j] = es[j - 1] * (p + (j - 1) as f64) / (p + q + (j - 1) as f64);
        }
        let binom = [
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0, 0.0],
            [1.0, 2.0, 1.0, 0.0],
            [1.0, 3.0, 3.0, 1.0],
        ];
        (0..=k)
            .map(|j| binom[k][j] * a.powi((k - j) as i32) * l.powi(j as i32) * es[j])
            .sum()
    };
    let f2 = (ln_beta(2.0 * p - 1.0, 2.0 * q - 1.0) - 2.0 * ln_beta(p, q)).exp();
    let mut m = Moments {
        s: [0.0; 4],
        q: [0.0; 2],
    };
    for (k, s) in m.s.iter_mut().enumerate() {
        *s = cbar * r.powi(k as i32 + 1) * poly(p, q, k);
    }
    for (k, qk) in m.q.iter_mut().enumerate() {
        *qk = cbar * cbar * r.powi(k as i32 + 1) / l * f2 * poly(2.0 * p - 1.0, 2.0 * q - 1.0, k);
    }
    m
}

/// `ln B(a, b)` via [`ln_gamma`].
fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// `ln Γ(x)` for `x > 0`: Lanczos approximation (g = 7, 9 terms), relative error ~1e-15.
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// Gauss–Legendre nodes and weights on `[-1, 1]`, ascending; Newton iteration on the
/// three-term recurrence.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0); n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out[i] = (-x, w);
        out[n - 1 - i] = (x, w);
    }
    if n % 2 == 1 {
        out[n / 2].0 = 0.0;
    }
    out
}

/// Gauss–Legendre rule mapped to `[a, b]`.
fn gl_on(n: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
    let (h, m) = (0.5 * (b - a), 0.5 * (a + b));
    gauss_legendre(n)
        .into_iter()
        .map(|(x, w)| (m + h * x, h * w))
        .collect()
}

/// `ψ_m(t) = I_t(m, m)`, the regularised incomplete beta function with integer `m`, a map of
/// `[0, 1]` onto itself with `ψ ~ t^m` at both ends:
/// `ψ_m(t) = Σ_{j=m}^{2m−1} C(2m−1, j) t^j (1−t)^(2m−1−j)`.
fn smooth_map(t: f64, m: usize) -> f64 {
    let n = 2 * m - 1;
    let mut binom = 1.0; // C(n, j), starting at j = 0
    let mut sum = 0.0;
    for j in 0..=n {
        if j >= m {
            sum += binom * t.powi(j as i32) * (1.0 - t).powi((n - j) as i32);
        }
        binom = binom * (n - j) as f64 / (j + 1) as f64;
    }
    sum
}

/// `ψ_m'(t) = t^(m−1) (1−t)^(m−1) / B(m, m)`, `1/B(m, m) = (2m−1)! / ((m−1)!)²`.
fn smooth_map_deriv(t: f64, m: usize) -> f64 {
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    let inv_b = fact(2 * m - 1) / (fact(m - 1) * fact(m - 1));
    inv_b * (t * (1.0 - t)).powi(m as i32 - 1)
}

/// Area under the knots (trapezoids); NaN-free for any input length.
fn pl_area(k: &[[f64; 2]]) -> f64 {
    k.windows(2)
        .map(|w| 0.5 * (w[1][0] - w[0][0]) * (w[0][1] + w[1][1]))
        .sum()
}

/// `∫ c dr` of the knots over `[u, v]` (exact: trapezoids of the clipped segments).
fn pl_area_between(k: &[[f64; 2]], u: f64, v: f64) -> f64 {
    k.windows(2)
        .map(|w| {
            let (a, b) = (w[0][0].max(u), w[1][0].min(v));
            if b > a {
                0.5 * (b - a) * (pl_chord(k, a) + pl_chord(k, b))
            } else {
                0.0
            }
        })
        .sum()
}

/// Linear interpolation of the knots, 0 outside them.
fn pl_chord(k: &[[f64; 2]], r: f64) -> f64 {
    let (Some(first), Some(last)) = (k.first(), k.last()) else {
        return 0.0;
    };
    if !(r >= first[0] && r <= last[0]) {
        return 0.0;
    }
    let i = k.partition_point(|kn| kn[0] <= r).clamp(1, k.len() - 1);
    let ([r0, c0], [r1, c1]) = (k[i - 1], k[i]);
    if r1 <= r0 {
        return c1;
    }
    c0 + (c1 - c0) * (r - r0) / (r1 - r0)
}

/// GL nodes on each segment of the knots, `counts[j]` on segment `j` (skipping zero counts).
fn pl_nodes(k: &[[f64; 2]], counts: &[usize]) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(counts.iter().sum());
    for (w, &cnt) in k.windows(2).zip(counts) {
        let ([r0, c0], [r1, c1]) = (w[0], w[1]);
        if cnt == 0 || r1 <= r0 {
            continue;
        }
        for (x, wt) in gl_on(cnt, r0, r1) {
            let u = (x - r0) / (r1 - r0);
            out.push((x, wt, c0 + (c1 - c0) * u));
        }
    }
    out
}

/// Shares `n ≥ #live` nodes among segments of lengths `segs` (zero-length segments get none):
/// one each, the rest in proportion to length by largest remainder.
fn share_nodes(segs: &[f64], n: usize) -> Vec<usize> {
    let live = segs.iter().filter(|&&l| l > 0.0).count();
    let total: f64 = segs.iter().sum();
    let extra = n - live;
    let mut counts: Vec<usize> = segs.iter().map(|&l| usize::from(l > 0.0)).collect();
    let ideal: Vec<f64> = segs.iter().map(|&l| extra as f64 * l / total).collect();
    for (c, x) in counts.iter_mut().zip(&ideal) {
        *c += x.floor() as usize;
    }
    let mut left = n.saturating_sub(counts.iter().sum::<usize>());
    let mut order: Vec<usize> = (0..segs.len()).filter(|&j| segs[j] > 0.0).collect();
    order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
    for &j in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[j] += 1;
        left -= 1;
    }
    counts
}

/// Knot checks: at least two, finite, strictly increasing `r ≥ 0`, chord ≥ 0, area > 0.
fn validate_knots(who: &str, k: &[[f64; 2]]) -> Result<(), String> {
    if k.len() < 2 {
        return Err(format!(
            "{who}: planform PiecewiseLinear needs at least 2 knots (r_m, chord_m), got {}",
            k.len()
        ));
    }
    for (i, &[r, c]) in k.iter().enumerate() {
        if !(r.is_finite() && c.is_finite()) {
            return Err(format!(
                "{who}: planform PiecewiseLinear knot {i} ({r}, {c}) must be finite"
            ));
        }
        if r < 0.0 {
            return Err(format!(
                "{who}: planform PiecewiseLinear knot {i}: r_m = {r} must be ≥ 0"
            ));
        }
        if c < 0.0 {
            return Err(format!(
                "{who}: planform PiecewiseLinear knot {i}: chord_m = {c} must be ≥ 0"
            ));
        }
        if i > 0 && r <= k[i - 1][0] {
            return Err(format!(
                "{who}: planform PiecewiseLinear knot {i}: r_m = {r} must be greater than the \
                 previous knot's {}",
                k[i - 1][0]
            ));
        }
    }
    let area = pl_area(k);
    if area.is_nan() || area <= 0.0 {
        return Err(format!(
            "{who}: planform PiecewiseLinear area = {area} m² must be > 0"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MM: f64 = 1.0e-3;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// `∫ (α + β r) r^k dr` over `[a, b]` for the linear chord through `(a, ca)`, `(b, cb)`.
    fn lin_moment(a: f64, ca: f64, b: f64, cb: f64, k: i32) -> f64 {
        let beta = (cb - ca) / (b - a);
        let alpha = ca - beta * a;
        let p = |e: i32| (b.powi(e) - a.powi(e)) / e as f64;
        alpha * p(k + 1) + beta * p(k + 2)
    }

    /// MFI eq. 9 and the text after Fig. 6: S = 21 mm², centre of area (6.70, −1.49) mm,
    /// I = 1020 mm⁴ (each within 0.5 %).
    #[test]
    fn mfi_eq9_morphology() {
        let w = Wing::preset("mfi").unwrap();
        let m = w.morphology();
        let (s, [xc, yc], i) = (
            m.area_m2 / MM.powi(2),
            m.centre_of_area_m,
            m.second_moment_m4,
        );
        println!(
            "MFI wing: S = {s:.4} mm², centre of area = ({:.4}, {:.4}) mm, I = {:.4} mm⁴",
            xc / MM,
            yc / MM,
            i / MM.powi(4)
        );
        assert!(rel(s, 21.0) < 0.005);
        assert!(rel(xc / MM, 6.70) < 0.005);
        assert!(rel(yc / MM, -1.49) < 0.005);
        assert!(rel(i / MM.powi(4), 1020.0) < 0.005);
        assert_eq!(m.length_m, 11.0 * MM);
        assert_eq!(m.root_offset_m, 3.0 * MM);
        // c(r) of MFI eq. 9 (with the sign fix): continuous at 8 mm, 0 at the tip and outside.
        for (r, c) in [
            (2.9, 0.0),
            (3.0, 2.0),
            (5.0, 2.8),
            (8.0, 4.0),
            (9.5, 2.0),
            (11.0, 0.0),
            (11.1, 0.0),
        ] {
            assert!((w.chord_m(r * MM) - c * MM).abs() < 1e-15, "c({r} mm)");
        }
    }

    /// Strip theory with strips normal to the rotation axis (not what the engine does): `x̂0` is
    /// measured perpendicular to the axis and `r` along it from the foot of the pivot. The MFI
    /// wing is the convex polygon (3,0), (11,0), (8,−4), (3,−2) mm. Test-only, for the report.
    fn pseudo_moment_normal_strips(axis: &AxisLine) -> f64 {
        let poly = [[3.0, 0.0], [11.0, 0.0], [8.0, -4.0], [3.0, -2.0]];
        let (s, c) = axis.angle_deg.to_radians().sin_cos();
        let [px, py] = [axis.point_m[0] / MM, axis.point_m[1] / MM];
        let along = |p: [f64; 2]| (p[0] - px) * c - (p[1] - py) * s;
        let across = |p: [f64; 2]| (p[0] - px) * s + (p[1] - py) * c; // + toward the LE side
        let rho0 = along([0.0, 0.0]);
        let (lo, hi, n) = (-20.0, 20.0, 40_000);
        let h = (hi - lo) / n as f64;
        let mut total = 0.0;
        for i in 0..n {
            let rho = lo + (i as f64 + 0.5) * h;
            let mut etas = Vec::new();
            for j in 0..4 {
                let (a, b) = (poly[j], poly[(j + 1) % 4]);
                let (fa, fb) = (along(a) - rho, along(b) - rho);
                if (fa <= 0.0) != (fb <= 0.0) {
                    let t = fa / (fa - fb);
                    etas.push(across([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]));
                }
            }
            if etas.len() == 2 {
                let (top, bot) = (etas[0].max(etas[1]), etas[0].min(etas[1]));
                let ch = top - bot;
                total += (0.75 * ch * ch - top * ch) * (rho - rho0) * h;
            }
        }
        total
    }

    /// MFI eq. 8, pseudo area moment Ĩ = ∫(¾ − x̂0(r)) c² r dr of the MFI wing (MFI text after
    /// Fig. 6: Ĩ = −140 mm⁴ for axis B; §III-B: 94.9 mm⁴ for the axis through the pivot and the
    /// centre of area). Reported, not asserted against MFI.
    ///
    /// The engine takes chordwise strips (normal to the leading edge) with `x̂0` measured along
    /// the chord, and gets ≈ 89.1 mm⁴ for the pivot–centre-of-area axis and ≈ −195 mm⁴ for a 26°
    /// axis through the distal corner (8, −4) tilted toward the trailing edge (the only reading in
    /// which "much of the wing has x̂0 > 0.75": x̂0 runs from 0.78 at the root to 1 at r = 8 mm;
    /// that line also passes within 0.1 mm of the pivot). MFI's geometry is incomplete: Fig. 6 is
    /// not in the text, axis B is given only in words (26°, "a corner of the distal edge"), and
    /// the paper does not say whether `x̂0`, `c` and `r` were measured along the chord or normal
    /// to and along the inclined axis (it notes ϕ_f is then the flapping angle of B about A).
    /// Strips normal to the axis (the test-only [`pseudo_moment_normal_strips`]) give ≈ −137 mm⁴
    /// for B, within 2.5 % of MFI's −140, and ≈ 101 mm⁴ for the centre-of-area axis; MFI's
    /// 94.9 lies between the two readings. The rounded centre (6.70, −1.49) changes ours by 0.4.
    #[test]
    fn mfi_eq8_pseudo_area_moment() {
        let w = Wing::preset("mfi").unwrap();
        let [xc, yc] = w.morphology().centre_of_area_m;
        let mm4 = MM.powi(4);
        let ca = AxisLine::through([0.0, 0.0], [xc, yc]);
        let axes = [
            ("pivot (0,0) – centre of area", ca, 94.9),
            (
                "26° through tip corner (11,0), toward TE",
                AxisLine::new(26.0, [11.0 * MM, 0.0]),
                -140.0,
            ),
            (
                "−26° through tip corner (11,0)",
                AxisLine::new(-26.0, [11.0 * MM, 0.0]),
                -140.0,
            ),
            (
                "26° through corner (8,−4), toward TE",
                AxisLine::new(26.0, [8.0 * MM, -4.0 * MM]),
                -140.0,
            ),
            (
                "−26° through corner (8,−4)",
                AxisLine::new(-26.0, [8.0 * MM, -4.0 * MM]),
                -140.0,
            ),
            (
                "pivot (0,0) – corner (8,−4) (26.57°)",
                AxisLine::through([0.0; 2], [8.0 * MM, -4.0 * MM]),
                -140.0,
            ),
        ];
        println!("MFI eq. 8: Ĩ in mm⁴            engine (chordwise)   strips ⟂ axis   MFI");
        for (name, axis, mfi) in axes {
            let it = w.pseudo_area_moment_m4(&axis) / mm4;
            let normal = pseudo_moment_normal_strips(&axis);
            println!("  {name:44} {it:10.2} {normal:14.2} {mfi:8.1}");
            assert!(it.is_finite() && normal.is_finite());
            // The per-element x̂0 of `elements` integrates to the same Ĩ, exactly (≥ 2 nodes per
            // segment: the integrand is cubic in r).
            let m = w.morphology();
            let (r, cbar) = (m.length_m, m.mean_chord_m);
            let sum: f64 = w
                .elements(7, Some(&axis))
                .iter()
                .map(|e| e.w_hat * (0.75 - e.x0_hat) * e.c_hat * e.c_hat * e.r_hat)
                .sum::<f64>()
                * cbar
                * cbar
                * r
                * r
                / mm4;
            assert!(
                (sum - it).abs() < 1e-10 * it.abs().max(1.0),
                "{sum} vs {it}"
            );
        }
        // Closed form for the pivot–centre-of-area axis: ¾∫c²r dr − (|y_c|/x_c) I, with
        // ∫c²r dr = 281⅔ + 140 mm⁴ (the two segments) and I = 1019⅚ mm⁴.
        let closed = 0.75 * (421.0 + 2.0 / 3.0) - (-yc / xc) * (1019.0 + 5.0 / 6.0);
        assert!(rel(w.pseudo_area_moment_m4(&ca) / mm4, closed) < 1e-12);
    }

    /// Quadrature exactness for the piecewise-linear MFI wing (MFI eq. 9): with ≥ 2 GL nodes per
    /// segment, Σ w ĉ = 1 and Σ w ĉ r̂² = I/(c̄R³), Σ w ĉ² r̂ match the closed forms to 1e-12.
    #[test]
    fn mfi_quadrature_is_exact() {
        let w = Wing::preset("mfi").unwrap();
        let (r, cbar) = (w.length_m, w.mean_chord_m);
        let segs = [
            (3.0 * MM, 2.0 * MM, 8.0 * MM, 4.0 * MM),
            (8.0 * MM, 4.0 * MM, 11.0 * MM, 0.0),
        ];
        let i_exact: f64 = segs
            .iter()
            .map(|&(a, ca, b, cb)| lin_moment(a, ca, b, cb, 2))
            .sum();
        // ∫c² r dr: 281⅔ mm⁴ on [3, 8] and (16/9)·∫₀³u²(11 − u)du = 140 mm⁴ on [8, 11].
        let rc2_exact = (281.0 + 2.0 / 3.0 + 140.0) * MM.powi(4);
        assert!(rel(i_exact, 1_019.833_333_333_333 * MM.powi(4)) < 1e-14);
        for n in [4, 5, 6, 9, 16, 33, 100] {
            let e = w.elements(n, None);
            assert_eq!(e.len(), n);
            let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
            let i2: f64 = e.iter().map(|e| e.w_hat * e.c_hat * e.r_hat.powi(2)).sum();
            let q1: f64 = e.iter().map(|e| e.w_hat * e.c_hat.powi(2) * e.r_hat).sum();
            assert!((s0 - 1.0).abs() < 1e-12, "n = {n}: Σ w ĉ = {s0}");
            assert!(rel(i2 * cbar * r.powi(3), i_exact) < 1e-12, "n = {n}");
            assert!(rel(q1 * cbar * cbar * r * r, rc2_exact) < 1e-12, "n = {n}");
        }
        assert!(rel(w.morphology().second_moment_m4, i_exact) < 1e-12);
        // Fewer nodes than segments: one strip carrying the mean chord, area still exact.
        let e = w.elements(1, None);
        assert_eq!(e.len(), 1);
        assert!((e[0].w_hat * e[0].c_hat - 1.0).abs() < 1e-14);
        let k3 = vec![[0.0, 1.0], [1.0, 2.0], [2.0, 0.5], [3.0, 0.0]];
        let w3 = Wing::piecewise_linear("three", k3).unwrap();
        let s: f64 = w3.elements(2, None).iter().map(|e| e.w_hat * e.c_hat).sum();
        assert!((s - 1.0).abs() < 1e-14);
        assert!(w.elements(0, None).is_empty());
    }

    /// Ellington (1984) beta planform (robofly: r̂1 = 0.49, r̂2 = 0.55): the closed-form morphology
    /// returns the inputs; the elements give ∫ĉ dr̂ = 1 and r̂1, r̂2 within 1e-3 at n = 16. Printed
    /// table: errors against the closed form for plain GL and for the smoothstep-mapped GL that
    /// `elements` uses, n = 8…64, with the observed order log2(e_n / e_2n).
    #[test]
    fn beta_planform_moments_and_convergence() {
        let w = Wing::preset("robofly").unwrap();
        let m = w.morphology();
        assert!((m.r1_hat - 0.49).abs() < 1e-12 && (m.r2_hat - 0.55).abs() < 1e-12);
        assert!((m.area_m2 / (w.length_m * w.mean_chord_m) - 1.0).abs() < 1e-12);
        let (p, q) = beta_pq(0.49, 0.55);
        println!("beta planform r̂1 = 0.49, r̂2 = 0.55: p = {p:.6}, q = {q:.6}");
        println!(
            "exact: r̂3 = {:.9}, ∫ĉ² = {:.9}, ∫r̂ĉ² = {:.9}",
            m.r3_hat, m.c2_hat, m.rc2_hat
        );
        let errors = |nodes: Vec<(f64, f64, f64)>| {
            let (r, c) = (w.length_m, w.mean_chord_m);
            let mm = Moments::from_nodes(&nodes);
            [
                mm.s[0] / (r * c) - 1.0,
                mm.s[1] / (r * r * c) - m.r1_hat,
                (mm.s[2] / (r * r * r * c)).sqrt() - m.r2_hat,
                mm.q[0] / (c * c * r) - m.c2_hat,
                mm.q[1] / (c * c * r * r) - m.rc2_hat,
            ]
        };
        for (label, order) in [
            ("plain Gauss–Legendre", 1),
            ("GL in t, s = ψ3(t) (elements)", BETA_MAP_ORDER),
        ] {
            println!("{label}:");
            println!("    n    ∫ĉ−1      r̂1 err    r̂2 err    ∫ĉ² err   ∫r̂ĉ² err  order(r̂2)");
            let mut prev: Option<f64> = None;
            for n in [8, 16, 32, 64] {
                let e = errors(w.beta_nodes(n, order, p, q));
                let rate = prev
                    .map(|p| format!("{:.2}", (p / e[2].abs()).log2()))
                    .unwrap_or_default();
                println!(
                    "  {n:3} {:10.2e} {:10.2e} {:10.2e} {:10.2e} {:10.2e}   {rate}",
                    e[0], e[1], e[2], e[3], e[4]
                );
                prev = Some(e[2].abs());
            }
        }
        // What `elements` returns.
        let at = |n: usize| {
            let e = w.elements(n, None);
            let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
            let s1: f64 = e.iter().map(|e| e.w_hat * e.c_hat * e.r_hat).sum();
            let s2: f64 = e
                .iter()
                .map(|e| e.w_hat * e.c_hat * e.r_hat * e.r_hat)
                .sum();
            (s0, s1, s2.sqrt())
        };
        let (s0, r1, r2) = at(16);
        assert!((s0 - 1.0).abs() < 1e-6 && (r1 - 0.49).abs() < 1e-3 && (r2 - 0.55).abs() < 1e-3);
        let errs: Vec<f64> = [8, 16, 32, 64]
            .iter()
            .map(|&n| (at(n).2 - 0.55).abs())
            .collect();
        assert!(
            errs.windows(2).all(|e| e[1] < e[0] / 50.0 || e[1] < 1e-13),
            "{errs:?}"
        );
        assert!(errs[3] < 1e-12);
        // With a root offset the distribution lives on [root, R]: ∫ĉ dr̂ is still 1.
        let off = Wing::new(
            "b",
            Planform::Beta {
                r1_hat: 0.45,
                r2_hat: 0.5,
            },
            1.0,
            0.3,
            0.2,
        )
        .unwrap();
        let e = off.elements(64, None);
        let s0: f64 = e.iter().map(|e| e.w_hat * e.c_hat).sum();
        assert!((s0 - 1.0).abs() < 1e-12);
        assert!(e.iter().all(|e| e.r_hat > 0.2 && e.r_hat < 1.0));
        let mo = off.morphology();
        assert!((mo.r1_hat - (0.2 + 0.8 * 0.45)).abs() < 1e-12);
        assert!((off.chord_m(0.1)).abs() == 0.0);
    }

    /// SD02 Methods: Robofly c̄ = 0.067 m, R = 0.25 m, aspect ratio of the wing pair 2R/c̄ = 7.46
    /// ("7.5"), within 0.5 %.
    #[test]
    fn robofly_sd02_dimensions() {
        let m = Wing::preset("robofly").unwrap().morphology();
        assert!(rel(m.mean_chord_m, 0.067) < 0.005);
        assert!(rel(m.aspect_ratio, 7.46) < 0.005);
        assert!(rel(m.length_m, 0.25) < 1e-12);
        let d = Wing::preset("drosophila").unwrap().morphology();
        assert!(rel(d.aspect_ratio, 7.5) < 1e-12 && rel(d.length_m, 2.5e-3) < 1e-12);
        assert!((d.r2_hat - m.r2_hat).abs() < 1e-12);
        let e = Wing::preset("nope").unwrap_err();
        assert!(
            e.contains("robofly") && e.contains("mfi") && e.contains("drosophila"),
            "{e}"
        );
    }

    /// Closed forms for the other planforms: rectangular (exact GL) and elliptic (θ-mapped GL,
    /// spectral): ∫ĉ = 1, r̂1 = (1 + a)/2, elliptic ∫ĉ² dr̂ = 32/(3π² L), L = 1 − a.
    #[test]
    fn rectangular_and_elliptic() {
        let a = 0.1;
        let l = 1.0 - a;
        let rect = Wing::new("r", Planform::Rectangular, 2.0, 0.5, 2.0 * a).unwrap();
        let ell = Wing::new("e", Planform::Elliptic, 2.0, 0.5, 2.0 * a).unwrap();
        let mr = rect.morphology();
        assert!(rel(mr.area_m2, 1.0) < 1e-14 && rel(mr.r1_hat, (1.0 + a) / 2.0) < 1e-14);
        assert!(rel(mr.r2_hat.powi(2), (1.0 - a.powi(3)) / (3.0 * l)) < 1e-14);
        assert!(rel(mr.c2_hat, 1.0 / l) < 1e-14);
        let me = ell.morphology();
        assert!(rel(me.area_m2, 1.0) < 1e-13 && rel(me.r1_hat, (1.0 + a) / 2.0) < 1e-13);
        let c2 = 32.0 / (3.0 * std::f64::consts::PI.powi(2) * l);
        assert!(rel(me.c2_hat, c2) < 1e-13);
        for n in [16, 40] {
            let s: f64 = ell
                .elements(n, None)
                .iter()
                .map(|e| e.w_hat * e.c_hat)
                .sum();
            assert!((s - 1.0).abs() < 1e-12, "elliptic n = {n}: {s}");
            let s: f64 = rect
                .elements(n, None)
                .iter()
                .map(|e| e.w_hat * e.c_hat)
                .sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
        // A constant axis line at y = −0.3 c gives x̂0 = 0.3 on every element; none gives NaN.
        let c = rect.chord_m(1.0);
        let axis = AxisLine::new(0.0, [0.0, -0.3 * c]);
        assert!(rect
            .elements(8, Some(&axis))
            .iter()
            .all(|e| (e.x0_hat - 0.3).abs() < 1e-14));
        assert!(rect.elements(8, None).iter().all(|e| e.x0_hat.is_nan()));
    }

    /// `scaled` keeps the non-dimensional shape.
    #[test]
    fn scaled_keeps_shape() {
        for name in PRESETS {
            let w = Wing::preset(name).unwrap();
            let s = w.scaled(2.0 * w.length_m, 0.5 * w.mean_chord_m);
            s.validate().unwrap();
            let (a, b) = (w.morphology(), s.morphology());
            assert!(rel(b.length_m, 2.0 * a.length_m) < 1e-14);
            assert!(rel(b.mean_chord_m, 0.5 * a.mean_chord_m) < 1e-12);
            for (x, y) in [
                (a.r1_hat, b.r1_hat),
                (a.r2_hat, b.r2_hat),
                (a.r3_hat, b.r3_hat),
                (a.c2_hat, b.c2_hat),
                (a.rc2_hat, b.rc2_hat),
                (4.0 * a.aspect_ratio, b.aspect_ratio),
            ] {
                assert!(rel(y, x) < 1e-12, "{name}: {x} vs {y}");
            }
            assert!(rel(b.root_offset_m + 1e-300, 2.0 * a.root_offset_m + 1e-300) < 1e-12);
        }
    }

    /// `validate`: bad values are errors that name the field, never panics.
    #[test]
    fn validate_names_the_field() {
        let good = Wing::preset("robofly").unwrap();
        let mfi = Wing::preset("mfi").unwrap();
        let with = |f: &dyn Fn(&mut Wing)| {
            let mut w = good.clone();
            f(&mut w);
            w
        };
        let pl = |k: Vec<[f64; 2]>| {
            let mut w = mfi.clone();
            w.planform = Planform::PiecewiseLinear(k);
            w
        };
        let cases: Vec<(Wing, &str)> = vec![
            (with(&|w| w.length_m = -1.0), "length_m"),
            (with(&|w| w.length_m = f64::NAN), "length_m"),
            (with(&|w| w.length_m = f64::INFINITY), "length_m"),
            (with(&|w| w.mean_chord_m = 0.0), "mean_chord_m"),
            (with(&|w| w.mean_chord_m = f64::NAN), "mean_chord_m"),
            (with(&|w| w.root_offset_m = 0.25), "root_offset_m"),
            (with(&|w| w.root_offset_m = -0.01), "root_offset_m"),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: 1.2,
                        r2_hat: 0.5,
                    }
                }),
                "r1_hat",
            ),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: 0.0,
                        r2_hat: 0.5,
                    }
                }),
                "r1_hat",
            ),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: 0.49,
                        r2_hat: 0.4,
                    }
                }),
                "r2_hat",
            ),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: 0.49,
                        r2_hat: 0.71,
                    }
                }),
                "r2_hat",
            ),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: 0.49,
                        r2_hat: 0.69,
                    }
                }),
                "p =",
            ),
            (
                with(&|w| {
                    w.planform = Planform::Beta {
                        r1_hat: f64::NAN,
                        r2_hat: 0.5,
                    }
                }),
                "r1_hat",
            ),
            (pl(vec![]), "at least 2 knots"),
            (pl(vec![[3e-3, 1e-3]]), "at least 2 knots"),
            (
                pl(vec![[3e-3, 2e-3], [2e-3, 4e-3], [11e-3, 0.0]]),
                "knot 1: r_m",
            ),
            (
                pl(vec![[3e-3, 2e-3], [8e-3, -4e-3], [11e-3, 0.0]]),
                "knot 1: chord_m",
            ),
            (pl(vec![[3e-3, 0.0], [8e-3, 0.0], [11e-3, 0.0]]), "area"),
            (
                pl(vec![[3e-3, 2e-3], [8e-3, f64::NAN], [11e-3, 0.0]]),
                "knot 1",
            ),
            (
                pl(vec![[3e-3, 2e-3], [8e-3, 4e-3], [12e-3, 0.0]]),
                "length_m",
            ),
            (
                pl(vec![[2e-3, 2e-3], [8e-3, 4e-3], [11e-3, 0.0]]),
                "root_offset_m",
            ),
            (
                pl(vec![[3e-3, 2e-3], [8e-3, 5e-3], [11e-3, 0.0]]),
                "mean_chord_m",
            ),
        ];
        for (w, field) in cases {
            let e = w.validate().expect_err(field);
            assert!(e.contains(field), "expected `{field}` in: {e}");
            // Nothing else panics on a bad wing either.
            let _ = (w.morphology(), w.elements(5, None), w.chord_m(0.005));
        }
        good.validate().unwrap();
        mfi.validate().unwrap();
        assert!(AxisLine::new(90.0, [0.0; 2])
            .validate()
            .unwrap_err()
            .contains("angle_deg"));
        assert!(AxisLine::new(26.0, [f64::NAN, 0.0])
            .validate()
            .unwrap_err()
            .contains("point_m"));
    }

    /// CSV input: `r_mm,chord_mm` with comments gives the MFI wing; errors name file and line.
    #[test]
    fn csv_tabulated_chord() {
        let dir = std::env::temp_dir().join(format!("flapsweep-wing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let p = write(
            "mfi_wing.csv",
            "# MFI eq. 9\nr_mm, chord_mm\n3,2\n\n8,4\n# tip\n11,0\n",
        );
        let w = Wing::from_csv(&p).unwrap();
        assert_eq!(w.name, "mfi_wing");
        let (a, b) = (w.morphology(), Wing::preset("mfi").unwrap().morphology());
        assert!(
            rel(a.area_m2, b.area_m2) < 1e-12
                && rel(a.second_moment_m4, b.second_moment_m4) < 1e-12
        );
        let p = write("m.csv", "r_m,chord_m\n0.0,0.01\n0.1,0.01\n");
        assert!(rel(Wing::from_csv(&p).unwrap().mean_chord_m, 0.01) < 1e-14);
        for (name, text, want) in [
            ("h.csv", "r,c\n1,2\n", "line 1: header"),
            (
                "n.csv",
                "# x\nr_m,chord_m\n0,1\n0.1,abc\n",
                "line 4: chord `abc`",
            ),
            (
                "c.csv",
                "r_m,chord_m\n0,1,2\n",
                "line 2: expected 2 columns",
            ),
            (
                "d.csv",
                "r_m,chord_m\n0.2,1\n0.1,1\n",
                "line 3: r 0.1 must be greater",
            ),
            ("z.csv", "r_m,chord_m\n0,-1\n1,1\n", "line 2: chord -1"),
            ("e.csv", "# nothing\n", "no header"),
            ("o.csv", "r_m,chord_m\n0.1,1\n", "at least 2 knots"),
        ] {
            let p = write(name, text);
            let e = Wing::from_csv(&p).unwrap_err();
            assert!(e.contains(want) && e.contains(name), "{name}: {e}");
        }
        let e = Wing::from_csv(&dir.join("missing.csv")).unwrap_err();
        assert!(e.contains("missing.csv"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An `x_le` column: read in the header's unit; on a straight line it gives the elements of
    /// that axis line (to round-off), also on the strip rule (fewer elements than segments);
    /// a short row and a mixed-unit header name the line.
    #[test]
    fn csv_leading_edge_column() {
        let dir = std::env::temp_dir().join(format!("flapsweep-le-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let axis = AxisLine::new(12.0, [4.0e-3, -0.7e-3]);
        let mut text = String::from("r_mm,chord_mm,x_le_mm\n");
        for [r, c] in [[3.0, 2.0], [8.0, 4.0], [11.0, 0.0]] {
            text += &format!("{r},{c},{:.17}\n", -axis.y_m(r * 1e-3) * 1e3);
        }
        let p = dir.join("mfi_le.csv");
        std::fs::write(&p, &text).unwrap();
        let (w, le) = Wing::read_csv(&p).unwrap();
        let le = le.expect("an x_le column");
        assert_eq!(w, Wing::from_csv(&p).unwrap());
        for n in [1, 2, 7, 16] {
            let (a, b) = (
                w.elements(n, Some(&axis)),
                w.elements_with_leading_edge(n, &le),
            );
            for (x, y) in a.iter().zip(&b) {
                assert_eq!((x.r_hat, x.w_hat, x.c_hat), (y.r_hat, y.w_hat, y.c_hat));
                assert!((x.x0_hat - y.x0_hat).abs() < 1e-12, "n = {n}: {x:?} {y:?}");
            }
            assert_eq!(a.len(), b.len());
        }
        for (text, want) in [
            (
                "r_m,chord_m,x_le_m\n0,1,0.2\n1,1\n",
                "line 3: expected 3 columns",
            ),
            ("r_m,chord_m,x_le_mm\n0,1,0.2\n", "line 1: header"),
            ("r_m,chord_m,x_le_m\n0,1,nan\n1,1,0\n", "line 2: x_le `nan`"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = Wing::read_csv(&p).unwrap_err();
            assert!(e.contains(want) && e.contains("mfi_le.csv"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Gauss–Legendre rule sanity: exact for degree 2n − 1, weights sum to 2.
    #[test]
    fn gauss_legendre_rule() {
        for n in [1, 2, 3, 7, 20, 101] {
            let g = gauss_legendre(n);
            assert!((g.iter().map(|x| x.1).sum::<f64>() - 2.0).abs() < 1e-13);
            let d = 2 * n - 2; // even degree ≤ 2n − 1
            let s: f64 = g.iter().map(|&(x, w)| w * x.powi(d as i32)).sum();
            assert!((s - 2.0 / (d as f64 + 1.0)).abs() < 1e-13, "n = {n}");
            assert!(g.windows(2).all(|p| p[0].0 < p[1].0));
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-13);
    }
}
