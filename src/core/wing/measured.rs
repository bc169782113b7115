//! A measured wing: the tabulated chord `c(r)` and, optionally, the leading edge's distance
//! `x_LE(r)` ahead of the rotation axis, read from a CSV file (docs/MODEL.md §3).

use super::{LeadingEdge, Wing, WingError};
use std::path::Path;

impl Wing {
    /// Reads a tabulated chord from a CSV file with the header `r_m,chord_m` (or
    /// `r_mm,chord_mm`, scaled by 1e-3); see [`Wing::read_csv`]. An `x_le` column, if present,
    /// is read and checked but not returned.
    pub fn from_csv(path: &Path) -> Result<Wing, WingError> {
        Wing::read_csv(path).map(|(w, _)| w)
    }

    /// Reads a tabulated wing: the header `r_m,chord_m` or `r_m,chord_m,x_le_m` (or the same
    /// in mm, `r_mm,chord_mm[,x_le_mm]`, scaled by 1e-3; one unit for every column). `x_le` is
    /// the leading edge's distance ahead of the rotation axis at each station (docs/MODEL.md §3),
    /// any sign. Lines starting with `#` and blank lines are skipped. The wing is named after
    /// the file stem and becomes `PiecewiseLinear`.
    pub fn read_csv(path: &Path) -> Result<(Wing, Option<LeadingEdge>), WingError> {
        let text = std::fs::read_to_string(path).map_err(|source| WingError::Unreadable {
            path: path.to_path_buf(),
            source,
        })?;
        let row = |line: usize, problem: String| WingError::Row {
            path: path.to_path_buf(),
            line,
            problem,
        };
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
                        return Err(WingError::BadHeader {
                            path: path.to_path_buf(),
                            line: line_no,
                            found: line.to_string(),
                        })
                    }
                };
                continue;
            };
            if fields.len() != width {
                return Err(row(
                    line_no,
                    format!(
                        "expected {width} columns ({}), found {}: `{line}`",
                        cols[..width].join(", "),
                        fields.len()
                    ),
                ));
            }
            let mut v = [0.0; 3];
            for (k, (f, col)) in fields.iter().zip(cols).enumerate() {
                v[k] = match f.parse::<f64>() {
                    Ok(x) if x.is_finite() => x * s,
                    _ => return Err(row(line_no, format!("{col} `{f}` is not a finite number"))),
                };
            }
            if v[1] < 0.0 {
                return Err(row(line_no, format!("chord {} must be ≥ 0", fields[1])));
            }
            if let Some(prev) = knots.last() {
                if v[0] <= prev[0] {
                    return Err(row(
                        line_no,
                        format!("r {} must be greater than the previous row's", fields[0]),
                    ));
                }
            }
            knots.push([v[0], v[1]]);
            if width == 3 {
                x_le.push([v[0], v[2]]);
            }
        }
        let Some((_, width)) = header else {
            return Err(WingError::NoHeader {
                path: path.to_path_buf(),
            });
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let wing = Wing::piecewise_linear(&name, knots).map_err(|e| WingError::Knots {
            path: path.to_path_buf(),
            error: Box::new(e),
        })?;
        Ok((wing, (width == 3).then_some(LeadingEdge { knots: x_le })))
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::rel;
    use super::super::AxisLine;
    use super::*;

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
            let e = Wing::from_csv(&p).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains(name), "{name}: {e}");
        }
        let e = Wing::from_csv(&dir.join("missing.csv")).unwrap_err();
        assert!(
            matches!(&e, WingError::Unreadable { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
        );
        let e = e.to_string();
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
            let e = Wing::read_csv(&p).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("mfi_le.csv"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
