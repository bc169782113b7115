//! The rows of a grid sweep as a Zarr v3 store ([`crate::io::zarr`]): one array per quantity and
//! the `valid` flag over the axes, a coordinate array per axis.
//!
//! Unsharded, the store is built in a temporary folder beside the target (`.map.zarr.partial`)
//! and renamed into place when whole. A shard (`--shard I/N`) writes its own chunks of the one
//! store in place, under a lock of its own (`shards/.I-of-N.lock`), so every shard of a sweep
//! runs at once into the same store; the shards' slices are whole chunks
//! (`io::zarr::shard_range`). The store's metadata is created once, by whichever shard comes
//! first (`Store::create`); each shard records its progress (`shards/I-of-N.progress.json`, for
//! `--resume`) and, when done, its completion record (`shards/I-of-N.json`: its sidecar, with
//! the shard's range and the spec hash). `io::zarr::verify` checks that every shard's record is
//! there. Rows are held until their chunk of the store is whole.

use crate::backend::{Backend, Rows};
use crate::core::model::QUANTITIES;
use crate::core::row::RowLayout;
use crate::io::sidecar::{Fallback, Sidecar, ToleranceRecord};
use crate::io::zarr::{self, Grid, Store, Values, Variable, SIDECAR_KEY};
use crate::io::{self, Dtype};
use crate::run::manifest::{self, Manifest};
use crate::run::sink::{Chunk, Finished, Progress, Resume, Sink};
use crate::run::Error;
use crate::sampling::shard::spec_hash;
use crate::sampling::{Shard, ShardRecord};
use crate::spec::Spec;
use rayon::prelude::*;
use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A sweep's (or one shard's) Zarr store.
pub struct ZarrSink<'a> {
    spec: &'a Spec,
    backend: &'a dyn Backend,
    out: PathBuf,
    /// Where the store is built: `out` for a shard, a temporary folder beside it otherwise.
    work: PathBuf,
    grid: Grid,
    vars: Vec<Variable>,
    range: Range<u64>,
    shard: Option<(Shard, ShardRecord)>,
    force: bool,
    resume: bool,
    tolerance: Option<ToleranceRecord>,
    fingerprint: String,
    locks: Vec<io::OutputLock>,
    store: Option<Store>,
    /// Rows from `flushed` (a chunk boundary) on are held until their chunk is whole.
    flushed: u64,
    pending: Pending,
    /// A chunk of the store was written since the last checkpoint.
    wrote: bool,
}

/// The files of shard `s` in `store`: (completion record, progress record, lock path); the
/// whole sweep (`None`) has only a progress record.
fn shard_files(store: &Path, s: Option<Shard>) -> (PathBuf, PathBuf, PathBuf) {
    match s {
        Some(s) => {
            let dir = store.join("shards");
            let stem = format!("{}-of-{}", s.index, s.count);
            (
                dir.join(format!("{stem}.json")),
                dir.join(format!("{stem}.progress.json")),
                dir.join(stem),
            )
        }
        None => (
            PathBuf::new(),
            store.join("progress.json"),
            store.to_path_buf(),
        ),
    }
}

