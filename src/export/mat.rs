//! A map as a MATLAB file: MAT v5 ("Level 5"), uncompressed, written by hand (the `matfile`
//! crate reads only). MATLAB's `load`, Octave and `scipy.io.loadmat` read it.
//!
//! The variables: one double array per quantity, shaped over the kept axes in their order
//! (`size(lift_mean) = [n1 n2 … nD]`, a column vector for one axis), one column vector per
//! axis (its nodes), `axes` (a cell row of the axis names, in `interpn`'s argument order),
//! `log_axes` (1 where the map interpolates in ln x: pass `log` of the nodes and the query to
//! `interpn` there), `units` (a struct: each axis's and quantity's unit), and `fixed`, `spec`,
//! `command` and `source` as char rows.
//!
//! MATLAB arrays are column-major (the first index fastest); the map's rows are C order (the
//! last axis fastest). So element (i1, …, iD) of an array, at linear index
//! i1 + n1·(i2 + n2·(…)), is the map's row Σ i_k·stride_k: the same axis order, the other
//! memory order.
//!
//! The format (MathWorks, "MAT-File Format"): a 128-byte header (116 bytes of text, 8 bytes of
//! subsystem offset, version 0x0100, the endian mark `IM`), then one data element per
//! variable. A data element is a tag (type, byte count: two u32) and its data, padded to 8
//! bytes. A variable is an `miMATRIX` element holding, in order, its array flags (class and
//! flags, `miUINT32`), dimensions (`miINT32`), name (`miINT8`) and then by class: the values
//! (double: `miDOUBLE`; char: `miUINT16` UTF-16 units), the elements (cell: one unnamed
//! `miMATRIX` each), or the field name length, the field names and one unnamed `miMATRIX` per
//! field (struct).

use super::{Error, Provenance, Selection};

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;

const MX_CELL: u32 = 1;
const MX_STRUCT: u32 = 2;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;

/// The names the file gives its own variables (a quantity or axis may not take them).
pub const RESERVED: [&str; 7] = [
    "axes", "log_axes", "units", "fixed", "spec", "command", "source",
];

/// A data element: tag and data, padded to a multiple of 8 bytes.
fn element(ty: u32, data: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(8 + data.len() + 7);
    v.extend_from_slice(&ty.to_le_bytes());
    v.extend_from_slice(&(data.len() as u32).to_le_bytes());
    v.extend_from_slice(data);
    while v.len() % 8 != 0 {
        v.push(0);
    }
    v
}

/// A variable (or a cell's or field's unnamed element, `name` empty).
fn matrix(class: u32, dims: &[usize], name: &str, body: &[u8]) -> Vec<u8> {
    let mut inner = element(
        MI_UINT32,
        &[class.to_le_bytes(), 0u32.to_le_bytes()].concat(),
    );
    let dims: Vec<u8> = dims
        .iter()
        .flat_map(|d| (*d as i32).to_le_bytes())
        .collect();
    inner.extend(element(MI_INT32, &dims));
    inner.extend(element(MI_INT8, name.as_bytes()));
    inner.extend_from_slice(body);
    element(MI_MATRIX, &inner)
}

/// A double array of `dims`, `values` in column-major order.
pub fn doubles(name: &str, dims: &[usize], values: &[f64]) -> Vec<u8> {
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    matrix(MX_DOUBLE, dims, name, &element(MI_DOUBLE, &data))
}

/// A char row.
pub fn chars(name: &str, text: &str) -> Vec<u8> {
    let units: Vec<u16> = text.encode_utf16().collect();
    let data: Vec<u8> = units.iter().flat_map(|u| u.to_le_bytes()).collect();
    matrix(MX_CHAR, &[1, units.len()], name, &element(MI_UINT16, &data))
}

/// A cell row of unnamed elements.
fn cell_row(name: &str, items: &[Vec<u8>]) -> Vec<u8> {
    matrix(MX_CELL, &[1, items.len()], name, &items.concat())
}

/// A 1×1 struct; each field is an unnamed element.
fn structure(name: &str, fields: &[(String, Vec<u8>)]) -> Vec<u8> {
    let len = fields.iter().map(|(n, _)| n.len()).max().unwrap_or(0) + 1;
    // The field name length, as a small data element (its 4 bytes inside the tag).
    let mut body = Vec::new();
    body.extend_from_slice(&((4u32 << 16) | MI_INT32).to_le_bytes());
    body.extend_from_slice(&(len as i32).to_le_bytes());
    let mut names = vec![0u8; len * fields.len()];
    for (i, (n, _)) in fields.iter().enumerate() {
        names[i * len..i * len + n.len()].copy_from_slice(n.as_bytes());
    }
    body.extend(element(MI_INT8, &names));
    for (_, f) in fields {
        body.extend_from_slice(f);
    }
    matrix(MX_STRUCT, &[1, 1], name, &body)
}

