//! Nothing written where it should not be, and no map beside the wrong sidecar, through the real
//! binary: side files never follow planted symbolic links; a commit cut short at any step (a
//! full disk, a SIGKILL) leaves the old pair or the new pair — or a pair every reader refuses
//! and `--resume` completes; one lock per output stem; writing through a link updates the
//! target's own sidecar; outputs never replace their own inputs; the rows' checksum catches a
//! flipped byte in a map, a partial output, a shard and a Zarr chunk; `merge` checks each
//! shard's spec hash against its spec text; `table` refuses an f4 map beside an f8 sidecar.

mod common;
use common::*;
use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Spec A (5 × 6) and spec B (6 × 5): both cover `AT`, with different answers there.
fn spec_a() -> String {
    small_spec(5, 6)
}
fn spec_b() -> String {
    small_spec(6, 5)
}
const AT: &str = "stroke_amplitude_deg=123,alpha_mid_deg=47";

fn sweep<'a>(spec: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["sweep", spec, "--out", out, "--backend", "cpu", "-q"];
    a.extend_from_slice(extra);
    a
}

/// A folder with specs a.toml and b.toml.
fn folder(tag: &str) -> TempDir {
    let d = TempDir::new(tag);
    std::fs::write(d.join("a.toml"), spec_a()).unwrap();
    std::fs::write(d.join("b.toml"), spec_b()).unwrap();
    d
}

/// `lift_mean` at [`AT`] from `table query --json`, or the error.
fn query(dir: &Path, map: &str) -> Result<f64, String> {
    let o = run_in(dir, &["table", "query", map, "--at", AT, "--json"], &[]);
    if !o.status.success() {
        return Err(stderr(&o));
    }
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    Ok(v["lift_mean"].as_f64().unwrap())
}

/// The bytes of `name` in `dir`.
fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The clean pair of spec `spec` at `out` (made in a folder of its own).
fn clean_pair(spec: &str, out: &str) -> (Vec<u8>, Vec<u8>) {
    let d = folder("safety-clean");
    run_ok(d.path(), &sweep(spec, out, &[]));
    let side = Path::new(out).with_extension("json");
    (
        bytes(d.path(), out),
        bytes(d.path(), side.to_str().unwrap()),
    )
}

/// Flips one bit of `path` at `offset` from its end.
fn flip(path: &Path, from_end: usize) {
    let mut b = std::fs::read(path).unwrap();
    let i = b.len() - from_end;
    b[i] ^= 0x10;
    std::fs::write(path, b).unwrap();
}

#[test]
fn side_files_never_follow_planted_links() {
    for planted in [
        ".o.npy.partial",
        ".o.lock",
        ".o.json.partial",
        "..o.npy.manifest.json.partial",
    ] {
        let d = folder("safety-links");
        let victim = d.join("victim.txt");
        std::fs::write(&victim, "only the sweep's user may write this\n").unwrap();
        symlink(&victim, d.join(planted)).unwrap();
        let o = run_in(d.path(), &sweep("a.toml", "o.npy", &[]), &[]);
        let err = stderr(&o);
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "only the sweep's user may write this\n",
            "{planted}: the link's target was written through"
        );
        assert!(!o.status.success(), "{planted}: the sweep went on: {err}");
        assert!(
            err.contains(planted) && err.contains("symbolic link"),
            "{planted}: {err}"
        );
        let link = std::fs::symlink_metadata(d.join("o.npy"));
        assert!(
            link.is_err() || !link.unwrap().file_type().is_symlink(),
            "{planted}: o.npy became a link"
        );
        println!("{planted} -> victim: {}", err.trim());
    }
}

/// The probe of the output folder never opens a planted name: it takes another.
#[test]
fn the_folder_probe_skips_a_planted_name() {
    let d = TempDir::new("safety-probe");
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    symlink(
        &victim,
        d.join(&format!(".flapsweep-probe-{}-0", std::process::id())),
    )
    .unwrap();
    flapsweep::io::check_target(&d.join("o.npy"), false).expect("the folder takes a new file");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
}