impl<'a> ZarrSink<'a> {
    /// The store `out` of `spec` on `backend`, laid out as `grid`/`vars` (`io::zarr::layout`),
    /// holding combinations `range` (a shard's whole chunks, or all).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        spec: &'a Spec,
        backend: &'a dyn Backend,
        out: &Path,
        (grid, vars): (Grid, Vec<Variable>),
        range: Range<u64>,
        shard: Option<Shard>,
        force: bool,
        resume: bool,
        tolerance: Option<ToleranceRecord>,
    ) -> ZarrSink<'a> {
        let total = grid.total();
        let shard = shard.map(|s| (s, s.record_of(&spec.text, total, range.clone())));
        // Unsharded: build beside, rename at the end. A shard: write in place.
        let work = match shard {
            Some(_) => out.to_path_buf(),
            None => io::temp_path(&io::resolve(out)),
        };
        ZarrSink {
            spec,
            backend,
            out: out.to_path_buf(),
            work,
            grid,
            vars,
            flushed: range.start,
            range,
            shard,
            force,
            resume,
            tolerance,
            fingerprint: manifest::fingerprint(spec, backend, out),
            locks: Vec::new(),
            store: None,
            pending: Pending::new(QUANTITIES.len(), backend.dtype()),
            wrote: false,
        }
    }

    fn files(&self) -> (PathBuf, PathBuf, PathBuf) {
        shard_files(&self.work, self.shard.as_ref().map(|(s, _)| *s))
    }

    /// The sidecar the store's root group carries (and a shard's completion record).
    fn sidecar(&self, fallback: Option<Fallback>) -> Sidecar {
        Sidecar::new(
            self.spec,
            self.backend.info(),
            self.backend.dtype(),
            fallback,
            self.tolerance.clone(),
        )
    }

    /// The store's metadata, created where absent and checked where present: a shard's before
    /// anything of it is touched, the whole sweep's in its fresh temporary folder.
    fn open_store(&self) -> Result<Store, Error> {
        let store = Store::open(&self.work)?;
        let root_attrs = serde_json::json!({ SIDECAR_KEY: self.sidecar(None).to_json() });
        store.create(&self.vars, root_attrs)?;
        let root = zarr::attributes(&self.work)?;
        let hash = root[SIDECAR_KEY]["spec"].as_str().map(spec_hash);
        if hash.as_deref() != Some(&spec_hash(&self.spec.text)[..]) {
            return Err(Error::Refused(format!(
                "--out {}: the store holds another spec's sweep; remove it (or write to another) to start over",
                self.out.display()
            )));
        }
        Ok(store)
    }

    /// True when `out` is a complete unsharded store of this spec and backend.
    fn complete_store(&self) -> bool {
        let Ok(attrs) = zarr::attributes(&self.out) else {
            return false;
        };
        let Ok(side) = serde_json::from_value::<Sidecar>(attrs[SIDECAR_KEY].clone()) else {
            return false;
        };
        !self.out.join("progress.json").exists()
            && !self.out.join("shards").exists()
            && side.spec == self.spec.text
            && side.backend.short_name() == self.backend.short_name()
            && side.dtype == self.backend.dtype().descr()
    }

    /// Writes every chunk of the store that the rows so far make whole.
    fn flush_whole_chunks(&mut self, upto: u64) -> Result<(), Error> {
        let grid = &self.grid;
        let store = self.store.as_ref().expect("created");
        let n_q = QUANTITIES.len();
        let mut k = grid
            .chunk_starting_at(self.flushed)
            .expect("a shard starts on a chunk boundary");
        while k < grid.chunks() && grid.rows(k).end <= upto {
            let len = (grid.rows(k).end - self.flushed) as usize;
            let region = grid.region(k);
            let pending = &self.pending;
            // The arrays' chunks compress and write in parallel.
            self.vars[..=n_q]
                .par_iter()
                .enumerate()
                .try_for_each(|(i, v)| store.write_chunk(v, &region, pending.values(i, len)))?;
            self.pending.drop_front(len);
            self.flushed += len as u64;
            k += 1;
            self.wrote = true;
        }
        Ok(())
    }
}

impl Sink for ZarrSink<'_> {
    fn begin(&mut self) -> Result<Resume, Error> {
        let out = self.out.clone();
        if out.exists() && !out.is_dir() {
            return Err(Error::Refused(format!(
                "--out {}: exists and is not a folder (a Zarr store is one)",
                out.display()
            )));
        }
        let (record_file, progress_file, lock_at) = self.files();
        let lock = |p: &Path| io::OutputLock::acquire(p).map_err(Error::Io);
        match self.shard {
            Some(_) => {
                fs::create_dir_all(out.join("shards"))
                    .map_err(|e| Error::Output(format!("--out {}: {e}", out.display())))?;
                self.locks.push(lock(&lock_at)?);
                self.store = Some(self.open_store()?);
            }
            None => self.locks.push(lock(&out)?),
        }
        let progress: Option<Manifest> = fs::read_to_string(&progress_file)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let done_before = match self.shard {
            Some(_) => record_file.exists(),
            None => self.complete_store(),
        };
        if self.resume && done_before {
            if let Some((_, r)) = &self.shard {
                let side = Sidecar::read(&record_file)?;
                if side.shard.as_ref() != Some(r)
                    || side.backend.short_name() != self.backend.short_name()
                {
                    return Err(Error::Refused(format!(
                        "--resume: {} records a different spec, backend or shard; run without --resume (with --force) to redo the shard",
                        record_file.display()
                    )));
                }
            }
            return Ok(Resume::Complete);
        }
        match (&progress, self.resume) {
            (Some(m), true) if m.fingerprint == self.fingerprint => {
                self.flushed = self.range.start + m.rows_done;
                return Ok(m.resume());
            }
            (Some(_), true) => {
                return Err(Error::Refused(format!(
                    "--resume: the partial output in {} was made by a different spec, backend or output; run without --resume (with --force) to start over",
                    self.work.display()
                )))
            }
            _ => {}
        }
        let started = done_before || progress.is_some();
        match &self.shard {
            Some((_, r)) => {
                if started && !self.force {
                    return Err(Error::Refused(format!(
                        "--out {}: shard {} has been run into it already; pass --resume to continue it or --force to redo it",
                        out.display(),
                        r.index
                    )));
                }
                let _ = fs::remove_file(&record_file);
                let _ = fs::remove_file(&progress_file);
            }
            None => {
                if out.exists() && !self.force {
                    return Err(Error::Refused(format!(
                        "--out {}: exists; pass --force to replace it (it is left as it is)",
                        out.display()
                    )));
                }
                let _ = fs::remove_dir_all(&self.work);
            }
        }
        Ok(Resume::Fresh)
    }

    fn create(&mut self) -> Result<(), Error> {
        if self.store.is_none() {
            self.store = Some(self.open_store()?);
        }
        let store = self.store.as_ref().expect("opened");
        // The coordinates (each shard writes the same values).
        let n_q = QUANTITIES.len();
        for (a, v) in self.spec.axes.iter().zip(&self.vars[n_q + 1..]) {
            let all = 0..a.values.len() as u64;
            store.write_chunk(v, std::slice::from_ref(&all), Values::F64(&a.values))?;
        }
        Ok(())
    }

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        let layout = self.spec.layout();
        self.pending.push(chunk.rows, layout);
        let upto = chunk.first + (chunk.rows.len() / layout.width()) as u64;
        self.flush_whole_chunks(upto)
    }

    fn checkpoint(&mut self, progress: &Progress) -> Result<(), Error> {
        if !std::mem::take(&mut self.wrote) {
            return Ok(());
        }
        let (_, progress_file, _) = self.files();
        let rows_done = self.flushed - self.range.start;
        Manifest::new(&self.fingerprint, rows_done, 0, progress)
            .write(&progress_file)
            .map_err(|e| Error::Output(format!("writing {}: {e}", progress_file.display())))
    }

    fn finish(&mut self, finished: &Finished) -> Result<(), Error> {
        let side = self.sidecar(finished.fallback.clone());
        let fail =
            |e: std::io::Error| Error::Output(format!("writing {}: {e}", self.out.display()));
        let (record_file, progress_file, _) = self.files();
        match &self.shard {
            Some((_, r)) => {
                let side = side.for_shard(r.clone());
                io::write_atomic(
                    &record_file,
                    serde_json::to_string_pretty(&side.to_json())
                        .unwrap()
                        .as_bytes(),
                )
                .map_err(fail)?;
                let _ = fs::remove_file(&progress_file);
            }
            None => {
                let store = self.store.take().expect("created");
                store.set_attributes(serde_json::json!({ SIDECAR_KEY: side.to_json() }))?;
                let _ = fs::remove_file(&progress_file);
                drop(store);
                replace_dir(&self.work, &self.out).map_err(fail)?;
            }
        }
        Ok(())
    }

    fn stopped(&mut self) -> u64 {
        self.flushed - self.range.start
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        Error::Interrupted {
            cause,
            kept: format!(
                ". {} rows of {} are saved; `--resume` continues from there",
                self.flushed - self.range.start,
                self.out.display()
            ),
        }
    }
}

