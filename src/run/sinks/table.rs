//! The rows as a table: an NPY file (with its JSON sidecar) or a CSV file.
//!
//! The rows stream to a temporary file (`.map.npy.partial`), synced after every chunk, while a
//! manifest beside it ([`manifest`]) records how many rows are durable, so `--resume` continues a
//! killed run where it stopped (and finds a complete output of the same spec and backend
//! complete). Only when every row is written is the pair committed (`TableWriter::finish`): the
//! sidecar, with the rows' checksum, first, then the rows; the manifest, which records the
//! checksum of the durable rows too, goes last, so that a run cut short anywhere in the commit
//! is completed by `--resume`.
//! A special target (a device such as `/dev/full`, a pipe) is written straight to, with no
//! partial file, manifest or sidecar. One process at a time writes an output ([`io::lock`]).

use crate::backend::Backend;
use crate::io::sidecar::{Sidecar, ToleranceRecord};
use crate::io::{self, TableWriter};
use crate::run::manifest::{self, Found, Manifest};
use crate::run::sink::{Chunk, Finished, Progress, Resume, Sink};
use crate::run::Error;
use crate::sampling::ShardRecord;
use crate::spec::Spec;
use std::path::{Path, PathBuf};

/// An I/O error while writing `out`, with what to do about a full disk.
fn write_error(out: &Path, e: &std::io::Error, resumable: bool) -> Error {
    let full = crate::io::is_disk_full(e);
    let again = if resumable {
        "; the rows done so far are kept: `--resume` continues from there"
    } else {
        ""
    };
    Error::Output(if full {
        format!(
            "writing {}: no space left on the device (os error 28); free some space and run again{again}",
            out.display()
        )
    } else {
        format!("writing {}: {e}{again}", out.display())
    })
}

/// An NPY or CSV output of a sweep (or of one shard of it).
pub struct TableSink<'a> {
    spec: &'a Spec,
    out: PathBuf,
    force: bool,
    resume: bool,
    /// The shard this run writes (`None`: the whole sweep).
    shard: Option<ShardRecord>,
    tolerance: Option<ToleranceRecord>,
    /// Rows of this output (the shard's, or the whole sweep's).
    total: u64,
    /// What `--resume` compares: the spec, the backend, the columns, the output.
    fingerprint: String,
    backend: &'a dyn Backend,
    lock: Option<io::OutputLock>,
    /// Set by `begin` when a partial run is continued.
    partial: Option<Manifest>,
    writer: Option<TableWriter>,
    /// An injected failure of the commit (the tests' fault plans).
    commit_fault: Option<io::CommitFault>,
}

impl<'a> TableSink<'a> {
    /// The output `out` (`.npy` or `.csv`, or a special file) of `total` rows of `spec` on
    /// `backend`; made by a plan, which has checked the target (unless it is to be resumed).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        spec: &'a Spec,
        backend: &'a dyn Backend,
        out: &Path,
        total: u64,
        shard: Option<ShardRecord>,
        force: bool,
        resume: bool,
        tolerance: Option<ToleranceRecord>,
    ) -> TableSink<'a> {
        TableSink {
            spec,
            out: out.to_path_buf(),
            force,
            resume,
            shard,
            tolerance,
            total,
            fingerprint: manifest::fingerprint(spec, backend, out),
            backend,
            lock: None,
            partial: None,
            writer: None,
            commit_fault: None,
        }
    }

    /// Injects a failure into the commit (`--test-faults commit-fault=N`).
    pub(crate) fn with_commit_fault(mut self, fault: Option<io::CommitFault>) -> Self {
        self.commit_fault = fault;
        self
    }

    fn manifest_file(&self) -> PathBuf {
        manifest::manifest_path(&self.out)
    }

    /// Rows kept so far (synced after every chunk).
    fn saved(&self) -> u64 {
        self.writer.as_ref().map_or(0, TableWriter::rows_written)
    }
}

