//! Determinism: the same spec gives byte-identical output (rows and sidecar) across
//! runs, across CPU thread counts (RAYON_NUM_THREADS = 1 and 2) and across chunk sizes, for
//! each backend: cpu (f32), reference (f64) and the GPU.

mod common;
use common::*;

/// One run's output and sidecar.
fn run(
    spec: &str,
    out: &str,
    backend: &str,
    chunk: Option<&str>,
    threads: Option<&str>,
) -> (Vec<u8>, Vec<u8>) {
    let dir = TempDir::new("det");
    std::fs::write(dir.join("s.toml"), spec).unwrap();
    let mut args = vec!["sweep", "s.toml", "--out", out, "--backend", backend, "-q"];
    if let Some(c) = chunk {
        args.extend(["--chunk-rows", c]);
    }
    let env: Vec<(&str, &str)> = threads
        .map(|t| ("RAYON_NUM_THREADS", t))
        .into_iter()
        .collect();
    let o = run_in(dir.path(), &args, &env);
    assert!(o.status.success(), "{backend} {args:?}: {}", stderr(&o));
    let main = std::fs::read(dir.join(out)).unwrap();
    let side = std::fs::read(dir.join(out).with_extension("json")).unwrap();
    (main, side)
}

/// Runs: default twice, 1 and 2 threads, chunks of 7, 64 and 100 000 rows (and the default).
fn check(spec: &str, out: &str, backend: &str) {
    let want = run(spec, out, backend, None, None);
    assert!(
        want.0.len() > 1000,
        "the output is too small to mean anything"
    );
    let variants: [(Option<&str>, Option<&str>); 6] = [
        (None, None),
        (None, Some("1")),
        (None, Some("2")),
        (Some("7"), Some("2")),
        (Some("64"), None),
        (Some("100000"), Some("1")),
    ];
    for (chunk, threads) in variants {
        let got = run(spec, out, backend, chunk, threads);
        assert!(
            got.0 == want.0,
            "{backend} {out}: rows differ with --chunk-rows {chunk:?}, RAYON_NUM_THREADS {threads:?}"
        );
        assert!(
            got.1 == want.1,
            "{backend} {out}: sidecars differ with --chunk-rows {chunk:?}, RAYON_NUM_THREADS {threads:?}"
        );
    }
    println!(
        "{backend} {out}: {} bytes, identical over 7 runs",
        want.0.len()
    );
}

/// 20 × 30 grid rows.
fn grid() -> String {
    small_spec(20, 30)
}

/// 500 random points over the same two axes plus the rotation axis.
fn random() -> String {
    small_spec(20, 30).replace(
        "[model]\n",
        "[model]\naxis = { from = 0.0, to = 0.5, steps = 3 }\n",
    ) + "[sampling]\nmode = \"random\"\ncount = 500\nseed = 7\n"
}

#[test]
fn cpu_is_deterministic() {
    check(&grid(), "o.npy", "cpu");
    check(&random(), "o.csv", "cpu");
}

#[test]
fn reference_is_deterministic() {
    check(&grid(), "o.npy", "reference");
    check(&random(), "o.csv", "reference");
}

#[test]
fn gpu_is_deterministic() {
    let Some(b) = gpu_backend() else { return };
    check(&grid(), "o.npy", &b);
    check(&random(), "o.csv", &b);
}
