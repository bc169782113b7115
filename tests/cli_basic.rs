//! The first commands through the real binary: `wing`, `trace` and `params`.

use std::process::Command;

fn flapsweep() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flapsweep"))
}

/// `flapsweep wing --preset mfi --json`: one JSON object in SI units with the morphology's keys, and MFI eq. 9's numbers (area 21 mm², centre of area (6.70, −1.49) mm, I = 1020 mm⁴).
#[test]
fn wing_json_has_the_morphology_in_si_units() {
    let out = flapsweep()
        .args(["wing", "--preset", "mfi", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "length_m",
        "area_m2",
        "mean_chord_m",
        "aspect_ratio",
        "r1_hat",
        "r2_hat",
        "r3_hat",
        "second_moment_m4",
        "centre_of_area_m",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(v["area_m2"].as_f64().unwrap(), 21e-6) < 0.005);
    assert!(rel(v["second_moment_m4"].as_f64().unwrap(), 1020e-12) < 0.005);
    assert!(rel(v["centre_of_area_m"][0].as_f64().unwrap(), 6.70e-3) < 0.005);
    assert!(rel(v["centre_of_area_m"][1].as_f64().unwrap(), -1.49e-3) < 0.005);
    // The table form prints the same wing.
    let table = flapsweep()
        .args(["wing", "--preset", "mfi"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&table.stdout).contains("21.000000 mm²"));
    // A bad preset is an error naming the valid ones.
    let bad = flapsweep()
        .args(["wing", "--preset", "bee"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("robofly"));
}

/// `flapsweep trace examples/trace-robofly.toml --out trace.csv`: one row per time sample with a
/// header naming every term with its unit, a sidecar with the stroke averages, and the averages
/// printed; the rows' force columns add up (total = translational + rotational + added mass).
#[test]
fn trace_writes_every_term_over_one_wingbeat() {
    let dir = std::env::temp_dir().join(format!("flapsweep-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("trace.csv");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/trace-robofly.toml");
    let out = flapsweep()
        .args(["trace", spec, "--out"])
        .arg(&csv)
        .arg("--force")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("lift_mean"));
    assert!(stdout.contains("stroke averages (both wings):"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t [s]",
        "trans_z [N]",
        "rot_z [N]",
        "added_z [N]",
        "force_z [N]",
        "torque_z [N m]",
        "power [W]",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 200, "time_samples = 200 in the example");
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(&format!("{name} ")))
            .unwrap()
    };
    for r in &rows {
        for axis in ["x", "y", "z"] {
            let sum = r[col(&format!("trans_{axis}"))]
                + r[col(&format!("rot_{axis}"))]
                + r[col(&format!("added_{axis}"))];
            let total = r[col(&format!("force_{axis}"))];
            assert!(
                (sum - total).abs() <= 1e-12 * (1.0 + total.abs()),
                "{axis}: {sum} vs {total}"
            );
        }
    }
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("trace.json")).unwrap()).unwrap();
    assert!(side["stroke_averages"]
        .as_array()
        .unwrap()
        .iter()
        .any(|q| q["name"] == "lift_mean"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `wings = 1` evaluates the right wing only (`[model] wings`: "1: right wing only"), and the
/// printed stroke averages say so; its lift is half that of both wings (the left wing is the
/// right one's mirror image, so it adds the same lift).
#[test]
fn trace_of_one_wing_says_right_wing() {
    let dir = std::env::temp_dir().join(format!("flapsweep-trace1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/trace-robofly.toml"
    ))
    .unwrap();
    let lift = |wings: u32| -> (String, f64) {
        let spec = dir.join(format!("w{wings}.toml"));
        let text = example.replace("[model]\n", &format!("[model]\nwings = {wings}\n"));
        assert_ne!(text, example, "the example has a [model] section");
        std::fs::write(&spec, text).unwrap();
        let csv = dir.join(format!("w{wings}.csv"));
        let out = flapsweep()
            .arg("trace")
            .arg(&spec)
            .arg("--out")
            .arg(&csv)
            .arg("--force")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let side: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(csv.with_extension("json")).unwrap())
                .unwrap();
        let l = side["stroke_averages"]
            .as_array()
            .unwrap()
            .iter()
            .find(|q| q["name"] == "lift_mean")
            .unwrap()["value"]
            .as_f64()
            .unwrap();
        (String::from_utf8_lossy(&out.stdout).into_owned(), l)
    };
    let (one, l1) = lift(1);
    let (two, l2) = lift(2);
    assert!(one.contains("stroke averages (right wing):"), "{one}");
    assert!(!one.contains("both wings"), "{one}");
    assert!(two.contains("stroke averages (both wings):"), "{two}");
    assert!(l1 > 0.0 && (l2 - 2.0 * l1).abs() <= 1e-12 * l2, "{l1} {l2}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `fourier = { csv = …, terms = N }` says how well the fit meets the data: `trace` and
/// `validate` print the residuals of each angle and of its rate to stderr; `sweep -q` does not.
/// ψ has a third harmonic of 3° that 2 terms drop, so its angle rms is 3°/√2 = 2.121° (Parseval,
/// 60 even samples); φ (two harmonics) fits exactly; θ is not in the CSV.
#[test]
fn fourier_csv_fit_prints_its_residuals() {
    let dir = std::env::temp_dir().join(format!("flapsweep-fourier-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("t,phi_deg,psi_deg\n");
    for j in 0..60 {
        let tau = j as f64 / 60.0;
        let w = std::f64::consts::TAU * tau;
        let phi = 70.0 * w.cos() + 5.0 * (2.0 * w).sin();
        let psi = 45.0 * w.sin() + 3.0 * (3.0 * w).cos();
        csv += &format!("{tau},{phi},{psi}\n");
    }
    std::fs::write(dir.join("angles.csv"), csv).unwrap();
    let spec = dir.join("fit.toml");
    std::fs::write(
        &spec,
        "[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = \"fourier\"\nfrequency_hz = 0.168\n\
         fourier = { csv = \"angles.csv\", terms = 2 }\n[resolution]\ntime_samples = 32\n\
         blade_elements = 8\n",
    )
    .unwrap();
    let out = flapsweep()
        .arg("trace")
        .arg(&spec)
        .arg("--out")
        .arg(dir.join("trace.csv"))
        .arg("--force")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("angles.csv: 2 harmonics fitted to 60 samples"),
        "{err}"
    );
    assert!(err.contains("theta  not in the CSV"), "{err}");
    let line = |name: &str| {
        err.lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no {name} line in {err}"))
            .to_string()
    };
    // The number after `key` in a line (`… angle rms 2.121e0°, …`).
    let num = |l: &str, key: &str| -> f64 {
        let rest = &l[l.find(key).unwrap_or_else(|| panic!("no {key} in {l}")) + key.len()..];
        let end = rest.find('°').unwrap();
        rest[..end].trim().parse().unwrap()
    };
    let (psi, phi) = (line("psi"), line("phi"));
    assert!(
        (num(&psi, "angle rms") - 3.0 / 2f64.sqrt()).abs() < 1e-3,
        "{psi}"
    );
    assert!((num(&psi, "max") - 3.0).abs() < 1e-3, "{psi}");
    // The dropped harmonic's rate, 2π·3·3° = 56.5°/cycle at its peak, 40.0 rms (the spline
    // adds (2π·3/60)⁴/180 ≈ 4e-4 of it).
    assert!((num(&psi, "rate rms") - 40.0).abs() < 0.1, "{psi}");
    assert!(num(&phi, "angle rms") < 1e-9, "{phi}");
    // φ fits exactly; its rate residual is the spline's alone, (2πk/60)⁴/180 of each
    // harmonic's slope (440 and 63 °/cycle): below 1e-3 °/cycle.
    assert!(num(&phi, "rate rms") < 1e-2, "{phi}");
    let quiet = flapsweep()
        .args(["sweep", "-q", "--backend", "reference", "--force"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.join("map.npy"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&quiet.stderr);
    assert!(quiet.status.success(), "{err}");
    assert!(!err.contains("harmonics fitted"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `flapsweep params` lists every key a spec accepts, each on a line under its section: the
/// vector keys, the slots and the other keys (the table `spec::keys::KEYS`).
#[test]
fn params_lists_every_key() {
    use flapsweep::core::params::{Slot, VECTOR_KEYS};
    use flapsweep::spec::keys::KEYS;
    let out = flapsweep().arg("params").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let listed = |section: &str, key: &str| {
        let head = format!("  [{section}] {key} ");
        text.lines().any(|l| l.starts_with(&head))
    };
    for (name, parts) in VECTOR_KEYS {
        assert!(listed(parts[0].info().section, name), "{name}:\n{text}");
    }
    for s in Slot::ALL {
        assert!(listed(s.info().section, s.info().name), "{s:?}:\n{text}");
    }
    for k in KEYS {
        let (section, path) = k.place();
        assert!(listed(section, &path), "{section}.{path}:\n{text}");
    }
}
