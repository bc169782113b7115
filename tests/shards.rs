//! `sweep --shard I/N` and `flapsweep merge`, on the CPU path: shards put back together give the
//! unsharded file byte for byte — and the shards of a reduced sweep the unsharded folder of
//! reductions; a finished shard re-run is a no-op; gaps, overlaps and shards of another sweep are
//! refused, naming the shard and its combinations, with nothing written.

use std::path::{Path, PathBuf};

mod common;
use common::{run_err, run_ok};

/// 5,050 combinations: 5 blocks of 1,024 rows.
fn workdir(name: &str) -> PathBuf {
    common::scratch(&format!("shards-{name}"), &spec())
}

fn spec() -> String {
    common::small_spec(50, 101)
}

fn shards(d: &Path, backend: &str, n: u64, extra: &[&str]) {
    for i in 0..n {
        let s = format!("{i}/{n}");
        let mut args = vec![
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            &s,
            "--backend",
            backend,
            "-q",
        ];
        args.extend_from_slice(extra);
        run_ok(d, &args);
    }
}

fn same(d: &Path, a: &str, b: &str) -> bool {
    ["npy", "json"].iter().all(|ext| {
        std::fs::read(d.join(format!("{a}.{ext}"))).unwrap()
            == std::fs::read(d.join(format!("{b}.{ext}"))).unwrap()
    })
}

