//! The rows reduced as they stream ([`crate::reduce`]): no dense map is written, only the
//! reductions, into a folder (`kept.csv`, `top.csv`, `pareto.csv`, `summary.json` and
//! `reductions.json`). Memory is bounded by one chunk and the reductions' state.
//!
//! `--resume` is refused: the reductions' state lives in memory, so a killed run starts again.
//! A stop ends the run at the next chunk with nothing written (the folder is left as it was).

use crate::backend::Rows;
use crate::io::{self, sidecar::Fallback};
use crate::reduce::{KeptWriter, Reducer};
use crate::run::sink::{Chunk, Finished, Resume, Sink};
use crate::run::Error;
use crate::spec::Spec;
use std::path::{Path, PathBuf};

/// The files a reduced sweep may write in its folder.
pub const FILES: [&str; 5] = [
    "kept.csv",
    "top.csv",
    "pareto.csv",
    "summary.json",
    "reductions.json",
];

/// Why `--resume` is refused with reductions.
pub const RESUME_REFUSED: &str = "--resume cannot continue a sweep with --keep, --top, --pareto \
or --summary: the reductions are held in memory, not on disk, so a killed run starts again \
(run it without --resume)";

/// Checks the output folder of a reduced sweep before any work: not a file, and holding no
/// earlier reductions unless `force`.
pub fn check_folder(dir: &Path, force: bool) -> Result<(), Error> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Refused(format!(
            "--out {}: with --keep, --top, --pareto or --summary the output is a folder (the reductions' files go in it), and this is a file",
            dir.display()
        )));
    }
    if !force {
        if let Some(f) = FILES.iter().map(|f| dir.join(f)).find(|p| p.exists()) {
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
    ) -> ReduceSink<'a> {
        reducer.single = single;
        ReduceSink {
            spec,
            dir: dir.to_path_buf(),
            reducer,
            record,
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
        let written = self
            .reducer
            .write(self.spec, &self.dir, self.record.clone())?;
        self.files.extend(written);
        // With --force: no file of an earlier run is left beside this run's.
        for f in FILES {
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
