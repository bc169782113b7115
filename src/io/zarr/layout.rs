//! The layout of a sweep's Zarr v3 store: one array per quantity of [`QUANTITIES`] and the
//! `valid` flag over the axes, a coordinate array per axis, chunked along the grid; and which
//! chunks a shard writes.

use super::{Grid, Kind, Variable};
use crate::core::model::QUANTITIES;
use crate::io::sidecar::VALID_MEANING;
use crate::io::{Dtype, Error};
use crate::sampling::{Sampling, Shard};
use crate::spec::Spec;

/// The root group's attribute that holds the sweep's sidecar.
pub const SIDECAR_KEY: &str = "flapsweep";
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
