//! `flapsweep slurm`: the sbatch scripts that run a sweep as a SLURM job array, one shard per
//! task (`sweep --shard slurm --resume`), and merge the shards in a job that waits for the
//! array (`--dependency=afterok`).

use crate::backend::BackendKind;
use crate::spec::Spec;
use crate::sweep::Shard;
use clap::Args;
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
MaxArraySize (read with `scontrol show config` when it is there).")]
pub struct SlurmArgs {
    /// The spec (TOML).
    pub spec: PathBuf,
    /// Array tasks (shards).
    #[arg(long)]
    pub tasks: u64,
    /// The merged output (.npy). Default: the spec's name with .npy, in the current folder.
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
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    /// Rows per chunk in each task (default: about 2 s of work).
    #[arg(long)]
    pub chunk_rows: Option<u64>,
    /// The flapsweep binary the tasks run (default: this one, by its absolute path).
    #[arg(long)]
    pub flapsweep: Option<PathBuf>,
    /// Submit both scripts with sbatch (the merge after the array) and print the job ids.
    #[arg(long)]
    pub submit: bool,
    /// Passed to each task's sweep (tests only).
    #[arg(long, hide = true)]
    pub test_faults: Option<String>,
}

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
/// (the binary) and `logs` are absolute.
pub fn scripts(
    a: &SlurmArgs,
    cwd: &Path,
    spec: &Path,
    out: &Path,
    exe: &Path,
    logs: &Path,
) -> Scripts {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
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
    array.push_str(&format!("#SBATCH --array=0-{}\n", a.tasks - 1));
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
    let backend = clap::ValueEnum::to_possible_value(&a.backend)
        .map(|v| v.get_name().to_string())
        .unwrap_or_else(|| "auto".into());
    array.push_str(&format!(
        "# One shard per task: task I writes {stem}.shard-I-of-{n}.npy. The task id is the shard\n\
         # index (not `--shard slurm`, which counts the array's tasks), so that one task can be\n\
         # resubmitted alone: sbatch --array=I this-script. --resume makes a requeued or\n\
         # resubmitted task continue its shard, and a finished one exit 0 at once.\n\
         set -euo pipefail\nexec {} sweep {} --out {} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" \
         --resume --quiet --backend {backend}",
        quote(&exe.display().to_string()),
        quote(&spec.display().to_string()),
        quote(&out.display().to_string()),
        n = a.tasks
    ));
    if let Some(c) = a.chunk_rows {
        array.push_str(&format!(" --chunk-rows {c}"));
    }
    if let Some(f) = &a.test_faults {
        array.push_str(&format!(" --test-faults {}", quote(f)));
    }
    array.push('\n');

    let mut merge = common;
    merge.push_str(&format!("#SBATCH --job-name=flapsweep-{stem}-merge\n"));
    merge.push_str(&format!(
        "#SBATCH --output={}\n",
        logs.join(format!("{stem}-merge-%j.out")).display()
    ));
    merge.push_str(&format!(
        "# Submit after the array: sbatch --dependency=afterok:<array job id> this-script\n\
         set -euo pipefail\nexec {} merge --force --out {}",
        quote(&exe.display().to_string()),
        quote(&out.display().to_string())
    ));
    for i in 0..a.tasks {
        let p = Shard {
            index: i,
            count: a.tasks,
        }
        .path(out);
        merge.push_str(&format!(" \\\n  {}", quote(&p.display().to_string())));
    }
    merge.push('\n');
    Scripts { array, merge }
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

pub fn run(a: SlurmArgs) -> Result<(), String> {
    let spec = Spec::load(&a.spec).map_err(|e| e.to_string())?;
    if a.tasks == 0 {
        return Err("--tasks 0 is out of range: must be ≥ 1".into());
    }
    if let Some(max) = slurm_config("MaxArraySize") {
        // Array indices run 0..tasks-1 and must stay below MaxArraySize.
        if a.tasks > max {
            return Err(format!(
                "--tasks {} is more than this cluster allows in one array (MaxArraySize = {max}: \
                 indices 0..{}); use --tasks {} or fewer",
                a.tasks,
                max.saturating_sub(1),
                max.saturating_sub(1).max(1)
            ));
        }
    }
    if let Some(max) = slurm_config("MaxJobCount") {
        if a.tasks + 1 > max {
            return Err(format!(
                "--tasks {}: every array task counts as a job, and this cluster holds at most \
                 MaxJobCount = {max}; use fewer tasks",
                a.tasks
            ));
        }
    }
    let n = spec.combinations();
    let blocks = n.div_ceil(crate::sweep::shard::ALIGN);
    if a.tasks > blocks {
        eprintln!(
            "note: {n} combinations make {blocks} blocks of {} rows, fewer than --tasks {}: some \
             shards are empty",
            crate::sweep::shard::ALIGN,
            a.tasks
        );
    }
    let out = match &a.out {
        Some(o) => o.clone(),
        None => a
            .spec
            .with_extension("npy")
            .file_name()
            .map(PathBuf::from)
            .unwrap_or_else(|| "map.npy".into()),
    };
    if crate::io::Format::from_path(&out)? != crate::io::Format::Npy {
        return Err(format!(
            "--out {}: a sharded sweep writes .npy (the shards merge into one NPY)",
            out.display()
        ));
    }
    let cwd = std::env::current_dir().map_err(|e| format!("the current folder: {e}"))?;
    let exe = match &a.flapsweep {
        Some(p) => absolute(p)?,
        None => std::env::current_exe().map_err(|e| format!("the flapsweep binary: {e}"))?,
    };
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
    let logs = absolute(&out.with_file_name(format!("{stem}.logs")))?;
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
    let s = scripts(&a, &cwd, &a.spec, &out, &exe, &logs);
    let array_path = out.with_file_name(format!("{stem}.array.sbatch"));
    let merge_path = out.with_file_name(format!("{stem}.merge.sbatch"));
    for (p, text) in [(&array_path, &s.array), (&merge_path, &s.merge)] {
        crate::io::write_atomic(p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    println!(
        "wrote {} ({} tasks, {n} combinations) and {}",
        array_path.display(),
        a.tasks,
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
    println!("array job {array_id} ({} tasks)", a.tasks);
    println!(
        "merge job {merge_id} (after the array succeeds) → {}",
        out.display()
    );
    Ok(())
}
