//! Output files: NPY arrays ([`npy`]) and CSV tables ([`csv`]), one row per combination, each
//! with a JSON sidecar.
//!
//! Files are written to a temporary name in the target folder (opened only as a new file of
//! this user's, never through a link: [`atomic`]) and committed only when complete
//! ([`TableWriter::finish`]): the sidecar, which records the rows' checksum ([`checksum`]), is
//! renamed into place first, then the rows. A reader checks the rows against the sidecar's
//! checksum, so it sees the old pair, the new pair, or (between the two renames) a pair it
//! refuses, which `--resume` completes; never a map beside the wrong sidecar.

pub(crate) mod atomic;
pub mod checksum;
pub(crate) mod csv;
mod error;
pub(crate) mod lock;
mod npy;
pub mod sidecar;
pub mod zarr;

pub use atomic::{
    check_output, check_target, create_new, is_special, open_own, resolve, sync_dir, temp_path,
    write_atomic,
};
pub use checksum::{check_table, Checked, RowHash};
pub use error::{is_disk_full, Error};
pub use lock::OutputLock;
pub use npy::{npy_header, npy_len, read_npy};
pub use sidecar::{columns, Sidecar};

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The element type of an NPY file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    F32,
    F64,
}

impl Dtype {
    pub fn descr(self) -> &'static str {
        match self {
            Dtype::F32 => "<f4",
            Dtype::F64 => "<f8",
        }
    }
    /// The element type an NPY `descr` (a sidecar's `dtype`) names.
    pub fn from_descr(descr: &str) -> Option<Dtype> {
        [Dtype::F32, Dtype::F64]
            .into_iter()
            .find(|d| d.descr() == descr)
    }
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F64 => 8,
        }
    }
}

/// The file format, from the output path's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Npy,
    Csv,
}

impl Format {
    /// The format from the extension; a special file (a device, a pipe) without one gets NPY.
    pub fn from_path(path: &Path) -> Result<Format, Error> {
        let ext = path.extension().and_then(|e| e.to_str());
        if ext.is_none() && is_special(path) {
            return Ok(Format::Npy);
        }
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("npy") => Ok(Format::Npy),
            Some("csv") => Ok(Format::Csv),
            _ => Err(Error::Invalid(format!(
                "--out {}: the file name must end in .npy or .csv (or .zarr, a Zarr store of a grid sweep)",
                path.display()
            ))),
        }
    }
}

/// The sidecar's path: `map.npy` → `map.json`, beside the file the path names (through a
/// symbolic link, the target's own sidecar).
pub fn sidecar_path(path: &Path) -> PathBuf {
    resolve(path).with_extension("json")
}

/// Writes the sidecar of `table` (pretty-printed JSON, through a temporary file). One writer for
/// every table, so that equal sidecars are equal bytes (`flapsweep merge` relies on it).
pub fn write_sidecar(table: &Path, sidecar: &serde_json::Value) -> io::Result<()> {
    write_atomic(&sidecar_path(table), json_pretty(sidecar).as_bytes())
}

/// `v` with the keys of every object in sorted order.
pub fn sorted(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            Value::Object(
                keys.into_iter()
                    .map(|k| (k.clone(), sorted(&m[k])))
                    .collect(),
            )
        }
        Value::Array(a) => Value::Array(a.iter().map(sorted).collect()),
        other => other.clone(),
    }
}

/// Pretty-printed JSON with every object's keys sorted, whether or not serde_json keeps
/// insertion order (its `preserve_order` feature, which `zarrs` turns on for the whole build):
/// the files and answers we write stay the same bytes.
pub fn json_pretty(v: &serde_json::Value) -> String {
    serde_json::to_string_pretty(&sorted(v)).expect("a JSON value prints")
}

/// An OS error on `path` that the caller names: shown as the OS message alone.
fn unnamed(path: &Path, source: std::io::Error) -> Error {
    Error::Os {
        path: path.to_path_buf(),
        context: None,
        source,
    }
}

