//! `flapsweep slurm SPEC --status` and `--resubmit`: which shards of a sharded sweep are
//! complete, running, partial or missing, read from the files alone (the shards' outputs and
//! sidecars, their resume manifests and their locks), and the jobs that finish the sweep after a
//! task was cancelled: only the shards still missing, a new merge job after them, and the old
//! merge job cancelled (by the id `--submit` recorded) when its dependency can no longer be met.

use crate::io::zarr;
use crate::run::manifest::{manifest_path, Manifest};
use crate::sampling::{Shard, ShardRecord};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The job record beside the scripts (`big.slurm.json`): the task count and every submission.
#[derive(Serialize, Deserialize, Debug, Default, Clone, PartialEq)]
pub struct JobRecord {
    pub tasks: u64,
    #[serde(default)]
    pub submissions: Vec<Submission>,
}

/// One `--submit` or `--resubmit`: the array job (with the shard indices it ran) and the merge
/// job that waits for it.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Submission {
    pub array: String,
    pub shards: Vec<u64>,
    pub merge: String,
}

/// `big.npy` → `big.slurm.json`.
pub fn record_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "map".into());
    out.with_file_name(format!("{stem}.slurm.json"))
}

impl JobRecord {
    pub fn read(out: &Path) -> Option<JobRecord> {
        let text = std::fs::read_to_string(record_path(out)).ok()?;
        serde_json::from_str(&text).ok()
    }

    pub fn write(&self, out: &Path) -> Result<(), String> {
        let p = record_path(out);
        crate::io::write_atomic(&p, serde_json::to_string_pretty(self).unwrap().as_bytes())
            .map_err(|e| format!("{}: {e}", p.display()))
    }
}

/// Where a shard stands, from its files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum State {
    /// Its output and sidecar (or its completion record in the store) are there.
    Complete,
    /// A process holds its lock (`holder`: the lock file's "pid host").
    Running { holder: String, rows: Option<u64> },
    /// Stopped or cancelled with `rows` durable; `--resume` continues it.
    Partial { rows: u64 },
    /// Nothing of it is there.
    Missing,
}

impl State {
    /// Not complete and not running: a task must be submitted for it.
    pub fn needs_task(&self) -> bool {
        matches!(self, State::Partial { .. } | State::Missing)
    }
}

/// One shard's files.
pub struct ShardFiles {
    /// The completion mark: the shard's output (its sidecar beside it), or its record in the
    /// store.
    done: PathBuf,
    /// The JSON file holding its shard record (its sidecar, or a reduced shard's state).
    sidecar: PathBuf,
    /// What its lock is taken on (`io::lock::lock_path` of it is the lock file).
    locked: PathBuf,
    /// Its resume manifest (none for a reduced shard, which keeps nothing partial).
    progress: Option<PathBuf>,
}

/// The files of shard `s` of the sweep whose whole output is `out`.
pub fn shard_files(out: &Path, s: Shard, reduced: bool) -> ShardFiles {
    if zarr::is_store(out) {
        let dir = out.join("shards");
        let stem = format!("{}-of-{}", s.index, s.count);
        let record = dir.join(format!("{stem}.json"));
        return ShardFiles {
            done: record.clone(),
            sidecar: record,
            locked: dir.join(&stem),
            progress: Some(dir.join(format!("{stem}.progress.json"))),
        };
    }
    let p = s.path(out);
    ShardFiles {
        done: p.clone(),
        sidecar: if reduced {
            p.join(crate::run::sinks::reduce::STATE)
        } else {
            crate::io::sidecar_path(&p)
        },
        progress: (!reduced).then(|| manifest_path(&p)),
        locked: p,
    }
}

/// True when a process holds the flock of the lock file `path` (`io::OutputLock`'s). Probed
/// with a shared lock taken and dropped at once, on an existing file only, so that the probe
/// creates nothing.
fn held(path: &Path) -> Option<bool> {
    let f = File::open(path).ok()?;
    // SAFETY: the descriptor belongs to `f`, open for both calls.
    let rc = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_SH | libc::LOCK_NB) };
    if rc == 0 {
        unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_UN) };
        return Some(false);
    }
    Some(std::io::Error::last_os_error().raw_os_error() == Some(libc::EWOULDBLOCK))
}

