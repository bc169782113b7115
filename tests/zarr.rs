//! `sweep --out NAME.zarr`, through the binary on the CPU path: the store holds the NPY map's
//! values with units and names; four shards writing into one store at once give the unsharded
//! store's arrays; `merge --out NAME.zarr` verifies the store and names a missing shard; `table
//! query` reads a store as it reads the NPY; a random sample is refused.

use flapsweep::io::read_npy;
use flapsweep::io::zarr::read_columns;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{run_err, run_ok};

/// 50 × 101 combinations. Chunks of 4 KiB hold 1,024 f32 values: 10 nodes of
/// `stroke_amplitude_deg` × all 101 of `alpha_mid_deg`, so 5 chunks per array (10 for f64).
fn workdir(name: &str) -> PathBuf {
    common::scratch(&format!("zarr-{name}"), &spec())
}

fn spec() -> String {
    common::small_spec(50, 101)
}

const CHUNK: &str = "4";

/// `flapsweep sweep s.toml --out OUT --backend BACKEND` with the test's chunk size, then `extra`.
fn sweep_args<'a>(out: &'a str, backend: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "sweep",
        "s.toml",
        "--out",
        out,
        "--backend",
        backend,
        "--zarr-chunk-kib",
        CHUNK,
    ];
    args.extend_from_slice(extra);
    args
}

