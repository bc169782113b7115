//! The interrupted-sweep campaign, kept as a test: sweeps killed by SIGTERM, SIGINT, SIGUSR1 and
//! SIGKILL at pseudo-random moments (a fixed seed), on the f32 fast path, the f64 reference and
//! the GPU path where there is an adapter, into NPY and CSV, each resumed with `--resume`; every
//! one must end byte-identical (rows and sidecar) to an uninterrupted run, with nothing left
//! beside it. Runs are started until about 40 s have passed (at most 80), and at least one of
//! every signal, format and backend must have run.

mod common;
use common::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SIGNALS: [(i32, &str); 4] = [
    (libc::SIGTERM, "TERM"),
    (libc::SIGINT, "INT"),
    (libc::SIGUSR1, "USR1"),
    (libc::SIGKILL, "KILL"),
];
const FORMATS: [&str; 2] = ["o.npy", "o.csv"];

/// 40 × 40 rows in chunks of 32, each followed by a short pause: a run of about half a second.
fn args<'a>(out: &'a str, backend: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "sweep",
        "s.toml",
        "--out",
        out,
        "--backend",
        backend,
        "--chunk-rows",
        "32",
        "-q",
    ];
    a.extend_from_slice(extra);
    a
}

fn pair(dir: &Path, out: &str) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join(out)).unwrap(),
        std::fs::read(dir.join("o.json")).unwrap(),
    )
}

/// One interrupted and resumed run; returns what the interruption left (rows kept, or
/// "finished" when the signal came too late).
fn interrupted(
    spec: &str,
    backend: &str,
    out: &str,
    sig: i32,
    delay: Duration,
    want: &(Vec<u8>, Vec<u8>),
) -> String {
    let d = TempDir::new("campaign");
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let child = Command::new(BIN)
        .current_dir(d.path())
        .args(args(out, backend, &["--test-faults", "chunk-delay-ms=8"]))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while rows_done(d.path(), out).is_none() && !d.join("o.json").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no durable chunk");
        std::thread::sleep(Duration::from_millis(1));
    }
    std::thread::sleep(delay);
    // SAFETY: kill(2) on our own child, not yet waited for (so, if it has exited, a zombie
    // whose pid is still ours).
    unsafe { libc::kill(child.id() as i32, sig) };
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    let left = match o.status.code() {
        Some(0) => "finished".to_string(),
        Some(75) => format!("{} rows kept", rows_done(d.path(), out).unwrap_or(0)),
        None if sig == libc::SIGKILL => format!("killed at {:?} rows", rows_done(d.path(), out)),
        other => panic!("{backend} {out} signal {sig}: exit {other:?}: {err}"),
    };
    let o = run_in(d.path(), &args(out, backend, &["--resume"]), &[]);
    assert!(
        o.status.success(),
        "{backend} {out} signal {sig} ({left}): --resume failed: {}",
        stderr(&o)
    );
    assert!(
        pair(d.path(), out) == *want,
        "{backend} {out} signal {sig} ({left}): the resumed output differs from a clean run"
    );
    let mut want_files = vec!["o.json".to_string(), out.to_string(), "s.toml".to_string()];
    want_files.sort();
    assert_eq!(
        d.listing(),
        want_files,
        "{backend} {out} signal {sig} ({left}): files left behind"
    );
    left
}

#[test]
fn interrupted_sweeps_resume_byte_identical() {
    let spec = small_spec(40, 40);
    let mut backends = vec!["cpu".to_string(), "reference".to_string()];
    backends.extend(gpu_backend());
    let mut clean = std::collections::HashMap::new();
    for b in &backends {
        for out in FORMATS {
            let d = TempDir::new("campaign-clean");
            std::fs::write(d.join("s.toml"), &spec).unwrap();
            run_ok(d.path(), &args(out, b, &[]));
            clean.insert((b.clone(), out), pair(d.path(), out));
        }
    }
    // Every signal × format × backend once, then on at random, until the time is up.
    let cover = SIGNALS.len() * FORMATS.len() * backends.len();
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        seed >> 33
    };
    let t0 = Instant::now();
    let mut runs = 0;
    while runs < 80 && (runs < cover || t0.elapsed() < Duration::from_secs(40)) {
        let k = if runs < cover {
            runs
        } else {
            next() as usize % cover
        };
        let (sig, name) = SIGNALS[k % SIGNALS.len()];
        let out = FORMATS[(k / SIGNALS.len()) % FORMATS.len()];
        let backend = &backends[k / (SIGNALS.len() * FORMATS.len())];
        let delay = Duration::from_millis(next() % 300);
        let left = interrupted(
            &spec,
            backend,
            out,
            sig,
            delay,
            &clean[&(backend.clone(), out)],
        );
        println!("{runs:2}: {backend} {out} SIG{name} after {delay:?}: {left}; resumed identical");
        runs += 1;
    }
    println!(
        "{runs} interrupted runs resumed byte-identical in {:?}",
        t0.elapsed()
    );
    assert!(runs >= cover);
}