/// The 128-byte header.
fn header(text: &str) -> Vec<u8> {
    let mut h: Vec<u8> = text.bytes().take(116).collect();
    h.resize(116, b' ');
    h.extend_from_slice(&[0u8; 8]);
    h.extend_from_slice(&0x0100u16.to_le_bytes());
    h.extend_from_slice(b"IM");
    h
}

/// A MATLAB variable name: a letter, then letters, digits or `_`, at most 63.
fn check_name(n: &str) -> Result<(), Error> {
    if !super::is_c_identifier(n) || n.len() > 63 || RESERVED.contains(&n) {
        return Err(Error::Invalid(format!(
            "--format mat: `{n}` cannot be a MATLAB variable of its own (a letter, then letters, digits or _, at most 63, none of {})",
            RESERVED.join(", ")
        )));
    }
    Ok(())
}

/// The quantity `j` of the selection in column-major order over its axes.
pub fn column_major(sel: &Selection, j: usize) -> Vec<f64> {
    let dims = sel.dims();
    let strides = sel.strides();
    let q = sel.quantities.len();
    (0..sel.nodes())
        .map(|mut l| {
            let mut row = 0;
            for (n, s) in dims.iter().zip(&strides) {
                row += (l % n) * s;
                l /= n;
            }
            sel.values[row * q + j]
        })
        .collect()
}

/// The file's bytes.
pub fn write(sel: &Selection, prov: &Provenance) -> Result<Vec<u8>, Error> {
    for n in sel
        .axes
        .iter()
        .map(|a| &a.name)
        .chain(sel.quantities.iter().map(|(n, _)| n))
    {
        check_name(n)?;
    }
    let mut dims = sel.dims();
    if dims.len() == 1 {
        dims.push(1);
    }
    let mut out = header(&format!(
        "MATLAB 5.0 MAT-file, written by flapsweep {} (table export)",
        env!("CARGO_PKG_VERSION")
    ));
    for a in &sel.axes {
        out.extend(doubles(&a.name, &[a.values.len(), 1], &a.values));
    }
    for (j, (n, _)) in sel.quantities.iter().enumerate() {
        out.extend(doubles(n, &dims, &column_major(sel, j)));
    }
    let names: Vec<Vec<u8>> = sel.axes.iter().map(|a| chars("", &a.name)).collect();
    out.extend(cell_row("axes", &names));
    let logs: Vec<f64> = sel
        .axes
        .iter()
        .map(|a| f64::from(u8::from(a.log)))
        .collect();
    out.extend(doubles("log_axes", &[1, logs.len()], &logs));
    let units: Vec<(String, Vec<u8>)> = sel
        .axes
        .iter()
        .map(|a| (a.name.clone(), chars("", &a.unit)))
        .chain(
            sel.quantities
                .iter()
                .map(|(n, u)| (n.clone(), chars("", u))),
        )
        .collect();
    out.extend(structure("units", &units));
    out.extend(chars("fixed", &sel.describe_fixed()));
    out.extend(chars("spec", &prov.spec));
    out.extend(chars("command", &prov.command));
    out.extend(chars(
        "source",
        &format!(
            "flapsweep {} table export of {} (computed by the {} backend)",
            env!("CARGO_PKG_VERSION"),
            prov.map,
            prov.backend
        ),
    ));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every element is padded to 8 bytes and its tag counts the unpadded data.
    #[test]
    fn elements_are_tagged_and_padded() {
        let e = element(MI_INT8, b"abc");
        assert_eq!(e.len(), 16);
        assert_eq!(&e[..8], &[1, 0, 0, 0, 3, 0, 0, 0]);
        assert_eq!(&e[8..11], b"abc");
        let h = header("MATLAB 5.0 MAT-file");
        assert_eq!(h.len(), 128);
        assert_eq!(&h[124..], &[0x00, 0x01, b'I', b'M']);
    }

    /// A double array: flags, dims, name, then the values (MATLAB's layout of `x = [1 2]`).
    #[test]
    fn a_double_array_has_matlabs_layout() {
        let m = doubles("x", &[1, 2], &[1.0, 2.0]);
        let u32s = |b: &[u8]| u32::from_le_bytes(b.try_into().unwrap());
        assert_eq!(u32s(&m[0..4]), MI_MATRIX);
        assert_eq!(u32s(&m[4..8]) as usize, m.len() - 8);
        assert_eq!((u32s(&m[8..12]), u32s(&m[12..16])), (MI_UINT32, 8));
        assert_eq!(u32s(&m[16..20]), MX_DOUBLE);
        assert_eq!((u32s(&m[24..28]), u32s(&m[28..32])), (MI_INT32, 8));
        assert_eq!((u32s(&m[32..36]), u32s(&m[36..40])), (1, 2));
        assert_eq!((u32s(&m[40..44]), u32s(&m[44..48])), (MI_INT8, 1));
        assert_eq!((u32s(&m[56..60]), u32s(&m[60..64])), (MI_DOUBLE, 16));
        assert_eq!(f64::from_le_bytes(m[72..80].try_into().unwrap()), 2.0);
    }
}