/// A full disk or a SIGKILL at each step of the commit of spec B over spec A's pair.
#[test]
fn a_commit_cut_short_leaves_the_old_pair_the_new_pair_or_a_refused_one_that_resume_completes() {
    let old = clean_pair("a.toml", "o.npy");
    let new = clean_pair("b.toml", "o.npy");
    let d = folder("safety-commit");
    run_ok(d.path(), &sweep("a.toml", "o.npy", &[]));
    let a_lift = query(d.path(), "o.npy").unwrap();
    for fault in [
        "commit-fault=1",
        "commit-fault=2",
        "commit-fault=3",
        "commit-kill=1",
        "commit-kill=2",
        "commit-kill=3",
    ] {
        // Back to spec A's pair.
        run_ok(d.path(), &sweep("a.toml", "o.npy", &["--force"]));
        let o = run_in(
            d.path(),
            &sweep("b.toml", "o.npy", &["--force", "--test-faults", fault]),
            &[],
        );
        let err = stderr(&o);
        assert!(!o.status.success(), "{fault}: {err}");
        if fault.starts_with("commit-fault") {
            assert!(
                err.contains("no space left") && err.contains("--resume"),
                "{fault}: {err}"
            );
        }
        let pair = (bytes(d.path(), "o.npy"), bytes(d.path(), "o.json"));
        let answer = query(d.path(), "o.npy");
        match fault.as_bytes()[fault.len() - 1] {
            b'1' => {
                assert!(pair == old, "{fault}: the old pair is not intact");
                assert_eq!(answer, Ok(a_lift), "{fault}");
            }
            b'2' => {
                assert!(pair.1 == new.1 && pair.0 == old.0, "{fault}");
                let e = answer.expect_err("a mismatched pair was answered from");
                assert!(e.contains("checksum") && e.contains("--resume"), "{e}");
                let v = run_in(d.path(), &["verify", "o.npy"], &[]);
                assert_eq!(v.status.code(), Some(1), "{fault}: verify passed");
            }
            _ => {
                assert!(pair == new, "{fault}: the new pair is not whole");
            }
        }
        // `--resume` (with the command that was cut short) finishes the new pair.
        let o = run_in(
            d.path(),
            &sweep("b.toml", "o.npy", &["--force", "--resume"]),
            &[],
        );
        assert!(o.status.success(), "{fault}: --resume: {}", stderr(&o));
        let pair = (bytes(d.path(), "o.npy"), bytes(d.path(), "o.json"));
        assert!(pair == new, "{fault}: --resume did not make the new pair");
        assert_eq!(
            d.listing(),
            vec!["a.toml", "b.toml", "o.json", "o.npy"],
            "{fault}: files left behind"
        );
        println!("{fault}: {}", err.trim());
    }
}