fn sweep(d: &Path, out: &str, backend: &str, extra: &[&str]) {
    run_ok(d, &sweep_args(out, backend, &[extra, &["-q"]].concat()));
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_store_holds_the_npy_maps_values_with_units_and_names() {
    for backend in ["cpu", "reference"] {
        let d = workdir(&format!("values-{backend}"));
        sweep(&d, "map.npy", backend, &[]);
        sweep(&d, "map.zarr", backend, &[]);
        let (rows, cols, npy) = read_npy(&d.join("map.npy")).unwrap();
        let (side, arrays) = read_columns(&d.join("map.zarr")).unwrap();
        assert_eq!(arrays.len(), cols);
        for (c, col) in arrays.iter().enumerate() {
            let want: Vec<f64> = (0..rows).map(|i| npy[i * cols + c]).collect();
            assert_eq!(*col, want, "{backend}: column {}", side.columns[c].name);
        }
        let npy_side = json(&d.join("map.json"));
        let axes: Vec<String> = side.axes.iter().map(|a| a.name.clone()).collect();
        assert_eq!(axes, ["stroke_amplitude_deg", "alpha_mid_deg"]);
        // Every array: its dimensions, units and long name; zstd chunks along the grid.
        for c in npy_side["columns"].as_array().unwrap() {
            let name = c["name"].as_str().unwrap();
            let meta = json(&d.join("map.zarr").join(name).join("zarr.json"));
            let dims: Vec<&str> = meta["dimension_names"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_str().unwrap())
                .collect();
            if axes.iter().any(|a| a == name) {
                assert_eq!(dims, [name], "coordinate {name}");
                assert_eq!(meta["shape"][0].as_u64().unwrap() as usize, {
                    let a = side.axes.iter().find(|a| a.name == name).unwrap();
                    a.values.len()
                });
            } else {
                assert_eq!(dims, axes, "{name}");
                assert_eq!(meta["shape"], serde_json::json!([50, 101]), "{name}");
                let chunk = &meta["chunk_grid"]["configuration"]["chunk_shape"];
                let run = if backend == "cpu" { 10 } else { 5 };
                assert_eq!(*chunk, serde_json::json!([run, 101]), "{backend} {name}");
            }
            assert_eq!(meta["attributes"]["units"], c["unit"], "{name} units");
            let long = meta["attributes"]["long_name"].as_str().unwrap();
            assert!(!long.is_empty(), "{name} has a long_name");
            let codecs = meta["codecs"].to_string();
            assert!(codecs.contains("zstd"), "{name}: {codecs}");
        }
        let n_chunks = std::fs::read_dir(d.join("map.zarr/lift_mean/c"))
            .unwrap()
            .count();
        // f64 chunks of 4 KiB hold half as many nodes: twice as many chunks.
        let want = if backend == "cpu" { 5 } else { 10 };
        assert_eq!(
            n_chunks, want,
            "{backend}: chunks along stroke_amplitude_deg"
        );
        // Nothing but the store is left beside it.
        let mut left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        left.sort();
        assert_eq!(left, ["map.json", "map.npy", "map.zarr", "s.toml"]);
    }
}

#[test]
fn four_shards_at_once_write_the_unsharded_store() {
    let d = workdir("shards");
    sweep(&d, "whole.zarr", "cpu", &[]);
    let bin = env!("CARGO_BIN_EXE_flapsweep");
    let children: Vec<_> = (0..4)
        .map(|i| {
            let s = format!("{i}/4");
            Command::new(bin)
                .current_dir(&d)
                .args([
                    "sweep",
                    "s.toml",
                    "--out",
                    "sharded.zarr",
                    "--backend",
                    "cpu",
                ])
                .args(["-q", "--zarr-chunk-kib", CHUNK, "--shard", &s])
                .output_spawned()
        })
        .collect();
    for (i, c) in children.into_iter().enumerate() {
        let o = c.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "shard {i}/4: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let said = run_ok(&d, &["merge", "--out", "sharded.zarr"]);
    assert!(
        said.contains("is complete") && said.contains("all 4 shards"),
        "{said}"
    );
    let (_, whole) = read_columns(&d.join("whole.zarr")).unwrap();
    let (side, sharded) = read_columns(&d.join("sharded.zarr")).unwrap();
    assert_eq!(whole, sharded);
    assert_eq!(side.rows, 5050);
    // Each shard recorded its range; together they tile the index space on chunk boundaries.
    let mut next = 0;
    for i in 0..4 {
        let r = json(&d.join(format!("sharded.zarr/shards/{i}-of-4.json")));
        assert_eq!(r["shard"]["start"].as_u64().unwrap(), next);
        next = r["shard"]["end"].as_u64().unwrap();
        assert_eq!(next % 1010, 0, "a chunk holds 10 × 101 combinations");
    }
    assert_eq!(next, 5050);
}

/// `Command::spawn` with captured output.
trait SpawnCaptured {
    fn output_spawned(&mut self) -> std::process::Child;
}
impl SpawnCaptured for Command {
    fn output_spawned(&mut self) -> std::process::Child {
        self.stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    }
}

#[test]
fn merge_refuses_a_store_with_a_shard_missing_and_resume_finishes_it() {
    let d = workdir("missing");
    for i in [0, 1, 3] {
        sweep(&d, "map.zarr", "cpu", &["--shard", &format!("{i}/4")]);
    }
    let e = run_err(&d, &["merge", "--out", "map.zarr"]);
    assert!(
        e.contains("shard 2 of 4 is missing") && e.contains("combinations 2020..3030"),
        "{e}"
    );
    assert!(
        read_columns(&d.join("map.zarr")).is_err(),
        "an incomplete store is not read"
    );
    let q = run_err(
        &d,
        &[
            "table",
            "query",
            "map.zarr",
            "--at",
            "stroke_amplitude_deg=90,alpha_mid_deg=40",
        ],
    );
    assert!(q.contains("shard 2 of 4 is missing"), "{q}");
    // Shard 2 run now; shard 3 again with --resume is a no-op; without it, refused.
    sweep(&d, "map.zarr", "cpu", &["--shard", "2/4", "--resume"]);
    let rerun = run_ok(
        &d,
        &sweep_args("map.zarr", "cpu", &["--shard", "3/4", "--resume"]),
    );
    assert!(rerun.contains("nothing to do"), "{rerun}");
    let e = run_err(&d, &sweep_args("map.zarr", "cpu", &["--shard", "3/4"]));
    assert!(e.contains("--resume") && e.contains("--force"), "{e}");
    // A shard of another chunking does not fit the store.
    let e = run_err(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.zarr",
            "--backend",
            "cpu",
            "--zarr-chunk-kib",
            "2",
            "--shard",
            "1/4",
            "--force",
        ],
    );
    assert!(e.contains("another sweep or chunking"), "{e}");
    let said = run_ok(&d, &["merge", "--out", "map.zarr"]);
    assert!(said.contains("is complete"), "{said}");
    sweep(&d, "map.npy", "cpu", &[]);
    let (rows, cols, npy) = read_npy(&d.join("map.npy")).unwrap();
    let (_, arrays) = read_columns(&d.join("map.zarr")).unwrap();
    for (c, col) in arrays.iter().enumerate() {
        assert!((0..rows).all(|i| col[i] == npy[i * cols + c]), "column {c}");
    }
}

#[test]
fn table_query_reads_a_store_as_it_reads_the_npy() {
    let d = workdir("query");
    sweep(&d, "map.npy", "cpu", &[]);
    sweep(&d, "map.zarr", "cpu", &[]);
    for at in [
        "stroke_amplitude_deg=97.5,alpha_mid_deg=41.3",
        "stroke_amplitude_deg=60,alpha_mid_deg=80",
    ] {
        let q = |map: &str| {
            let o = common::run_in(&d, &["table", "query", map, "--at", at, "--json"], &[]);
            assert!(o.status.success(), "{}", common::stderr(&o));
            String::from_utf8_lossy(&o.stdout).to_string()
        };
        let (a, b) = (q("map.npy"), q("map.zarr"));
        assert!(a.contains("lift_mean"), "{a}");
        assert_eq!(a, b, "at {at}");
    }
    let p = run_ok(
        &d,
        &[
            "plot",
            "map.zarr",
            "--x",
            "stroke_amplitude_deg",
            "--y",
            "alpha_mid_deg",
            "--z",
            "lift_mean",
            "--out",
            "m.png",
        ],
    );
    assert!(p.contains("wrote"), "{p}");
    assert!(std::fs::metadata(d.join("m.png")).unwrap().len() > 0);
}

#[test]
fn a_random_sample_is_not_written_to_a_store() {
    let d = workdir("random");
    std::fs::write(
        d.join("r.toml"),
        spec() + "[sampling]\nmode = \"random\"\ncount = 100\nseed = 1\n",
    )
    .unwrap();
    let e = run_err(
        &d,
        &[
            "sweep",
            "r.toml",
            "--out",
            "r.zarr",
            "--backend",
            "cpu",
            "-q",
        ],
    );
    assert!(
        e.contains("sampling = \"grid\"") && e.contains(".npy"),
        "{e}"
    );
    assert!(!d.join("r.zarr").exists() && !d.join(".r.zarr.partial").exists());
    let e = run_err(&d, &["merge", "--out", "none.zarr"]);
    assert!(e.contains("none.zarr"), "{e}");
}

/// Starts `flapsweep ARGS` in `d`, paced (chunks of 64 rows, `delay_ms` apart), and waits
/// until `file` exists.
fn start_until(d: &Path, args: &[&str], delay_ms: u64, file: &Path) -> std::process::Child {
    let faults = format!("chunk-delay-ms={delay_ms}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_flapsweep"))
        .current_dir(d)
        .args(args)
        .args(["-q", "--chunk-rows", "64", "--test-faults", &faults])
        .output_spawned();
    let t0 = std::time::Instant::now();
    while !file.exists() {
        if let Some(st) = child.try_wait().unwrap() {
            let o = child.wait_with_output().unwrap();
            panic!(
                "{args:?} ended ({st}) before {} appeared: {}",
                file.display(),
                String::from_utf8_lossy(&o.stderr)
            );
        }
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(120),
            "{} never appeared",
            file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child
}

fn rows_done(p: &Path) -> Option<u64> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
    v["rows_done"].as_u64()
}

