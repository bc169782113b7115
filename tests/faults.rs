//! Faulty devices, with injected faults (the hidden `sweep --test-faults` flag):
//! - `fail-chunk=N` makes the GPU fail its N-th chunk (0-based): the error names the
//!   chunk, the exit status is 1, no final file or sidecar appears, and the partial file and its
//!   manifest stay so that `--resume` finishes the job — byte-identical to a clean GPU run.
//! - With `--on-device-error cpu` the sweep completes, the rows after the fault are exactly the
//!   CPU path's, the rows before it exactly the GPU's, and the sidecar records the fallback.
//! - `poll-timeout-ms=0` (a hung poll): an error naming the chunk.
//! - No adapter (`VK_ICD_FILENAMES=/nonexistent.json`): `--backend vulkan` fails and says what
//!   to install; `--backend auto` falls back to the CPU with a notice, recorded in the sidecar.

mod common;
use common::*;
use std::path::Path;

/// 20 × 30 = 600 rows: with `--chunk-rows 64`, ten chunks.
fn spec() -> String {
    small_spec(20, 30)
}

/// The error lines of a run.
fn errors(s: &str) -> Vec<&str> {
    s.lines().filter(|l| l.starts_with("error")).collect()
}

fn sweep<'a>(out: &'a str, backend: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "sweep",
        "s.toml",
        "--out",
        out,
        "--backend",
        backend,
        "--chunk-rows",
        "64",
        "-q",
    ];
    a.extend_from_slice(extra);
    a
}

fn fresh() -> TempDir {
    let d = TempDir::new("faults");
    std::fs::write(d.join("s.toml"), spec()).unwrap();
    d
}

