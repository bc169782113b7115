//! `flapsweep sweep` and `flapsweep validate` through the real binary (output and
//! cross-validation): NPY rows and the JSON sidecar, CSV with a header, byte-identical reruns
//! on the GPU and on the CPU backend, GPU and CPU within the validation tolerance, the built-in
//! hover map, the exit status of `validate`, and a GPU run without Mesa's runtime-folder noise.

mod common;

use flapsweep::backend::row_width;
use flapsweep::backend::validate::{self, Tolerance};
use flapsweep::core::model::{self, QUANTITIES};
use flapsweep::spec::Spec;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_flapsweep");

/// 3 × 4 × 2 = 24 combinations of the robofly wing with Berman–Wang kinematics.
const SMALL: &str = r#"[wing]
preset = "robofly"

[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4

[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = { from = 60, to = 180, steps = 3 }
alpha_mid_deg = [10, 30, 55, 80]
rotation_phase = 0.1

[model]
translational = "dickinson1999"
rotational = "theory"
axis = [0.0, 0.5]
added_mass = true

[resolution]
time_samples = 32
blade_elements = 8
"#;

/// A fresh folder for one test, with the small spec in it.
fn workdir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flapsweep-cli-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    d
}

fn run(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    eprintln!(
        "$ flapsweep {}\n{}{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn run_ok(dir: &Path, args: &[&str]) -> Output {
    let out = run(dir, args);
    assert!(out.status.success(), "flapsweep {} failed", args.join(" "));
    out
}

/// Reads a little-endian f4/f8 NPY file (format 1.0–3.0, C order) → (shape, values).
fn read_npy(path: &Path) -> ((usize, usize), Vec<f64>) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "NPY magic");
    let (hlen, start) = if b[6] == 1 {
        (u16::from_le_bytes([b[8], b[9]]) as usize, 10)
    } else {
        (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
    };
    let header = std::str::from_utf8(&b[start..start + hlen]).unwrap();
    assert_eq!((start + hlen) % 64, 0, "the data is 64-byte aligned");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape = header.split("'shape': (").nth(1).unwrap();
    let shape: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    assert_eq!(shape.len(), 2, "{header}");
    let data = &b[start + hlen..];
    let values: Vec<f64> = if header.contains("'<f4'") {
        data.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect()
    } else {
        assert!(header.contains("'<f8'"), "{header}");
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    assert_eq!(
        values.len(),
        shape[0] * shape[1],
        "no bytes missing or left over"
    );
    ((shape[0], shape[1]), values)
}

fn small_spec() -> Spec {
    common::spec(SMALL)
}

/// Whether the GPU checks of this test run: a GPU must be there unless FLAPSWEEP_NO_GPU=1.
fn gpu_expected(test: &str) -> bool {
    common::gpu(test).is_some()
}

#[test]
fn sweep_writes_npy_rows_and_a_sidecar() {
    let gpu = gpu_expected("sweep_writes_npy_rows_and_a_sidecar");
    let d = workdir("npy");
    // Chunks of 7 do not divide the 24 rows.
    let o = run_ok(
        &d,
        &["sweep", "small.toml", "--out", "x.npy", "--chunk-rows", "7"],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("backend:"), "it says which backend it took");
    let spec = small_spec();
    let n = spec.combinations() as usize;
    assert_eq!(n, 24);
    let ((rows, cols), v) = read_npy(&d.join("x.npy"));
    assert_eq!((rows, cols), (n, row_width(spec.axes.len())));
    for i in 0..n {
        let p = spec.params(i as u64);
        for (j, a) in spec.axes.iter().enumerate() {
            assert_eq!(
                v[i * cols + j],
                p[a.slot] as f32 as f64,
                "row {i} axis {}",
                a.name()
            );
        }
        assert_eq!(v[i * cols + cols - 1], 1.0, "row {i} is valid");
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("x.json")).unwrap()).unwrap();
    assert_eq!(meta["spec"].as_str().unwrap(), SMALL, "the spec, as given");
    assert_eq!(meta["rows"].as_u64().unwrap(), n as u64);
    let axes = meta["axes"].as_array().unwrap();
    assert_eq!(axes.len(), spec.axes.len());
    for (a, s) in axes.iter().zip(&spec.axes) {
        assert_eq!(a["name"].as_str().unwrap(), s.name());
        let vals: Vec<f64> = a["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(vals, s.values, "{}: its values", s.name());
    }
    let (names, units) = flapsweep::io::columns(&spec);
    let columns = meta["columns"].as_array().unwrap();
    assert_eq!(columns.len(), cols);
    for ((c, n), u) in columns.iter().zip(&names).zip(&units) {
        assert_eq!(c["name"].as_str().unwrap(), n);
        assert_eq!(c["unit"].as_str().unwrap(), u);
    }
    for &model::Quantity { name: q, unit, .. } in QUANTITIES {
        assert!(names.iter().any(|n| n == q), "column {q}");
        assert!(!unit.is_empty() || q == "omega_hat_peak" || q == "reynolds");
    }
    assert_eq!(
        meta["crate_version"].as_str().unwrap(),
        env!("CARGO_PKG_VERSION")
    );
    assert!(
        meta["tolerance"]["u"].as_f64().unwrap() > 0.0,
        "the tolerance"
    );
    let software_only = flapsweep::backend::gpu::adapters(flapsweep::backend::gpu::Api::Any)
        .first()
        .is_some_and(|a| a.is_software());
    if software_only {
        assert_eq!(
            meta["backend"]["kind"], "cpu",
            "auto never takes a software GPU: {stderr}"
        );
        assert!(
            stderr.contains("auto never takes a software GPU"),
            "{stderr}"
        );
    } else if gpu {
        assert_eq!(
            meta["backend"]["kind"], "gpu",
            "auto takes the hardware GPU"
        );
        assert!(!meta["backend"]["adapter"]["name"]
            .as_str()
            .unwrap()
            .is_empty());
        assert!(!meta["backend"]["adapter"]["backend"]
            .as_str()
            .unwrap()
            .is_empty());
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_writes_csv_with_a_header() {
    let d = workdir("csv");
    run_ok(
        &d,
        &[
            "sweep",
            "small.toml",
            "--out",
            "x.csv",
            "--backend",
            "cpu",
            "--quiet",
        ],
    );
    let text = std::fs::read_to_string(d.join("x.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let spec = small_spec();
    let (names, _) = flapsweep::io::columns(&spec);
    let head: Vec<&str> = header.split(',').collect();
    assert_eq!(head.len(), names.len());
    for (h, n) in head.iter().zip(&names) {
        assert!(h.starts_with(n.as_str()), "header {h:?} names column {n}");
    }
    assert!(
        header.contains("lift_mean [N]"),
        "units in the header: {header}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 24);
    for (i, r) in rows.iter().enumerate() {
        let f: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f.len(), names.len());
        let p = spec.params(i as u64);
        assert_eq!(f[0] as f32, p[spec.axes[0].slot] as f32, "row {i}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn reruns_are_byte_identical_gpu_and_cpu() {
    let gpu = gpu_expected("reruns_are_byte_identical_gpu_and_cpu");
    let d = workdir("identical");
    let mut backends = vec!["cpu"];
    if gpu {
        backends.push("vulkan");
    }
    for b in backends {
        for ext in ["npy", "csv"] {
            // Distinct stems per format: map.npy and map.csv would share the sidecar map.json.
            let a = format!("a-{b}-{ext}.{ext}");
            let c = format!("b-{b}-{ext}.{ext}");
            for out in [&a, &c] {
                run_ok(
                    &d,
                    &[
                        "sweep",
                        "small.toml",
                        "--out",
                        out,
                        "--backend",
                        b,
                        "--quiet",
                        "--chunk-rows",
                        "5",
                    ],
                );
            }
            let fa = std::fs::read(d.join(&a)).unwrap();
            let fb = std::fs::read(d.join(&c)).unwrap();
            assert!(fa.len() > 100);
            assert!(fa == fb, "{b}: {a} and {c} differ");
            let ja = std::fs::read(d.join(&a).with_extension("json")).unwrap();
            let jb = std::fs::read(d.join(&c).with_extension("json")).unwrap();
            assert!(ja == jb, "{b}: the sidecars of {a} and {c} differ");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The GPU and the CPU f32 path each stay within the validation bound `factor × S` of the f64
/// reference (`validate`'s module doc), so they agree within twice that bound.
#[test]
fn gpu_and_cpu_backends_agree_within_the_tolerance() {
    if !gpu_expected("gpu_and_cpu_backends_agree_within_the_tolerance") {
        return;
    }
    let d = workdir("agree");
    run_ok(
        &d,
        &[
            "sweep",
            "small.toml",
            "--out",
            "g.npy",
            "--backend",
            "vulkan",
            "--quiet",
        ],
    );
    run_ok(
        &d,
        &[
            "sweep",
            "small.toml",
            "--out",
            "c.npy",
            "--backend",
            "cpu",
            "--quiet",
        ],
    );
    let ((n, w), g) = read_npy(&d.join("g.npy"));
    let (_, c) = read_npy(&d.join("c.npy"));
    let spec = small_spec();
    let factor = Tolerance::default().factor(spec.blade_elements * 2, spec.time_samples);
    let elements = spec.elements();
    let na = spec.axes.len();
    let mut worst = 0.0f64;
    for i in 0..n {
        let p = spec.params(i as u64).cast::<f32>().cast::<f64>();
        let (s, sc) = model::evaluate(&p, &spec.fourier, &elements, spec.time_samples);
        let reference = s.to_array();
        for q in 0..QUANTITIES.len() {
            let bound = 2.0 * factor * validate::scale(q, &sc, reference[q]);
            let diff = (g[i * w + na + q] - c[i * w + na + q]).abs();
            assert!(
                diff <= bound,
                "row {i} {}: GPU {} vs CPU {} (bound {bound:e})",
                QUANTITIES[q].name,
                g[i * w + na + q],
                c[i * w + na + q]
            );
            if bound > 0.0 {
                worst = worst.max(diff / bound);
            }
        }
    }
    eprintln!("GPU vs CPU: worst difference {worst:.3e} of twice the bound");
    let _ = std::fs::remove_dir_all(&d);
}

/// `flapsweep sweep` with no spec is the built-in hover map (not run here: 1.37 M rows).
#[test]
fn sweep_without_a_spec_is_the_hover_map() {
    let spec = Spec::hover_map();
    assert_eq!(spec.combinations(), 1_370_250, "25 × 29 × 21 × 3 × 3 × 10");
    assert_eq!(
        flapsweep::spec::HOVER_MAP,
        std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/hover-map.toml"
        ))
        .unwrap()
    );
    // Through the binary: the size guard names the built-in spec's count and writes nothing.
    let d = workdir("nospec");
    let o = run(
        &d,
        &["sweep", "--max-combinations", "1000", "--backend", "cpu"],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("1370250 combinations"), "{err}");
    assert!(!d.join("hover-map.npy").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn validate_exits_zero_when_it_passes() {
    let d = workdir("validate");
    let o = run_ok(
        &d,
        &[
            "validate",
            "small.toml",
            "--sample",
            "12",
            "--backend",
            "auto",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("PASS"), "{out}");
    assert!(out.contains("worst err/bound"), "{out}");
    // A failing check exits non-zero; its logic is `Report::record` / `Report::passed`, tested
    // with synthetic cases in src/backend/validate.rs. Here: a spec it cannot check is an error too.
    std::fs::write(d.join("bad.toml"), "[model]\naxis = 99.0\n").unwrap();
    let o = run(&d, &["validate", "bad.toml", "--sample", "3"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("model.axis"));
    let _ = std::fs::remove_dir_all(&d);
}

/// Without `XDG_RUNTIME_DIR`, a GPU run gets a private runtime folder (`$TMPDIR/flapsweep-xdg-UID`,
/// mode 0700) and its stderr carries no "XDG_RUNTIME_DIR is invalid" from the drivers.
#[test]
fn a_gpu_run_without_a_runtime_dir_is_quiet_about_it() {
    let Some(backend) = common::gpu_backend() else {
        return;
    };
    let d = workdir("xdg");
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let o = Command::new(BIN)
        .args([
            "sweep",
            "small.toml",
            "--out",
            "x.npy",
            "--backend",
            &backend,
        ])
        .current_dir(&d)
        .env_remove("XDG_RUNTIME_DIR")
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("backend: "), "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let made: Vec<_> = std::fs::read_dir(&tmp).unwrap().flatten().collect();
    assert_eq!(made.len(), 1, "one private folder in TMPDIR");
    let m = made[0].metadata().unwrap();
    let uid = std::fs::metadata("/proc/self").unwrap().uid();
    assert_eq!(
        made[0].file_name().to_string_lossy(),
        format!("flapsweep-xdg-{uid}")
    );
    assert!(m.is_dir() && m.permissions().mode() & 0o777 == 0o700);
    let _ = std::fs::remove_dir_all(&d);
}
