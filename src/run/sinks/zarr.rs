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
//! there, and the chunk files the shards' rows are in. Rows are held until their chunk of the
//! store is whole; at each checkpoint the rows of the chunk not yet whole are appended to a
//! side file (`shards/I-of-N.pending`, or `pending.rows` in the unsharded temporary folder), so
//! that a stop keeps them as the NPY path keeps its rows.
//!
//! The store's lock (`io::OutputLock` on the store) excludes an unsharded sweep and shard tasks
//! from each other: an unsharded run holds it throughout, and holds every shard's lock found in
//! `shards/` (refused while a shard runs); a shard task holds it only while it takes its own
//! shard's lock (waiting a moment for a shard doing the same), so that shards run together but
//! not beside an unsharded run. While shards are missing, the root group carries the
//! `incomplete` attribute; the shard that completes the store, or `flapsweep merge --out
//! NAME.zarr`, removes it.

use crate::backend::{Backend, Rows};
use crate::core::model::QUANTITIES;
use crate::core::row::RowLayout;
use crate::io::sidecar::{Fallback, Sidecar, ToleranceRecord};
use crate::io::zarr::{self, Grid, Store, Values, Variable};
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
    /// Rows of `pending` in the pending file (which holds rows from `flushed` on when
    /// `file_first == Some(flushed)`).
    saved: u64,
    file_first: Option<u64>,
}

