//! `flapsweep slurm`: the sbatch scripts that run a sweep as a SLURM job array, one shard per
//! task (`sweep --shard slurm --resume`), and merge the shards in a job that waits for the
//! array (`--dependency=afterok`).

use super::slurm_jobs;
use super::sweep::ReductionArgs;
use super::BackendArg;
use crate::app::signals::EXIT_STOPPED;
use crate::backend::Kind;
use crate::reduce::{self, Reducer};
use crate::sampling::Shard;
use crate::spec::Spec;
use clap::Args;
use slurm_jobs::JobRecord;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Args)]
#[command(after_help = "Example:\n  \
flapsweep slurm big.toml --tasks 64 --partition cpu --cpus-per-task 16 --time 2:00:00 --out big.npy\n  \
sbatch big.array.sbatch   # then: sbatch --dependency=afterok:<array job id> big.merge.sbatch\n  \
flapsweep slurm big.toml --tasks 64 --out big.npy --submit   # both, and print the job ids\n\n\
Array task I runs `flapsweep sweep SPEC --shard I/N --resume` and writes \
big.shard-I-of-N.npy; a requeued task, or one resubmitted alone (`sbatch --array=I \
big.array.sbatch`), continues its shard, and a finished one exits 0 at once. The merge job writes big.npy, byte for byte what one unsharded run on the same backend \
writes. Logs go to big.logs/, one file per task. The number of tasks must fit the cluster's \
MaxArraySize (read with `scontrol show config` when it is there).\n\n\
With --time, SLURM warns each task 120 s before its limit (SIGUSR1): the sweep stops at its next \
safe point, exits 75, and the task requeues itself (`scontrol requeue`) to continue with \
--resume. A cancelled task (scancel) is not requeued. With --out big.zarr the tasks write their \
chunks of one store and the merge job only checks that every shard finished.")]
pub struct SlurmArgs {
    /// The spec (TOML).
    pub spec: PathBuf,
    /// Array tasks (shards). With --status or --resubmit, default: the count recorded when the
    /// scripts were written (NAME.slurm.json).
    #[arg(long)]
    pub tasks: Option<u64>,
    /// The merged output (.npy), or a Zarr store (.zarr) that the tasks write into together.
    /// Default: the spec's name with .npy, in the current folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The partition (`#SBATCH --partition`); default: the cluster's default.
    #[arg(long)]
    pub partition: Option<String>,
    /// GPUs per task (`#SBATCH --gpus-per-task`).
    #[arg(long)]
    pub gpus_per_task: Option<u32>,
    /// CPUs per task (`#SBATCH --cpus-per-task`); the CPU backends use them all.
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    /// Wall-time limit per task (`#SBATCH --time`, e.g. 2:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// The backend each task runs (see `flapsweep sweep --help`).
    #[arg(long, value_enum, default_value_t = BackendArg(Kind::Auto))]
    pub backend: BackendArg,
    /// Rows per chunk in each task (default: about 2 s of work).
    #[arg(long)]
    pub chunk_rows: Option<u64>,
    /// With a .zarr --out: the store's chunk size in KiB (see `flapsweep sweep --help`).
    #[arg(long, value_name = "KIB")]
    pub zarr_chunk_kib: Option<u64>,
    /// The flapsweep binary the tasks run (default: this one, by its absolute path).
    #[arg(long)]
    pub flapsweep: Option<PathBuf>,
    /// Submit both scripts with sbatch (the merge after the array) and print the job ids.
    #[arg(long)]
    pub submit: bool,
    /// Say which shards are complete, running, partial (stopped with rows kept) or missing,
    /// from the files alone, and the recorded jobs; writes and submits nothing.
    #[arg(long, conflicts_with_all = ["submit", "resubmit"])]
    pub status: bool,
    /// After a cancelled or failed task: submit (the scripts written before, unchanged) an array
    /// of only the shards that are neither complete, running nor still queued, and a new merge
    /// job after them; cancel each recorded merge job left pending on a dependency that can no
    /// longer be met.
    #[arg(long, conflicts_with = "submit")]
    pub resubmit: bool,
    /// Passed to each task's sweep (tests only).
    #[arg(long, hide = true)]
    pub test_faults: Option<String>,
    /// A reduced sweep: each task reduces its shard into its own folder (a requeued task
    /// starts its shard again) and the merge job joins them into the --out folder.
    #[command(flatten)]
    pub reductions: ReductionArgs,
}

