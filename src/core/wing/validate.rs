//! The checks of a wing's fields: every value finite and in its range, the beta planform's
//! exponents large enough for `∫ĉ² dr̂` (SD02 eq. 3) to be finite, a piecewise-linear wing's
//! scale equal to its knots' (docs/MODEL.md §3).

use super::planform::{beta_pq, pl_area};
use super::{Planform, Wing, WingError};

impl Wing {
    /// Checks every field; errors name the field and its allowed range. Never panics.
    pub fn validate(&self) -> Result<(), WingError> {
        let bad = |field: &'static str, message: String| {
            Err(WingError::OutOfRange {
                wing: self.name.clone(),
                field,
                message,
            })
        };
        let (r, cbar, root) = (self.length_m, self.mean_chord_m, self.root_offset_m);
        if let Planform::PiecewiseLinear(knots) = &self.planform {
            if let Some(message) = knots_problem(knots) {
                return bad("knots", message);
            }
        }
        if !(r.is_finite() && r > 0.0) {
            return bad(
                "length_m",
                format!("length_m = {r} must be a finite number > 0 (metres)"),
            );
        }
        if !(cbar.is_finite() && cbar > 0.0) {
            return bad(
                "mean_chord_m",
                format!("mean_chord_m = {cbar} must be a finite number > 0 (metres)"),
            );
        }
        if !(root.is_finite() && (0.0..r).contains(&root)) {
            return bad(
                "root_offset_m",
                format!("root_offset_m = {root} must be ≥ 0 and < length_m = {r} (metres)"),
            );
        }
        match &self.planform {
            Planform::Rectangular | Planform::Elliptic => {}
            Planform::Beta { r1_hat, r2_hat } => {
                let (r1, r2) = (*r1_hat, *r2_hat);
                if !(r1.is_finite() && r1 > 0.0 && r1 < 1.0) {
                    return bad(
                        "r1_hat",
                        format!("planform Beta r1_hat = {r1} must be in (0, 1)"),
                    );
                }
                if !(r2.is_finite() && r2 > r1 && r2 * r2 < r1) {
                    return bad(
                        "r2_hat",
                        format!(
                            "planform Beta r2_hat = {r2} must be in (r1_hat, sqrt(r1_hat)) = \
                             ({r1}, {:.6})",
                            r1.sqrt()
                        ),
                    );
                }
                let (p, q) = beta_pq(r1, r2);
                if !(p > 0.5 && q > 0.5) {
                    return bad(
                        "r2_hat",
                        format!(
                            "planform Beta (r1_hat, r2_hat) = ({r1}, {r2}) gives exponents \
                             p = {p:.4}, q = {q:.4}; both must be > 0.5 so that ∫ĉ² dr̂ is \
                             finite (lower r2_hat toward r1_hat)"
                        ),
                    );
                }
            }
            Planform::PiecewiseLinear(knots) => {
                let (first, last, area) = (knots[0][0], knots[knots.len() - 1][0], pl_area(knots));
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(f64::MIN_POSITIVE);
                if !close(r, last) {
                    return bad(
                        "length_m",
                        format!(
                            "length_m = {r} must equal the last knot's r = {last} \
                             (build the wing with Wing::piecewise_linear)"
                        ),
                    );
                }
                if !close(root, first) {
                    return bad(
                        "root_offset_m",
                        format!(
                            "root_offset_m = {root} must equal the first knot's r = {first} \
                             (build the wing with Wing::piecewise_linear)"
                        ),
                    );
                }
                if !close(cbar, area / last) {
                    return bad(
                        "mean_chord_m",
                        format!(
                            "mean_chord_m = {cbar} must equal S/R = {} from the knots \
                             (build the wing with Wing::piecewise_linear)",
                            area / last
                        ),
                    );
                }
            }
        }
        Ok(())
    }
}

/// What is wrong with the knots, if anything (naming the knot): fewer than two, not finite, `r`
/// negative or not strictly increasing, a negative chord, or no area.
fn knots_problem(k: &[[f64; 2]]) -> Option<String> {
    if k.len() < 2 {
        return Some(format!(
            "planform PiecewiseLinear needs at least 2 knots (r_m, chord_m), got {}",
            k.len()
        ));
    }
    for (i, &[r, c]) in k.iter().enumerate() {
        if !(r.is_finite() && c.is_finite()) {
            return Some(format!(
                "planform PiecewiseLinear knot {i} ({r}, {c}) must be finite"
            ));
        }
        if r < 0.0 {
            return Some(format!(
                "planform PiecewiseLinear knot {i}: r_m = {r} must be ≥ 0"
            ));
        }
        if c < 0.0 {
            return Some(format!(
                "planform PiecewiseLinear knot {i}: chord_m = {c} must be ≥ 0"
            ));
        }
        if i > 0 && r <= k[i - 1][0] {
            return Some(format!(
                "planform PiecewiseLinear knot {i}: r_m = {r} must be greater than the \
                 previous knot's {}",
                k[i - 1][0]
            ));
        }
    }
    let area = pl_area(k);
    if area.is_nan() || area <= 0.0 {
        return Some(format!(
            "planform PiecewiseLinear area = {area} m² must be > 0"
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::super::AxisLine;
    use super::*;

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
            assert!(matches!(e, WingError::OutOfRange { .. }), "{e:?}");
            let e = e.to_string();
            assert!(e.contains(field), "expected `{field}` in: {e}");
            // Nothing else panics on a bad wing either.
            let _ = (w.morphology(), w.elements(5, None), w.chord_m(0.005));
        }
        good.validate().unwrap();
        mfi.validate().unwrap();
        assert!(AxisLine::new(90.0, [0.0; 2])
            .validate()
            .unwrap_err()
            .to_string()
            .contains("angle_deg"));
        assert!(AxisLine::new(26.0, [f64::NAN, 0.0])
            .validate()
            .unwrap_err()
            .to_string()
            .contains("point_m"));
    }
}
