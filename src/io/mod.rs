//! Output files: NPY arrays ([`npy`]) and CSV tables ([`csv`]), one row per combination, each
//! with a JSON sidecar.
//!
//! Files are written to a temporary name in the target folder and renamed into place only when
//! complete, the sidecar last ([`atomic`]), so a crash never leaves a half-written file under the
//! real name and the previous file (if any) stays intact until the new one is whole.

pub(crate) mod atomic;
pub(crate) mod csv;
mod error;
pub(crate) mod lock;
mod npy;
pub mod sidecar;
pub mod zarr;

pub use atomic::{check_target, is_special, resolve, temp_path, write_atomic};
pub use error::{is_disk_full, Error};
pub use lock::OutputLock;
pub use npy::{npy_header, npy_len, read_npy};
pub use sidecar::{columns, Sidecar};

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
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

/// The sidecar's path: `map.npy` → `map.json`.
pub fn sidecar_path(path: &Path) -> PathBuf {
    path.with_extension("json")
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
    /// Written straight to a special file ([`is_special`]): no temporary file, no sidecar.
    direct: bool,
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
            OpenOptions::new()
                .write(true)
                .create(true)
                .truncate(true)
                .open(&temp)?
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
            direct,
        })
    }

    /// Reopens a partial file to continue after `rows_done` complete rows, which end at byte
    /// `bytes_done` (for `--resume`); anything after that is cut off. An OS error is shown
    /// without the path: the caller names it.
    pub fn resume(
        path: &Path,
        cols: usize,
        rows: u64,
        dtype: Dtype,
        rows_done: u64,
        bytes_done: u64,
    ) -> Result<TableWriter, Error> {
        let format = Format::from_path(path)?;
        if is_special(path) {
            return Err(Error::Invalid(
                "a device or pipe cannot be resumed: it has no partial file".into(),
            ));
        }
        let temp = temp_path(&resolve(path));
        let header_len = match format {
            Format::Npy => npy_header(dtype, rows, cols).len() as u64,
            Format::Csv => 0,
        };
        if format == Format::Npy
            && bytes_done != header_len + rows_done * (cols * dtype.size()) as u64
        {
            return Err(Error::Invalid(
                "the manifest does not match the partial file's layout".into(),
            ));
        }
        let os = |source| unnamed(&temp, source);
        let mut file = OpenOptions::new().write(true).open(&temp).map_err(os)?;
        if file.metadata().map_err(os)?.len() < bytes_done {
            return Err(Error::Invalid(
                "the partial file is shorter than its manifest says".into(),
            ));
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
            direct: false,
        })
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
            (Format::Npy, Dtype::F32) => self.out.write_all(bytemuck::cast_slice(data))?,
            (Format::Npy, Dtype::F64) => {
                for v in data {
                    self.out.write_all(&(*v as f64).to_le_bytes())?;
                }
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
            (Format::Npy, Dtype::F64) => self.out.write_all(bytemuck::cast_slice(data))?,
            (Format::Npy, Dtype::F32) => {
                for v in data {
                    self.out.write_all(&(*v as f32).to_le_bytes())?;
                }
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

    /// One CSV line ([`csv::row_line`]).
    fn csv_row(&mut self, row: impl Iterator<Item = f64>, single: bool) -> io::Result<()> {
        csv::row_line(&mut self.line, row, single);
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

    /// Completes the table: checks the row count, syncs, renames into place, then writes the
    /// sidecar (itself through a temporary file). Nothing is renamed if anything fails. A special
    /// file is only flushed: it gets no sidecar.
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
        // Through a symbolic link: replace the file it points to, keep the link.
        fs::rename(&self.temp, resolve(&self.path))?;
        write_sidecar(&self.path, sidecar)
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