/// Bytes before the rows of a pending file: the first row's combination index and the values
/// per row, as little-endian u64.
const PENDING_HEAD: u64 = 16;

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
            saved: 0,
            file_first: None,
        }
    }

    fn files(&self) -> (PathBuf, PathBuf, PathBuf) {
        shard_files(&self.work, self.shard.as_ref().map(|(s, _)| *s))
    }

    /// The file of the rows held for the chunk not yet whole.
    fn pending_file(&self) -> PathBuf {
        match &self.shard {
            Some((s, _)) => self
                .work
                .join("shards")
                .join(format!("{}-of-{}.pending", s.index, s.count)),
            None => self.work.join("pending.rows"),
        }
    }

    /// Appends the rows of `pending` not yet in the pending file (rewriting it when it holds
    /// rows of an earlier chunk), durably; removes it when no row is pending.
    fn save_pending(&mut self) -> std::io::Result<()> {
        use std::io::Write;
        let path = self.pending_file();
        let len = self.pending.len() as u64;
        if len == 0 {
            self.file_first = None;
            self.saved = 0;
            return match fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
                _ => Ok(()),
            };
        }
        let fresh = self.file_first != Some(self.flushed) || self.saved > len;
        let mut f = fs::OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(fresh)
            .open(&path)?;
        let from = if fresh {
            let mut head = self.flushed.to_le_bytes().to_vec();
            head.extend_from_slice(&(self.pending.width() as u64).to_le_bytes());
            f.write_all(&head)?;
            0
        } else {
            let keep = PENDING_HEAD + self.saved * self.pending.row_bytes() as u64;
            f.set_len(keep)?;
            use std::io::Seek;
            f.seek(std::io::SeekFrom::Start(keep))?;
            self.saved as usize
        };
        f.write_all(&self.pending.row_major(from))?;
        f.sync_data()?;
        self.file_first = Some(self.flushed);
        self.saved = len;
        Ok(())
    }

    /// Reads back the `rows` pending rows from `first` on; false (nothing read) when the file
    /// does not hold them.
    fn load_pending(&mut self, first: u64, rows: u64) -> bool {
        let path = self.pending_file();
        let Ok(bytes) = fs::read(&path) else {
            return false;
        };
        let row = self.pending.row_bytes() as u64;
        let word = |i: usize| {
            bytes
                .get(i * 8..i * 8 + 8)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
        };
        if word(0) != Some(first)
            || word(1) != Some(self.pending.width() as u64)
            || (bytes.len() as u64) < PENDING_HEAD + rows * row
        {
            return false;
        }
        let body = &bytes[PENDING_HEAD as usize..(PENDING_HEAD + rows * row) as usize];
        self.pending.push_row_major(body);
        self.file_first = Some(first);
        self.saved = rows;
        true
    }

    /// The first combination of the chunk that combination `at` is in (`at` itself at a chunk
    /// boundary or the end).
    fn chunk_start(&self, at: u64) -> u64 {
        let g = &self.grid;
        let (mut lo, mut hi) = (0, g.chunks());
        // The last chunk starting at or before `at`.
        while hi - lo > 1 {
            let m = lo + (hi - lo) / 2;
            if g.rows(m).start <= at {
                lo = m;
            } else {
                hi = m;
            }
        }
        g.rows(lo).start.min(at)
    }

    /// The first chunk of `chunks` this sink's rows are in that is missing from the store at
    /// `root` ([`zarr::missing_chunk`]).
    fn missing_chunk(&self, root: &Path) -> Result<Option<String>, Error> {
        let side = self.sidecar(None);
        let (Some(a), Some(b)) = (
            self.grid.chunk_starting_at(self.range.start),
            self.grid.chunk_starting_at(self.range.end),
        ) else {
            return Ok(None);
        };
        Ok(zarr::missing_chunk(root, &self.grid, &side, a..b)?)
    }

    /// The locks of an unsharded run into an existing store: every shard's found in
    /// `shards/` (so that no shard task writes into the store that this run replaces).
    fn lock_shards(&mut self) -> Result<(), Error> {
        let dir = self.out.join("shards");
        let Ok(entries) = fs::read_dir(&dir) else {
            return Ok(());
        };
        let mut stems: Vec<String> = entries
            .flatten()
            .filter_map(|e| shard_stem(&e.file_name().to_string_lossy()))
            .collect();
        stems.sort();
        stems.dedup();
        for stem in stems {
            let lock = io::OutputLock::acquire(&dir.join(&stem)).map_err(|e| {
                Error::Refused(format!(
                    "--out {}: shard {stem} is being written into the store ({e}); wait for it, or cancel it, before replacing the store",
                    self.out.display()
                ))
            })?;
            self.locks.push(lock);
        }
        Ok(())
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
        let root_attrs = zarr::root_attributes(&self.sidecar(None).to_json(), true);
        store.create(&self.vars, root_attrs)?;
        let root = zarr::attributes(&self.work)?;
        let side = zarr::sidecar_json(&root).unwrap_or_default();
        let hash = side["spec"].as_str().map(spec_hash);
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
        let Ok(side) = zarr::sidecar_json(&attrs)
            .and_then(|v| serde_json::from_value::<Sidecar>(v).map_err(|e| e.to_string()))
        else {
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
                // The store's lock while taking the shard's: refused while an unsharded run
                // holds it; another shard holds it only for a moment.
                let store_lock = lock_briefly_held(&out)?;
                self.locks.push(lock(&lock_at)?);
                drop(store_lock);
                self.store = Some(self.open_store()?);
            }
            None => {
                self.locks.push(lock(&out)?);
                self.lock_shards()?;
            }
        }
        let progress: Option<Manifest> = fs::read_to_string(&progress_file)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let done_before = match self.shard {
            Some(_) => record_file.exists(),
            None => self.complete_store(),
        };
        if self.resume && done_before {
            // Complete by its records: and by its chunks?
            if let Some(m) = self.missing_chunk(&out)? {
                return Err(Error::Refused(format!(
                    "--resume: {} is recorded complete, but {m}; run without --resume (with --force) to write it again",
                    match &self.shard {
                        Some((s, _)) => format!("shard {} of {} of {}", s.index, s.count, out.display()),
                        None => out.display().to_string(),
                    }
                )));
            }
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
                // Whole chunks up to the chunk of the last durable row, that chunk's rows from
                // the pending file (or, if it does not hold them, again).
                let at = self.range.start + m.rows_done;
                let first = self.chunk_start(at).max(self.range.start);
                self.flushed = first;
                let rows = if at > first && self.load_pending(first, at - first) {
                    at
                } else {
                    first
                };
                return Ok(match m.resume() {
                    Resume::At { fallback, .. } => Resume::At {
                        rows: rows - self.range.start,
                        fallback,
                    },
                    other => other,
                });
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
                let _ = fs::remove_file(self.pending_file());
                // The store is not complete while this shard runs again.
                if let Ok(mut attrs) = zarr::attributes(&out) {
                    if attrs.get(zarr::INCOMPLETE).is_none() {
                        attrs[zarr::INCOMPLETE] = zarr::layout::INCOMPLETE_TEXT.into();
                        Store::open_existing(&out)?.set_attributes(attrs)?;
                    }
                }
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
        let wrote = std::mem::take(&mut self.wrote);
        if !wrote && self.saved == self.pending.len() as u64 {
            return Ok(());
        }
        // The rows of the chunk not yet whole first, then the manifest that counts them.
        self.save_pending().map_err(|e| {
            Error::Output(format!("writing {}: {e}", self.pending_file().display()))
        })?;
        let (_, progress_file, _) = self.files();
        let rows_done = self.flushed - self.range.start + self.saved;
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
                let _ = fs::remove_file(self.pending_file());
                // The shard that completes the store removes its `incomplete` marker.
                if zarr::verify(&self.out).is_ok() {
                    zarr::mark_complete(&self.out)?;
                }
            }
            None => {
                let store = self.store.take().expect("created");
                store.set_attributes(zarr::root_attributes(&side.to_json(), false))?;
                let _ = fs::remove_file(&progress_file);
                let _ = fs::remove_file(self.pending_file());
                drop(store);
                replace_dir(&self.work, &self.out).map_err(fail)?;
            }
        }
        Ok(())
    }

    fn stopped(&mut self) -> u64 {
        self.flushed - self.range.start + self.saved
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        Error::Interrupted {
            cause,
            kept: format!(
                ". {} rows of {} are saved; `--resume` continues from there",
                self.flushed - self.range.start + self.saved,
                self.out.display()
            ),
        }
    }
}