/// The root group's attributes.
fn root_attrs(store: &Path) -> serde_json::Value {
    json(&store.join("zarr.json"))["attributes"].clone()
}

/// A shard stopped inside its first chunk keeps the rows it had (the NPY path's guarantee):
/// its progress counts them before any chunk is whole, and `--resume` continues from them. The
/// store carries `incomplete` until the shard that completes it removes it, and its root
/// attributes are flat strings.
#[test]
fn a_stopped_shard_keeps_the_rows_of_its_unfinished_chunk_and_incomplete_goes_when_done() {
    let d = workdir("pending");
    sweep(&d, "whole.zarr", "cpu", &[]);
    // Shard 1 of 2: chunks 2..5, combinations 2020..5050, chunks of 1,010 rows.
    let progress = d.join("map.zarr/shards/1-of-2.progress.json");
    let args = sweep_args("map.zarr", "cpu", &["--shard", "1/2"]);
    let mut child = start_until(&d, &args, 100, &progress);
    let t0 = std::time::Instant::now();
    while rows_done(&progress).unwrap_or(0) < 256 {
        assert!(t0.elapsed() < std::time::Duration::from_secs(120));
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = rows_done(&progress).unwrap();
    assert!(
        (256..1010).contains(&kept),
        "the kill landed inside the first chunk: {kept} rows"
    );
    let attrs = root_attrs(&d.join("map.zarr"));
    assert!(attrs["incomplete"].is_string(), "{attrs}");
    assert!(
        attrs.as_object().unwrap().values().all(|v| v.is_string()),
        "flat, string-valued root attributes: {attrs}"
    );
    let said = run_ok(
        &d,
        &sweep_args(
            "map.zarr",
            "cpu",
            &["--shard", "1/2", "--resume", "-q", "--log-line"],
        ),
    );
    let resumed: u64 = said
        .split("resumed at row ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no `resumed at row` in: {said}"));
    assert!(resumed >= kept, "resumed at {resumed}, {kept} were kept");
    assert!(
        root_attrs(&d.join("map.zarr"))["incomplete"].is_string(),
        "shard 0 is still missing"
    );
    let said = run_ok(
        &d,
        &sweep_args("map.zarr", "cpu", &["--shard", "0/2", "-q", "--log-line"]),
    );
    assert!(said.contains("a fresh run"), "{said}");
    assert!(
        root_attrs(&d.join("map.zarr")).get("incomplete").is_none(),
        "the shard that completed the store removed the marker"
    );
    assert!(!d.join("map.zarr/shards/1-of-2.pending").exists());
    let (_, whole) = read_columns(&d.join("whole.zarr")).unwrap();
    let (_, got) = read_columns(&d.join("map.zarr")).unwrap();
    assert!(
        whole == got,
        "the resumed store differs from the unsharded one"
    );
}

