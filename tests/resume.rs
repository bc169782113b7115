//! Nothing lost, nothing half-written: a real `flapsweep sweep` is killed with SIGKILL
//! at several points (before its first chunk is durable, after the first chunk, mid-run, near the
//! end), resumed with `--resume` after each kill, and the finished NPY/CSV and sidecar must be
//! byte-identical to an uninterrupted run — on the CPU backend and on the GPU backend. A crash
//! must leave the previous complete output intact, and `--resume` with a changed spec must be
//! refused without touching the partial output. `--resume` on a complete output of the same spec
//! and backend says so and exits 0 (schedulers re-run finished tasks).

mod common;
use common::*;
use std::path::Path;

/// 50 × 80 = 4000 rows; with `--chunk-rows 64` that is 63 chunks, each synced to disk.
fn spec() -> String {
    small_spec(50, 80)
}

fn sweep_args<'a>(out: &'a str, backend: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "sweep",
        "s.toml",
        "--out",
        out,
        "--backend",
        backend,
        "--chunk-rows",
        "64",
    ];
    a.extend_from_slice(extra);
    a
}

/// The finished output and its sidecar (NPY: `.json`; CSV: `.json` too).
fn finished(dir: &Path, out: &str) -> (Vec<u8>, Vec<u8>) {
    let main = std::fs::read(dir.join(out)).expect("the finished output");
    let side = std::fs::read(dir.join(out).with_extension("json")).expect("the sidecar");
    assert!(
        !manifest(dir, out).exists(),
        "the manifest outlives a finished sweep"
    );
    assert!(
        !dir.join(format!(".{out}.partial")).exists(),
        "the partial file outlives a finished sweep"
    );
    (main, side)
}

/// Kill at several points, resuming after each, and compare with an uninterrupted run.
fn kill_resume_identical(backend: &str, out: &str) {
    let clean = TempDir::new("resume-clean");
    std::fs::write(clean.join("s.toml"), spec()).unwrap();
    let o = run_in(clean.path(), &sweep_args(out, backend, &["-q"]), &[]);
    assert!(
        o.status.success(),
        "uninterrupted run failed: {}",
        stderr(&o)
    );
    let want = finished(clean.path(), out);

    let dir = TempDir::new("resume-killed");
    std::fs::write(dir.join("s.toml"), spec()).unwrap();
    let mut log = Vec::new();
    for (i, at) in [0u64, 64, 1600, 3800].into_iter().enumerate() {
        let args = if i == 0 {
            sweep_args(out, backend, &[])
        } else {
            sweep_args(out, backend, &["--resume"])
        };
        let got = kill_at(dir.path(), &args, out, at);
        log.push(format!("killed at ≥{at}: manifest says {got:?}"));
        if at > 0 {
            assert!(got.unwrap() >= at);
        }
    }
    let before = rows_done(dir.path(), out).expect("a manifest after the last kill");
    let o = run_in(dir.path(), &sweep_args(out, backend, &["--resume"]), &[]);
    let err = stderr(&o);
    assert!(o.status.success(), "resume failed: {err}");
    assert!(
        err.contains(&format!("resumed at row {before}")),
        "the last run did not resume at row {before}: {err}"
    );
    let got = finished(dir.path(), out);
    assert!(
        got.0 == want.0,
        "{backend} {out}: resumed output differs from an uninterrupted run ({})",
        log.join("; ")
    );
    assert!(got.1 == want.1, "{backend} {out}: sidecars differ");
    println!(
        "{backend} {out}: {} → byte-identical after resume at {before}",
        log.join(", ")
    );
}

#[test]
fn cpu_npy_kill_and_resume_is_byte_identical() {
    kill_resume_identical("cpu", "o.npy");
}

#[test]
fn cpu_csv_kill_and_resume_is_byte_identical() {
    kill_resume_identical("cpu", "o.csv");
}

#[test]
fn gpu_kill_and_resume_is_byte_identical() {
    let Some(b) = gpu_backend() else { return };
    kill_resume_identical(&b, "o.npy");
    kill_resume_identical(&b, "o.csv");
}

