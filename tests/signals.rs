//! Safe under a scheduler, through the real binary: one writer per output (a second is refused
//! naming the first; a stale lock file is taken over), SIGTERM stops a sweep within seconds with
//! its finished rows kept (exit 75) and `--resume` makes the same bytes as a clean run, on the
//! CPU path and on the GPU; a SIGKILL loses at most about one time-sized chunk of work.

mod common;
use common::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// Signal to exit, well inside SLURM's default KillWait of 30 s.
const BOUND: Duration = Duration::from_secs(5);

fn args<'a>(out: &'a str, backend: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["sweep", "s.toml", "--out", out, "--backend", backend, "-q"];
    a.extend_from_slice(extra);
    a
}

fn spawn(dir: &Path, a: &[&str]) -> Child {
    Command::new(BIN)
        .current_dir(dir)
        .args(a)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn clean(spec: &str, out: &str, backend: &str) -> Vec<u8> {
    let d = TempDir::new("signals-clean");
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let o = run_in(d.path(), &args(out, backend, &[]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read(d.join(out)).unwrap()
}

fn wait_for(what: &str, child: &mut Child, cond: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        if let Some(st) = child.try_wait().unwrap() {
            panic!(
                "the sweep ended ({st}) before {what}: the test spec is too small for this machine"
            );
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "never {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

/// A spec heavy enough that one CPU chunk of all its rows takes seconds.
fn heavy() -> String {
    heavy_of(60)
}

/// [`heavy`] of `n × n` rows.
fn heavy_of(n: usize) -> String {
    small_spec(n, n)
        .replace("time_samples = 16", "time_samples = 256")
        .replace("blade_elements = 4", "blade_elements = 32")
}

#[test]
fn a_second_writer_is_refused_naming_the_first() {
    let spec = small_spec(50, 80);
    let want = clean(&spec, "o.npy", "cpu");
    let d = TempDir::new("signals-lock");
    std::fs::write(d.join("s.toml"), &spec).unwrap();
    let slow = ["--chunk-rows", "64", "--test-faults", "chunk-delay-ms=20"];
    let mut first = spawn(d.path(), &args("o.npy", "cpu", &slow));
    wait_for("its first chunk", &mut first, || {
        rows_done(d.path(), "o.npy").is_some()
    });
    for extra in [&[][..], &["--resume"][..], &["--force"][..]] {
        let o = run_in(d.path(), &args("o.npy", "cpu", extra), &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {err}");
        assert!(
            err.contains(&format!("another flapsweep (pid {} on ", first.id()))
                && err.contains("is writing o.npy; wait for it or stop it"),
            "{extra:?}: {err}"
        );
        println!("second writer {extra:?} → {}", err.trim());
    }
    let st = first.wait().unwrap();
    assert!(st.success(), "the first writer failed");
    assert!(
        std::fs::read(d.join("o.npy")).unwrap() == want,
        "the first's output differs from a clean run"
    );
    assert!(
        !d.join(".o.lock").exists(),
        "the lock file outlives the sweep"
    );
}

#[test]
fn a_stale_lock_file_is_taken_over() {
    let spec = small_spec(5, 6);
    let want = clean(&spec, "o.npy", "cpu");
    let d = TempDir::new("signals-stale");
    std::fs::write(d.join("s.toml"), &spec).unwrap();
    // Left by a killed writer: the file is there, its flock went with the process.
    std::fs::write(d.join(".o.lock"), "4242 node12\n").unwrap();
    let o = run_in(d.path(), &args("o.npy", "cpu", &[]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(d.join("o.npy")).unwrap() == want);
    assert_eq!(d.listing(), vec!["o.json", "o.npy", "s.toml"]);
}

/// SIGTERM once `ready`; the sweep exits 75 within [`BOUND`] keeping rows, and `--resume`
/// makes the clean run's bytes. Returns the signal-to-exit time and the rows kept.
fn term_then_resume(
    spec: &str,
    backend: &str,
    extra: &[&str],
    sig: i32,
    ready: u64,
) -> (Duration, u64) {
    let out = "o.npy";
    let want = clean(spec, out, backend);
    let d = TempDir::new("signals-term");
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let mut child = spawn(d.path(), &args(out, backend, extra));
    let partial = d.join(&format!(".{out}.partial"));
    wait_for("the kill point", &mut child, || {
        partial.exists() && rows_done(d.path(), out).unwrap_or(0) >= ready
    });
    std::thread::sleep(Duration::from_millis(300));
    let t = Instant::now();
    signal(&child, sig);
    let o = child.wait_with_output().unwrap();
    let took = t.elapsed();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(75), "{err}");
    assert!(took < BOUND, "signal to exit took {took:?}");
    let kept = rows_done(d.path(), out).expect("a manifest of the rows kept");
    assert!(kept > 0, "no rows kept");
    assert!(
        err.contains(&format!("{kept} of ")) && err.contains("--resume"),
        "{err}"
    );
    println!(
        "{backend} {extra:?}: signal {sig} → exit 75 in {took:?}, {kept} rows kept: {}",
        err.trim()
    );
    let o = run_in(d.path(), &args(out, backend, &["--resume"]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(d.join(out)).unwrap() == want,
        "resumed output differs from a clean run"
    );
    (took, kept)
}

#[test]
fn sigterm_mid_chunk_on_the_cpu_keeps_the_finished_rows() {
    // One chunk of every row: the stop lands inside it, between slices (120² rows, several
    // times what the fast path does before the signal comes).
    let n = 120;
    let spec = heavy_of(n);
    let total = (n * n).to_string();
    let (_, kept) = term_then_resume(&spec, "cpu", &["--chunk-rows", &total], libc::SIGTERM, 0);
    assert!(
        kept < (n * n) as u64,
        "the chunk finished before the signal"
    );
    // SIGINT and SIGUSR1 too, and the f64 reference.
    term_then_resume(
        &spec,
        "reference",
        &["--chunk-rows", &total],
        libc::SIGINT,
        0,
    );
    // Small chunks, each followed by a pause, so that the signal lands mid-run however fast
    // the fast path is.
    let slow = ["--chunk-rows", "256", "--test-faults", "chunk-delay-ms=100"];
    term_then_resume(&heavy(), "cpu", &slow, libc::SIGUSR1, 1);
}

#[test]
fn sigterm_on_the_gpu_keeps_the_finished_chunks() {
    let Some(b) = gpu_backend() else { return };
    // Small chunks, each followed by a pause, so that the signal always lands mid-run however
    // fast the adapter is (a fast GPU could otherwise finish before it).
    let slow = ["--chunk-rows", "256", "--test-faults", "chunk-delay-ms=100"];
    term_then_resume(&heavy_of(150), &b, &slow, libc::SIGTERM, 1);
}

#[test]
fn sigkill_loses_at_most_one_time_sized_chunk() {
    // 300² rows: several seconds of the fast path's work, so that the kill lands mid-sweep.
    let spec = heavy_of(300);
    let out = "o.npy";
    let want = clean(&spec, out, "cpu");
    let d = TempDir::new("signals-kill");
    std::fs::write(d.join("s.toml"), &spec).unwrap();
    let mut child = spawn(d.path(), &args(out, "cpu", &[]));
    wait_for("a durable chunk", &mut child, || {
        rows_done(d.path(), out).is_some()
    });
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, libc::SIGKILL);
    let killed = SystemTime::now();
    assert!(!child.wait().unwrap().success());
    let durable = std::fs::metadata(manifest(d.path(), out))
        .unwrap()
        .modified()
        .unwrap();
    let lost = killed.duration_since(durable).unwrap_or_default();
    // One chunk is about 2 s of work (sweep::chunks::TARGET); allow for a loaded machine.
    println!("SIGKILL: {lost:?} of work since the last durable chunk");
    assert!(lost < Duration::from_secs(4), "lost {lost:?} of work");
    let o = run_in(d.path(), &args(out, "cpu", &["--resume"]), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(d.join(out)).unwrap() == want);
}