/// The state of shard `s` from its files; `Complete` only when its sidecar records this shard
/// of this spec.
pub fn state(out: &Path, s: Shard, spec_text: &str, reduced: bool) -> State {
    let f = shard_files(out, s, reduced);
    let rows = || -> Option<u64> {
        let text = std::fs::read_to_string(f.progress.as_ref()?).ok()?;
        Some(serde_json::from_str::<Manifest>(&text).ok()?.rows_done)
    };
    let lock = crate::io::lock::lock_path(&f.locked);
    if held(&lock) == Some(true) {
        let holder = std::fs::read_to_string(&lock)
            .unwrap_or_default()
            .trim()
            .to_string();
        return State::Running {
            holder,
            rows: rows(),
        };
    }
    if f.done.exists() {
        // The shard record of its sidecar, its completion record or its saved state.
        let record: Option<ShardRecord> = std::fs::read_to_string(&f.sidecar)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| serde_json::from_value(v.get("shard")?.clone()).ok());
        if record.is_some_and(|r| {
            r.index == s.index
                && r.count == s.count
                && r.spec_hash == crate::sampling::shard::spec_hash(spec_text)
        }) {
            return State::Complete;
        }
    }
    match rows() {
        Some(rows) => State::Partial { rows },
        None => State::Missing,
    }
}

/// The states of all `tasks` shards.
pub fn states(out: &Path, tasks: u64, spec_text: &str, reduced: bool) -> Vec<State> {
    (0..tasks)
        .map(|i| {
            state(
                out,
                Shard {
                    index: i,
                    count: tasks,
                },
                spec_text,
                reduced,
            )
        })
        .collect()
}

/// `0,3,5-7` (sbatch's `--array` list).
pub fn array_list(shards: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < shards.len() {
        let mut j = i;
        while j + 1 < shards.len() && shards[j + 1] == shards[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}-{}", shards[i], shards[j])
        } else {
            shards[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
}

/// The `--status` report: one line per shard, then the totals.
pub fn report(out: &Path, states: &[State], ranges: &[std::ops::Range<u64>]) -> String {
    let n = states.len();
    let w = (n.saturating_sub(1)).to_string().len();
    let mut text = String::new();
    for (i, (s, r)) in states.iter().zip(ranges).enumerate() {
        let len = r.end - r.start;
        let what = match s {
            State::Complete => "complete".to_string(),
            State::Running { holder, rows } => format!(
                "running ({}){}",
                if holder.is_empty() {
                    "lock held"
                } else {
                    holder
                },
                rows.map(|k| format!(", {k} of {len} rows durable"))
                    .unwrap_or_default()
            ),
            State::Partial { rows } => {
                format!(
                    "partial: {rows} of {len} rows durable, not running (--resume continues it)"
                )
            }
            State::Missing => "missing".to_string(),
        };
        text.push_str(&format!(
            "shard {i:>w$} of {n}  combinations {}..{}  {what}\n",
            r.start, r.end
        ));
    }
    let count = |f: fn(&State) -> bool| states.iter().filter(|s| f(s)).count();
    let complete = count(|s| *s == State::Complete);
    let running = count(|s| matches!(s, State::Running { .. }));
    let partial = count(|s| matches!(s, State::Partial { .. }));
    let missing = count(|s| *s == State::Missing);
    text.push_str(&format!(
        "{}: {complete} complete, {running} running, {partial} partial, {missing} missing of {n} shards\n",
        out.display()
    ));
    text
}

/// `scontrol show job -o ID`'s `Key=value` words.
fn job_fields(id: &str) -> Option<Vec<(String, String)>> {
    let o = Command::new("scontrol")
        .args(["show", "job", "-o", id])
        .output()
        .ok()?;
    if !o.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    Some(
        text.split_whitespace()
            .filter_map(|w| w.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    )
}

fn field<'a>(fields: &'a [(String, String)], key: &str) -> Option<&'a str> {
    fields
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

/// The shards whose tasks of `array` SLURM still holds pending or running (`squeue -r`), with
/// each task's job id (`ARRAY_I`).
fn queued_tasks(array: &str) -> Vec<(u64, String)> {
    let Ok(o) = Command::new("squeue")
        .args(["-h", "-r", "-j", array, "-o", "%i %t"])
        .output()
    else {
        return Vec::new();
    };
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let (id, st) = l.split_once(' ')?;
            // Pending, running, configuring, completing, requeued, suspended.
            matches!(
                st.trim(),
                "PD" | "R" | "CF" | "CG" | "RQ" | "S" | "RF" | "RH"
            )
            .then_some(())?;
            let (_, task) = id.split_once('_')?;
            Some((task.parse().ok()?, id.to_string()))
        })
        .collect()
}

/// What `--resubmit` did.
pub struct Resubmitted {
    pub lines: Vec<String>,
}

