//! The rows reduced as they stream ([`crate::reduce`]): no dense map is written, only the
//! reductions, into a folder (each kind's files and `reductions.json`: [`crate::reduce::files`]).
//! Memory is bounded by one chunk and the reductions' state.
//!
//! A shard (`--shard I/N`) writes its kept rows and its saved state (`state.json`: the
//! reductions' mergeable state with the shard's record, the spec and the run) into a folder of
//! its own; [`merge_shards`] combines the shards' folders into exactly the folder the unsharded
//! sweep writes.
//!
//! `--resume` is refused: the reductions' state lives in memory, so a killed run starts again.
//! A stop ends the run at the next chunk with nothing written (the folder is left as it was).

use crate::backend::Rows;
use crate::io::{self, sidecar::Fallback};
use crate::reduce::{self, keep, Columns, KeptWriter, Reducer, State};
use crate::run::merge::{check_cover, shard_name};
use crate::run::sink::{Chunk, Finished, Resume, Sink};
use crate::run::Error;
use crate::sampling::ShardRecord;
use crate::spec::Spec;
use std::path::{Path, PathBuf};

/// The files a reduced sweep (or a shard of one) may write in its folder: the reductions', then
/// a shard's [`STATE`].
pub fn folder_files() -> impl Iterator<Item = &'static str> {
    reduce::files().chain([STATE])
}

/// A shard's saved state, in its folder.
pub const STATE: &str = "state.json";

/// What [`ShardState::format`] says.
const STATE_FORMAT: &str = "flapsweep reduced shard";

/// A shard's saved reductions and what made them: what [`merge_shards`] reads.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ShardState {
    /// [`STATE_FORMAT`].
    pub format: String,
    pub shard: ShardRecord,
    /// The spec's text and where it came from.
    pub spec: String,
    pub spec_source: String,
    /// What `reductions.json` records of the run.
    pub run: serde_json::Value,
    pub reductions: State,
}

/// Why `--resume` is refused with reductions.
pub fn resume_refused() -> String {
    format!(
        "--resume cannot continue a sweep with {}: the reductions are held in memory, not on \
         disk, so a killed run starts again (run it without --resume)",
        reduce::kind_flags()
    )
}

/// Checks the output folder of a reduced sweep before any work: not a file, and holding no
/// earlier reductions unless `force`.
pub fn check_folder(dir: &Path, force: bool) -> Result<(), Error> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Refused(format!(
            "--out {}: with {} the output is a folder (the reductions' files go in it), and this is a file",
            dir.display(),
            reduce::kind_flags()
        )));
    }
    if !force {
        if let Some(f) = folder_files().map(|f| dir.join(f)).find(|p| p.exists()) {
            return Err(Error::Refused(format!(
                "--out {}: holds {} of an earlier run; pass --force to replace it (it is left as it is)",
                dir.display(),
                f.display()
            )));
        }
    }
    Ok(())
}

/// A sweep's reductions, written into the folder `dir`.
pub struct ReduceSink<'a> {
    spec: &'a Spec,
    dir: PathBuf,
    pub reducer: Reducer,
    /// What `reductions.json` records of the run (backend, tolerance, …).
    record: serde_json::Value,
    /// The shard this run is (it saves its state instead of writing the reductions).
    shard: Option<ShardRecord>,
    lock: Option<io::OutputLock>,
    kept: Option<KeptWriter>,
    /// The files written, once finished.
    pub files: Vec<PathBuf>,
}

impl<'a> ReduceSink<'a> {
    /// `reducer` (compiled for `spec`) fed rows of `single` precision (f32), its files in `dir`.
    pub(crate) fn new(
        spec: &'a Spec,
        dir: &Path,
        mut reducer: Reducer,
        single: bool,
        record: serde_json::Value,
        shard: Option<ShardRecord>,
    ) -> ReduceSink<'a> {
        reducer.single = single;
        ReduceSink {
            spec,
            dir: dir.to_path_buf(),
            reducer,
            record,
            shard,
            lock: None,
            kept: None,
            files: Vec::new(),
        }
    }

    fn abandon_kept(&mut self) {
        if let Some(k) = self.kept.take() {
            k.abandon();
        }
    }
}

