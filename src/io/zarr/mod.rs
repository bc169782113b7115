//! Zarr v3 stores (the `zarrs` crate): one array per quantity over a grid's axes, a 1-D
//! coordinate array per axis, zstd-compressed chunks along the grid.
//!
//! The grid index is C order over the axes (last axis fastest), so a chunk of shape
//! `[1, …, 1, c, n_{j+1}, …, n_{k-1}]` ([`Grid`]) holds a contiguous run of combination indices:
//! chunks can be written one after another as rows stream in, and a slice of the index space
//! made of whole chunks (a shard) is a region of the store that no other slice touches.
//! Metadata files are created if absent, each through an exclusive link, so several writers
//! starting together agree on one copy ([`create_file`]).

pub mod layout;
pub mod verify;

pub use layout::{
    layout, root_attributes, shard_range, sidecar_json, INCOMPLETE, SIDECAR_KEY, VALID,
};
pub use verify::{mark_complete, missing_chunk, read_columns, verify, Verified};

use super::Error;
use std::fs;
use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use zarrs::array::codec::{CodecOptions, ZstdCodec};
use zarrs::array::{
    Array, ArrayBuilder, ArrayMetadata, DataType, FillValueMetadataV3, ZARR_NAN_F32, ZARR_NAN_F64,
};
use zarrs::array_subset::ArraySubset;
use zarrs::filesystem::FilesystemStore;

/// Uncompressed bytes per chunk and array unless told otherwise (about 1 MiB).
pub const CHUNK_BYTES: u64 = 1 << 20;
/// zstd level of every chunk.
pub const ZSTD_LEVEL: i32 = 3;

/// True when `path` names a Zarr store (`.zarr`).
pub fn is_store(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("zarr"))
}

/// The chunking of a grid of `shape` (C order): trailing axes whole, one axis `split` cut into
/// runs of `run` nodes, the leading axes one node per chunk.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grid {
    pub shape: Vec<u64>,
    pub chunk: Vec<u64>,
    split: usize,
    /// Nodes of the axes after `split` (combinations per node of `split`).
    inner: u64,
}

impl Grid {
    /// Chunks of at most `target` elements (at least one node of the split axis).
    pub fn new(shape: &[u64], target: u64) -> Grid {
        assert!(!shape.is_empty() && shape.iter().all(|&n| n > 0));
        let target = target.max(1);
        let mut inner = 1u64;
        let mut split = 0;
        for j in (0..shape.len()).rev() {
            split = j;
            if inner.saturating_mul(shape[j]) > target {
                break;
            }
            if j > 0 {
                inner *= shape[j];
            }
        }
        // The whole grid fits one chunk when the loop ran out at axis 0 without breaking.
        let run = (target / inner).clamp(1, shape[split]);
        let chunk = (0..shape.len())
            .map(|j| match j.cmp(&split) {
                std::cmp::Ordering::Less => 1,
                std::cmp::Ordering::Equal => run,
                std::cmp::Ordering::Greater => shape[j],
            })
            .collect();
        Grid {
            shape: shape.to_vec(),
            chunk,
            split,
            inner,
        }
    }

    /// Chunks along the split axis per node of the leading axes.
    fn per_row(&self) -> u64 {
        self.shape[self.split].div_ceil(self.chunk[self.split])
    }

    /// Combinations in the grid.
    pub fn total(&self) -> u64 {
        self.shape.iter().product()
    }

    /// Chunks in the grid (numbered in combination order).
    pub fn chunks(&self) -> u64 {
        self.shape[..self.split].iter().product::<u64>() * self.per_row()
    }

    /// The combination indices chunk `k` holds (`k == chunks()`: the empty range at the end).
    pub fn rows(&self, k: u64) -> Range<u64> {
        let line = self.shape[self.split] * self.inner;
        let (p, q) = (k / self.per_row(), k % self.per_row());
        let run = self.chunk[self.split];
        let at = |q: u64| p * line + (q * run).min(self.shape[self.split]) * self.inner;
        if k >= self.chunks() {
            return self.total()..self.total();
        }
        at(q)..at(q + 1)
    }