/// A table being written: rows of `cols` numbers, streamed to a temporary file.
pub struct TableWriter {
    path: PathBuf,
    temp: PathBuf,
    format: Format,
    dtype: Dtype,
    cols: usize,
    rows_expected: u64,
    rows_written: u64,
    header_len: u64,
    out: BufWriter<File>,
    line: String,
    /// Element conversions, before they are written and hashed.
    scratch: Vec<u8>,
    /// The checksum of the rows written so far ([`checksum`]).
    hash: RowHash,
    /// Written straight to a special file ([`is_special`]): no temporary file, no sidecar.
    direct: bool,
    /// An injected failure of the commit (the tests' `--test-faults commit-fault=N`).
    commit_fault: Option<CommitFault>,
}

/// A failure injected into [`TableWriter::finish`] at step `step`: 1, writing the sidecar
/// (nothing renamed); 2, after the sidecar's rename, before the rows' rename; 3, after both
/// renames (before the caller removes its manifest). As a full disk (`ENOSPC`), or, with `kill`,
/// as a `SIGKILL` of the process.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommitFault {
    pub step: u64,
    pub kill: bool,
}

impl CommitFault {
    /// Fails (or dies) here when this is the step.
    pub fn at(fault: Option<CommitFault>, step: u64) -> io::Result<()> {
        match fault {
            Some(f) if f.step == step && f.kill => {
                // SAFETY: kill(2) on this process; it does not return.
                unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
                unreachable!("SIGKILL returned")
            }
            Some(f) if f.step == step => Err(io::Error::from_raw_os_error(libc::ENOSPC)),
            _ => Ok(()),
        }
    }
}

impl TableWriter {
    /// Starts a table of `rows` rows with the given column names, in the format of the path's
    /// extension. For CSV, `units` go in the header as `name [unit]`. An OS error is shown
    /// without the path: the caller names it.
    pub fn create(
        path: &Path,
        names: &[String],
        units: &[String],
        rows: u64,
        dtype: Dtype,
    ) -> Result<TableWriter, Error> {
        let format = Format::from_path(path)?;
        TableWriter::create_as(path, format, names, units, rows, dtype)
            .map_err(|source| unnamed(path, source))
    }

    /// [`TableWriter::create`] in a given format, whatever the path's extension.
    pub fn create_as(
        path: &Path,
        format: Format,
        names: &[String],
        units: &[String],
        rows: u64,
        dtype: Dtype,
    ) -> io::Result<TableWriter> {
        let direct = is_special(path);
        let temp = if direct {
            path.to_path_buf()
        } else {
            temp_path(&resolve(path))
        };
        let file = if direct {
            // Never create, truncate or rename anything beside a device or pipe.
            OpenOptions::new().write(true).open(&temp)?
        } else {
            create_new(&temp)?
        };
        let mut out = BufWriter::with_capacity(1 << 20, file);
        let header = match format {
            Format::Npy => npy_header(dtype, rows, names.len()),
            Format::Csv => csv::header(names, units)?,
        };
        out.write_all(&header)?;
        Ok(TableWriter {
            path: path.to_path_buf(),
            temp,
            format,
            dtype,
            cols: names.len(),
            rows_expected: rows,
            rows_written: 0,
            header_len: header.len() as u64,
            out,
            line: String::new(),
            scratch: Vec::new(),
            hash: RowHash::new(),
            direct,
            commit_fault: None,
        })
    }

