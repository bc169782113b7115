//! Sharded sweeps on a real SLURM: munged, slurmctld and slurmd started on localhost by this
//! harness (Debian's `slurm-wlm` and `munge`, which `.ci/run` installs), the scripts of
//! `flapsweep slurm` submitted with sbatch, and the merged map compared byte for byte with the
//! unsharded sweep. Without SLURM the tests fail and say why; `FLAPSWEEP_NO_SLURM=1` skips them,
//! loudly.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use std::time::{Duration, Instant};

mod common;

/// One SLURM at a time: both tests share the daemons' ports.
static SERIAL: Mutex<()> = Mutex::new(());

/// A single-node cluster in a folder of its own; stopped (by its own pids) when dropped.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

fn sh(cmd: &mut Command) -> Output {
    cmd.output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"))
}

impl Cluster {
    /// Starts munged, slurmctld and slurmd; `None` (after a loud notice) with FLAPSWEEP_NO_SLURM=1.
    fn start(test: &str) -> Option<Cluster> {
        if std::env::var("FLAPSWEEP_NO_SLURM").as_deref() == Ok("1") {
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "\n!!!!!!!! {test}: NO SLURM CHECKED — FLAPSWEEP_NO_SLURM=1 !!!!!!!!\n"
            );
            return None;
        }
        for bin in [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "scontrol",
            "squeue",
        ] {
            let found = Command::new("sh")
                .args(["-c", &format!("command -v {bin}")])
                .output()
                .is_ok_and(|o| o.status.success());
            assert!(
                found,
                "{test}: `{bin}` is not installed: install Debian's slurm-wlm and munge \
                 (`apt-get install slurm-wlm munge`; .ci/run does), or set FLAPSWEEP_NO_SLURM=1 \
                 to run without the SLURM tests on purpose"
            );
        }
        // Short: the munge socket's path must fit a sockaddr_un.
        let dir = PathBuf::from(format!("/tmp/fs-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for sub in ["munge", "state", "spool"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir.join("munge"), std::fs::Permissions::from_mode(0o700))
            .unwrap();
        let key = dir.join("munge/munge.key");
        let bytes: Vec<u8> = (0..1024u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8 ^ std::process::id() as u8)
            .collect();
        std::fs::write(&key, bytes).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o400)).unwrap();
        let m = |f: &str| dir.join("munge").join(f).display().to_string();
        let o = sh(Command::new("munged").args([
            &format!("--key-file={}", m("munge.key")),
            &format!("--socket={}", m("munge.socket")),
            &format!("--pid-file={}", m("munged.pid")),
            &format!("--log-file={}", m("munged.log")),
            &format!("--seed-file={}", m("seed")),
            "-f",
        ]));
        assert!(
            o.status.success(),
            "{test}: munged did not start: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let d = |f: &str| dir.join(f).display().to_string();
        let conf = dir.join("slurm.conf");
        std::fs::write(
            &conf,
            format!(
                "ClusterName=ci\nSlurmctldHost=localhost\nSlurmUser=root\nSlurmdUser=root\n\
                 AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket={}\n\
                 ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
                 SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
                 SchedulerType=sched/backfill\nMpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n\
                 AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\n\
                 ReturnToService=2\nStateSaveLocation={}\nSlurmdSpoolDir={}\n\
                 SlurmctldPidFile={}\nSlurmdPidFile={}\nSlurmctldLogFile={}\nSlurmdLogFile={}\n\
                 MaxArraySize=1001\nKillWait=5\n\
                 NodeName=localhost CPUs={cpus} RealMemory=1000 State=UNKNOWN\n\
                 PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
                m("munge.socket"),
                d("state"),
                d("spool"),
                d("slurmctld.pid"),
                d("slurmd.pid"),
                d("slurmctld.log"),
                d("slurmd.log"),
            ),
        )
        .unwrap();
        let cluster = Cluster { dir, conf };
        for daemon in ["slurmctld", "slurmd"] {
            let o = sh(Command::new(daemon).args(["-f", &cluster.conf.display().to_string()]));
            assert!(
                o.status.success(),
                "{test}: {daemon} did not start: {}\n{}",
                String::from_utf8_lossy(&o.stderr),
                cluster.logs()
            );
            std::thread::sleep(Duration::from_secs(1));
        }
        let t0 = Instant::now();
        loop {
            let o = sh(cluster.cmd("sinfo").args(["-h", "-o", "%T"]));
            let state = String::from_utf8_lossy(&o.stdout).trim().to_string();
            if state == "idle" {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(60),
                "{test}: the node is not idle after 60 s (sinfo: {state:?})\n{}",
                cluster.logs()
            );
            std::thread::sleep(Duration::from_millis(500));
        }
        Some(cluster)
    }