    /// The chunk whose first combination is `start`, if one is.
    pub fn chunk_starting_at(&self, start: u64) -> Option<u64> {
        let line = self.shape[self.split] * self.inner;
        let (p, r) = (start / line, start % line);
        let step = self.chunk[self.split] * self.inner;
        (r % step == 0 && start <= self.total()).then(|| p * self.per_row() + r / step)
    }

    /// The nodes chunk `k` covers along each axis (clipped at the grid's end).
    pub fn region(&self, k: u64) -> Vec<Range<u64>> {
        self.indices(k)
            .iter()
            .zip(&self.chunk)
            .zip(&self.shape)
            .map(|((&i, &c), &n)| i * c..((i + 1) * c).min(n))
            .collect()
    }

    /// The chunk grid indices of chunk `k`.
    pub fn indices(&self, k: u64) -> Vec<u64> {
        let mut idx = vec![0; self.shape.len()];
        idx[self.split] = k % self.per_row();
        let mut p = k / self.per_row();
        for j in (0..self.split).rev() {
            idx[j] = p % self.shape[j];
            p /= self.shape[j];
        }
        idx
    }
}

/// The element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    F32,
    F64,
    Bool,
}

/// One array of a store: a quantity (or flag) over the grid, or an axis's coordinates.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub kind: Kind,
    pub dims: Vec<String>,
    pub shape: Vec<u64>,
    pub chunk: Vec<u64>,
    pub units: String,
    pub long_name: String,
}

impl Variable {
    fn builder(&self) -> ArrayBuilder {
        let (shape, chunk) = (self.shape.clone(), self.chunk.clone());
        let mut b = match self.kind {
            Kind::F32 => ArrayBuilder::new(shape, chunk, DataType::Float32, ZARR_NAN_F32),
            Kind::F64 => ArrayBuilder::new(shape, chunk, DataType::Float64, ZARR_NAN_F64),
            Kind::Bool => ArrayBuilder::new(
                shape,
                chunk,
                DataType::Bool,
                FillValueMetadataV3::Bool(false),
            ),
        };
        b.bytes_to_bytes_codecs(vec![Arc::new(ZstdCodec::new(ZSTD_LEVEL, true))])
            .dimension_names(Some(self.dims.clone()));
        let attrs = b.attributes_mut();
        attrs.insert("units".into(), self.units.clone().into());
        attrs.insert("long_name".into(), self.long_name.clone().into());
        b
    }

    /// The array's `zarr.json`.
    pub fn metadata(&self) -> Result<serde_json::Value, Error> {
        let m = self.builder().build_metadata().map_err(|e| Error::Zarr {
            context: format!("internal error: Zarr metadata of {}", self.name),
            source: Box::new(e),
        })?;
        Ok(serde_json::to_value(&m).expect("Zarr metadata is plain JSON"))
    }
}

/// Values of one array's chunk.
pub enum Values<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    Bool(&'a [bool]),
}

/// A store on disk, open for writing chunks and reading arrays.
pub struct Store {
    root: PathBuf,
    fs: Arc<FilesystemStore>,
}

/// Creates `path` with `bytes` unless it exists, through a temporary file and an exclusive hard
/// link (so that writers racing to create it leave one whole copy). Ok(false): it existed.
pub fn create_file(path: &Path, bytes: &[u8]) -> io::Result<bool> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let temp = path.with_file_name(format!(".{name}.{}.new", std::process::id()));
    fs::write(&temp, bytes)?;
    fs::File::open(&temp)?.sync_all()?;
    let r = fs::hard_link(&temp, path);
    let _ = fs::remove_file(&temp);
    match r {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e),
    }
}

impl Store {
    /// Opens (creating the folder if needed) the store at `root`.
    pub fn open(root: &Path) -> Result<Store, Error> {
        fs::create_dir_all(root).map_err(|e| Error::os(root, e))?;
        let fs = FilesystemStore::new(root).map_err(|e| Error::zarr(root, e))?;
        Ok(Store {
            root: root.to_path_buf(),
            fs: Arc::new(fs),
        })
    }

