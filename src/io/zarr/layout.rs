//! The layout of a sweep's Zarr v3 store: one array per quantity of [`QUANTITIES`] and the
//! `valid` flag over the axes, a coordinate array per axis, chunked along the grid; and which
//! chunks a shard writes.

use super::{Grid, Kind, Variable};
use crate::core::model::QUANTITIES;
use crate::io::sidecar::VALID_MEANING;
use crate::io::{Dtype, Error};
use crate::sampling::{Sampling, Shard};
use crate::spec::Spec;

/// The root group's attribute that holds the sweep's sidecar, as JSON text (root attributes
/// are flat strings, so that `xarray`'s `to_netcdf()` writes them).
pub const SIDECAR_KEY: &str = "flapsweep";
/// The root group's attribute present while a store written by shards is not yet complete;
/// removed by `flapsweep merge --out NAME.zarr` (or by the shard that completes the store).
pub const INCOMPLETE: &str = "incomplete";
/// What [`INCOMPLETE`] says.
pub const INCOMPLETE_TEXT: &str = "not every shard of this store has finished: values of \
missing shards read as NaN and valid = False; `flapsweep merge --out NAME.zarr` checks the store, \
names the missing shards, and removes this attribute once it is complete";

/// The root group's attributes: the sidecar `side` as JSON text, and the [`INCOMPLETE`] marker
/// when `incomplete`.
pub fn root_attributes(side: &serde_json::Value, incomplete: bool) -> serde_json::Value {
    let mut attrs = serde_json::Map::new();
    attrs.insert(
        SIDECAR_KEY.into(),
        serde_json::to_string(side).expect("plain JSON").into(),
    );
    if incomplete {
        attrs.insert(INCOMPLETE.into(), INCOMPLETE_TEXT.into());
    }
    attrs.into()
}

/// The sidecar in root attributes `attrs` (JSON text; a nested object, as stores written before
/// the attributes were flat hold it, is read too).
pub fn sidecar_json(attrs: &serde_json::Value) -> Result<serde_json::Value, String> {
    match attrs.get(SIDECAR_KEY) {
        Some(serde_json::Value::String(text)) => {
            serde_json::from_str(text).map_err(|e| format!("the {SIDECAR_KEY} attribute: {e}"))
        }
        Some(v @ serde_json::Value::Object(_)) => Ok(v.clone()),
        _ => Err(format!("no {SIDECAR_KEY} attribute")),
    }
}
/// The quantity arrays' names, then the flag's.
pub const VALID: &str = "valid";

/// The grid and arrays of `spec`'s store, quantities in `dtype`, chunks of about `chunk_bytes`.
pub fn layout(spec: &Spec, dtype: Dtype, chunk_bytes: u64) -> Result<(Grid, Vec<Variable>), Error> {
    if spec.sampling != Sampling::Grid {
        return Err(Error::Invalid(format!(
            "--out .zarr: the spec samples {:?}; a Zarr store is a grid over the axes, so it needs \
             sampling = \"grid\". Write a random or Sobol' sample to an .npy (or .csv) file",
            spec.sampling
        )));
    }
    if spec.axes.is_empty() {
        return Err(Error::Invalid(
            "--out .zarr: the spec sweeps no axis; a Zarr store needs at least one \
                    (write a single combination to an .npy file)"
                .into(),
        ));
    }
    let shape: Vec<u64> = spec.axes.iter().map(|a| a.values.len() as u64).collect();
    let grid = Grid::new(&shape, chunk_bytes / dtype.size() as u64);
    let dims: Vec<String> = spec.axes.iter().map(|a| a.name().to_string()).collect();
    let kind = match dtype {
        Dtype::F32 => Kind::F32,
        Dtype::F64 => Kind::F64,
    };
    let over_grid = |name: &str, kind, units: &str, long_name: &str| Variable {
        name: name.to_string(),
        kind,
        dims: dims.clone(),
        shape: grid.shape.clone(),
        chunk: grid.chunk.clone(),
        units: units.to_string(),
        long_name: long_name.to_string(),
    };
    let mut vars: Vec<Variable> = QUANTITIES
        .iter()
        .map(|q| {
            over_grid(
                q.name,
                kind,
                q.unit,
                &crate::core::labels::of(q.name).map_or(q.doc.into(), |l| l.long_name()),
            )
        })
        .collect();
    vars.push(over_grid(VALID, Kind::Bool, "", VALID_MEANING));
    for a in &spec.axes {
        let info = a.slot.info();
        let n = a.values.len() as u64;
        vars.push(Variable {
            name: info.name.to_string(),
            kind: Kind::F64,
            dims: vec![info.name.to_string()],
            shape: vec![n],
            chunk: vec![n],
            units: info.unit.to_string(),
            long_name: crate::core::labels::slot(a.slot).long_name(),
        });
    }
    Ok((grid, vars))
}