impl Sink for ReduceSink<'_> {
    fn begin(&mut self) -> Result<Resume, Error> {
        let dir = &self.dir;
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Output(format!("--out {}: {e}", dir.display())))?;
        self.lock = Some(io::OutputLock::acquire(dir)?);
        Ok(Resume::Fresh)
    }

    fn create(&mut self) -> Result<(), Error> {
        if self.reducer.keep.is_some() {
            let k = KeptWriter::create(&self.dir, &self.reducer.columns, self.reducer.single)?;
            self.kept = Some(k);
        }
        Ok(())
    }

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        match chunk.rows {
            Rows::F32(v) => self.reducer.feed_f32(chunk.first, v),
            Rows::F64(v) => self.reducer.feed(chunk.first, v),
        }
        if let Some(k) = &mut self.kept {
            if let Err(e) = k.write(&self.reducer.take_kept()) {
                self.abandon_kept();
                return Err(e.into());
            }
        }
        Ok(())
    }

    fn finish(&mut self, finished: &Finished) -> Result<(), Error> {
        if let Some(Fallback { reason, .. }) = &finished.fallback {
            self.record["fallback_to_cpu"] = reason.clone().into();
        }
        if let Some(k) = self.kept.take() {
            self.files.push(k.finish()?);
        }
        match &self.shard {
            Some(shard) => {
                let state = ShardState {
                    format: STATE_FORMAT.into(),
                    shard: shard.clone(),
                    spec: self.spec.text.clone(),
                    spec_source: self.spec.source.clone(),
                    run: self.record.clone(),
                    reductions: self.reducer.state(),
                };
                let p = self.dir.join(STATE);
                let json = io::json_pretty(&serde_json::to_value(&state).expect("plain data"));
                io::write_atomic(&p, json.as_bytes())
                    .map_err(|e| Error::Output(format!("writing {}: {e}", p.display())))?;
                self.files.push(p);
            }
            None => {
                let written = self
                    .reducer
                    .write(self.spec, &self.dir, self.record.clone())?;
                self.files.extend(written);
            }
        }
        // With --force: no file of an earlier run is left beside this run's.
        for f in folder_files() {
            let p = self.dir.join(f);
            if !self.files.contains(&p) {
                let _ = std::fs::remove_file(p);
            }
        }
        Ok(())
    }

    fn stopped(&mut self) -> u64 {
        self.abandon_kept();
        0
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        self.abandon_kept();
        Error::Interrupted {
            cause,
            kept: "; no reductions were written".into(),
        }
    }
}

/// What [`merge_shards`] did.
#[derive(Clone, Debug)]
pub struct Merged {
    pub shards: usize,
    /// Combinations of the whole sweep.
    pub rows: u64,
    pub files: Vec<PathBuf>,
}

/// A shard's folder, read.
struct Part {
    dir: PathBuf,
    state: ShardState,
}

impl Part {
    fn read(dir: &Path) -> Result<Part, Error> {
        let p = dir.join(STATE);
        let text = std::fs::read_to_string(&p).map_err(|e| {
            Error::Refused(format!(
                "{}: not a reduced shard's folder ({}: {e}; `sweep --shard I/N` with reductions writes one)",
                dir.display(),
                p.display()
            ))
        })?;
        let state: ShardState = serde_json::from_str(&text)
            .map_err(|e| Error::Refused(format!("{}: {e}", p.display())))?;
        if state.format != STATE_FORMAT {
            return Err(Error::Refused(format!(
                "{}: \"format\" is {:?}, not {STATE_FORMAT:?}",
                p.display(),
                state.format
            )));
        }
        Ok(Part {
            dir: dir.to_path_buf(),
            state,
        })
    }

    fn name(&self) -> String {
        shard_name(&self.dir, &self.state.shard)
    }

    /// The run record, less what one shard may have alone (its fallback to the CPU).
    fn run(&self) -> serde_json::Value {
        let mut run = self.state.run.clone();
        if let Some(o) = run.as_object_mut() {
            o.remove("fallback_to_cpu");
        }
        run
    }
}

