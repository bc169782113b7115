//! The named wings of the papers: Robofly (SD02 Methods), the MFI wing (MFI eq. 9) and a
//! Drosophila-sized Robofly planform (docs/MODEL.md §3).

use super::{Planform, Wing, WingError};

/// Names accepted by [`Wing::preset`].
pub const PRESETS: &[&str] = &["robofly", "mfi", "drosophila"];

impl Wing {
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
    pub fn preset(name: &str) -> Result<Wing, WingError> {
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
            _ => Err(WingError::UnknownPreset {
                name: name.to_string(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{rel, MM};
    use super::*;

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
        let e = Wing::preset("nope").unwrap_err().to_string();
        assert!(
            e.contains("robofly") && e.contains("mfi") && e.contains("drosophila"),
            "{e}"
        );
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
}
