//! Reading a sweep's Zarr store back: [`verify`] checks that it is complete (unsharded, or
//! every shard's completion record present and tiling the index space), [`read_columns`] reads
//! its columns as the NPY rows hold them.

use super::layout::{shard_range, SIDECAR_KEY, VALID};
use super::{Grid, Store};
use crate::io::sidecar::Sidecar;
use crate::io::{Dtype, Error};
use crate::sampling::shard::{spec_hash, Shard, ShardRecord};
use std::fs;
use std::path::{Path, PathBuf};

/// What [`verify`] found.
#[derive(Clone, Debug)]
pub struct Verified {
    /// 0: an unsharded store.
    pub shards: u64,
    pub rows: u64,
    pub side: Sidecar,
}

/// Checks that the store at `root` is complete: an unsharded store renamed into place, or one
/// whose every shard has left its completion record, all of one spec and backend, the records'
/// ranges tiling the index space. Refusals name the missing or wrong shard and its range.
pub fn verify(root: &Path) -> Result<Verified, Error> {
    let attrs = super::attributes(root)?;
    let side: Sidecar = super::sidecar_json(&attrs)
        .and_then(|v| serde_json::from_value(v).map_err(|e| e.to_string()))
        .map_err(|e| {
            Error::format(
                root,
                format!(
                    "the root group has no {SIDECAR_KEY} sidecar ({e}); not a store `flapsweep sweep` wrote"
                ),
            )
        })?;
    let grid = store_grid(root, &side)?;
    let shards_dir = root.join("shards");
    if !shards_dir.exists() {
        if root.join("progress.json").exists() {
            return Err(Error::format(root, "an unfinished sweep"));
        }
        if let Some(m) = missing_chunk(root, &grid, &side, 0..grid.chunks())? {
            return Err(Error::format(
                root,
                format!("{m}: the store is damaged; write it again (sweep … --force)"),
            ));
        }
        return Ok(Verified {
            shards: 0,
            rows: side.rows,
            side,
        });
    }
    let mut records: Vec<(PathBuf, Sidecar, ShardRecord)> = Vec::new();
    let entries = fs::read_dir(&shards_dir).map_err(|e| Error::os(&shards_dir, e))?;
    for e in entries.flatten() {
        let p = e.path();
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        if !name.ends_with(".json") || name.ends_with(".progress.json") || name.starts_with('.') {
            continue;
        }
        let s = Sidecar::read(&p)?;
        let r = s
            .shard
            .clone()
            .ok_or_else(|| Error::format(&p, "no shard record"))?;
        records.push((p, s, r));
    }
    let Some(first) = records.first() else {
        return Err(Error::format(
            root,
            format!(
                "no shard has finished (no completion record in {})",
                shards_dir.display()
            ),
        ));
    };
    let count = first.2.count;
    let total = side.rows;
    let hash = spec_hash(&side.spec);
    for (p, s, r) in &records {
        if r.spec_hash != hash || r.count != count || r.total != total {
            return Err(Error::format(
                p,
                format!(
                    "shard {} of {} is of another sweep (spec hash {}, the store's {hash}, or another shard count)",
                    r.index, r.count, r.spec_hash
                ),
            ));
        }
        if s.backend.short_name() != side.backend.short_name() || s.dtype != side.dtype {
            return Err(Error::format(
                p,
                format!(
                    "shard {} of {count} ran on backend {}, the store's is {}",
                    r.index,
                    s.backend.short_name(),
                    side.backend.short_name()
                ),
            ));
        }
    }
    for i in 0..count {
        let want = shard_range(&grid, Shard::new(i, count).map_err(Error::Invalid)?);
        match records.iter().find(|(_, _, r)| r.index == i) {
            None => {
                return Err(Error::format(
                    root,
                    format!(
                        "shard {i} of {count} is missing: combinations {}..{} have no completion record ({}); run that shard (with --resume)",
                        want.start,
                        want.end,
                        shards_dir.join(format!("{i}-of-{count}.json")).display()
                    ),
                ))
            }
            Some((p, _, r)) if r.start != want.start || r.end != want.end => {
                return Err(Error::format(
                    p,
                    format!(
                        "shard {i} of {count} records combinations {}..{}, it must hold {}..{}",
                        r.start, r.end, want.start, want.end
                    ),
                ))
            }
            Some(_) => {}
        }
    }
    // Completeness from the chunks themselves: a record says the shard finished, the chunk
    // files that its rows are in.
    for i in 0..count {
        let s = Shard::new(i, count).map_err(Error::Invalid)?;
        let want = shard_range(&grid, s);
        let (Some(a), Some(b)) = (
            grid.chunk_starting_at(want.start),
            grid.chunk_starting_at(want.end),
        ) else {
            continue;
        };
        if let Some(m) = missing_chunk(root, &grid, &side, a..b)? {
            return Err(Error::format(
                root,
                format!(
                    "{m}, although shard {i} of {count} recorded it finished; run that shard again: sweep … --shard {i}/{count} --force"
                ),
            ));
        }
    }
    Ok(Verified {
        shards: count,
        rows: total,
        side,
    })
}

