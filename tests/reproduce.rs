//! Each `results/NAME/` folder regenerates from `flapsweep reproduce NAME`: the
//! regenerated CSV tables match the committed ones to 1e-9 (relative), every committed figure is
//! drawn again, and the checks the papers imply hold on the regenerated data.

use flapsweep::app::reproduce;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn committed(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("results")
        .join(name)
}

fn files(dir: &Path, ext: &str) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(ext))
        .collect()
}

fn same_number(a: &str, b: &str) -> bool {
    if a == b {
        return true;
    }
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) => (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300),
        _ => false,
    }
}

fn compare_csv(a: &Path, b: &Path) {
    let read = |p: &Path| -> Vec<Vec<String>> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .comment(Some(b'#'))
            .flexible(true)
            .from_path(p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        r.records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect()
    };
    let (ra, rb) = (read(a), read(b));
    assert_eq!(ra.len(), rb.len(), "{}: row count", b.display());
    for (i, (x, y)) in ra.iter().zip(&rb).enumerate() {
        assert_eq!(
            x.len(),
            y.len(),
            "{} line {}: field count",
            b.display(),
            i + 1
        );
        for (u, v) in x.iter().zip(y) {
            assert!(
                same_number(u, v),
                "{} line {}: committed `{u}`, regenerated `{v}`",
                b.display(),
                i + 1
            );
        }
    }
}

/// Regenerates `name` into a temporary folder and compares it with the committed folder.
fn regenerate(name: &str) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let written = reproduce::run(name, tmp.path()).unwrap();
    assert!(!written.is_empty());
    let old = committed(name);
    let csvs = files(&old, ".csv");
    assert!(!csvs.is_empty(), "{name}: no CSV committed");
    assert_eq!(
        csvs,
        files(tmp.path(), ".csv"),
        "{name}: the CSV files differ"
    );
    for f in &csvs {
        compare_csv(&old.join(f), &tmp.path().join(f));
    }
    let pngs = files(&old, ".png");
    assert!(!pngs.is_empty(), "{name}: no figure committed");
    for f in &pngs {
        let p = tmp.path().join(f);
        let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "{name}: figure {f} not regenerated");
    }
    assert_eq!(
        pngs,
        files(tmp.path(), ".png"),
        "{name}: the figures differ"
    );
    assert!(tmp.path().join("README.md").is_file());
    tmp
}

/// The registry and `results/` agree: every registered result has its committed folder, and
/// every folder under `results/` is a registered result.
#[test]
fn every_result_folder_is_registered() {
    let registered: BTreeSet<String> = reproduce::names().map(String::from).collect();
    assert_eq!(
        registered.len(),
        reproduce::PAPERS.len(),
        "names are unique"
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let folders: BTreeSet<String> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_dir())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(registered, folders);
    for p in reproduce::PAPERS {
        assert!(!p.what.is_empty(), "{}: no description", p.name);
    }
    let err = reproduce::run("no-such-result", &root.join("no-such-result")).unwrap_err();
    assert!(err.contains("no-such-result") && err.contains(reproduce::PAPERS[0].name));
    assert!(!root.join("no-such-result").exists());
}

fn column(path: &Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let i = r.headers().unwrap().iter().position(|h| h == name).unwrap();
    r.records()
        .map(|x| x.unwrap()[i].parse().unwrap())
        .collect()
}

/// SD02 eq. 7 and 12 applied to the model's own forces give back the C_rot that went in: with
/// `rotational = "theory"` slope −π and x̂0-intercept 0.75 (SD02 eq. 9) at every ω.
#[test]
fn sd2002_rotational_coefficient() {
    let t = regenerate("sd2002-rotational-coefficient");
    let p = t.path().join("regressions.csv");
    let slopes = column(&p, "theory_slope");
    assert_eq!(slopes.len(), 18);
    for s in slopes {
        assert!((s + std::f64::consts::PI).abs() < 1e-9, "slope {s}");
    }
    for x in column(&p, "theory_x0_intercept") {
        assert!((x - 0.75).abs() < 1e-9, "x0 intercept {x}");
    }
    assert_eq!(
        column(&t.path().join("crot_exp.csv"), "x0_hat").len(),
        18 * 9
    );
}

