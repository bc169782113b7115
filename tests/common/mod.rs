//! Helpers shared by the reliability tests: fresh temporary folders, running the real binary,
//! finding out whether a GPU adapter is there.
#![allow(dead_code)]

use flapsweep::backend::gpu::Gpu;
use flapsweep::spec::Spec;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_flapsweep");

/// A fresh, empty folder, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static N: AtomicU64 = AtomicU64::new(0);
        let p = std::env::temp_dir().join(format!(
            "flapsweep-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
    pub fn path(&self) -> &Path {
        &self.0
    }
    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// Every entry (hidden ones too), relative, sorted; folders end in `/`.
    pub fn listing(&self) -> Vec<String> {
        fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
            let Ok(rd) = std::fs::read_dir(dir) else {
                return;
            };
            for e in rd.flatten() {
                let p = e.path();
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                if p.is_dir() {
                    out.push(format!("{rel}/"));
                    walk(root, &p, out);
                } else {
                    out.push(rel);
                }
            }
        }
        let mut v = Vec::new();
        walk(&self.0, &self.0, &mut v);
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // A test may have made a folder read-only.
        let _ = Command::new("chmod")
            .arg("-R")
            .arg("u+w")
            .arg(&self.0)
            .status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `flapsweep ARGS` in folder `dir` with extra environment variables.
pub fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(BIN);
    c.current_dir(dir).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the flapsweep binary runs")
}

/// A fresh folder `flapsweep-TAG-PID` in the temporary directory, holding `s.toml` = `spec`.
pub fn scratch(tag: &str, spec: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flapsweep-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("s.toml"), spec).unwrap();
    d
}

/// `flapsweep ARGS` in `dir`, which must succeed: what it printed (stdout, then stderr).
pub fn run_ok(dir: &Path, args: &[&str]) -> String {
    let o = run_in(dir, args, &[]);
    assert!(
        o.status.success(),
        "flapsweep {} failed:\n{}",
        args.join(" "),
        stderr(&o)
    );
    String::from_utf8_lossy(&o.stdout).to_string() + &stderr(&o)
}

