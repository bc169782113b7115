//! Lookup tables: multilinear interpolation is exact at the nodes and linear between
//! them along each axis; inversion recovers the parameters of points taken from a map; a map
//! written by `sweep` loads and answers queries; bad queries are errors naming the axis; every
//! sweep sidecar in `results/` reads into the typed sidecar and writes back byte for byte.

use flapsweep::table::{ForceMap, InvertOptions, MapAxis};
use proptest::prelude::*;

fn axis(name: &str, values: Vec<f64>, log: bool) -> MapAxis {
    MapAxis {
        name: name.into(),
        unit: String::new(),
        values,
        log,
        choices: None,
        categorical: false,
    }
}

/// Strictly increasing axis values from positive gaps.
fn values_from(start: f64, gaps: &[f64]) -> Vec<f64> {
    let mut v = vec![start];
    for g in gaps {
        let last = *v.last().unwrap();
        v.push(last + g);
    }
    v
}

/// A map over `axes` with two quantity columns given by `data` (rows × 2), axis columns first.
fn map_with(axes: Vec<MapAxis>, q: impl Fn(&[usize], &[f64]) -> [f64; 2]) -> ForceMap {
    let dims: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
    let rows: usize = dims.iter().product();
    let mut columns: Vec<(String, String)> = axes
        .iter()
        .map(|a| (a.name.clone(), String::new()))
        .collect();
    columns.push(("lift_mean".into(), "N".into()));
    columns.push(("thrust_mean".into(), "N".into()));
    let mut data = vec![];
    for r in 0..rows {
        let mut idx = vec![0; dims.len()];
        let mut rest = r;
        for k in (0..dims.len()).rev() {
            idx[k] = rest % dims[k];
            rest /= dims[k];
        }
        let x: Vec<f64> = idx.iter().zip(&axes).map(|(i, a)| a.values[*i]).collect();
        data.extend_from_slice(&x);
        data.extend_from_slice(&q(&idx, &x));
    }
    ForceMap::new(axes, columns, data).unwrap()
}

