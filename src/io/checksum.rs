//! The content checksum of a table's rows: XXH3-128 of the bytes after the header (an NPY
//! file's raw little-endian rows, a CSV file's lines after its header line), written as
//! `xxh3-128:` and 32 hex digits. The sidecar records it (`rows_checksum`), the manifest of a
//! partial output records it for the durable rows, and every reader of a table checks it
//! ([`check_table`]): `table`, `merge` (each shard), `--resume` and `flapsweep verify`.
//!
//! XXH3 finds accidental damage (a flipped bit, a truncated or swapped file, rows of another
//! run), at memory speed; it is not a cryptographic hash, and does not stand against someone who
//! rewrites both the rows and the sidecar.

use super::{csv, npy_header, npy_len, Dtype, Error, Format, Sidecar};
use std::fs::File;
use std::io::Read;
use std::path::Path;
use xxhash_rust::xxh3::Xxh3;

/// The checksum's name, the prefix of its text.
pub const ALGORITHM: &str = "xxh3-128";

/// A running checksum of rows.
#[derive(Clone, Default)]
pub struct RowHash(Xxh3);

impl RowHash {
    pub fn new() -> RowHash {
        RowHash::default()
    }
    pub fn update(&mut self, bytes: &[u8]) {
        self.0.update(bytes);
    }
    /// `xxh3-128:` and the digest of the bytes so far, in hex.
    pub fn text(&self) -> String {
        format!("{ALGORITHM}:{:032x}", self.0.digest128())
    }
}

/// The checksum text of `bytes`.
pub fn of(bytes: &[u8]) -> String {
    let mut h = RowHash::new();
    h.update(bytes);
    h.text()
}

/// What [`check_table`] found: a table of the sidecar's rows, whose checksum agrees with the
/// sidecar's (`checked`), or that has no checksum recorded (written before checksums were).
#[derive(Clone, Debug, PartialEq)]
pub struct Checked {
    pub rows: u64,
    pub bytes: u64,
    pub checksum: String,
    /// False when the sidecar records no checksum (nothing to compare with).
    pub checked: bool,
}

/// The bytes of `file` from the current position on, through `hash`; with `lines`, also counts
/// the lines (an unfinished last line among them).
fn hash_rest(
    file: &mut File,
    hash: &mut RowHash,
    lines_too: bool,
    path: &Path,
) -> Result<(u64, u64), Error> {
    let mut buf = vec![0u8; 1 << 20];
    let (mut bytes, mut lines) = (0u64, 0u64);
    let mut last = b'\n';
    loop {
        let k = file.read(&mut buf).map_err(|e| Error::os(path, e))?;
        if k == 0 {
            break;
        }
        hash.update(&buf[..k]);
        if lines_too {
            lines += buf[..k].iter().filter(|&&b| b == b'\n').count() as u64;
        }
        last = buf[k - 1];
        bytes += k as u64;
    }
    if lines_too && bytes > 0 && last != b'\n' {
        // An unfinished last line counts as a line, so that a cut CSV is refused.
        lines += 1;
    }
    Ok((bytes, lines))
}