/// `flapsweep ARGS` in `dir`, which must fail: its stderr.
pub fn run_err(dir: &Path, args: &[&str]) -> String {
    let o = run_in(dir, args, &[]);
    assert!(
        !o.status.success(),
        "flapsweep {} succeeded",
        args.join(" ")
    );
    stderr(&o)
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// True when running as root (permission bits do not stop root's writes).
pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// The `--backend` value of the first GPU adapter `flapsweep adapters` lists (vulkan, metal, dx12,
/// gl), or `None` — which is allowed only with `FLAPSWEEP_NO_GPU=1`: without it, a missing
/// adapter fails the test.
pub fn gpu_backend() -> Option<String> {
    let o = Command::new(BIN).arg("adapters").output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let first = text
        .lines()
        .next()
        .and_then(|l| l.split_whitespace().next())
        .filter(|w| ["vulkan", "metal", "dx12", "gl"].contains(w))
        .map(str::to_string);
    if first.is_none() {
        if std::env::var("FLAPSWEEP_NO_GPU").as_deref() == Ok("1") {
            eprintln!(
                "\n!!!!!!!! FLAPSWEEP_NO_GPU=1: no GPU adapter, the GPU half of this test is NOT RUN !!!!!!!!\n"
            );
        } else {
            panic!(
                "no GPU adapter found (`flapsweep adapters` said: {text}); install one (e.g. Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1) or set FLAPSWEEP_NO_GPU=1 to say on purpose there is none"
            );
        }
    }
    first
}

/// A small spec of `a × b` grid rows with a cheap resolution.
pub fn small_spec(a: usize, b: usize) -> String {
    format!(
        r#"[wing]
preset = "robofly"
[fluid]
density_kg_m3 = 880.0
kinematic_viscosity_m2_s = 1.2e-4
[kinematics]
family = "berman-wang"
frequency_hz = 0.168
stroke_amplitude_deg = {{ from = 60, to = 180, steps = {a} }}
alpha_mid_deg = {{ from = 10, to = 80, steps = {b} }}
[model]
translational = "dickinson1999"
rotational = "theory"
added_mass = true
[resolution]
time_samples = 16
blade_elements = 4
"#
    )
}

/// The manifest of a partial output `out` in `dir`.
pub fn manifest(dir: &Path, out: &str) -> std::path::PathBuf {
    dir.join(format!(".{out}.manifest.json"))
}

pub fn rows_done(dir: &Path, out: &str) -> Option<u64> {
    let text = std::fs::read_to_string(manifest(dir, out)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["rows_done"].as_u64()
}

/// Starts a sweep and SIGKILLs it once its manifest says at least `at` rows are durable (`at` =
/// 0: as soon as its partial file exists, before any manifest). Returns the rows the manifest
/// showed at the kill (None: no manifest yet).
pub fn kill_at(dir: &Path, args: &[&str], out: &str, at: u64) -> Option<u64> {
    kill_at_with_faults(dir, args, out, at, "")
}

/// [`kill_at`] with more injected faults (`--test-faults`, e.g. `fail-chunk=2`).
pub fn kill_at_with_faults(
    dir: &Path,
    args: &[&str],
    out: &str,
    at: u64,
    faults: &str,
) -> Option<u64> {
    let had_final = dir.join(out).exists();
    // A short pause after each durable chunk, so that the kill points are reached on a fast
    // machine too; kills still land mid-chunk as well as between chunks.
    let plan = if faults.is_empty() {
        "chunk-delay-ms=2".to_string()
    } else {
        format!("chunk-delay-ms=2,{faults}")
    };
    let mut child = Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .args(["--test-faults", &plan])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.join(format!(".{out}.partial"));
    let t0 = Instant::now();
    loop {
        let ready = if at == 0 {
            partial.exists()
        } else {
            rows_done(dir, out).is_some_and(|r| r >= at)
        };
        if ready {
            break;
        }
        if let Some(st) = child.try_wait().unwrap() {
            panic!("the sweep ended ({st}) before the kill point {at}: the test spec is too small for this machine");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no progress to row {at}"
        );
        std::thread::sleep(Duration::from_micros(500));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    let st = child.wait().unwrap();
    assert!(!st.success(), "the sweep finished before it was killed");
    let at_kill = rows_done(dir, out);
    assert!(
        had_final || !dir.join(out).exists(),
        "a killed sweep left a final file {out}"
    );
    at_kill
}

// GPU helpers (tests/gpu_*.rs, cli_sweep.rs).

/// True when the run says on purpose that the machine has no GPU adapter
/// (`FLAPSWEEP_NO_GPU=1`).
pub fn no_gpu_on_purpose() -> bool {
    std::env::var("FLAPSWEEP_NO_GPU").is_ok_and(|v| v == "1")
}

/// The adapter of the GPU tests (`validate::test_adapter`: Vulkan first, so lavapipe where
/// there is no GPU). Panics (the test FAILS) when there is none, unless `FLAPSWEEP_NO_GPU=1`,
/// in which case it says so loudly and returns `None`.
pub fn gpu(test: &str) -> Option<Gpu> {
    match flapsweep::backend::validate::test_adapter() {
        Ok(g) => Some(g),
        Err(e) if no_gpu_on_purpose() => {
            // Straight to the stderr handle, past the test harness's capture of eprintln!.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "\n!!!!!!!! {test}: NO GPU CHECKED — FLAPSWEEP_NO_GPU=1 says this machine has no \
                 adapter ({e}) !!!!!!!!\n"
            );
            None
        }
        Err(e) => panic!(
            "{test}: no GPU adapter ({e}). Install Mesa's lavapipe \
             (`apt-get install mesa-vulkan-drivers libvulkan1`), or set FLAPSWEEP_NO_GPU=1 to \
             run without GPU checks on purpose"
        ),
    }
}

pub fn spec(text: &str) -> Spec {
    Spec::parse(text, "<test spec>", Path::new(".")).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `fourier = { terms = n, … }` (degrees) with every one of the `n` harmonics in use, each
/// coefficient ∝ 1/k like measured angles (a stroke, a small deviation and a rotation).
pub fn fourier_all_terms(n: usize) -> String {
    let list = |amp: f64, phase: f64| {
        (1..=n)
            .map(|k| {
                let k = k as f64;
                format!("{:.6}", amp / k * (phase * k).cos())
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "fourier = {{ terms = {n}, phi_a0 = 5.0, phi_a = [{}], phi_b = [{}], theta_a = [{}], \
         theta_b = [{}], psi_a0 = 2.0, psi_a = [{}], psi_b = [{}] }}",
        list(60.0, 0.3),
        list(8.0, 1.1),
        list(4.0, 0.7),
        list(3.0, 2.0),
        list(6.0, 0.5),
        list(45.0, 0.2)
    )
}