impl Sink for TableSink<'_> {
    fn begin(&mut self) -> Result<Resume, Error> {
        // One writer per output, before anything is read or written.
        if !io::is_special(&self.out) {
            self.lock = Some(io::OutputLock::acquire(&self.out)?);
        }
        if !self.resume {
            return Ok(Resume::Fresh);
        }
        let found = manifest::find(self.spec, self.backend, &self.out, self.shard.as_ref())?;
        Ok(match found {
            Found::Nothing => Resume::Fresh,
            Found::Complete => Resume::Complete,
            Found::Partial(m) => {
                let resume = m.resume();
                self.partial = Some(m);
                resume
            }
        })
    }

    fn create(&mut self) -> Result<(), Error> {
        let (names, units) = io::columns(self.spec);
        let dtype = self.backend.dtype();
        let writer = match self.partial.take() {
            Some(m) => TableWriter::resume(
                &self.out,
                &names,
                &units,
                self.total,
                dtype,
                m.rows_done,
                m.bytes_done,
                m.rows_checksum.as_deref(),
            )
            .map_err(|e| {
                Error::Output(format!("--resume: cannot reopen the partial output: {e}"))
            })?,
            None => {
                // Checked before the run when it was not asked to resume.
                if self.resume {
                    io::check_target(&self.out, self.force)?;
                }
                let w = TableWriter::create(&self.out, &names, &units, self.total, dtype)
                    .map_err(|e| Error::Output(format!("--out {}: {e}", self.out.display())))?;
                // A manifest of an older killed run would now describe the wrong partial file.
                if !w.is_direct() {
                    let _ = std::fs::remove_file(self.manifest_file());
                }
                w
            }
        };
        let mut writer = writer;
        writer.set_commit_fault(self.commit_fault);
        self.writer = Some(writer);
        Ok(())
    }

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        let w = self.writer.as_mut().expect("created");
        let direct = w.is_direct();
        if let Err(e) = chunk.rows.write(w).and_then(|_| w.sync()) {
            if direct {
                self.writer.take().expect("created").abandon();
            }
            return Err(write_error(&self.out, &e, !direct));
        }
        Ok(())
    }

    fn checkpoint(&mut self, progress: &Progress) -> Result<(), Error> {
        let w = self.writer.as_ref().expect("created");
        if w.is_direct() {
            return Ok(());
        }
        let io_err = |e: std::io::Error| write_error(&self.out, &e, true);
        let bytes_done = std::fs::metadata(w.temp_path()).map_err(io_err)?.len();
        let mut m = Manifest::new(&self.fingerprint, progress.rows_done, bytes_done, progress);
        m.rows_checksum = Some(w.checksum());
        m.write(&self.manifest_file()).map_err(io_err)
    }

    fn finish(&mut self, finished: &Finished) -> Result<(), Error> {
        let mut side = Sidecar::new(
            self.spec,
            finished.backend.clone(),
            finished.dtype,
            finished.fallback.clone(),
            self.tolerance.clone(),
        );
        if let Some(r) = self.shard.clone() {
            side = side.for_shard(r);
        }
        let w = self.writer.take().expect("created");
        let direct = w.is_direct();
        if !direct {
            side.rows_checksum = Some(w.checksum());
        }
        w.finish(&side.to_json())
            .map_err(|e| write_error(&self.out, &e, !direct))?;
        if !direct {
            let _ = std::fs::remove_file(self.manifest_file());
        }
        Ok(())
    }

    fn stopped(&mut self) -> u64 {
        let saved = self.saved();
        if saved == 0 {
            // Nothing durable: leave nothing behind.
            if let Some(w) = self.writer.take() {
                w.abandon();
            }
        }
        saved
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        let saved = self.saved();
        let w = self.writer.take().expect("created");
        let kept = if saved == 0 || w.is_direct() {
            // Nothing durable: leave nothing behind.
            w.abandon();
            "; no rows were saved".to_string()
        } else {
            let mut w = w;
            let _ = w.sync();
            format!(
                ". {saved} of {} rows are saved; `--resume` continues from there",
                self.total
            )
        };
        Error::Interrupted { cause, kept }
    }
}
