//! NPY arrays (format 1.0 written, 1.0–3.0 read): 2-D, C order, little-endian f4 or f8.
//!
//! The header is written by hand (a dozen lines): it lets the rows stream to disk as raw
//! little-endian slices at disk speed, which an element-by-element writer cannot; `npyz` reads
//! the result back in the tests.

use super::{Dtype, Error};
use std::path::Path;

/// The NPY v1.0 header for a 2-D C-order array of `rows` × `cols`.
pub fn npy_header(dtype: Dtype, rows: u64, cols: usize) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': ({rows}, {cols}), }}",
        dtype.descr()
    );
    // magic (6) + version (2) + header length (2) + dict + padding + '\n' ≡ 0 mod 64.
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let mut h = Vec::with_capacity(unpadded + pad);
    h.extend_from_slice(b"\x93NUMPY\x01\x00");
    h.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.extend(std::iter::repeat_n(b' ', pad));
    h.push(b'\n');
    h
}

/// The size in bytes of the NPY file [`npy_header`] starts: header and rows.
pub fn npy_len(dtype: Dtype, rows: u64, cols: usize) -> u64 {
    npy_header(dtype, rows, cols).len() as u64 + rows * (cols * dtype.size()) as u64
}

/// Reads a 2-D little-endian f4/f8 C-order NPY file: (rows, cols, data as f64).
pub fn read_npy(path: &Path) -> Result<(usize, usize, Vec<f64>), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::os(path, e))?;
    let bad = |why: &str| Error::format(path, format!("not a flapsweep NPY file ({why})"));
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("no NPY magic"));
    }
    let (hlen, hstart) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(bad("unknown NPY version")),
    };
    if bytes.len() < hstart + hlen {
        return Err(bad("truncated header"));
    }
    let header = std::str::from_utf8(&bytes[hstart..hstart + hlen]).map_err(|_| bad("header"))?;
    let size = if header.contains("'<f4'") {
        4
    } else if header.contains("'<f8'") {
        8
    } else {
        return Err(bad("dtype is not <f4 or <f8"));
    };
    if !header.contains("'fortran_order': False") {
        return Err(bad("Fortran order"));
    }
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("no shape"))?;
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad("shape"))?;
    if dims.len() != 2 {
        return Err(bad("not a 2-D array"));
    }
    let (rows, cols) = (dims[0], dims[1]);
    let body = &bytes[hstart + hlen..];
    if body.len() != rows * cols * size {
        return Err(Error::format(
            path,
            format!(
                "{} data bytes, expected {rows} × {cols} × {size}: the file is truncated or damaged",
                body.len()
            ),
        ));
    }
    let data = if size == 4 {
        body.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
            .collect()
    } else {
        body.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    Ok((rows, cols, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_64_byte_aligned_and_parses() {
        for rows in [0u64, 1, 1_370_250, u32::MAX as u64 * 7] {
            for cols in [1usize, 19, 300] {
                let h = npy_header(Dtype::F32, rows, cols);
                assert_eq!(h.len() % 64, 0);
                assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
                let len = u16::from_le_bytes([h[8], h[9]]) as usize;
                assert_eq!(len + 10, h.len());
                assert_eq!(*h.last().unwrap(), b'\n');
            }
        }
    }

    /// What the writer's header announces, the reader finds: shape, dtype, the f64 values.
    #[test]
    fn a_written_header_and_rows_read_back() {
        let path = std::env::temp_dir().join(format!("flapsweep-npy-{}.npy", std::process::id()));
        let values = [1.5f64, -2.0, 3.25, 0.0, 1e-300, 7.0];
        let mut bytes = npy_header(Dtype::F64, 3, 2);
        for v in values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(&path, &bytes).unwrap();
        let got = read_npy(&path);
        let _ = std::fs::remove_file(&path);
        assert_eq!(got.unwrap(), (3, 2, values.to_vec()));
    }
}