    /// Reopens a partial file to continue after `rows_done` complete rows, which end at byte
    /// `bytes_done` (for `--resume`); anything after that is cut off. The durable part is
    /// checked against what the manifest says of it: its header (the one [`TableWriter::create`]
    /// writes of `names` and `units`), its length, for CSV its line count, and the checksum of
    /// its rows where the manifest records one (`checksum`). An OS error is shown without the
    /// path: the caller names it.
    #[allow(clippy::too_many_arguments)]
    pub fn resume(
        path: &Path,
        names: &[String],
        units: &[String],
        rows: u64,
        dtype: Dtype,
        rows_done: u64,
        bytes_done: u64,
        checksum: Option<&str>,
    ) -> Result<TableWriter, Error> {
        let cols = names.len();
        let format = Format::from_path(path)?;
        if is_special(path) {
            return Err(Error::Invalid(
                "a device or pipe cannot be resumed: it has no partial file".into(),
            ));
        }
        let temp = temp_path(&resolve(path));
        let header = match format {
            Format::Npy => npy_header(dtype, rows, cols),
            Format::Csv => csv::header(names, units).map_err(|e| unnamed(&temp, e))?,
        };
        let header_len = header.len() as u64;
        let layout = |why: &str| {
            Error::Invalid(format!(
                "the manifest does not match the partial file ({why}); run without --resume (with --force) to start over"
            ))
        };
        if rows_done > rows || bytes_done < header_len {
            return Err(layout("more rows than the output has, or no header"));
        }
        if format == Format::Npy
            && bytes_done != header_len + rows_done * (cols * dtype.size()) as u64
        {
            return Err(layout("its byte count is not the rows' size"));
        }
        let os = |source| unnamed(&temp, source);
        let mut file = open_own(&temp).map_err(os)?;
        if file.metadata().map_err(os)?.len() < bytes_done {
            return Err(Error::Invalid(
                "the partial file is shorter than its manifest says".into(),
            ));
        }
        let mut head = vec![0u8; header.len()];
        file.read_exact(&mut head).map_err(os)?;
        if head != header {
            return Err(layout("its header is not this sweep's"));
        }
        let (hash, lines) = checksum::hash_range(&mut file, header_len, bytes_done, &temp)?;
        if format == Format::Csv && lines != rows_done {
            return Err(layout(&format!(
                "{lines} complete rows where it says {rows_done}"
            )));
        }
        if let Some(want) = checksum {
            if hash.text() != want {
                return Err(Error::Invalid(format!(
                    "the durable rows' checksum is {}, but the manifest records {want}: the partial file was changed or damaged; run without --resume (with --force) to start over",
                    hash.text()
                )));
            }
        }
        file.set_len(bytes_done).map_err(os)?;
        file.seek(SeekFrom::Start(bytes_done)).map_err(os)?;
        Ok(TableWriter {
            path: path.to_path_buf(),
            temp,
            format,
            dtype,
            cols,
            rows_expected: rows,
            rows_written: rows_done,
            header_len,
            out: BufWriter::with_capacity(1 << 20, file),
            line: String::new(),
            scratch: Vec::new(),
            hash,
            direct: false,
            commit_fault: None,
        })
    }

    /// The checksum of the rows written so far ([`checksum`]).
    pub fn checksum(&self) -> String {
        self.hash.text()
    }

    /// Injects a failure into [`TableWriter::finish`] (the tests' fault plans).
    pub fn set_commit_fault(&mut self, fault: Option<CommitFault>) {
        self.commit_fault = fault;
    }