/// Refuses folders that are not the shards of one reduced sweep, each exactly once.
fn check(parts: &[Part]) -> Result<(), Error> {
    let first = &parts[0];
    let (a, s0) = (&first.state, &first.state.shard);
    for p in &parts[1..] {
        let (b, s) = (&p.state, &p.state.shard);
        let what = if b.spec != a.spec || s.spec_hash != s0.spec_hash {
            Some("specs")
        } else if s.count != s0.count || s.total != s0.total {
            Some("shard counts or sweep sizes")
        } else if b.reductions.request != a.reductions.request
            || b.reductions.columns != a.reductions.columns
        {
            Some("reductions")
        } else if p.run() != first.run() {
            Some("backends")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(Error::Refused(format!(
                "{} and {} are not shards of one sweep: their {what} differ",
                first.name(),
                p.name()
            )));
        }
    }
    let cover: Vec<_> = parts
        .iter()
        .map(|p| (&p.state.shard, p.dir.as_path()))
        .collect();
    check_cover(&cover, "folders")
}

/// Merges the shards' folders `inputs` into `out`, which then holds exactly the files the
/// unsharded sweep writes (the kept rows joined in index order, the reductions merged
/// exactly); `force` replaces earlier reductions there. Nothing is written unless every shard
/// is there, once, of one sweep.
pub fn merge_shards(out: &Path, inputs: &[PathBuf], force: bool) -> Result<Merged, Error> {
    if inputs.is_empty() {
        return Err(Error::Refused("merge: no shard folders given".into()));
    }
    let mut parts = inputs
        .iter()
        .map(|d| Part::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    check(&parts)?;
    parts.sort_by_key(|p| p.state.shard.index);
    check_folder(out, force)?;
    let first = &parts[0].state;
    let source = Path::new(&first.spec_source);
    let spec_dir = source.parent().unwrap_or(Path::new("."));
    let spec = Spec::parse(&first.spec, &first.spec_source, spec_dir)
        .map_err(|e| Error::Refused(format!("merge: the shards' spec no longer reads: {e}")))?;
    let request: crate::reduce::Request = serde_json::from_value(first.reductions.request.clone())
        .map_err(|e| Error::Refused(format!("{}: the request: {e}", parts[0].dir.display())))?;
    let mut run = first.run.clone();
    if let Some(reason) = parts
        .iter()
        .find_map(|p| p.state.run.get("fallback_to_cpu"))
    {
        run["fallback_to_cpu"] = reason.clone();
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Error::Output(format!("--out {}: {e}", out.display())))?;
    let _lock = io::OutputLock::acquire(out)?;
    let mut files = Vec::new();
    if request.keep.is_some() {
        files.push(join_kept(out, &spec, first.reductions.single, &parts)?);
    }
    let states = parts.iter().map(|p| p.state.reductions.clone());
    files.extend(crate::reduce::write_merged(
        &spec, &request, states, out, run,
    )?);
    for f in folder_files() {
        let p = out.join(f);
        if !files.contains(&p) {
            let _ = std::fs::remove_file(p);
        }
    }
    Ok(Merged {
        shards: parts.len(),
        rows: parts[0].state.shard.total,
        files,
    })
}

/// `kept.csv` of the whole sweep: the header, then every shard's rows in order
/// ([`KeptWriter`], renamed into place when whole).
fn join_kept(out: &Path, spec: &Spec, single: bool, parts: &[Part]) -> Result<PathBuf, Error> {
    use std::io::BufRead;
    let mut w = KeptWriter::create(out, &Columns::of(spec), single)?;
    let joined = parts.iter().try_for_each(|p| {
        let f = p.dir.join(keep::FILE);
        let unreadable = |e: std::io::Error| Error::Refused(format!("{}: {e}", f.display()));
        let mut r = std::io::BufReader::new(std::fs::File::open(&f).map_err(unreadable)?);
        r.read_until(b'\n', &mut Vec::new()).map_err(unreadable)?; // its header
        w.append(&mut r).map_err(Error::from)
    });
    match joined {
        Ok(()) => Ok(w.finish()?),
        Err(e) => {
            w.abandon();
            Err(e)
        }
    }
}