    /// A SLURM client command that talks to this cluster.
    fn cmd(&self, bin: &str) -> Command {
        let mut c = Command::new(bin);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn logs(&self) -> String {
        ["slurmctld.log", "slurmd.log"]
            .iter()
            .map(|f| {
                let text = std::fs::read_to_string(self.dir.join(f)).unwrap_or_default();
                let tail: Vec<&str> = text.lines().rev().take(15).collect();
                format!(
                    "--- {f} (last lines)\n{}",
                    tail.into_iter().rev().collect::<Vec<_>>().join("\n")
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// `JobState` of a job (or array task `ID_I`), or None once SLURM has forgotten it.
    fn state(&self, job: &str) -> Option<String> {
        let o = sh(self.cmd("scontrol").args(["show", "job", "-o", job]));
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        text.split_whitespace()
            .find_map(|w| w.strip_prefix("JobState="))
            .map(str::to_string)
    }

    /// Waits until `job` has ended; returns its final state.
    fn wait(&self, job: &str, limit: Duration) -> String {
        let t0 = Instant::now();
        loop {
            match self.state(job).as_deref() {
                Some(
                    s @ ("COMPLETED" | "FAILED" | "CANCELLED" | "TIMEOUT" | "NODE_FAIL"
                    | "OUT_OF_MEMORY"),
                ) => return s.to_string(),
                Some("PENDING") if self.reason(job).contains("DependencyNeverSatisfied") => {
                    return "DEPENDENCY_NEVER_SATISFIED".into()
                }
                other => assert!(
                    t0.elapsed() < limit,
                    "job {job} still {other:?} after {limit:?}\n{}",
                    self.logs()
                ),
            }
            std::thread::sleep(Duration::from_millis(300));
        }
    }

    fn reason(&self, job: &str) -> String {
        let o = sh(self.cmd("scontrol").args(["show", "job", "-o", job]));
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .find_map(|w| w.strip_prefix("Reason="))
            .unwrap_or("")
            .to_string()
    }

    fn pid(&self, file: &str) -> Option<i32> {
        std::fs::read_to_string(self.dir.join(file))
            .ok()?
            .trim()
            .parse()
            .ok()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self.cmd("scancel").args(["--user", "root"]).output();
        // By their own pids only: other processes on the machine are not ours.
        for f in ["slurmd.pid", "slurmctld.pid", "munge/munged.pid"] {
            if let Some(pid) = self.pid(f) {
                unsafe {
                    libc::kill(pid, libc::SIGTERM);
                }
                let t0 = Instant::now();
                while unsafe { libc::kill(pid, 0) } == 0 && t0.elapsed() < Duration::from_secs(10) {
                    std::thread::sleep(Duration::from_millis(100));
                }
            }
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn run_ok(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let o = common::run_in(dir, args, env);
    assert!(
        o.status.success(),
        "flapsweep {} failed:\n{}",
        args.join(" "),
        common::stderr(&o)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn job_id(stdout: &str, what: &str) -> String {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix(what))
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no `{what}` line in:\n{stdout}"))
        .to_string()
}

/// A work folder with the spec and the unsharded map (`whole.npy`) made on the CPU path.
fn workdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flapsweep-slurm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    // 5,050 combinations: 5 blocks of 1,024 rows, so 4 shards all hold rows.
    std::fs::write(d.join("s.toml"), common::small_spec(50, 101)).unwrap();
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
        &[],
    );
    d
}

fn assert_same_as_whole(d: &Path, merged: &str) {
    for ext in ["npy", "json"] {
        let a = std::fs::read(d.join(format!("whole.{ext}"))).unwrap();
        let b = std::fs::read(d.join(format!("{merged}.{ext}"))).unwrap();
        assert!(
            a == b,
            "{merged}.{ext} differs from the unsharded whole.{ext}"
        );
    }
}

/// `flapsweep slurm s.toml --tasks 4 --out map.npy --backend cpu EXTRA… --submit` on `cluster`:
/// the array's and the merge's job ids.
fn submit(cluster: &Cluster, d: &Path, extra: &[&str]) -> (String, String) {
    submit_to(cluster, d, "map.npy", extra)
}

/// [`submit`] with `--out out`.
fn submit_to(cluster: &Cluster, d: &Path, out: &str, extra: &[&str]) -> (String, String) {
    let conf = cluster.conf.display().to_string();
    let mut args = vec![
        "slurm",
        "s.toml",
        "--tasks",
        "4",
        "--out",
        out,
        "--backend",
        "cpu",
    ];
    args.extend_from_slice(extra);
    args.push("--submit");
    let out = run_ok(d, &args, &[("SLURM_CONF", &conf)]);
    (job_id(&out, "array job "), job_id(&out, "merge job "))
}

#[test]
fn a_four_task_array_and_its_merge_job_give_the_unsharded_file() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(cluster) =
        Cluster::start("a_four_task_array_and_its_merge_job_give_the_unsharded_file")
    else {
        return;
    };
    let d = workdir("array");
    let (array, merge) = submit(&cluster, &d, &[]);
    let end = cluster.wait(&merge, Duration::from_secs(180));
    assert_eq!(end, "COMPLETED", "merge job {merge}\n{}", cluster.logs());
    for i in 0..4 {
        assert!(
            d.join(format!("map.shard-{i}-of-4.npy")).is_file(),
            "shard {i}"
        );
        let log = d.join("map.logs").join(format!("map-{array}_{i}.out"));
        assert!(log.is_file(), "the log of task {i}: {}", log.display());
    }
    assert_same_as_whole(&d, "map");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_task_cancelled_mid_run_and_resubmitted_still_gives_the_unsharded_file() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(cluster) =
        Cluster::start("a_task_cancelled_mid_run_and_resubmitted_still_gives_the_unsharded_file")
    else {
        return;
    };
    let d = workdir("cancel");
    // Paced: chunks of 64 rows, 150 ms apart, so each task runs for seconds.
    let (array, merge) = submit(
        &cluster,
        &d,
        &["--chunk-rows", "64", "--test-faults", "chunk-delay-ms=150"],
    );
    // Cancel task 1 once some of its rows are durable (its resume manifest exists).
    let manifest = d.join(".map.shard-1-of-4.npy.manifest.json");
    let t0 = Instant::now();
    while !manifest.is_file() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "task 1 never wrote a chunk\n{}",
            cluster.logs()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let task = format!("{array}_1");
    let o = sh(cluster.cmd("scancel").arg(&task));
    assert!(
        o.status.success(),
        "scancel {task}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(cluster.wait(&task, Duration::from_secs(60)), "CANCELLED");
    for i in [0, 2, 3] {
        assert_eq!(
            cluster.wait(&format!("{array}_{i}"), Duration::from_secs(180)),
            "COMPLETED",
            "task {i}"
        );
    }
    assert!(
        !d.join("map.shard-1-of-4.npy").exists() && manifest.is_file(),
        "the cancelled shard is partial, its durable rows recorded"
    );
    assert_eq!(
        cluster.wait(&merge, Duration::from_secs(60)),
        "DEPENDENCY_NEVER_SATISFIED"
    );
    let conf = cluster.conf.display().to_string();
    let slurm = |extra: &str| {
        run_ok(
            &d,
            &["slurm", "s.toml", "--out", "map.npy", extra],
            &[("SLURM_CONF", &conf)],
        )
    };

    // Which shards are done, from the files alone (the task count from the scripts' record).
    let status = slurm("--status");
    let line = |i: usize| {
        status
            .lines()
            .find(|l| l.starts_with(&format!("shard {i} of 4")))
            .unwrap_or_else(|| panic!("no line for shard {i}:\n{status}"))
            .to_string()
    };
    for i in [0, 2, 3] {
        assert!(line(i).ends_with("complete"), "{status}");
    }
    assert!(
        line(1).contains("combinations 1024..2048  partial: ") && line(1).contains("not running"),
        "{status}"
    );
    assert!(
        status.contains("3 complete, 0 running, 1 partial, 0 missing of 4 shards")
            && status.contains("not merged yet")
            && status.contains(&format!(
                "submitted: array job {array} (shards 0-3), merge job {merge}"
            ))
            && status.contains("--resubmit"),
        "{status}"
    );

    // Resubmit: shard 1 alone (its task resumes it), a new merge job after it, and the old
    // merge job, stuck on its dependency, cancelled by its id.
    let said = slurm("--resubmit");
    assert!(
        said.contains(&format!(
            "cancelled merge job {merge} (pending, DependencyNeverSatisfied"
        )),
        "{said}"
    );
    let again = job_id(&said, "array job ");
    assert!(
        said.contains(&format!("array job {again} (shards 1: 1 of 4)")),
        "{said}"
    );
    let merge2 = job_id(&said, "merge job ");
    assert_eq!(
        cluster.wait(&merge2, Duration::from_secs(180)),
        "COMPLETED",
        "{}",
        cluster.logs()
    );
    assert_eq!(cluster.state(&merge).as_deref(), Some("CANCELLED"));
    let log = std::fs::read_to_string(d.join("map.logs").join(format!("map-{again}_1.out")))
        .unwrap_or_default();
    assert!(!log.contains("error"), "the resumed task's log: {log}");
    // The task's one summary line: rows, rate, and that it resumed.
    assert!(
        log.lines()
            .any(|l| l.starts_with("wrote 1024 rows to map.shard-1-of-4.npy")
                && l.contains("combinations/s")
                && l.contains("resumed at row ")),
        "the resumed task's log: {log}"
    );
    let log0 = std::fs::read_to_string(d.join("map.logs").join(format!("map-{array}_0.out")))
        .unwrap_or_default();
    assert!(log0.contains("a fresh run"), "task 0's log: {log0}");
    assert_same_as_whole(&d, "map");
    let status = slurm("--status");
    assert!(
        status.contains("4 complete, 0 running, 0 partial, 0 missing of 4 shards")
            && status.contains("merged (complete)")
            && !status.contains("--resubmit"),
        "{status}"
    );
    let said = slurm("--resubmit");
    assert!(said.contains("nothing to submit"), "{said}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_four_task_array_writes_one_zarr_store_and_the_merge_job_verifies_it() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(cluster) =
        Cluster::start("a_four_task_array_writes_one_zarr_store_and_the_merge_job_verifies_it")
    else {
        return;
    };
    let d = workdir("zarr");
    // Chunks of 4 KiB: 5 chunks of 10 × 101 combinations, so every task writes some.
    let chunk = ["--zarr-chunk-kib", "4"];
    let mut whole = vec![
        "sweep",
        "s.toml",
        "--out",
        "whole.zarr",
        "--backend",
        "cpu",
        "-q",
    ];
    whole.extend_from_slice(&chunk);
    run_ok(&d, &whole, &[]);
    let (array, merge) = submit_to(&cluster, &d, "map.zarr", &chunk);
    let end = cluster.wait(&merge, Duration::from_secs(180));
    assert_eq!(end, "COMPLETED", "merge job {merge}\n{}", cluster.logs());
    let log =
        std::fs::read_to_string(d.join("map.logs").join(format!("map-merge-{merge}.out"))).unwrap();
    assert!(
        log.contains("is complete") && log.contains("all 4 shards"),
        "{log}"
    );
    for i in 0..4 {
        assert!(
            d.join(format!("map.zarr/shards/{i}-of-4.json")).is_file(),
            "task {i} of {array}"
        );
    }
    let (_, a) = flapsweep::io::zarr::read_columns(&d.join("whole.zarr")).unwrap();
    let (_, b) = flapsweep::io::zarr::read_columns(&d.join("map.zarr")).unwrap();
    assert!(
        a == b,
        "the store the array wrote differs from the unsharded store"
    );
    let _ = std::fs::remove_dir_all(&d);
}