/// A chunk file deleted from a complete store makes it incomplete: `table query`, `merge --out`
/// and `--resume` say which chunk is missing, sharded or not.
#[test]
fn a_deleted_chunk_is_missing_for_table_merge_and_resume() {
    let d = workdir("deleted");
    sweep(&d, "map.zarr", "cpu", &[]);
    for i in 0..4 {
        sweep(&d, "sh.zarr", "cpu", &["--shard", &format!("{i}/4")]);
    }
    // Chunk 2 of 5 (combinations 2020..3030) of lift_mean: shard 2 of 4 holds it (chunks
    // ⌊2·5/4⌋..⌊3·5/4⌋).
    for store in ["map.zarr", "sh.zarr"] {
        let chunk = d.join(store).join("lift_mean/c/2/0");
        assert!(chunk.is_file(), "{}", chunk.display());
        std::fs::remove_file(&chunk).unwrap();
        let at = ["--at", "stroke_amplitude_deg=90,alpha_mid_deg=40"];
        let q = run_err(&d, &[&["table", "query", store][..], &at].concat());
        let m = run_err(&d, &["merge", "--out", store]);
        for e in [&q, &m] {
            assert!(
                e.contains("chunk 2 (combinations 2020..3030) of array lift_mean is missing"),
                "{store}: {e}"
            );
        }
    }
    let e = run_err(&d, &sweep_args("map.zarr", "cpu", &["--resume"]));
    assert!(e.contains("is missing") && e.contains("--force"), "{e}");
    let e = run_err(
        &d,
        &sweep_args("sh.zarr", "cpu", &["--shard", "2/4", "--resume"]),
    );
    assert!(
        e.contains("shard 2 of 4") && e.contains("is missing"),
        "{e}"
    );
    // Shards whose chunks are all there still resume as complete.
    let ok = run_ok(
        &d,
        &sweep_args("sh.zarr", "cpu", &["--shard", "1/4", "--resume"]),
    );
    assert!(ok.contains("nothing to do"), "{ok}");
    sweep(&d, "sh.zarr", "cpu", &["--shard", "2/4", "--force"]);
    run_ok(&d, &["merge", "--out", "sh.zarr"]);
}

