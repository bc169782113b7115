//! The rotation axis in the wing plane: a straight [`AxisLine`] or a measured [`LeadingEdge`],
//! which give each blade element its own `x̂0(r)` (MFI eq. 8; docs/MODEL.md §3, §9), and MFI's
//! pseudo area moment `Ĩ` about such an axis (MFI eq. 8).

use super::planform::pl_chord;
use super::{Wing, WingError};
use serde::{Deserialize, Serialize};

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
    pub fn validate(&self) -> Result<(), WingError> {
        if !(self.angle_deg.is_finite() && self.angle_deg.abs() < 90.0) {
            return Err(WingError::Axis {
                field: "angle_deg",
                message: format!(
                    "angle_deg = {} is out of range: must be between −90 and 90",
                    self.angle_deg
                ),
            });
        }
        if !self.point_m.iter().all(|v| v.is_finite()) {
            return Err(WingError::Axis {
                field: "point_m",
                message: format!("point_m = {:?} must be finite (metres)", self.point_m),
            });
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

#[cfg(test)]
mod tests {
    use super::super::testing::{rel, MM};
    use super::*;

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
}
