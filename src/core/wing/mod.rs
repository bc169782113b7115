//! Wing geometry: planforms, morphology and blade-element quadrature (docs/MODEL.md §3).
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
//!
//! Files by concern: the chord of each planform (`planform`), its moments (`moments`), the
//! blade elements (`elements`) and their quadrature rules (`quadrature`), the rotation axis
//! (`axis`), the named wings (`presets`), the measured-wing CSV (`measured`), the checks
//! (`validate`) and their errors (`error`).

use serde::{Deserialize, Serialize};

mod axis;
mod elements;
mod error;
mod measured;
mod moments;
mod planform;
mod presets;
mod quadrature;
mod validate;

pub use axis::{AxisLine, LeadingEdge};
pub use elements::Element;
pub use error::WingError;
pub use presets::PRESETS;

use planform::pl_area;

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

impl Wing {
    /// A wing with a given planform and scale; checked with [`Wing::validate`]. For a
    /// `PiecewiseLinear` planform the scale comes from the knots (use [`Wing::piecewise_linear`]).
    pub fn new(
        name: &str,
        planform: Planform,
        length_m: f64,
        mean_chord_m: f64,
        root_offset_m: f64,
    ) -> Result<Wing, WingError> {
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
    pub fn piecewise_linear(name: &str, knots: Vec<[f64; 2]>) -> Result<Wing, WingError> {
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

    /// `root_offset / R`.
    fn root_hat(&self) -> f64 {
        self.root_offset_m / self.length_m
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
}

/// Helpers of the unit tests.
#[cfg(test)]
mod testing {
    pub(super) const MM: f64 = 1.0e-3;

    pub(super) fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }
}