/// Renames the folder `from` to `to`, replacing a store there (moved aside first, then removed).
fn replace_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    let to = io::resolve(to);
    if to.exists() {
        let name = to.file_name().unwrap_or_default().to_string_lossy();
        let old = to.with_file_name(format!(".{name}.old"));
        let _ = fs::remove_dir_all(&old);
        fs::rename(&to, &old)?;
        fs::rename(from, &to)?;
        fs::remove_dir_all(&old)
    } else {
        fs::rename(from, &to)
    }
}

/// Rows waiting for their chunk to be whole, one column per quantity array and the flag.
struct Pending {
    f32: Vec<Vec<f32>>,
    f64: Vec<Vec<f64>>,
    valid: Vec<bool>,
    dtype: Dtype,
}

impl Pending {
    fn new(n_q: usize, dtype: Dtype) -> Pending {
        let cols = |on: bool| if on { n_q } else { 0 };
        Pending {
            f32: vec![Vec::new(); cols(dtype == Dtype::F32)],
            f64: vec![Vec::new(); cols(dtype == Dtype::F64)],
            valid: Vec::new(),
            dtype,
        }
    }

    /// Appends whole rows of `layout`.
    fn push(&mut self, rows: &Rows, layout: RowLayout) {
        match rows {
            Rows::F32(v) => self.push_rows(v, layout),
            Rows::F64(v) => self.push_rows(v, layout),
        }
    }

    fn push_rows<T: Copy + Into<f64>>(&mut self, rows: &[T], layout: RowLayout)
    where
        f64: From<T>,
    {
        for row in rows.chunks_exact(layout.width()) {
            for (c, x) in row[layout.quantities()].iter().enumerate() {
                let x = f64::from(*x);
                match self.dtype {
                    Dtype::F32 => self.f32[c].push(x as f32),
                    Dtype::F64 => self.f64[c].push(x),
                }
            }
            self.valid.push(layout.is_valid(row));
        }
    }

    /// The first `len` values of array `i` (the quantities, then the flag).
    fn values(&self, i: usize, len: usize) -> Values<'_> {
        match (self.dtype, i == self.f32.len().max(self.f64.len())) {
            (_, true) => Values::Bool(&self.valid[..len]),
            (Dtype::F32, false) => Values::F32(&self.f32[i][..len]),
            (Dtype::F64, false) => Values::F64(&self.f64[i][..len]),
        }
    }

    fn drop_front(&mut self, len: usize) {
        self.f32.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.f64.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.valid.drain(..len);
    }
}