/// SD02 Fig. 3 ordering: advanced rotation gives more mean lift than symmetrical, delayed less.
#[test]
fn sd2002_revised_model() {
    let t = regenerate("sd2002-revised-model");
    let lift = column(&t.path().join("summary.csv"), "lift_mean_N");
    assert_eq!(lift.len(), 3);
    assert!(lift[0] > lift[1] && lift[1] > lift[2], "{lift:?}");
}

/// MFI: at zero actuator phase pure flapping gives zero mean lift and zero net thrust.
#[test]
fn mfi_force_map() {
    let t = regenerate("mfi-force-map");
    let z = t.path().join("zero_phase.csv");
    let peak = column(&z, "force_peak_N");
    assert_eq!(peak.len(), 13);
    for (k, (l, th)) in column(&z, "lift_mean_N")
        .iter()
        .zip(column(&z, "thrust_mean_N"))
        .enumerate()
    {
        assert!(peak[k] > 0.0);
        assert!(
            l.abs() <= 1e-9 * peak[k] && th.abs() <= 1e-9 * peak[k],
            "{l} {th}"
        );
    }
    // The map covers −60 … 60° × 12 … 84 V (MFI Figs. 3–4).
    let phase = column(&t.path().join("force_map.csv"), "actuator_phase_deg");
    assert_eq!(phase.len(), 25 * 13);
}

/// CH10: the damping coefficients are counter-torques (positive), yaw the largest (Table 2), and
/// the cross terms vanish for the kinematics symmetric between the wings (CH10 Eq. 5–6, A–F).
#[test]
fn cheng2010_damping() {
    let t = regenerate("cheng2010-damping");
    let d = t.path().join("damping.csv");
    let (xx, yy, zz) = (
        column(&d, "C_xs_xs_1e-12Nms"),
        column(&d, "C_ys_ys_1e-12Nms"),
        column(&d, "C_zs_zs_1e-12Nms"),
    );
    assert_eq!(zz.len(), 7);
    for k in 0..7 {
        assert!(xx[k] > 0.0 && yy[k] > 0.0 && zz[k] > xx[k] && zz[k] > yy[k]);
    }
    let cross = column(&d, "C_zs_xs_1e-12Nms");
    for c in &cross[..6] {
        assert!(c.abs() < 1e-6 * zz[0], "{c}");
    }
}

#[test]
fn design_space() {
    let tmp = regenerate("design-space");
    // The front and the top 20 are of the kept designs (lift above 8 µN, positive power): a
    // few thousand of them, and a front of more than ten.
    let lift = column(&tmp.path().join("pareto.csv"), "lift_mean [N]");
    let power = column(&tmp.path().join("pareto.csv"), "power_mean [W]");
    assert!(lift.len() >= 10 && lift.iter().all(|l| *l > 8e-6));
    let kept = std::fs::read_to_string(tmp.path().join("kept.csv")).unwrap();
    assert!((1000..10_000).contains(&(kept.lines().count() - 1)));
    assert!(power.iter().all(|p| *p > 0.0));
    let top = column(&tmp.path().join("top.csv"), "max lift_mean / power_mean");
    assert_eq!(top.len(), 20);
    assert!(top.windows(2).all(|w| w[0] >= w[1]), "best first");
    let readme = std::fs::read_to_string(tmp.path().join("README.md")).unwrap();
    assert!(readme.contains("matter most"), "{readme}");
}

#[test]
fn trim_hover() {
    let tmp = regenerate("trim-hover");
    // The power curve rises with the body mass, and its multiplier is positive.
    let power = column(&tmp.path().join("power-curve.csv"), "power_mean [W]");
    let lambda = column(&tmp.path().join("power-curve.csv"), "multiplier [W/N]");
    assert_eq!(power.len(), 16);
    assert!(power.windows(2).all(|w| w[0] < w[1]));
    assert!(lambda.iter().all(|l| *l > 0.0));
    let readme = std::fs::read_to_string(tmp.path().join("README.md")).unwrap();
    assert!(
        readme.contains("Marginal power per unit weight"),
        "{readme}"
    );
}