#[test]
fn merged_shards_are_the_unsharded_file_byte_for_byte() {
    for (backend, n) in [("cpu", 4), ("reference", 3), ("cpu", 7)] {
        let d = workdir(&format!("merge-{backend}-{n}"));
        run_ok(
            &d,
            &[
                "sweep",
                "s.toml",
                "--out",
                "whole.npy",
                "--backend",
                backend,
                "-q",
            ],
        );
        // Small chunks that do not divide the shards.
        shards(&d, backend, n, &["--chunk-rows", "300"]);
        let side: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(format!("map.shard-1-of-{n}.json"))).unwrap(),
        )
        .unwrap();
        let rec = &side["shard"];
        assert_eq!(rec["index"], 1);
        assert_eq!(rec["count"], n);
        assert_eq!(rec["total"], 5050);
        assert_eq!(
            side["rows"],
            rec["end"].as_u64().unwrap() - rec["start"].as_u64().unwrap()
        );
        assert_eq!(rec["spec_hash"].as_str().unwrap().len(), 16);
        // Given in a scrambled order, sidecars included (as a shell glob gives them).
        let mut files: Vec<String> = (0..n)
            .rev()
            .map(|i| format!("map.shard-{i}-of-{n}.npy"))
            .collect();
        files.push(format!("map.shard-0-of-{n}.json"));
        let mut args = vec!["merge", "--out", "map.npy", "-q"];
        args.extend(files.iter().map(String::as_str));
        run_ok(&d, &args);
        assert!(same(&d, "map", "whole"), "{backend}, {n} shards");
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn a_finished_shard_rerun_with_resume_is_a_no_op() {
    let d = workdir("rerun");
    run_ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            "1/4",
            "--backend",
            "cpu",
            "-q",
        ],
    );
    let before = std::fs::metadata(d.join("map.shard-1-of-4.npy"))
        .unwrap()
        .modified()
        .unwrap();
    let err = run_ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            "1/4",
            "--backend",
            "cpu",
            "--resume",
        ],
    );
    assert!(err.contains("nothing to do"), "{err}");
    let after = std::fs::metadata(d.join("map.shard-1-of-4.npy"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after, "untouched");
    // Another shard's file is not mistaken for this one.
    std::fs::copy(
        d.join("map.shard-1-of-4.npy"),
        d.join("map.shard-2-of-4.npy"),
    )
    .unwrap();
    std::fs::copy(
        d.join("map.shard-1-of-4.json"),
        d.join("map.shard-2-of-4.json"),
    )
    .unwrap();
    let err = run_err(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            "2/4",
            "--backend",
            "cpu",
            "--resume",
        ],
    );
    assert!(err.contains("different spec, backend or shard"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn gaps_overlaps_and_foreign_shards_are_refused_and_nothing_is_written() {
    let d = workdir("refuse");
    shards(&d, "cpu", 4, &[]);
    let merge = |files: &[&str]| {
        let mut args = vec!["merge", "--out", "m.npy"];
        args.extend_from_slice(files);
        let err = run_err(&d, &args);
        assert!(
            !d.join("m.npy").exists() && !d.join("m.json").exists(),
            "nothing written: {err}"
        );
        assert!(!d.join(".m.npy.partial").exists(), "no partial file: {err}");
        err
    };
    let err = merge(&[
        "map.shard-0-of-4.npy",
        "map.shard-1-of-4.npy",
        "map.shard-3-of-4.npy",
    ]);
    assert!(
        err.contains("shard 2 of 4 is missing: combinations 2048..3072"),
        "{err}"
    );
    let err = merge(&[
        "map.shard-0-of-4.npy",
        "map.shard-1-of-4.npy",
        "map.shard-2-of-4.npy",
        "map.shard-3-of-4.npy",
        "./map.shard-2-of-4.npy",
    ]);
    assert!(
        err.contains("combinations 2048..3072 overlap: shard 2 of 4 is given twice"),
        "{err}"
    );

    // A shard of the same spec on another backend.
    std::fs::create_dir(d.join("ref")).unwrap();
    std::fs::write(d.join("ref/s.toml"), spec()).unwrap();
    run_ok(
        &d.join("ref"),
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            "3/4",
            "--backend",
            "reference",
            "-q",
        ],
    );
    let err = merge(&[
        "map.shard-0-of-4.npy",
        "map.shard-1-of-4.npy",
        "map.shard-2-of-4.npy",
        "ref/map.shard-3-of-4.npy",
    ]);
    assert!(
        err.contains("ref/map.shard-3-of-4.npy (shard 3 of 4, combinations 3072..5050)"),
        "{err}"
    );
    assert!(err.contains("backends (cpu and reference)"), "{err}");

    // A shard of another spec.
    std::fs::create_dir(d.join("other")).unwrap();
    std::fs::write(d.join("other/s.toml"), common::small_spec(50, 100)).unwrap();
    run_ok(
        &d.join("other"),
        &[
            "sweep",
            "s.toml",
            "--out",
            "map.npy",
            "--shard",
            "0/4",
            "--backend",
            "cpu",
            "-q",
        ],
    );
    let err = merge(&[
        "other/map.shard-0-of-4.npy",
        "map.shard-1-of-4.npy",
        "map.shard-2-of-4.npy",
        "map.shard-3-of-4.npy",
    ]);
    assert!(err.contains("specs differ"), "{err}");

    // A truncated shard, and an unsharded output.
    std::fs::copy(d.join("map.shard-1-of-4.npy"), d.join("cut.npy")).unwrap();
    std::fs::copy(d.join("map.shard-1-of-4.json"), d.join("cut.json")).unwrap();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(d.join("cut.npy"))
        .unwrap();
    f.set_len(1000).unwrap();
    let err = merge(&[
        "map.shard-0-of-4.npy",
        "cut.npy",
        "map.shard-2-of-4.npy",
        "map.shard-3-of-4.npy",
    ]);
    assert!(
        err.contains("cut.npy (shard 1 of 4, combinations 1024..2048) is not a complete shard"),
        "{err}"
    );
    run_ok(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "whole.npy",
            "--backend",
            "cpu",
            "-q",
        ],
    );
    let err = merge(&["whole.npy"]);
    assert!(err.contains("not a shard's output"), "{err}");

    let err = run_err(&d, &["sweep", "s.toml", "--out", "x.npy", "--shard", "4/4"]);
    assert!(err.contains("--shard 4/4 is out of range"), "{err}");
    let err = run_err(
        &d,
        &[
            "sweep",
            "s.toml",
            "--out",
            "x.csv",
            "--shard",
            "0/4",
            "--backend",
            "cpu",
        ],
    );
    assert!(err.contains("must be an .npy file"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The reductions of a sweep split into shards and merged are the unsharded sweep's folder,
/// byte for byte: kept rows in index order, the top K and the front with ties to the lower
/// index, the summary from exact sums; on the f32 fast path and the f64 reference.
#[test]
fn reduced_shards_merge_into_the_unsharded_folder_byte_for_byte() {
    let reductions = [
        "--keep",
        "lift_mean > 0",
        "--top",
        "7",
        "--by",
        "lift_mean / power_mean",
        "--pareto",
        "max:lift_mean,min:power_mean",
        "--summary",
    ];
    for (backend, n) in [("cpu", 3), ("reference", 5)] {
        let d = workdir(&format!("reduced-{backend}-{n}"));
        let sweep = |out: &str, shard: Option<String>| {
            let mut args = vec!["sweep", "s.toml", "--out", out, "--backend", backend, "-q"];
            args.extend_from_slice(&reductions);
            if let Some(s) = &shard {
                args.extend(["--shard", s]);
            }
            run_ok(&d, &args);
        };
        sweep("whole.reduced", None);
        for i in 0..n {
            sweep("parts.reduced", Some(format!("{i}/{n}")));
        }
        let parts: Vec<String> = (0..n)
            .map(|i| format!("parts.shard-{i}-of-{n}.reduced"))
            .collect();
        let mut merge = vec!["merge", "--out", "merged.reduced", "-q"];
        merge.extend(parts.iter().map(String::as_str));
        run_ok(&d, &merge);
        let files = |dir: &str| {
            let mut names: Vec<String> = std::fs::read_dir(d.join(dir))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| !n.starts_with('.'))
                .collect();
            names.sort();
            names
        };
        let names = files("whole.reduced");
        assert_eq!(
            names,
            [
                "kept.csv",
                "pareto.csv",
                "reductions.json",
                "summary.json",
                "top.csv"
            ]
        );
        assert_eq!(files("merged.reduced"), names);
        for f in &names {
            let (a, b) = (
                std::fs::read(d.join("whole.reduced").join(f)).unwrap(),
                std::fs::read(d.join("merged.reduced").join(f)).unwrap(),
            );
            assert!(a == b, "{backend}, {n} shards: {f} differs");
        }

        // A missing or a doubled shard is refused, and nothing is written.
        let err = run_err(&d, &["merge", "--out", "gap.reduced", &parts[0], &parts[2]]);
        assert!(err.contains(&format!("shard 1 of {n} is missing")), "{err}");
        let err = run_err(
            &d,
            &[
                "merge",
                "--out",
                "twice.reduced",
                &parts[0],
                &parts[0],
                &parts[1],
            ],
        );
        assert!(err.contains("is given twice"), "{err}");
        assert!(!d.join("gap.reduced").exists() && !d.join("twice.reduced").exists());
    }
}