/// Starts a slow sweep and waits for its first durable chunk.
fn slow(dir: &Path, spec: &str, out: &str) -> std::process::Child {
    let child = Command::new(BIN)
        .current_dir(dir)
        .args(sweep(spec, out, &["--chunk-rows", "4"]))
        .args(["--test-faults", "chunk-delay-ms=50"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while rows_done(dir, out).is_none() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no durable chunk");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

#[test]
fn o_npy_and_o_csv_share_one_lock_as_they_share_o_json() {
    let d = folder("safety-stem");
    let mut first = slow(d.path(), "a.toml", "o.npy");
    let o = run_in(d.path(), &sweep("b.toml", "o.csv", &[]), &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("pid {} on", first.id())) && err.contains("is writing o.csv"),
        "{err}"
    );
    assert!(first.wait().unwrap().success());
    let side: serde_json::Value = serde_json::from_slice(&bytes(d.path(), "o.json")).unwrap();
    assert_eq!(side["spec"].as_str().unwrap(), spec_a());
    assert!(!d.join(".o.lock").exists(), "the lock outlives the sweep");
}

#[test]
fn writing_through_a_link_updates_the_targets_own_sidecar() {
    let d = folder("safety-through");
    std::fs::create_dir(d.join("real")).unwrap();
    run_ok(d.path(), &sweep("a.toml", "real/o.npy", &[]));
    symlink("real/o.npy", d.join("link.npy")).unwrap();
    run_ok(d.path(), &sweep("b.toml", "link.npy", &["--force"]));
    let new = clean_pair("b.toml", "o.npy");
    assert!(bytes(d.path(), "real/o.npy") == new.0);
    assert!(
        bytes(d.path(), "real/o.json") == new.1,
        "the target's sidecar is stale"
    );
    assert!(
        !d.join("link.json").exists(),
        "a sidecar beside the link describes the target"
    );
    assert_eq!(query(d.path(), "real/o.npy"), query(d.path(), "link.npy"));
    assert!(std::fs::symlink_metadata(d.join("link.npy"))
        .unwrap()
        .file_type()
        .is_symlink());
}

/// Kills a slow sweep of spec A into `out` once some rows are durable.
fn killed(dir: &Path, out: &str) {
    let mut child = slow(dir, "a.toml", out);
    std::thread::sleep(Duration::from_millis(120));
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
}

#[test]
fn resume_checks_the_manifest_and_the_durable_rows_of_npy_and_csv() {
    for out in ["o.npy", "o.csv"] {
        for damage in ["rows_done", "flip"] {
            let d = folder("safety-resume");
            killed(d.path(), out);
            let m = manifest(d.path(), out);
            let partial = d.join(&format!(".{out}.partial"));
            if damage == "rows_done" {
                let mut v: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
                let r = v["rows_done"].as_u64().unwrap();
                v["rows_done"] = (r + 1).into();
                if out == "o.npy" {
                    // One row more, laid out as the NPY file would be: only the checksum of
                    // the durable rows can tell.
                    let b = std::fs::read(&partial).unwrap();
                    let header = u16::from_le_bytes([b[8], b[9]]) as u64 + 10;
                    let done = v["bytes_done"].as_u64().unwrap();
                    let row = (done - header) / r;
                    v["bytes_done"] = (done + row).into();
                    if (b.len() as u64) < done + row {
                        let f = std::fs::OpenOptions::new().append(true).open(&partial);
                        f.unwrap().set_len(done + row).unwrap();
                    }
                }
                std::fs::write(&m, v.to_string()).unwrap();
            } else {
                let len = rows_done(d.path(), out).unwrap();
                assert!(len > 0);
                let v: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
                let end = v["bytes_done"].as_u64().unwrap() as usize;
                let total = std::fs::metadata(&partial).unwrap().len() as usize;
                // A byte among the durable rows (CSV: a digit, so the line count stays).
                let mut b = std::fs::read(&partial).unwrap();
                let i = (0..end - 2)
                    .rev()
                    .find(|&i| b[i].is_ascii_digit() && (out == "o.npy" || b[i] != b'9'))
                    .unwrap();
                b[i] = if out == "o.npy" { b[i] ^ 1 } else { b[i] + 1 };
                assert!(end <= total);
                std::fs::write(&partial, b).unwrap();
            }
            let err = run_err(d.path(), &sweep("a.toml", out, &["--resume"]));
            assert!(
                err.contains("--resume") && err.contains("start over"),
                "{out} {damage}: {err}"
            );
            println!("{out} {damage}: {}", err.trim());
        }
    }
}

#[test]
fn outputs_never_replace_their_own_inputs() {
    let d = folder("safety-inputs");
    run_ok(d.path(), &sweep("a.toml", "o.npy", &[]));
    let map = bytes(d.path(), "o.npy");
    let side = bytes(d.path(), "o.json");
    std::fs::write(
        d.join("pts.csv"),
        "stroke_amplitude_deg,alpha_mid_deg\n100,40\n",
    )
    .unwrap();
    for out in ["o.npy", "pts.csv", "o.csv"] {
        let err = run_err(
            d.path(),
            &[
                "table", "query", "o.npy", "--batch", "pts.csv", "--out", out, "--force",
            ],
        );
        assert!(err.contains("an input of this command"), "{out}: {err}");
    }
    assert!(bytes(d.path(), "o.npy") == map && bytes(d.path(), "o.json") == side);

    // merge --out onto one of its shards.
    for i in 0..2 {
        let idx = format!("{i}/2");
        run_ok(d.path(), &sweep("a.toml", "s.npy", &["--shard", &idx]));
        let name = format!("s.shard-{i}-of-2");
        std::fs::rename(d.join(&format!("{name}.npy")), d.join(&format!("s{i}.npy"))).unwrap();
        std::fs::rename(
            d.join(&format!("{name}.json")),
            d.join(&format!("s{i}.json")),
        )
        .unwrap();
    }
    let s0 = bytes(d.path(), "s0.npy");
    let err = run_err(
        d.path(),
        &[
            "merge", "--out", "s0.npy", "s0.npy", "s1.npy", "--force", "-q",
        ],
    );
    assert!(err.contains("an input of this command"), "{err}");
    assert!(bytes(d.path(), "s0.npy") == s0);

    // fit --out onto its forces file.
    let fit_spec = "[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = \"berman-wang\"\n[resolution]\ntime_samples = 32\nblade_elements = 4\n";
    std::fs::write(d.join("f.toml"), fit_spec).unwrap();
    let forces = "t_s,fx_N,fy_N,fz_N\n0,0,0,0\n0.1,0,0,0\n";
    std::fs::write(d.join("forces.csv"), forces).unwrap();
    let err = run_err(
        d.path(),
        &[
            "fit",
            "f.toml",
            "--forces",
            "forces.csv",
            "--free",
            "lift_coefficients",
            "--out",
            "forces.csv",
            "--force",
        ],
    );
    assert!(err.contains("an input of this command"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("forces.csv")).unwrap(),
        forces
    );

    // plot replaces an existing figure only with --force, and never its map.
    std::fs::write(d.join("fig.png"), "an earlier figure").unwrap();
    let plot = |out: &str, force: bool| {
        let mut a = vec![
            "plot",
            "o.npy",
            "--x",
            "stroke_amplitude_deg",
            "--y",
            "alpha_mid_deg",
            "--z",
            "lift_mean",
            "--out",
            out,
        ];
        if force {
            a.push("--force");
        }
        run_in(d.path(), &a, &[])
    };
    let o = plot("fig.png", false);
    assert!(
        !o.status.success(),
        "plot replaced a figure without --force"
    );
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("fig.png")).unwrap(),
        "an earlier figure"
    );
    let o = plot("fig.png", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(d.join("fig.png")).unwrap().len() > 1000);
}