impl SlurmArgs {
    /// The task count (resolved in [`run`] before the scripts are made).
    fn n(&self) -> u64 {
        self.tasks.expect("the task count is resolved first")
    }
}

/// Seconds before a task's time limit that SLURM warns it (`--signal=B:USR1@…`), enough for a
/// chunk of about 2 s and the requeue.
pub const WARN_S: u32 = 120;

/// `'text'` for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> Result<PathBuf, String> {
    std::path::absolute(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// `scontrol show config`'s `NAME = value` as a number, where scontrol is there.
fn slurm_config(name: &str) -> Option<u64> {
    let o = Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()?;
    String::from_utf8_lossy(&o.stdout).lines().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == name)
            .then(|| v.split_whitespace().next()?.parse().ok())
            .flatten()
    })
}

/// The two scripts' text: the array job and the merge job.
pub struct Scripts {
    pub array: String,
    pub merge: String,
}

/// The scripts for `a`: they run in `cwd`, where `spec` and `out` (the merged output) are
/// as given, so that the sidecars record the spec's path as a sweep run there would; `exe`
/// (the binary) and `logs` are absolute. `reduced`: the sweep has reductions (from the flags or
/// the spec's `[output]` table), so `out` and the shards are folders.
pub fn scripts(
    a: &SlurmArgs,
    cwd: &Path,
    spec: &Path,
    out: &Path,
    exe: &Path,
    logs: &Path,
    reduced: bool,
) -> Scripts {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
    let zarr = crate::io::zarr::is_store(out);
    let mut head = String::from("#!/bin/bash\n");
    let mut sbatch = |line: String| head.push_str(&format!("#SBATCH {line}\n"));
    if let Some(p) = &a.partition {
        sbatch(format!("--partition={p}"));
    }
    if let Some(t) = &a.time {
        sbatch(format!("--time={t}"));
    }
    sbatch(format!("--chdir={}", cwd.display()));
    let common = head;
    let mut array = common.clone();
    array.push_str(&format!("#SBATCH --job-name=flapsweep-{stem}\n"));
    // A task may be put back in the queue (below), and is warned before its time limit.
    array.push_str("#SBATCH --requeue\n");
    if a.time.is_some() {
        array.push_str(&format!("#SBATCH --signal=B:USR1@{WARN_S}\n"));
    }
    array.push_str(&format!("#SBATCH --array=0-{}\n", a.n() - 1));
    array.push_str(&format!(
        "#SBATCH --output={}\n",
        logs.join(format!("{stem}-%A_%a.out")).display()
    ));
    if let Some(c) = a.cpus_per_task {
        array.push_str(&format!("#SBATCH --cpus-per-task={c}\n"));
    }
    if let Some(g) = a.gpus_per_task {
        array.push_str(&format!("#SBATCH --gpus-per-task={g}\n"));
    }
    let backend = a.backend.0.name();
    let writes = if zarr {
        format!("its own chunks of {stem}.zarr (all tasks write into the one store)")
    } else if reduced {
        format!("the folder {stem}.shard-I-of-{}.reduced", a.n())
    } else {
        format!("{stem}.shard-I-of-{}.npy", a.n())
    };
    // A reduced shard keeps nothing partial: a requeued task starts it again.
    let again = if reduced { "--force" } else { "--resume" };
    array.push_str(&format!(
        "# One shard per task: task I writes {writes}. The task id is the shard\n\
         # index (not `--shard slurm`, which counts the array's tasks), so that one task can be\n\
         # resubmitted alone: sbatch --array=I this-script. --resume makes a requeued or\n\
         # resubmitted task continue its shard, and a finished one exit 0 at once (a reduced\n\
         # shard, which keeps nothing partial, starts again: --force).\n\
         set -uo pipefail\n\
         # SIGUSR1 (sent {WARN_S} s before the time limit, with --time) stops the sweep at its next safe\n\
         # point, every finished row kept; it then exits {stopped} and the task is requeued.\n\
         stopping=0 pid=\n\
         trap 'stopping=1; kill -USR1 \"$pid\" 2>/dev/null' USR1\n\
         {} sweep {} --out {} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" \
         {again} --quiet --log-line --backend {backend}",
        quote(&exe.display().to_string()),
        quote(&spec.display().to_string()),
        quote(&out.display().to_string()),
        n = a.n(),
        stopped = EXIT_STOPPED,
    ));
    if let Some(c) = a.chunk_rows {
        array.push_str(&format!(" --chunk-rows {c}"));
    }
    if let Some(k) = a.zarr_chunk_kib {
        array.push_str(&format!(" --zarr-chunk-kib {k}"));
    }
    if let Some(f) = &a.test_faults {
        array.push_str(&format!(" --test-faults {}", quote(f)));
    }
    array.push_str(&a.reductions.to_args(quote));
    array.push_str(&format!(
        " &\n\
         pid=$!\n\
         wait \"$pid\"; status=$?\n\
         # The trap interrupted `wait`: wait for the sweep's own exit status.\n\
         if [ \"$stopping\" = 1 ] && [ \"$status\" -gt 128 ]; then wait \"$pid\"; status=$?; fi\n\
         # Stopped on the warning (not cancelled: scancel's SIGTERM is not trapped): requeue.\n\
         if [ \"$status\" -eq {EXIT_STOPPED} ] && [ \"$stopping\" = 1 ]; then\n  \
         scontrol requeue \"${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}\"\n\
         fi\n\
         exit \"$status\"\n"
    ));

    let mut merge = common;
    merge.push_str(&format!("#SBATCH --job-name=flapsweep-{stem}-merge\n"));
    merge.push_str(&format!(
        "#SBATCH --output={}\n",
        logs.join(format!("{stem}-merge-%j.out")).display()
    ));
    if zarr {
        merge.push_str(&format!(
            "# Submit after the array: sbatch --dependency=afterok:<array job id> this-script\n\
             # The tasks wrote into the one store: this only checks that every shard finished.\n\
             set -euo pipefail\nexec {} merge --out {}\n",
            quote(&exe.display().to_string()),
            quote(&out.display().to_string())
        ));
        return Scripts { array, merge };
    }
    merge.push_str(&format!(
        "# Submit after the array: sbatch --dependency=afterok:<array job id> this-script\n\
         set -euo pipefail\nexec {} merge --force --out {}",
        quote(&exe.display().to_string()),
        quote(&out.display().to_string())
    ));
    for i in 0..a.n() {
        let p = Shard {
            index: i,
            count: a.n(),
        }
        .path(out);
        merge.push_str(&format!(" \\\n  {}", quote(&p.display().to_string())));
    }
    merge.push('\n');
    Scripts { array, merge }
}