    pub fn rows_written(&self) -> u64 {
        self.rows_written
    }
    pub fn header_len(&self) -> u64 {
        self.header_len
    }
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }
    /// True when writing straight to a special file (no partial file, sidecar or manifest).
    pub fn is_direct(&self) -> bool {
        self.direct
    }

    /// Appends whole rows (`data.len()` a multiple of the column count).
    pub fn write_f32(&mut self, data: &[f32]) -> io::Result<()> {
        debug_assert_eq!(data.len() % self.cols, 0);
        match (self.format, self.dtype) {
            (Format::Npy, Dtype::F32) => self.raw(bytemuck::cast_slice(data))?,
            (Format::Npy, Dtype::F64) => {
                let mut b = std::mem::take(&mut self.scratch);
                b.clear();
                b.extend(data.iter().flat_map(|v| (*v as f64).to_le_bytes()));
                let r = self.raw(&b);
                self.scratch = b;
                r?
            }
            (Format::Csv, _) => {
                for row in data.chunks_exact(self.cols) {
                    self.csv_row(row.iter().map(|v| *v as f64), true)?;
                }
            }
        }
        self.rows_written += (data.len() / self.cols) as u64;
        Ok(())
    }

    /// Appends whole rows of f64.
    pub fn write_f64(&mut self, data: &[f64]) -> io::Result<()> {
        debug_assert_eq!(data.len() % self.cols, 0);
        match (self.format, self.dtype) {
            (Format::Npy, Dtype::F64) => self.raw(bytemuck::cast_slice(data))?,
            (Format::Npy, Dtype::F32) => {
                let mut b = std::mem::take(&mut self.scratch);
                b.clear();
                b.extend(data.iter().flat_map(|v| (*v as f32).to_le_bytes()));
                let r = self.raw(&b);
                self.scratch = b;
                r?
            }
            (Format::Csv, _) => {
                for row in data.chunks_exact(self.cols) {
                    self.csv_row(row.iter().copied(), false)?;
                }
            }
        }
        self.rows_written += (data.len() / self.cols) as u64;
        Ok(())
    }

    /// Row bytes, written and hashed.
    fn raw(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.hash.update(bytes);
        self.out.write_all(bytes)
    }

    /// One CSV line ([`csv::row_line`]).
    fn csv_row(&mut self, row: impl Iterator<Item = f64>, single: bool) -> io::Result<()> {
        csv::row_line(&mut self.line, row, single);
        self.hash.update(self.line.as_bytes());
        self.out.write_all(self.line.as_bytes())
    }

    /// Flushes the data to disk (for the resume manifest: rows counted there are durable).
    /// On a special file only the flush counts (devices and pipes need not support fsync).
    pub fn sync(&mut self) -> io::Result<()> {
        self.out.flush()?;
        if self.direct {
            return Ok(());
        }
        self.out.get_ref().sync_data()
    }

    /// Completes the table: checks the row count and syncs the rows, then commits the pair.
    /// First the sidecar is written through its temporary file and renamed into place — the
    /// commit point; it records the rows' checksum where the caller put it in (`rows_checksum`,
    /// [`TableWriter::checksum`]) — then the rows are renamed into place and the folder synced.
    /// A failure before the commit point leaves the old pair; one between the two renames
    /// leaves the new sidecar beside the old rows, which readers refuse by the checksum and the
    /// partial file to finish from (`--resume`). A special file is only flushed: it gets no
    /// sidecar.
    pub fn finish(mut self, sidecar: &serde_json::Value) -> io::Result<()> {
        if self.rows_written != self.rows_expected {
            return Err(io::Error::other(format!(
                "internal error: {} rows written of {} expected; {} left as it was",
                self.rows_written,
                self.rows_expected,
                self.path.display()
            )));
        }
        self.out.flush()?;
        if self.direct {
            return Ok(());
        }
        self.out.get_ref().sync_all()?;
        drop(self.out);
        // Through a symbolic link: replace the file it points to, keep the link, and write
        // the target's own sidecar.
        let real = resolve(&self.path);
        CommitFault::at(self.commit_fault, 1)?;
        write_sidecar(&real, sidecar)?;
        CommitFault::at(self.commit_fault, 2)?;
        fs::rename(&self.temp, &real)?;
        sync_dir(&atomic_parent(&real))?;
        CommitFault::at(self.commit_fault, 3)
    }

    /// Gives up: removes the temporary file (never the special file written straight to).
    pub fn abandon(self) {
        let temp = self.temp.clone();
        let direct = self.direct;
        // Dropping a BufWriter flushes it; a failed flush is of no interest here.
        let (file, _) = self.out.into_parts();
        drop(file);
        if !direct {
            let _ = fs::remove_file(temp);
        }
    }
}

/// The folder a file is in (`.` for a bare name).
fn atomic_parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