fn clean_run(backend: &str) -> Vec<u8> {
    let d = fresh();
    let o = run_in(d.path(), &sweep("o.npy", backend, &[]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read(d.join("o.npy")).unwrap()
}

fn manifest_rows(dir: &Path) -> u64 {
    let text =
        std::fs::read_to_string(dir.join(".o.npy.manifest.json")).expect("the manifest stays");
    serde_json::from_str::<serde_json::Value>(&text).unwrap()["rows_done"]
        .as_u64()
        .unwrap()
}

/// Bytes of rows `from..to` of an f32 NPY file.
fn rows(npy: &[u8], cols: usize, from: usize, to: usize) -> &[u8] {
    let header = u16::from_le_bytes([npy[8], npy[9]]) as usize + 10;
    &npy[header + from * cols * 4..header + to * cols * 4]
}

#[test]
fn an_injected_chunk_failure_stops_cleanly_and_resumes() {
    let Some(b) = gpu_backend() else { return };
    let d = fresh();
    let o = run_in(
        d.path(),
        &sweep("o.npy", &b, &["--test-faults", "fail-chunk=2"]),
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let e = errors(&err);
    assert_eq!(e.len(), 1, "{err}");
    assert!(
        e[0].contains("chunk starting at combination 128") && e[0].contains("injected fault"),
        "{err}"
    );
    assert!(
        e[0].contains("128 of 600 rows are saved") && e[0].contains("--resume"),
        "{err}"
    );
    println!("--test-faults fail-chunk=2 → {}", e[0]);
    assert!(
        !d.join("o.npy").exists() && !d.join("o.json").exists(),
        "a failed sweep left a final file"
    );
    assert!(
        d.join(".o.npy.partial").exists(),
        "the partial output is kept for --resume"
    );
    assert_eq!(manifest_rows(d.path()), 128);
    let o = run_in(d.path(), &sweep("o.npy", &b, &["--resume"]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(d.join("o.npy")).unwrap() == clean_run(&b),
        "resumed GPU output differs from a clean GPU run"
    );
}

#[test]
fn on_device_error_cpu_finishes_on_the_cpu_and_says_so() {
    let Some(b) = gpu_backend() else { return };
    let d = fresh();
    let o = run_in(
        d.path(),
        &sweep(
            "o.npy",
            &b,
            &["--on-device-error", "cpu", "--test-faults", "fail-chunk=2"],
        ),
        &[],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let got = std::fs::read(d.join("o.npy")).unwrap();
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("o.json")).unwrap()).unwrap();
    let fb = &side["device_error_fallback"];
    assert!(
        fb["reason"].as_str().unwrap().contains("combination 128"),
        "{side}"
    );
    assert_eq!(
        fb["chunks_on_cpu"].as_u64(),
        Some(8),
        "chunks 2..9 on the CPU: {fb}"
    );
    assert!(!d.join(".o.npy.manifest.json").exists() && !d.join(".o.npy.partial").exists());
    let cols = side["columns"].as_array().unwrap().len();
    let (gpu, cpu) = (clean_run(&b), clean_run("cpu"));
    assert_eq!(got.len(), gpu.len(), "a short file");
    assert!(
        rows(&got, cols, 0, 128) == rows(&gpu, cols, 0, 128),
        "rows before the fault are not the GPU's"
    );
    assert!(
        rows(&got, cols, 128, 600) == rows(&cpu, cols, 128, 600),
        "rows after the fault are not the CPU path's"
    );
    println!("--on-device-error cpu → sidecar device_error_fallback = {fb}");
}

#[test]
fn a_poll_past_its_timeout_is_an_error_naming_the_chunk() {
    let Some(b) = gpu_backend() else { return };
    let d = fresh();
    let o = run_in(
        d.path(),
        &sweep("o.npy", &b, &["--test-faults", "poll-timeout-ms=0"]),
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let e = errors(&err);
    assert_eq!(e.len(), 1, "{err}");
    assert!(
        e[0].contains("chunk starting at combination 0") && e[0].contains("did not finish within"),
        "{err}"
    );
    println!("--test-faults poll-timeout-ms=0 → {}", e[0]);
    assert!(e[0].contains("no rows were saved"), "{err}");
    assert_eq!(
        d.listing(),
        vec!["s.toml".to_string()],
        "a failure before any durable chunk leaves nothing"
    );
    // The same with --on-device-error cpu: finished on the CPU, recorded.
    let o = run_in(
        d.path(),
        &sweep(
            "o.npy",
            &b,
            &[
                "--on-device-error",
                "cpu",
                "--force",
                "--test-faults",
                "poll-timeout-ms=0",
            ],
        ),
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(d.join("o.npy")).unwrap() == clean_run("cpu"),
        "all chunks fell back: the CPU path's bytes"
    );
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("o.json")).unwrap()).unwrap();
    assert_eq!(
        side["device_error_fallback"]["chunks_on_cpu"].as_u64(),
        Some(10)
    );
}

const NO_VULKAN: (&str, &str) = ("VK_ICD_FILENAMES", "/nonexistent.json");

#[test]
fn no_vulkan_adapter_is_an_error_that_says_what_to_install() {
    let d = fresh();
    let before = d.listing();
    let o = run_in(d.path(), &sweep("o.npy", "vulkan", &[]), &[NO_VULKAN]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let e = errors(&err);
    assert_eq!(e.len(), 1, "{err}");
    assert!(
        e[0].contains("no vulkan adapter found")
            && e[0].contains("apt-get install mesa-vulkan-drivers"),
        "{err}"
    );
    println!("--backend vulkan, no Vulkan driver → {}", e[0]);
    assert_eq!(d.listing(), before, "nothing may be left behind");
}

#[test]
fn auto_without_an_adapter_falls_back_to_the_cpu_with_a_notice() {
    let d = fresh();
    let args = ["sweep", "s.toml", "--out", "o.npy", "--backend", "auto"];
    let o = run_in(d.path(), &args, &[NO_VULKAN, ("WGPU_BACKEND", "vulkan")]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let notice = err
        .lines()
        .find(|l| l.starts_with("backend:"))
        .unwrap_or_default();
    assert!(
        notice.contains("backend: cpu") && notice.contains("notice: no GPU adapter found"),
        "{err}"
    );
    println!("--backend auto, no adapter → {notice}");
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("o.json")).unwrap()).unwrap();
    assert_eq!(side["backend"]["kind"], "cpu");
    assert!(std::fs::read(d.join("o.npy")).unwrap() == clean_run("cpu"));
}

#[test]
fn a_fallback_survives_a_kill_and_resume() {
    let Some(b) = gpu_backend() else { return };
    // Uninterrupted: chunk 2 fails, chunks 2..9 on the CPU.
    let d = fresh();
    let args = sweep("o.npy", &b, &["--on-device-error", "cpu"]);
    let mut faulty = args.clone();
    faulty.extend(["--test-faults", "fail-chunk=2"]);
    let o = run_in(d.path(), &faulty, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = (
        std::fs::read(d.join("o.npy")).unwrap(),
        std::fs::read(d.join("o.json")).unwrap(),
    );
    // Killed after the fallback, resumed without the fault: it stays on the CPU and says so.
    let k = fresh();
    let at = kill_at_with_faults(k.path(), &args, "o.npy", 320, "fail-chunk=2");
    assert!(at.unwrap() >= 320);
    let mut resume = args.clone();
    resume.push("--resume");
    let o = run_in(k.path(), &resume, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(k.join("o.npy")).unwrap() == want.0,
        "rows differ from the uninterrupted fallback run"
    );
    assert!(
        std::fs::read(k.join("o.json")).unwrap() == want.1,
        "the sidecar lost the fallback record"
    );
}