/// Submits what the sweep still needs: an array of the shards that are neither complete,
/// running, nor still queued, and a merge job after them (and after the queued tasks); cancels
/// each recorded merge job left waiting on an array that can no longer succeed. `sbatch` runs
/// `sbatch --parsable ARGS…` and returns the job id.
pub fn resubmit(
    out: &Path,
    record: &mut JobRecord,
    states: &[State],
    array_script: &Path,
    merge_script: &Path,
    merged: bool,
    sbatch: impl Fn(&[&str]) -> Result<String, String>,
) -> Result<Resubmitted, String> {
    let mut lines = Vec::new();
    let mut queued: Vec<(u64, String)> = Vec::new();
    for s in &record.submissions {
        queued.extend(queued_tasks(&s.array));
    }
    let missing: Vec<u64> = states
        .iter()
        .enumerate()
        .filter(|(i, s)| s.needs_task() && !queued.iter().any(|(q, _)| *q == *i as u64))
        .map(|(i, _)| i as u64)
        .collect();
    let waiting: Vec<String> = states
        .iter()
        .enumerate()
        .filter(|(_, s)| !matches!(s, State::Complete))
        .filter_map(|(i, _)| {
            queued
                .iter()
                .find(|(q, _)| *q == i as u64)
                .map(|(_, id)| id.clone())
        })
        .collect();
    if missing.is_empty() && merged {
        lines.push(format!(
            "{}: every shard is complete and merged; nothing to submit",
            out.display()
        ));
        return Ok(Resubmitted { lines });
    }
    // The recorded merge jobs still pending: each waits on an array with a task that ended
    // without success (the shard it ran is missing), so its dependency can no longer be met.
    let mut pending_merge = None;
    for s in &record.submissions {
        let Some(f) = job_fields(&s.merge) else {
            continue;
        };
        if field(&f, "JobState") != Some("PENDING") {
            continue;
        }
        let reason = field(&f, "Reason").unwrap_or("").to_string();
        if missing.is_empty() && reason != "DependencyNeverSatisfied" {
            // Waiting on tasks that may still succeed: it will run.
            pending_merge = Some(s.merge.clone());
            continue;
        }
        let o = Command::new("scancel")
            .arg(&s.merge)
            .output()
            .map_err(|e| format!("--resubmit: cannot run scancel ({e})"))?;
        if !o.status.success() {
            return Err(format!(
                "--resubmit: scancel {} failed: {}",
                s.merge,
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        lines.push(format!(
            "cancelled merge job {} (pending, {reason}: it waits on array job {}, which can no longer succeed)",
            s.merge, s.array
        ));
    }
    if let (true, Some(id)) = (missing.is_empty(), &pending_merge) {
        lines.push(format!(
            "no shard is missing ({} still queued or running); merge job {id} waits for them",
            waiting.len()
        ));
        return Ok(Resubmitted { lines });
    }
    let array_path = array_script.display().to_string();
    let merge_path = merge_script.display().to_string();
    let mut after: Vec<String> = waiting.clone();
    let array_id = if missing.is_empty() {
        String::new()
    } else {
        let list = array_list(&missing);
        let id = sbatch(&[&format!("--array={list}"), &array_path])?;
        lines.push(format!(
            "array job {id} (shards {list}: {} of {})",
            missing.len(),
            states.len()
        ));
        after.insert(0, id.clone());
        id
    };
    let merge_id = if after.is_empty() {
        sbatch(&[&merge_path])?
    } else {
        sbatch(&[
            &format!("--dependency=afterok:{}", after.join(":")),
            &merge_path,
        ])?
    };
    lines.push(format!(
        "merge job {merge_id} (after {}) → {}",
        if after.is_empty() {
            "nothing: every shard is complete".to_string()
        } else {
            after.join(", ")
        },
        out.display()
    ));
    record.submissions.push(Submission {
        array: array_id,
        shards: missing,
        merge: merge_id,
    });
    record.write(out)?;
    Ok(Resubmitted { lines })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_join_runs_of_indices() {
        assert_eq!(array_list(&[1]), "1");
        assert_eq!(array_list(&[0, 1, 2, 5, 7, 8]), "0-2,5,7-8");
    }

    /// A shard with a resume manifest is partial; with its lock held, running; with its output
    /// and a sidecar of this shard of this spec, complete; with nothing, missing.
    #[test]
    fn a_shards_state_is_read_from_its_files() {
        let dir = std::env::temp_dir().join(format!("flapsweep-status-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("map.npy");
        let s = |i| Shard { index: i, count: 3 };
        let text = "spec";
        assert_eq!(state(&out, s(0), text, false), State::Missing);
        let f = shard_files(&out, s(0), false);
        std::fs::write(
            f.progress.as_ref().unwrap(),
            r#"{"fingerprint":"x","rows_done":64,"bytes_done":0}"#,
        )
        .unwrap();
        assert_eq!(state(&out, s(0), text, false), State::Partial { rows: 64 });
        let lock = crate::io::OutputLock::acquire(&f.locked).unwrap();
        assert!(matches!(
            state(&out, s(0), text, false),
            State::Running { rows: Some(64), .. }
        ));
        drop(lock);
        assert_eq!(state(&out, s(0), text, false), State::Partial { rows: 64 });
        let _ = std::fs::remove_dir_all(&dir);
    }
}