fn arb_map() -> impl Strategy<Value = (ForceMap, Vec<Vec<f64>>)> {
    // 1–3 axes of 2–5 nodes, random node values.
    (1usize..=3)
        .prop_flat_map(|d| {
            (
                prop::collection::vec(prop::collection::vec(0.1f64..3.0, 1..=4), d),
                prop::collection::vec(any::<bool>(), d),
                prop::collection::vec(-1e3f64..1e3, 2 * 125),
            )
        })
        .prop_map(|(gaps, logs, table)| {
            let axes: Vec<MapAxis> = gaps
                .iter()
                .zip(&logs)
                .enumerate()
                .map(|(k, (g, log))| axis(&format!("a{k}"), values_from(0.5, g), *log))
                .collect();
            let vals: Vec<Vec<f64>> = axes.iter().map(|a| a.values.clone()).collect();
            let m = map_with(axes, |idx, _| {
                let flat = idx.iter().fold(0, |acc, i| acc * 5 + i);
                [table[2 * flat], table[2 * flat + 1]]
            });
            (m, vals)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// At every node the interpolant returns the stored row, bit for bit.
    #[test]
    fn exact_at_nodes((m, vals) in arb_map(), pick in prop::collection::vec(0usize..5, 3)) {
        let idx: Vec<usize> = vals.iter().zip(&pick).map(|(v, p)| p % v.len()).collect();
        let point: Vec<f64> = idx.iter().zip(&vals).map(|(i, v)| v[*i]).collect();
        let got = m.interpolate(&point, false).unwrap();
        prop_assert_eq!(got.as_slice(), m.node(&idx));
    }

    /// Along any one axis between two neighbouring nodes (the others at nodes) the interpolant
    /// is the straight line between the node values (in ln x on log axes).
    #[test]
    fn linear_between_nodes((m, vals) in arb_map(), pick in prop::collection::vec(0usize..5, 3),
                            along in 0usize..3, t in 0.0f64..1.0) {
        let k = along % vals.len();
        let mut idx: Vec<usize> = vals.iter().zip(&pick).map(|(v, p)| p % v.len()).collect();
        idx[k] = idx[k].min(vals[k].len() - 2);
        let (x0, x1) = (vals[k][idx[k]], vals[k][idx[k] + 1]);
        let x = if m.axes[k].log { (x0.ln() + t * (x1.ln() - x0.ln())).exp() } else { x0 + t * (x1 - x0) };
        let mut point: Vec<f64> = idx.iter().zip(&vals).map(|(i, v)| v[*i]).collect();
        point[k] = x;
        let got = m.interpolate(&point, false).unwrap();
        let lo = m.node(&idx).to_vec();
        let mut up = idx.clone();
        up[k] += 1;
        let hi = m.node(&up).to_vec();
        let d = vals.len();
        for c in d..d + 2 {
            let want = (1.0 - t) * lo[c] + t * hi[c];
            prop_assert!((got[c] - want).abs() <= 1e-9 * (1.0 + lo[c].abs() + hi[c].abs()),
                "column {c}: {} vs {want}", got[c]);
        }
        prop_assert_eq!(got[k], x);
    }

    /// Inversion recovers the parameters of a point of the map. The map is injective by
    /// construction (lift = G(a) + H(b), thrust = G2(a) − H2(b) with G, H, G2, H2 increasing,
    /// which the bilinear interpolant reproduces exactly), so the solution is unique.
    #[test]
    fn inversion_recovers_points(ga in prop::collection::vec(0.1f64..2.0, 3..=6),
                                 gb in prop::collection::vec(0.1f64..2.0, 3..=6),
                                 inc in prop::collection::vec(0.05f64..3.0, 4 * 7),
                                 ua in 0.0f64..1.0, ub in 0.0f64..1.0) {
        let va = values_from(1.0, &ga);
        let vb = values_from(0.2, &gb);
        let cum = |o: usize, i: usize| -> f64 { inc[o * 7..o * 7 + i].iter().sum() };
        let m = map_with(vec![axis("a", va.clone(), false), axis("b", vb.clone(), true)], |idx, _| {
            [cum(0, idx[0]) + cum(1, idx[1]), cum(2, idx[0]) - cum(3, idx[1])]
        });
        let a = va[0] + ua * (va.last().unwrap() - va[0]);
        let b = (vb[0].ln() + ub * (vb.last().unwrap().ln() - vb[0].ln())).exp();
        let row = m.interpolate(&[a, b], false).unwrap();
        let r = m.invert(&InvertOptions {
            targets: vec![("lift_mean".into(), row[2]), ("thrust_mean".into(), row[3])],
            ..Default::default()
        }).unwrap();
        prop_assert_eq!(r.found, 1, "{:?}", r.solutions);
        let s = &r.solutions[0];
        prop_assert!((s.point[0] - a).abs() < 1e-6 * (1.0 + a.abs()), "a {} vs {a}", s.point[0]);
        prop_assert!((s.point[1] - b).abs() < 1e-6 * (1.0 + b.abs()), "b {} vs {b}", s.point[1]);
    }
}

#[test]
fn outside_the_grid_is_an_error_unless_clamped() {
    let m = map_with(vec![axis("a", vec![1.0, 2.0, 3.0], false)], |_, x| {
        [x[0] * 2.0, -x[0]]
    });
    let err = m.interpolate(&[3.5], false).unwrap_err();
    // `--clamp` is suggested by `table query`, which has it (`clamp_hint`), not by the error
    // itself: `table invert` and `plot` have no such flag.
    assert!(!err.to_string().contains("--clamp"), "{err}");
    let e = format!("{err}{}", err.clamp_hint());
    assert!(
        e.contains("a=3.5") && e.contains("1 … 3") && e.contains("--clamp"),
        "{e}"
    );
    assert_eq!(m.interpolate(&[3.5], true).unwrap()[1], 6.0);
    assert_eq!(m.interpolate(&[-1.0], true).unwrap()[1], 2.0);
    let e = m.query(&[], false).unwrap_err().to_string();
    assert!(e.contains("missing: a"), "{e}");
    let e = m
        .query(&[("b".into(), 1.0)], false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`b` is not an axis"), "{e}");
}

#[test]
fn categorical_axes_take_exact_values_only() {
    let mut cat = axis("translational", vec![0.0, 1.0, 2.0], false);
    cat.categorical = true;
    cat.choices = Some(vec![
        "dickinson1999".into(),
        "whitney-wood2010".into(),
        "wang2004".into(),
    ]);
    assert_eq!(cat.parse_value("wang2004").unwrap(), 2.0);
    let m = map_with(vec![cat, axis("x", vec![0.0, 1.0], false)], |i, x| {
        [i[0] as f64 + x[1], 0.0]
    });
    assert_eq!(m.interpolate(&[1.0, 0.25], false).unwrap()[2], 1.25);
    let e = m.interpolate(&[0.5, 0.25], false).unwrap_err().to_string();
    assert!(e.contains("exact values only"), "{e}");
    // Inversion enumerates the categorical axis: lift = k + x = 1.5 needs x = 1.5 for k = 0
    // (outside), x = 0.5 for k = 1, x = −0.5 for k = 2 (outside): one solution.
    let r = m
        .invert(&InvertOptions {
            targets: vec![("lift_mean".into(), 1.5)],
            ..Default::default()
        })
        .unwrap();
    assert_eq!(r.found, 1);
    assert_eq!(r.solutions[0].point, vec![1.0, 0.5]);
}

#[test]
fn unreachable_target_reports_the_nearest_point() {
    let m = map_with(
        vec![
            axis("a", vec![0.0, 1.0, 2.0], false),
            axis("b", vec![0.0, 1.0], false),
        ],
        |_, x| [x[0] + x[1], x[0] - x[1]],
    );
    // lift ≤ 3 on the map: 10 is out of reach; the nearest point is the corner (2, 1).
    let r = m
        .invert(&InvertOptions {
            targets: vec![("lift_mean".into(), 10.0)],
            ..Default::default()
        })
        .unwrap();
    assert!(r.solutions.is_empty());
    assert_eq!(r.bracketing_cells, 0);
    let n = r.nearest.unwrap();
    assert_eq!(n.point, vec![2.0, 1.0]);
    assert!(n.residual > 1.0);
    // With b fixed at 0.5 the target lift 1 is reached at a = 0.5 only.
    let r = m
        .invert(&InvertOptions {
            targets: vec![("lift_mean".into(), 1.0)],
            fix: vec![("b".into(), 0.5)],
            ..Default::default()
        })
        .unwrap();
    assert_eq!(r.found, 1);
    assert!((r.solutions[0].point[0] - 0.5).abs() < 1e-12);
}

/// A map written by the sweep engine loads, is exact at its nodes and inverts back to them.
#[test]
fn sweep_output_loads_and_inverts() {
    let dir = tempfile::tempdir().unwrap();
    let spec_text = r#"
[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "sane-dickinson"
frequency_hz = 0.168
stroke_amplitude_deg = { from = 100, to = 180, steps = 5 }
alpha_mid_deg = { from = 20, to = 60, steps = 5 }
rotation_phase = 0.0
rotation_duration = 0.16
[model]
translational = ["dickinson1999", "wang2004"]
rotational = "constant"
rotational_coefficient = 1.55
axis = 0.25
[resolution]
time_samples = 32
blade_elements = 6
"#;
    let spec = flapsweep::spec::Spec::parse(spec_text, "t.toml", dir.path()).unwrap();
    let out = dir.path().join("m.npy");
    let reference =
        flapsweep::backend::choice::Choice::new(flapsweep::backend::Kind::Reference, None);
    flapsweep::plan::Plan::sweep(flapsweep::plan::SweepRequest::new(
        spec,
        out.clone(),
        reference,
    ))
    .map_err(flapsweep::Error::from)
    .and_then(|p| p.open_and_run())
    .unwrap();
    let m = ForceMap::load(&out).unwrap();
    assert_eq!(m.axes.len(), 3);
    assert!(m.axes[2].categorical, "translational is categorical");
    // Node (140°, 40°, wang2004) = row 2·(5·2) + 2·2 + 1 = 25 of the file.
    let q = m
        .query(
            &[
                ("stroke_amplitude_deg".into(), 140.0),
                ("alpha_mid_deg".into(), 40.0),
                ("translational".into(), 2.0),
            ],
            false,
        )
        .unwrap();
    assert_eq!(q.as_slice(), &m.data[25 * m.width()..26 * m.width()]);
    let lift = m.column_index("lift_mean").unwrap();
    let power = m.column_index("power_mean").unwrap();
    // Lift and power at that node, the coefficient set fixed: the node is among the solutions.
    let r = m
        .invert(&InvertOptions {
            targets: vec![
                ("lift_mean".into(), q[lift]),
                ("power_mean".into(), q[power]),
            ],
            fix: vec![("translational".into(), 2.0)],
            max: 50,
            ..Default::default()
        })
        .unwrap();
    assert!(
        r.solutions
            .iter()
            .any(|s| (s.point[0] - 140.0).abs() < 1e-6 && (s.point[1] - 40.0).abs() < 1e-6),
        "{:?}",
        r.solutions
    );
}

/// Every sidecar a sweep wrote into `results/` (`"format": "flapsweep sweep"`) reads into
/// `sweep::Sidecar`, serialises back to the same bytes, and its grid map loads; every `.npy`
/// there has such a sidecar.
#[test]
fn every_sweep_sidecar_in_results_reads_back_byte_for_byte() {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = vec![];
    walk(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/results")),
        &mut files,
    );
    files.sort();
    let mut sweeps = 0;
    for json in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
    {
        let text = std::fs::read_to_string(json).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if v["format"] != flapsweep::io::sidecar::FORMAT {
            continue;
        }
        sweeps += 1;
        let side = flapsweep::io::Sidecar::parse(&text, json)
            .unwrap_or_else(|e| panic!("{}: {e}", json.display()));
        assert!(
            side.to_json() == v,
            "{}: a field is lost or changed on reading",
            json.display()
        );
        // As `io::write_sidecar` prints it.
        let back = flapsweep::io::json_pretty(&side.to_json());
        let first = back
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .map(|i| (back.lines().nth(i), text.lines().nth(i)));
        assert!(
            back == text,
            "{}: written back, the bytes differ: {first:?}",
            json.display()
        );
        let npy = json.with_extension("npy");
        if npy.exists() && side.sampling == flapsweep::sampling::Sampling::Grid {
            let m = ForceMap::load(&npy).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(m.axes.len(), side.axes.len());
            assert_eq!(m.rows() as u64, side.rows);
        }
    }
    let npys = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "npy"))
        .count();
    assert!(
        npys > 0 && sweeps >= npys,
        "{npys} .npy files but {sweeps} sweep sidecars in results/"
    );
    for npy in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "npy"))
    {
        let side = npy.with_extension("json");
        assert!(
            flapsweep::io::Sidecar::read(&side).is_ok(),
            "{}: no sweep sidecar beside it",
            npy.display()
        );
    }
    println!("{sweeps} sweep sidecars in results/ read back byte for byte");
}