#[test]
fn merge_checks_each_shards_spec_hash_and_table_the_element_type() {
    let d = folder("safety-merge");
    for i in 0..2 {
        let idx = format!("{i}/2");
        run_ok(d.path(), &sweep("a.toml", "s.npy", &["--shard", &idx]));
        let name = format!("s.shard-{i}-of-2");
        std::fs::rename(d.join(&format!("{name}.npy")), d.join(&format!("s{i}.npy"))).unwrap();
        std::fs::rename(
            d.join(&format!("{name}.json")),
            d.join(&format!("s{i}.json")),
        )
        .unwrap();
    }
    run_ok(
        d.path(),
        &["merge", "--out", "m.npy", "s0.npy", "s1.npy", "-q"],
    );
    // The same edit of every shard's spec text: the shards still agree with each other, but
    // no longer with their spec hash.
    for i in 0..2 {
        let p = d.join(&format!("s{i}.json"));
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let spec = v["spec"].as_str().unwrap().replace("60", "61");
        v["spec"] = spec.into();
        std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    }
    let err = run_err(
        d.path(),
        &["merge", "--out", "m2.npy", "s0.npy", "s1.npy", "-q"],
    );
    assert!(err.contains("spec_hash"), "{err}");
    assert!(!d.join("m2.npy").exists());

    // An f4 map beside a sidecar that says f8.
    let p = d.join("m.json");
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("\"<f4\""));
    std::fs::write(&p, text.replace("\"<f4\"", "\"<f8\"")).unwrap();
    let e = query(d.path(), "m.npy").expect_err("an f4 map read as f8");
    assert!(e.contains("m.npy"), "{e}");
}