#[test]
fn a_crash_leaves_the_previous_output_intact() {
    let dir = TempDir::new("resume-previous");
    std::fs::write(dir.join("s.toml"), small_spec(3, 4)).unwrap();
    let o = run_in(dir.path(), &sweep_args("o.npy", "cpu", &["-q"]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let old = finished(dir.path(), "o.npy");
    // A new, larger spec over the same output, killed mid-run.
    std::fs::write(dir.join("s.toml"), spec()).unwrap();
    kill_at(
        dir.path(),
        &sweep_args("o.npy", "cpu", &["--force"]),
        "o.npy",
        640,
    );
    let npy = std::fs::read(dir.join("o.npy")).unwrap();
    let json = std::fs::read(dir.join("o.json")).unwrap();
    assert!(
        npy == old.0 && json == old.1,
        "the killed run damaged the previous output"
    );
    // Resuming completes the new one.
    let o = run_in(
        dir.path(),
        &sweep_args("o.npy", "cpu", &["--resume", "-q"]),
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let new = finished(dir.path(), "o.npy");
    assert_ne!(new.0, old.0);
    let side: serde_json::Value = serde_json::from_slice(&new.1).unwrap();
    let cols = side["columns"].as_array().unwrap().len();
    let header = u16::from_le_bytes([new.0[8], new.0[9]]) as usize + 10;
    assert_eq!(
        new.0.len(),
        header + 4000 * cols * 4,
        "header + rows × columns × 4 bytes"
    );
}

#[test]
fn resume_with_a_changed_spec_is_refused() {
    let dir = TempDir::new("resume-changed");
    std::fs::write(dir.join("s.toml"), spec()).unwrap();
    kill_at(dir.path(), &sweep_args("o.npy", "cpu", &[]), "o.npy", 640);
    let partial = std::fs::read(dir.join(".o.npy.partial")).unwrap();
    let m = std::fs::read(manifest(dir.path(), "o.npy")).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        spec().replace("frequency_hz = 0.168", "frequency_hz = 0.2"),
    )
    .unwrap();
    let o = run_in(
        dir.path(),
        &sweep_args("o.npy", "cpu", &["--resume", "-q"]),
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--resume") && err.contains("different spec"),
        "{err}"
    );
    println!("changed spec on --resume → {}", err.trim());
    assert!(!dir.join("o.npy").exists());
    assert_eq!(
        std::fs::read(dir.join(".o.npy.partial")).unwrap(),
        partial,
        "the refused resume touched the partial file"
    );
    assert_eq!(std::fs::read(manifest(dir.path(), "o.npy")).unwrap(), m);
    // The backend is part of what must match, too.
    std::fs::write(dir.join("s.toml"), spec()).unwrap();
    let o = run_in(
        dir.path(),
        &sweep_args("o.npy", "reference", &["--resume", "-q"]),
        &[],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("different spec, backend"));
}

/// An output reached through a symbolic link: the file it points to is replaced (through a
/// temporary file beside it), the link stays, and nothing is left beside either.
#[test]
fn an_output_through_a_symlink_replaces_the_target_and_keeps_the_link() {
    let dir = TempDir::new("symlink");
    std::fs::create_dir(dir.join("real")).unwrap();
    std::fs::write(dir.join("real/o.npy"), b"previous").unwrap();
    std::os::unix::fs::symlink("real/o.npy", dir.join("o.npy")).unwrap();
    std::fs::write(dir.join("s.toml"), small_spec(3, 4)).unwrap();
    let o = run_in(
        dir.path(),
        &sweep_args("o.npy", "cpu", &["--force", "-q"]),
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(dir.join("o.npy"))
        .unwrap()
        .file_type()
        .is_symlink());
    let npy = std::fs::read(dir.join("real/o.npy")).unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    // The sidecar is the target's own, beside it (not beside the link).
    assert_eq!(
        dir.listing(),
        vec!["o.npy", "real/", "real/o.json", "real/o.npy", "s.toml"]
    );
}

/// `--resume` on a complete output: the same spec and backend is "complete", exit 0, nothing
/// touched; another spec or backend, or a data file that is not whole, is refused.
#[test]
fn resume_of_a_complete_output_says_so_and_succeeds() {
    for out in ["o.npy", "o.csv"] {
        let dir = TempDir::new("resume-complete");
        std::fs::write(dir.join("s.toml"), small_spec(3, 4)).unwrap();
        let o = run_in(dir.path(), &sweep_args(out, "cpu", &["-q"]), &[]);
        assert!(o.status.success(), "{}", stderr(&o));
        let done = finished(dir.path(), out);
        let listing = dir.listing();
        let o = run_in(dir.path(), &sweep_args(out, "cpu", &["--resume"]), &[]);
        let err = stderr(&o);
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains(&format!("{out} is complete (12 rows")) && err.contains("nothing to do"),
            "{err}"
        );
        println!(
            "--resume on a complete {out} → {}",
            err.lines().last().unwrap_or("")
        );
        let o = run_in(
            dir.path(),
            &sweep_args(out, "cpu", &["--resume", "-q"]),
            &[],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).is_empty(), "-q: {}", stderr(&o));
        assert!(
            finished(dir.path(), out) == done,
            "a finished output was touched"
        );
        assert_eq!(dir.listing(), listing, "something was left beside it");

        // Another backend, another spec: refused, nothing touched.
        let o = run_in(
            dir.path(),
            &sweep_args(out, "reference", &["--resume", "-q"]),
            &[],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains("is complete") && err.contains("different spec, backend"),
            "{err}"
        );
        std::fs::write(
            dir.join("s.toml"),
            small_spec(3, 4).replace("frequency_hz = 0.168", "frequency_hz = 0.2"),
        )
        .unwrap();
        let o = run_in(
            dir.path(),
            &sweep_args(out, "cpu", &["--resume", "-q"]),
            &[],
        );
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("different spec, backend"));
        assert!(finished(dir.path(), out) == done && dir.listing() == listing);
    }
    // An NPY cut short behind its sidecar's back is not complete.
    let dir = TempDir::new("resume-short");
    std::fs::write(dir.join("s.toml"), small_spec(3, 4)).unwrap();
    let o = run_in(dir.path(), &sweep_args("o.npy", "cpu", &["-q"]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let npy = std::fs::read(dir.join("o.npy")).unwrap();
    std::fs::write(dir.join("o.npy"), &npy[..npy.len() - 4]).unwrap();
    let o = run_in(
        dir.path(),
        &sweep_args("o.npy", "cpu", &["--resume", "-q"]),
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cut, lengthened") && err.contains("--force"),
        "{err}"
    );
}