/// Checks that the table `path` (NPY or CSV, by its extension) is what its sidecar `side`
/// describes: the header the writer makes of the sidecar's element type, rows and columns,
/// exactly the sidecar's rows, and the rows' checksum where the sidecar records one. Reads the
/// file once; an f4 file beside an f8 sidecar, a cut or a lengthened file and a flipped byte
/// are each refused, naming the file.
pub fn check_table(path: &Path, side: &Sidecar) -> Result<Checked, Error> {
    let format = Format::from_path(path)?;
    let bad = |why: String| Error::format(path, why);
    let mut file = File::open(path).map_err(|e| Error::os(path, e))?;
    let header = match format {
        Format::Npy => {
            let dtype = Dtype::from_descr(&side.dtype).ok_or_else(|| {
                bad(format!(
                    "its sidecar's dtype {:?} is not <f4 or <f8",
                    side.dtype
                ))
            })?;
            let len = file.metadata().map_err(|e| Error::os(path, e))?.len();
            let expect = npy_len(dtype, side.rows, side.columns.len());
            if len != expect {
                return Err(bad(format!(
                    "{len} bytes, but its sidecar's {} rows × {} columns of {} make {expect}: the file is cut, lengthened or of another run",
                    side.rows,
                    side.columns.len(),
                    side.dtype
                )));
            }
            npy_header(dtype, side.rows, side.columns.len())
        }
        Format::Csv => {
            let names: Vec<String> = side.columns.iter().map(|c| c.name.clone()).collect();
            let units: Vec<String> = side.columns.iter().map(|c| c.unit.clone()).collect();
            csv::header(&names, &units).map_err(|e| Error::os(path, e))?
        }
    };
    let mut head = vec![0u8; header.len()];
    if file.read_exact(&mut head).is_err() || head != header {
        return Err(bad(format!(
            "its header is not the one its sidecar's element type ({}), rows and columns make: the file and the sidecar are of different runs",
            side.dtype
        )));
    }
    let mut hash = RowHash::new();
    let (bytes, lines) = hash_rest(&mut file, &mut hash, format == Format::Csv, path)?;
    if format == Format::Csv && lines != side.rows {
        return Err(bad(format!(
            "{lines} rows, but its sidecar says {}: the file is cut, lengthened or of another run",
            side.rows
        )));
    }
    let checksum = hash.text();
    let checked = match &side.rows_checksum {
        Some(want) if *want != checksum => {
            return Err(bad(format!(
                "its rows' checksum is {checksum}, but its sidecar records {want}: the file is damaged, or a sweep's commit was cut short (then `sweep --resume` completes it)"
            )))
        }
        Some(_) => true,
        None => false,
    };
    Ok(Checked {
        rows: side.rows,
        bytes: header.len() as u64 + bytes,
        checksum,
        checked,
    })
}

/// The checksum of the bytes `start..end` of `file` (the durable rows of a partial file), and
/// the number of newlines among them.
pub fn hash_range(
    file: &mut File,
    start: u64,
    end: u64,
    path: &Path,
) -> Result<(RowHash, u64), Error> {
    use std::io::{Seek, SeekFrom};
    file.seek(SeekFrom::Start(start))
        .map_err(|e| Error::os(path, e))?;
    let mut hash = RowHash::new();
    let mut limited = (&mut *file).take(end - start);
    let mut buf = vec![0u8; 1 << 20];
    let mut lines = 0u64;
    loop {
        let k = limited.read(&mut buf).map_err(|e| Error::os(path, e))?;
        if k == 0 {
            break;
        }
        hash.update(&buf[..k]);
        lines += buf[..k].iter().filter(|&&b| b == b'\n').count() as u64;
    }
    Ok((hash, lines))
}

/// What [`verify`] found at an output.
#[derive(Clone, Debug, PartialEq)]
pub enum Verified {
    /// An NPY or CSV table that its sidecar describes ([`check_table`]).
    Table(Checked),
    /// A complete Zarr store whose every chunk was read back (each zstd frame's checksum
    /// checked as it is decoded): `shards` 0 for an unsharded store.
    Zarr { rows: u64, shards: u64 },
}

/// `flapsweep verify`: checks a sweep's output against its own records without trusting
/// either: an NPY or CSV table against its sidecar (header, rows, checksum), a Zarr store for
/// completeness (`zarr::verify`) and every chunk's contents (each decoded, which checks the
/// chunk's checksum).
pub fn verify(path: &Path) -> Result<Verified, Error> {
    if super::zarr::is_store(path) {
        let v = super::zarr::verify(path)?;
        super::zarr::read_columns(path)?;
        return Ok(Verified::Zarr {
            rows: v.rows,
            shards: v.shards,
        });
    }
    let side = Sidecar::read(&super::sidecar_path(path))?;
    Ok(Verified::Table(check_table(path, &side)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text is the algorithm and 32 hex digits, and a running hash equals the whole one.
    #[test]
    fn a_running_checksum_is_the_checksum_of_the_whole() {
        let bytes: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let whole = of(&bytes);
        assert!(
            whole.starts_with("xxh3-128:") && whole.len() == 9 + 32,
            "{whole}"
        );
        let mut h = RowHash::new();
        for part in bytes.chunks(4093) {
            h.update(part);
        }
        assert_eq!(h.text(), whole);
        let mut flipped = bytes.clone();
        flipped[54_321] ^= 1;
        assert_ne!(of(&flipped), whole);
    }
}
