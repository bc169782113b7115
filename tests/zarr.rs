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
            "8",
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