    /// Opens the store at `root`, which must exist (a reader creates nothing).
    pub fn open_existing(root: &Path) -> Result<Store, Error> {
        if !root.is_dir() {
            return Err(Error::format(root, "no such store (a folder)"));
        }
        Store::open(root)
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Creates the metadata of `vars` and of the root group (attributes `attrs`, and the arrays'
    /// metadata consolidated inline for readers that look there) where absent. An array whose
    /// existing metadata differs from what `vars` makes belongs to another sweep: an error.
    pub fn create(&self, vars: &[Variable], attrs: serde_json::Value) -> Result<(), Error> {
        let mut consolidated = serde_json::Map::new();
        for v in vars {
            let meta = v.metadata()?;
            let dir = self.root.join(&v.name);
            fs::create_dir_all(&dir).map_err(|e| Error::os(&dir, e))?;
            let file = dir.join("zarr.json");
            let bytes = serde_json::to_vec_pretty(&meta).unwrap();
            if !create_file(&file, &bytes).map_err(|e| Error::os(&file, e))? {
                let old = fs::read(&file).map_err(|e| Error::os(&file, e))?;
                if old != bytes {
                    return Err(Error::format(
                        &self.root,
                        format!(
                            "the store holds an array {} of another sweep or chunking; remove the store (or write to another) to start over",
                            v.name
                        ),
                    ));
                }
            }
            consolidated.insert(v.name.clone(), meta);
        }
        let root = serde_json::json!({
            "zarr_format": 3,
            "node_type": "group",
            "attributes": attrs,
            "consolidated_metadata": {
                "kind": "inline",
                "must_understand": false,
                "metadata": consolidated,
            },
        });
        let file = self.root.join("zarr.json");
        create_file(&file, &serde_json::to_vec_pretty(&root).unwrap())
            .map_err(|e| Error::os(&file, e))?;
        Ok(())
    }

    /// Replaces the root group's attributes (a store being written by one process only).
    pub fn set_attributes(&self, attrs: serde_json::Value) -> Result<(), Error> {
        let file = self.root.join("zarr.json");
        let mut root: serde_json::Value = read_json(&file)?;
        root["attributes"] = attrs;
        super::write_atomic(&file, &serde_json::to_vec_pretty(&root).unwrap())
            .map_err(|e| Error::os(&file, e))
    }

    fn array(&self, name: &str) -> Result<Array<FilesystemStore>, Error> {
        Array::open(self.fs.clone(), &format!("/{name}")).map_err(|e| Error::zarr(&self.root, e))
    }

    /// A Zarr library error while `doing` (`writing valid`) on this store.
    fn failed(&self, doing: &str, e: impl std::error::Error + Send + Sync + 'static) -> Error {
        Error::Zarr {
            context: format!("{doing} of {}", self.root.display()),
            source: Box::new(e),
        }
    }

    /// Writes the nodes `region` (one chunk, [`Grid::region`]) of array `var`.
    pub fn write_chunk(
        &self,
        var: &Variable,
        region: &[Range<u64>],
        data: Values,
    ) -> Result<(), Error> {
        let meta = ArrayMetadata::V3(
            var.builder()
                .build_metadata()
                .map_err(|e| Error::zarr(&self.root, e))?,
        );
        let a = Array::new_with_metadata(self.fs.clone(), &format!("/{}", var.name), meta)
            .map_err(|e| Error::zarr(&self.root, e))?;
        let sub = ArraySubset::new_with_ranges(region);
        // Every chunk is stored, those of fill values too (all rows invalid), so that a chunk
        // file missing means a chunk not written ([`verify::missing_chunk`]).
        let mut o = CodecOptions::default();
        o.set_store_empty_chunks(true);
        let r = match data {
            Values::F32(d) => a.store_array_subset_elements_opt(&sub, d, &o),
            Values::F64(d) => a.store_array_subset_elements_opt(&sub, d, &o),
            Values::Bool(d) => a.store_array_subset_elements_opt(&sub, d, &o),
        };
        r.map_err(|e| self.failed(&format!("writing {}", var.name), e))
    }

    /// The files of chunks `chunks` (numbered as `grid` numbers them) of array `name`.
    pub fn chunk_files(
        &self,
        name: &str,
        grid: &Grid,
        chunks: Range<u64>,
    ) -> Result<Vec<PathBuf>, Error> {
        let a = self.array(name)?;
        Ok(chunks
            .map(|k| self.root.join(a.chunk_key(&grid.indices(k)).as_str()))
            .collect())
    }

    /// A whole array, as f64 (a flag as 0 and 1), with its shape.
    pub fn read(&self, name: &str) -> Result<(Vec<u64>, Vec<f64>), Error> {
        let a = self.array(name)?;
        let all = a.subset_all();
        let e = |e: zarrs::array::ArrayError| self.failed(&format!("reading {name}"), e);
        let v: Vec<f64> = match a.data_type() {
            DataType::Float32 => a
                .retrieve_array_subset_elements::<f32>(&all)
                .map_err(e)?
                .into_iter()
                .map(f64::from)
                .collect(),
            DataType::Float64 => a.retrieve_array_subset_elements::<f64>(&all).map_err(e)?,
            DataType::Bool => a
                .retrieve_array_subset_elements::<bool>(&all)
                .map_err(e)?
                .into_iter()
                .map(|b| if b { 1.0 } else { 0.0 })
                .collect(),
            other => {
                return Err(Error::format(
                    &self.root,
                    format!("array {name} has data type {other}, not one flapsweep writes"),
                ))
            }
        };
        Ok((a.shape().to_vec(), v))
    }
}

/// A JSON file, parsed; errors name it.
pub fn read_json(file: &Path) -> Result<serde_json::Value, Error> {
    let text = fs::read_to_string(file).map_err(|e| Error::os(file, e))?;
    serde_json::from_str(&text).map_err(|e| Error::format(file, e.to_string()))
}

/// The root group's attributes of the store at `root`; without a readable root `zarr.json`,
/// `root` is not a store.
pub fn attributes(root: &Path) -> Result<serde_json::Value, Error> {
    let file = root.join("zarr.json");
    let not_a_store = |e: &dyn std::fmt::Display| {
        Error::format(
            &file,
            format!("{e}; a Zarr store written by `flapsweep sweep --out NAME.zarr` has one"),
        )
    };
    let text = fs::read_to_string(&file).map_err(|e| not_a_store(&e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| not_a_store(&e))?;
    Ok(v.get("attributes").cloned().unwrap_or_default())
}

/// The chunk shape recorded in array `name`'s metadata.
pub fn chunk_shape(root: &Path, name: &str) -> Result<Vec<u64>, Error> {
    let file = root.join(name).join("zarr.json");
    let v = read_json(&file)?;
    v.pointer("/chunk_grid/configuration/chunk_shape")
        .and_then(|s| s.as_array())
        .and_then(|s| s.iter().map(|x| x.as_u64()).collect())
        .ok_or_else(|| Error::format(&file, "no regular chunk_shape"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_the_index_space_in_order() {
        for (shape, target) in [
            (vec![7u64, 5, 3], 4u64),
            (vec![7, 5, 3], 15),
            (vec![7, 5, 3], 16),
            (vec![7, 5, 3], 1000),
            (vec![10], 3),
            (vec![4, 6], 1),
        ] {
            let g = Grid::new(&shape, target);
            let mut next = 0;
            for k in 0..g.chunks() {
                let r = g.rows(k);
                assert_eq!(r.start, next, "{shape:?}/{target}: chunk {k} contiguous");
                assert!(r.end > r.start && r.end - r.start <= target.max(g.inner));
                assert_eq!(g.chunk_starting_at(r.start), Some(k));
                // The chunk's grid indices times the chunk shape give its first node.
                let first: u64 = g
                    .indices(k)
                    .iter()
                    .zip(&g.chunk)
                    .zip(&shape)
                    .fold(0, |acc, ((i, c), n)| acc * n + i * c);
                assert_eq!(first, r.start);
                next = r.end;
            }
            assert_eq!(next, g.total());
            assert_eq!(g.rows(g.chunks()), g.total()..g.total());
        }
    }
}