/// `3-of-8` from a name in a store's `shards/` (`3-of-8.json`, `.3-of-8.lock`, …).
fn shard_stem(name: &str) -> Option<String> {
    let name = name.trim_start_matches('.');
    let (i, rest) = name.split_once("-of-")?;
    let n: String = rest.chars().take_while(char::is_ascii_digit).collect();
    (!i.is_empty() && i.chars().all(|c| c.is_ascii_digit()) && !n.is_empty())
        .then(|| format!("{i}-of-{n}"))
}

/// The lock on the store `out`, taken by a shard task for a moment: retried for 5 s
/// while held (by another shard taking its own lock, which lets go at once), refused when it
/// stays held (an unsharded run replacing the store, or `merge`).
fn lock_briefly_held(out: &Path) -> Result<io::OutputLock, Error> {
    let t0 = std::time::Instant::now();
    loop {
        match io::OutputLock::acquire(out) {
            Ok(l) => return Ok(l),
            Err(e @ io::Error::Locked { .. }) => {
                if t0.elapsed() > std::time::Duration::from_secs(5) {
                    return Err(Error::Refused(format!(
                        "{e}: an unsharded sweep (or a merge) holds the whole store; a shard does not write beside it"
                    )));
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => return Err(Error::Io(e)),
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

    /// Rows held.
    fn len(&self) -> usize {
        self.valid.len()
    }

    /// Values per row in a pending file: the quantities, then the flag (0 or 1).
    fn width(&self) -> usize {
        self.f32.len().max(self.f64.len()) + 1
    }

    fn row_bytes(&self) -> usize {
        self.width() * self.dtype.size()
    }

    /// Rows `from..` as a pending file holds them: row after row, each value little-endian in
    /// the element type, the flag last.
    fn row_major(&self, from: usize) -> Vec<u8> {
        let mut out = Vec::with_capacity((self.len() - from) * self.row_bytes());
        for r in from..self.len() {
            let flag: f64 = if self.valid[r] { 1.0 } else { 0.0 };
            match self.dtype {
                Dtype::F32 => {
                    self.f32.iter().for_each(|c| out.extend(c[r].to_le_bytes()));
                    out.extend((flag as f32).to_le_bytes());
                }
                Dtype::F64 => {
                    self.f64.iter().for_each(|c| out.extend(c[r].to_le_bytes()));
                    out.extend(flag.to_le_bytes());
                }
            }
        }
        out
    }

    /// Appends rows read back from a pending file ([`Pending::row_major`]).
    fn push_row_major(&mut self, bytes: &[u8]) {
        let size = self.dtype.size();
        for row in bytes.chunks_exact(self.row_bytes()) {
            let mut values = row.chunks_exact(size);
            let n_q = self.width() - 1;
            for c in 0..n_q {
                let v = values.next().expect("a whole row");
                match self.dtype {
                    Dtype::F32 => self.f32[c].push(f32::from_le_bytes(v.try_into().unwrap())),
                    Dtype::F64 => self.f64[c].push(f64::from_le_bytes(v.try_into().unwrap())),
                }
            }
            let flag = values.next().expect("a whole row");
            self.valid.push(flag.iter().any(|&b| b != 0));
        }
    }

    fn drop_front(&mut self, len: usize) {
        self.f32.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.f64.iter_mut().for_each(|c| drop(c.drain(..len)));
        self.valid.drain(..len);
    }
}