/// The combinations shard `s` writes into a store chunked as `grid`: whole chunks.
pub fn shard_range(grid: &Grid, s: Shard) -> std::ops::Range<u64> {
    s.range_over(grid.chunks(), |k| grid.rows(k).start)
}

/// Chunks of `spec`'s store with quantities in `dtype` and chunks of about `chunk_bytes`.
fn chunks_of(spec: &Spec, dtype: Dtype, chunk_bytes: u64) -> u64 {
    let shape: Vec<u64> = spec.axes.iter().map(|a| a.values.len() as u64).collect();
    if shape.is_empty() || shape.contains(&0) {
        return 0;
    }
    Grid::new(&shape, (chunk_bytes / dtype.size() as u64).max(1)).chunks()
}

/// The largest chunk size in KiB, at most `max_kib`, that gives `spec`'s store (quantities in
/// `dtype`) at least `tasks` chunks, so that every one of `tasks` shards writes some; `Err`
/// with the largest useful shard count (the chunks at 1 KiB) when none does.
pub fn chunk_kib_for(spec: &Spec, dtype: Dtype, tasks: u64, max_kib: u64) -> Result<u64, u64> {
    let chunks = |kib: u64| chunks_of(spec, dtype, kib.saturating_mul(1024));
    let max_kib = max_kib.max(1);
    if chunks(max_kib) >= tasks {
        return Ok(max_kib);
    }
    if chunks(1) < tasks {
        return Err(chunks(1));
    }
    // chunks(lo) ≥ tasks > chunks(hi): fewer, larger chunks as the size grows.
    let (mut lo, mut hi) = (1, max_kib);
    while hi - lo > 1 {
        let m = lo + (hi - lo) / 2;
        if chunks(m) >= tasks {
            lo = m;
        } else {
            hi = m;
        }
    }
    Ok(lo)
}

/// Refuses `count` shards of a store with fewer chunks (some shards would write nothing),
/// naming the largest useful count and a chunk size that fits `count`. `what` names the flag.
pub fn check_shards(
    spec: &Spec,
    dtype: Dtype,
    chunk_bytes: u64,
    count: u64,
    what: &str,
) -> Result<(), Error> {
    let have = chunks_of(spec, dtype, chunk_bytes);
    if have >= count {
        return Ok(());
    }
    let kib = chunk_bytes / 1024;
    let fix = match chunk_kib_for(spec, dtype, count, kib) {
        Ok(k) => format!(", or --zarr-chunk-kib {k} (chunks small enough for {count} shards)"),
        Err(max) => format!(" (even --zarr-chunk-kib 1 makes only {max} chunks)"),
    };
    Err(Error::Invalid(format!(
        "{what}: the Zarr store has {have} chunks of {kib} KiB, fewer than {count} shards, and a \
         shard writes whole chunks, so {} shards would be empty; use {have} shards or fewer{fix}",
        count - have
    )))
}

/// The chunk size (bytes) of `spec`'s store written as `count` shards (or unsharded: `None`):
/// `kib` when given (refused when it leaves a shard empty), else the default ([`CHUNK_BYTES`])
/// or, when that makes fewer chunks than shards, the largest size that gives every shard some
/// (reckoned with f32 quantities, the fewer chunks, so that every shard and every backend
/// agrees). Refused, naming the largest useful count, when even 1 KiB chunks are too few.
///
/// [`CHUNK_BYTES`]: super::CHUNK_BYTES
pub fn chunk_bytes(
    spec: &Spec,
    dtype: Dtype,
    kib: Option<u64>,
    count: Option<u64>,
    what: &str,
) -> Result<u64, Error> {
    let default_kib = super::CHUNK_BYTES / 1024;
    match (kib, count) {
        (Some(k), Some(n)) => {
            check_shards(spec, dtype, k.saturating_mul(1024), n, what)?;
            Ok(k.saturating_mul(1024))
        }
        (Some(k), None) => Ok(k.saturating_mul(1024)),
        (None, None) => Ok(super::CHUNK_BYTES),
        (None, Some(n)) => match chunk_kib_for(spec, Dtype::F32, n, default_kib) {
            Ok(k) => Ok(k * 1024),
            Err(max) => Err(Error::Invalid(format!(
                "{what}: the Zarr store of {} combinations has at most {max} chunks (at \
                 --zarr-chunk-kib 1), and a shard writes whole chunks, so {} shards would be \
                 empty; use {max} shards or fewer",
                spec.combinations(),
                n - max
            ))),
        },
    }
}