/// The paths the scripts name unquoted in `#SBATCH` lines hold no control character, and the
/// merge job's list of shards fits its command line ([`MAX_MERGE_ARGS`]).
fn check_paths(cwd: &Path, out: &Path, logs: &Path, tasks: u64) -> Result<(), String> {
    for (what, p) in [("the current folder", cwd), ("the log folder", logs)] {
        let text = p.display().to_string();
        if let Some(c) = text.chars().find(|c| c.is_control()) {
            return Err(format!(
                "{what} {text:?} holds {c:?}, which would break its #SBATCH line; run from, and write to, a folder without control characters"
            ));
        }
    }
    if !crate::io::zarr::is_store(out) {
        let last = Shard {
            index: tasks - 1,
            count: tasks,
        }
        .path(out);
        let bytes = tasks * (quote(&last.display().to_string()).len() as u64 + 4);
        if bytes > MAX_MERGE_ARGS {
            return Err(format!(
                "--tasks {}: the merge job would pass {bytes} bytes of shard names to `flapsweep merge`, more than a command line safely holds ({MAX_MERGE_ARGS}); use fewer tasks",
                tasks
            ));
        }
    }
    Ok(())
}

/// Runs `sbatch --parsable ARGS…` and returns the job id.
fn sbatch(args: &[&str]) -> Result<String, String> {
    let o = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| format!("--submit: cannot run sbatch ({e}); is SLURM installed here?"))?;
    if !o.status.success() {
        return Err(format!(
            "--submit: sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&o.stdout);
    // `id` or `id;cluster`
    Ok(text.trim().split(';').next().unwrap_or("").to_string())
}

/// The most array tasks: SLURM's own ceiling on `MaxArraySize` is 4,000,001 (indices up to
/// 4,000,000), whatever the cluster sets.
pub const MAX_TASKS: u64 = 4_000_001;

/// The most bytes of shard paths the merge job passes to `flapsweep merge`: half of Linux's
/// usual 2 MiB for a command line (`ARG_MAX`), so that its `exec` cannot fail.
pub const MAX_MERGE_ARGS: u64 = 1 << 20;

/// A value that goes into a `#SBATCH` line: refused if it holds a character that would end the
/// line or start another option (a newline, a control character), or one outside `allowed`.
fn check_sbatch_value(
    flag: &str,
    v: &str,
    allowed: fn(char) -> bool,
    what: &str,
) -> Result<(), String> {
    match v.chars().find(|&c| c.is_control() || !allowed(c)) {
        None if !v.is_empty() => Ok(()),
        None => Err(format!("{flag} is empty: give {what}")),
        Some(c) => Err(format!(
            "{flag} {:?}: {:?} is not allowed in a #SBATCH line; give {what}",
            v, c
        )),
    }
}

/// The options checked before anything is written: the task count against SLURM's ceiling, the
/// combinations and the merge job's command line (`n` combinations), and the values that go into
/// `#SBATCH` lines.
fn check_options(a: &SlurmArgs, tasks: u64, n: u64) -> Result<(), String> {
    if tasks == 0 {
        return Err("--tasks 0 is out of range: must be ≥ 1".into());
    }
    if tasks > MAX_TASKS - 1 {
        return Err(format!(
            "--tasks {} is out of range: SLURM holds at most {} tasks in one array",
            tasks,
            MAX_TASKS - 1
        ));
    }
    if tasks > n {
        return Err(format!(
            "--tasks {} is more than the spec's {n} combinations: at most {n} tasks have work",
            tasks
        ));
    }
    if let Some(p) = &a.partition {
        check_sbatch_value(
            "--partition",
            p,
            |c| c.is_ascii_alphanumeric() || "_-.,".contains(c),
            "partition names of letters, digits, `_`, `-` and `.`, separated by commas",
        )?;
    }
    if let Some(t) = &a.time {
        check_sbatch_value(
            "--time",
            t,
            |c| c.is_ascii_alphanumeric() || ":-".contains(c),
            "a time limit such as 90, 2:00:00 or 1-12:00:00",
        )?;
    }
    Ok(())
}

pub fn run(mut a: SlurmArgs) -> Result<(), String> {
    let spec = Spec::load(&a.spec)?;
    let request = a.reductions.given.over_spec(&spec)?;
    let reduced = request.any();
    let out = match &a.out {
        Some(o) => o.clone(),
        None => a
            .spec
            .with_extension(if reduced { "reduced" } else { "npy" })
            .file_name()
            .map(PathBuf::from)
            .unwrap_or_else(|| "map.npy".into()),
    };
    let record = JobRecord::read(&out);
    if a.status || a.resubmit {
        let recorded = record.as_ref().map(|r| r.tasks);
        match (a.tasks, recorded) {
            (Some(t), Some(r)) if t != r => {
                return Err(format!(
                    "--tasks {t}: the scripts of {} were written for {r} tasks ({})",
                    out.display(),
                    slurm_jobs::record_path(&out).display()
                ))
            }
            (None, None) => {
                return Err(format!(
                    "{}: no record of the scripts ({} is missing); give --tasks N, the count they were written for",
                    out.display(),
                    slurm_jobs::record_path(&out).display()
                ))
            }
            (None, Some(r)) => a.tasks = Some(r),
            _ => {}
        }
    }
    let tasks = a
        .tasks
        .ok_or("--tasks N is required: the number of array tasks (shards)")?;
    check_options(&a, tasks, spec.combinations())?;
    if a.status || a.resubmit {
        return status_or_resubmit(
            &a,
            &spec,
            &out,
            reduced,
            record.unwrap_or(JobRecord {
                tasks,
                submissions: Vec::new(),
            }),
        );
    }
    if let Some(max) = slurm_config("MaxArraySize") {
        // Array indices run 0..tasks-1 and must stay below MaxArraySize.
        if tasks > max {
            return Err(format!(
                "--tasks {tasks} is more than this cluster allows in one array (MaxArraySize = {max}: \
                 indices 0..{}); use --tasks {} or fewer",
                max.saturating_sub(1),
                max.saturating_sub(1).max(1)
            ));
        }
    }
    if let Some(max) = slurm_config("MaxJobCount") {
        if tasks + 1 > max {
            return Err(format!(
                "--tasks {tasks}: every array task counts as a job, and this cluster holds at most \
                 MaxJobCount = {max}; use fewer tasks"
            ));
        }
    }
    let n = spec.combinations();
    let blocks = n.div_ceil(crate::sampling::shard::ALIGN);
    if tasks > blocks && !crate::io::zarr::is_store(&out) {
        eprintln!(
            "note: {n} combinations make {blocks} blocks of {} rows, fewer than --tasks {tasks}: some \
             shards are empty",
            crate::sampling::shard::ALIGN,
        );
    }
    if reduced {
        // Checked here, not in every task: the expressions, and that the output is a folder.
        Reducer::new(&spec, &request)?;
        if crate::io::zarr::is_store(&out) || crate::io::Format::from_path(&out).is_ok() {
            return Err(format!(
                "--out {}: with {} the output is a folder for the reductions' files (the \
                 shards' folders merge into it), not a file",
                out.display(),
                reduce::kind_flags()
            ));
        }
    } else if crate::io::zarr::is_store(&out) {
        use crate::io::zarr::{layout, CHUNK_BYTES};
        let dtype = crate::io::Dtype::F32;
        layout::layout(&spec, dtype, CHUNK_BYTES)?;
        // The tasks choose the same chunks (`sweep --shard`): small enough for each to write
        // some, or refused here.
        let bytes = layout::chunk_bytes(
            &spec,
            dtype,
            a.zarr_chunk_kib,
            Some(tasks),
            &format!("--tasks {tasks}"),
        )?;
        if a.zarr_chunk_kib.is_none() && bytes != CHUNK_BYTES {
            eprintln!(
                "note: the store gets chunks of {} KiB (not the default {} KiB), so that each of \
                 the {tasks} tasks writes some of it",
                bytes / 1024,
                CHUNK_BYTES / 1024
            );
        }
    } else if crate::io::Format::from_path(&out)? != crate::io::Format::Npy {
        return Err(format!(
            "--out {}: a sharded sweep writes .npy (the shards merge into one NPY) or .zarr \
             (the shards write into one store)",
            out.display()
        ));
    }
    let cwd = std::env::current_dir().map_err(|e| format!("the current folder: {e}"))?;
    let exe = match &a.flapsweep {
        Some(p) => absolute(p)?,
        None => std::env::current_exe().map_err(|e| format!("the flapsweep binary: {e}"))?,
    };
    let logs = absolute(&logs_dir(&out))?;
    check_paths(&cwd, &out, &logs, tasks)?;
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
    let s = scripts(&a, &cwd, &a.spec, &out, &exe, &logs, reduced);
    let (array_path, merge_path) = script_paths(&out);
    for (p, text) in [(&array_path, &s.array), (&merge_path, &s.merge)] {
        crate::io::write_atomic(p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    // The jobs of scripts for another task count are not this sweep's.
    let mut record = record.filter(|r| r.tasks == tasks).unwrap_or(JobRecord {
        tasks,
        submissions: Vec::new(),
    });
    record.write(&out)?;
    println!(
        "wrote {} ({tasks} tasks, {n} combinations) and {}",
        array_path.display(),
        merge_path.display()
    );
    if !a.submit {
        println!(
            "submit with:\n  id=$(sbatch --parsable {})\n  sbatch --dependency=afterok:$id {}",
            array_path.display(),
            merge_path.display()
        );
        return Ok(());
    }
    let array_id = sbatch(&[&array_path.display().to_string()])?;
    let merge_id = sbatch(&[
        &format!("--dependency=afterok:{array_id}"),
        &merge_path.display().to_string(),
    ])?;
    record.submissions.push(slurm_jobs::Submission {
        array: array_id.clone(),
        shards: (0..tasks).collect(),
        merge: merge_id.clone(),
    });
    record.write(&out)?;
    println!("array job {array_id} ({tasks} tasks)");
    println!(
        "merge job {merge_id} (after the array succeeds) → {}",
        out.display()
    );
    Ok(())
}

/// `big.npy` → `big.logs`.
fn logs_dir(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
    out.with_file_name(format!("{stem}.logs"))
}

/// `big.npy` → (`big.array.sbatch`, `big.merge.sbatch`).
fn script_paths(out: &Path) -> (PathBuf, PathBuf) {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
    (
        out.with_file_name(format!("{stem}.array.sbatch")),
        out.with_file_name(format!("{stem}.merge.sbatch")),
    )
}

/// `--status` and `--resubmit`.
fn status_or_resubmit(
    a: &SlurmArgs,
    spec: &Spec,
    out: &Path,
    reduced: bool,
    mut record: JobRecord,
) -> Result<(), String> {
    use crate::io::zarr;
    let tasks = a.n();
    let total = spec.combinations();
    let ranges: Vec<std::ops::Range<u64>> = (0..tasks)
        .map(|i| {
            let s = Shard {
                index: i,
                count: tasks,
            };
            if !zarr::is_store(out) {
                return s.range(total);
            }
            // The store's own chunking where it has been created, else the tasks' choice.
            let grid = zarr::chunk_shape(out, zarr::VALID)
                .map(|c| c.iter().product::<u64>() * 4)
                .or_else(|_| {
                    zarr::layout::chunk_bytes(
                        spec,
                        crate::io::Dtype::F32,
                        a.zarr_chunk_kib,
                        Some(tasks),
                        "",
                    )
                })
                .unwrap_or(zarr::CHUNK_BYTES);
            zarr::layout(spec, crate::io::Dtype::F32, grid)
                .map(|(g, _)| zarr::shard_range(&g, s))
                .unwrap_or_else(|_| s.range(total))
        })
        .collect();
    let states = slurm_jobs::states(out, tasks, &spec.text, reduced);
    let merged = if zarr::is_store(out) {
        zarr::verify(out).is_ok()
    } else if reduced {
        out.join(crate::reduce::RECORD).is_file()
    } else {
        crate::io::Sidecar::read(&crate::io::sidecar_path(out)).is_ok_and(|s| s.shard.is_none())
    };
    if a.status {
        print!("{}", slurm_jobs::report(out, &states, &ranges));
        println!(
            "{}: {}",
            out.display(),
            if merged {
                "merged (complete)"
            } else {
                "not merged yet"
            }
        );
        for s in &record.submissions {
            println!(
                "submitted: array job {} (shards {}), merge job {}",
                if s.array.is_empty() { "-" } else { &s.array },
                slurm_jobs::array_list(&s.shards),
                s.merge
            );
        }
        if !merged && states.iter().any(slurm_jobs::State::needs_task) {
            println!(
                "resubmit the missing shards and a new merge job with: flapsweep slurm {} --out {} --resubmit",
                a.spec.display(),
                out.display()
            );
        }
        return Ok(());
    }
    let (array_path, merge_path) = script_paths(out);
    for p in [&array_path, &merge_path] {
        if !p.is_file() {
            return Err(format!(
                "--resubmit: {} is missing; write the scripts first (flapsweep slurm {} --tasks {tasks} --out {} …)",
                p.display(),
                a.spec.display(),
                out.display()
            ));
        }
    }
    let r = slurm_jobs::resubmit(
        out,
        &mut record,
        &states,
        &array_path,
        &merge_path,
        merged,
        sbatch,
    )?;
    for l in r.lines {
        println!("{l}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use std::process::Stdio;
    use std::time::{Duration, Instant};

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        a: SlurmArgs,
    }

    fn scripts_for(args: &[&str], out: &str, exe: &Path) -> Scripts {
        let cli = Cli::parse_from(["slurm"].iter().chain(args));
        let d = Path::new("/work/x");
        let reduced = cli
            .a
            .reductions
            .given
            .over_spec(&Spec::hover_map())
            .unwrap()
            .any();
        scripts(
            &cli.a,
            d,
            Path::new("s.toml"),
            Path::new(out),
            exe,
            &d.join("logs"),
            reduced,
        )
    }

    /// The array script, run by bash with a stand-in sweep that stops on SIGUSR1 with status 75
    /// and a stand-in `scontrol` that logs its arguments: the warning requeues the task, and
    /// SIGTERM (a cancel) does not.
    #[test]
    fn a_task_stopped_by_the_time_limit_warning_requeues_itself_and_a_cancelled_one_does_not() {
        let dir = std::env::temp_dir().join(format!("flapsweep-slurm-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let sweep = dir.join("fake-flapsweep");
        let stop = EXIT_STOPPED;
        std::fs::write(
            &sweep,
            format!(
                "#!/bin/bash\ntrap 'exit {stop}' USR1 TERM\necho \"$@\" > {}/args\nwhile :; do sleep 0.05; done\n",
                dir.display()
            ),
        )
        .unwrap();
        let scontrol = dir.join("scontrol");
        std::fs::write(
            &scontrol,
            format!(
                "#!/bin/bash\necho \"$@\" >> {}/scontrol.log\n",
                dir.display()
            ),
        )
        .unwrap();
        for f in [&sweep, &scontrol] {
            Command::new("chmod").arg("+x").arg(f).status().unwrap();
        }
        let s = scripts_for(
            &[
                "s.toml",
                "--tasks",
                "4",
                "--time",
                "1:00:00",
                "--backend",
                "cpu",
            ],
            "big.npy",
            &sweep,
        );
        assert!(s.array.contains("#SBATCH --requeue\n"), "{}", s.array);
        assert!(s
            .array
            .contains(&format!("#SBATCH --signal=B:USR1@{WARN_S}\n")));
        let script = dir.join("array.sbatch");
        // --chdir would be the submitting folder; here the script runs where it is.
        std::fs::write(&script, &s.array).unwrap();
        for (signal, requeued) in [("USR1", true), ("TERM", false)] {
            let _ = std::fs::remove_file(dir.join("scontrol.log"));
            let _ = std::fs::remove_file(dir.join("args"));
            let path = format!("{}:{}", dir.display(), std::env::var("PATH").unwrap());
            let mut child = Command::new("bash")
                .arg(&script)
                .env("PATH", path)
                .env("SLURM_ARRAY_JOB_ID", "4242")
                .env("SLURM_ARRAY_TASK_ID", "3")
                .stdout(Stdio::null())
                .spawn()
                .unwrap();
            let t0 = Instant::now();
            while !dir.join("args").exists() {
                assert!(
                    t0.elapsed() < Duration::from_secs(20),
                    "the sweep never started"
                );
                std::thread::sleep(Duration::from_millis(20));
            }
            let args = std::fs::read_to_string(dir.join("args")).unwrap();
            assert!(args.contains("--shard 3/4 --resume"), "{args}");
            if signal == "TERM" {
                // scancel signals every process of the task, the sweep included.
                Command::new("pkill")
                    .args(["-TERM", "-P", &child.id().to_string()])
                    .status()
                    .unwrap();
            }
            Command::new("kill")
                .args([&format!("-{signal}"), &child.id().to_string()])
                .status()
                .unwrap();
            let status = child.wait().unwrap();
            let log = std::fs::read_to_string(dir.join("scontrol.log")).unwrap_or_default();
            if requeued {
                assert_eq!(status.code(), Some(stop.into()), "{signal}");
                assert_eq!(log, "requeue 4242_3\n", "{signal}");
            } else {
                assert_eq!(log, "", "a cancelled task is not requeued");
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_zarr_out_has_the_tasks_write_one_store_and_the_merge_job_only_verify() {
        let s = scripts_for(
            &["s.toml", "--tasks", "3"],
            "big.zarr",
            Path::new("/bin/fs"),
        );
        assert!(s
            .array
            .contains("--out 'big.zarr' --shard \"$SLURM_ARRAY_TASK_ID/3\""));
        assert!(!s.array.contains("--signal"), "no warning without --time");
        assert!(s.merge.contains("merge --out 'big.zarr'\n"), "{}", s.merge);
        assert!(!s.merge.contains("shard-"), "{}", s.merge);
        let npy = scripts_for(&["s.toml", "--tasks", "3"], "big.npy", Path::new("/bin/fs"));
        assert!(
            npy.merge.contains("'big.shard-2-of-3.npy'"),
            "{}",
            npy.merge
        );
    }

    /// With reductions, each task reduces its shard into a folder of its own, passes the flags
    /// on and starts again when requeued (it keeps nothing partial); the merge job joins the
    /// folders.
    #[test]
    fn a_reduced_sweep_has_each_task_reduce_its_shard_and_the_merge_job_join_them() {
        let args = [
            "s.toml",
            "--tasks",
            "3",
            "--top",
            "5",
            "--by",
            "lift_mean / power_mean",
            "--summary",
        ];
        let s = scripts_for(&args, "big.reduced", Path::new("/bin/fs"));
        assert!(
            s.array.contains(
                "--force --quiet --log-line --backend auto --top '5' --by 'lift_mean / power_mean' --summary"
            ),
            "{}",
            s.array
        );
        let sweep = s.array.lines().find(|l| l.contains(" sweep ")).unwrap();
        assert!(!sweep.contains("--resume"), "{sweep}");
        assert!(s.array.contains("big.shard-I-of-3.reduced"), "{}", s.array);
        assert!(
            s.merge.contains("merge --force --out 'big.reduced'")
                && s.merge.contains("'big.shard-0-of-3.reduced'")
                && s.merge.contains("'big.shard-2-of-3.reduced'"),
            "{}",
            s.merge
        );
    }
}