/// The chunk grid of the store at `root`, checked against the one flapsweep writes for the
/// axes of `side`.
fn store_grid(root: &Path, side: &Sidecar) -> Result<Grid, Error> {
    let shape: Vec<u64> = side.axes.iter().map(|a| a.values.len() as u64).collect();
    let chunk = super::chunk_shape(root, VALID)?;
    if shape.is_empty() || shape.contains(&0) {
        return Err(Error::format(root, "a store over no axis"));
    }
    let grid = Grid::new(&shape, chunk.iter().product());
    if grid.chunk != chunk {
        return Err(Error::format(
            root,
            format!("chunk shape {chunk:?} is not one flapsweep writes for axes {shape:?}"),
        ));
    }
    Ok(grid)
}

/// The first chunk of `chunks` that is missing from the store at `root` (a file of any array
/// over the grid: the quantities and `valid`, as `side` lists them), said as "chunk K
/// (combinations A..B) of array NAME is missing (FILE)"; `None` when all are there.
pub fn missing_chunk(
    root: &Path,
    grid: &Grid,
    side: &Sidecar,
    chunks: std::ops::Range<u64>,
) -> Result<Option<String>, Error> {
    let store = Store::open_existing(root)?;
    for c in &side.columns[side.axes.len()..] {
        let files = store.chunk_files(&c.name, grid, chunks.clone())?;
        if let Some((k, f)) = (chunks.start..).zip(&files).find(|(_, f)| !f.is_file()) {
            let r = grid.rows(k);
            return Ok(Some(format!(
                "chunk {k} (combinations {}..{}) of array {} is missing ({})",
                r.start,
                r.end,
                c.name,
                f.display()
            )));
        }
    }
    Ok(None)
}

/// Removes the [`INCOMPLETE`](super::INCOMPLETE) marker from the root group of the store at
/// `root` (which [`verify`] found complete), if it has one. Ok(true): it had one.
pub fn mark_complete(root: &Path) -> Result<bool, Error> {
    let mut attrs = super::attributes(root)?;
    let Some(map) = attrs.as_object_mut() else {
        return Ok(false);
    };
    if map.remove(super::INCOMPLETE).is_none() {
        return Ok(false);
    }
    Store::open_existing(root)?.set_attributes(attrs)?;
    Ok(true)
}

/// A complete store's sidecar and its columns in row order (the axis values, the quantities,
/// `valid`), each a whole array of f64 over the grid: what `table` and `plot` read.
pub fn read_columns(root: &Path) -> Result<(Sidecar, Vec<Vec<f64>>), Error> {
    let v = verify(root)?;
    let store = Store::open_existing(root)?;
    let side = v.side;
    let rows = side.rows as usize;
    let f32_axes = side.dtype == Dtype::F32.descr();
    let mut cols = Vec::with_capacity(side.columns.len());
    // Axis columns: the node value of each row's index, as the NPY rows hold it.
    let mut stride = rows;
    for a in &side.axes {
        let n = a.values.len();
        stride /= n;
        let col: Vec<f64> = (0..rows)
            .map(|i| {
                let x = a.values[(i / stride) % n];
                if f32_axes {
                    x as f32 as f64
                } else {
                    x
                }
            })
            .collect();
        cols.push(col);
    }
    for c in &side.columns[side.axes.len()..] {
        let (_, v) = store.read(&c.name)?;
        if v.len() != rows {
            return Err(Error::format(
                root,
                format!("array {} has {} values, the grid {rows}", c.name, v.len()),
            ));
        }
        cols.push(v);
    }
    Ok((side, cols))
}