#[test]
fn a_flipped_byte_is_caught_in_a_map_a_csv_a_shard_and_a_zarr_chunk() {
    let d = folder("safety-flip");
    run_ok(d.path(), &sweep("a.toml", "o.npy", &[]));
    run_ok(d.path(), &sweep("a.toml", "c.csv", &[]));
    let v = run_ok(d.path(), &["verify", "o.npy", "c.csv"]);
    assert!(
        v.contains("o.npy: intact") && v.contains("c.csv: intact"),
        "{v}"
    );
    query(d.path(), "o.npy").unwrap();

    flip(&d.join("o.npy"), 13);
    let e = query(d.path(), "o.npy").expect_err("a flipped byte was answered from");
    assert!(e.contains("checksum"), "{e}");
    let o = run_in(d.path(), &["verify", "o.npy"], &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("DAMAGED"), "{}", stderr(&o));
    let e = run_err(d.path(), &sweep("a.toml", "o.npy", &["--resume"]));
    assert!(e.contains("checksum"), "{e}");

    // A digit of the CSV (the line count stays).
    let mut b = bytes(d.path(), "c.csv");
    let i = b.len()
        - 1
        - b.iter()
            .rev()
            .position(|c| (b'1'..=b'8').contains(c))
            .unwrap();
    b[i] += 1;
    std::fs::write(d.join("c.csv"), b).unwrap();
    let o = run_in(d.path(), &["verify", "c.csv"], &[]);
    assert_eq!(o.status.code(), Some(1), "a damaged CSV verified");

    for i in 0..2 {
        let idx = format!("{i}/2");
        run_ok(d.path(), &sweep("a.toml", "s.npy", &["--shard", &idx]));
        let name = format!("s.shard-{i}-of-2");
        std::fs::rename(d.join(&format!("{name}.npy")), d.join(&format!("s{i}.npy"))).unwrap();
        std::fs::rename(
            d.join(&format!("{name}.json")),
            d.join(&format!("s{i}.json")),
        )
        .unwrap();
    }
    flip(&d.join("s1.npy"), 21);
    let e = run_err(
        d.path(),
        &["merge", "--out", "m.npy", "s0.npy", "s1.npy", "-q"],
    );
    assert!(e.contains("s1.npy") && e.contains("checksum"), "{e}");
    assert!(!d.join("m.npy").exists());

    // A Zarr store: every chunk carries zstd's checksum, and verify reads every chunk.
    run_ok(d.path(), &sweep("a.toml", "z.zarr", &[]));
    let v = run_ok(d.path(), &["verify", "z.zarr"]);
    assert!(v.contains("z.zarr: intact"), "{v}");
    let meta = std::fs::read_to_string(d.join("z.zarr/lift_mean/zarr.json")).unwrap();
    assert!(
        meta.contains("\"checksum\": true"),
        "zstd without its checksum: {meta}"
    );
    let chunk = walk(&d.join("z.zarr/lift_mean"))
        .into_iter()
        .find(|p| p.file_name().unwrap() != "zarr.json")
        .expect("a chunk of lift_mean");
    let len = std::fs::metadata(&chunk).unwrap().len() as usize;
    flip(&chunk, len / 2);
    let o = run_in(d.path(), &["verify", "z.zarr"], &[]);
    assert_eq!(o.status.code(), Some(1), "a damaged chunk verified");
    println!("zarr: {}", stderr(&o).trim());
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}