/// An unsharded `--force` sweep into a store is refused while a shard writes into it, and a
/// shard is refused while an unsharded sweep replaces the store: one lock excludes them.
#[test]
fn an_unsharded_force_sweep_and_a_shard_task_exclude_each_other() {
    let d = workdir("exclude");
    sweep(&d, "map.zarr", "cpu", &["--shard", "1/4"]);
    let before = std::fs::read(d.join("map.zarr/shards/1-of-4.json")).unwrap();
    let progress = d.join("map.zarr/shards/0-of-4.progress.json");
    let mut shard = start_until(
        &d,
        &sweep_args("map.zarr", "cpu", &["--shard", "0/4"]),
        300,
        &progress,
    );
    let e = run_err(&d, &sweep_args("map.zarr", "cpu", &["--force", "-q"]));
    assert!(e.contains("shard 0-of-4 is being written"), "{e}");
    assert_eq!(
        std::fs::read(d.join("map.zarr/shards/1-of-4.json")).unwrap(),
        before,
        "the refused sweep left the store as it was"
    );
    shard.kill().unwrap();
    shard.wait().unwrap();

    // The other way: an unsharded run replacing the store refuses a shard beside it.
    let partial = d.join(".map.zarr.partial/progress.json");
    let mut whole = start_until(
        &d,
        &sweep_args("map.zarr", "cpu", &["--force"]),
        200,
        &partial,
    );
    let e = run_err(
        &d,
        &sweep_args("map.zarr", "cpu", &["--shard", "2/4", "-q"]),
    );
    assert!(e.contains("holds the whole store"), "{e}");
    assert!(
        !d.join("map.zarr/shards/2-of-4.progress.json").exists()
            && !d.join("map.zarr/shards/2-of-4.json").exists(),
        "the refused shard wrote nothing"
    );
    whole.kill().unwrap();
    whole.wait().unwrap();
}

/// With more shards than the default chunks, the chunks are made small enough that no shard is
/// empty; more shards than even 1 KiB chunks give are refused, naming the largest useful count.
#[test]
fn shards_of_a_store_are_never_empty() {
    let d = workdir("empty");
    // 5,050 combinations: one chunk of the default 1 MiB.
    let run = |i: u64, n: u64| {
        common::run_in(
            &d,
            &[
                "sweep",
                "s.toml",
                "--out",
                "m.zarr",
                "--backend",
                "cpu",
                "-q",
                "--shard",
                &format!("{i}/{n}"),
            ],
            &[],
        )
    };
    for i in 0..8 {
        let o = run(i, 8);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let r = json(&d.join(format!("m.zarr/shards/{i}-of-8.json")));
        assert!(
            r["shard"]["end"].as_u64() > r["shard"]["start"].as_u64(),
            "shard {i} of 8 is empty: {r}"
        );
    }
    run_ok(&d, &["merge", "--out", "m.zarr"]);
    // At 1 KiB, 256 f32 values: 2 nodes × 101, so 25 chunks.
    let o = run(0, 30);
    assert!(!o.status.success());
    let e = common::stderr(&o);
    assert!(
        e.contains("at most 25 chunks") && e.contains("use 25 shards or fewer"),
        "{e}"
    );
}
