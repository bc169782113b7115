//! `flapsweep merge`: the shards of one sweep ([`super::shard`]) put back into the NPY file and
//! sidecar that the unsharded sweep on the same backend writes, byte for byte.
//!
//! Every shard's sidecar is read first and checked against the first's (spec, backend, element
//! type, columns, shard count) and against its own file (its `spec_hash` against its spec
//! text; its file's header, length and rows' checksum against the sidecar, `io::check_table`);
//! every shard index must be there exactly once and hold exactly its rows. Only then are the
//! rows copied, shard after shard through a fixed buffer (each shard's checksum checked again
//! as it is read), into a temporary file that is committed as a sweep's table is: the sidecar,
//! with the merged rows' checksum, first, then the rows.

use super::{Error, Observer};
use crate::io::sidecar::{Fallback, Sidecar};
use crate::io::{self, Dtype};
use crate::sampling::shard::{spec_hash, Shard, ShardRecord};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Clone, Debug)]
pub struct MergeReport {
    pub shards: usize,
    pub rows: u64,
    pub bytes: u64,
}

/// One shard's output, checked.
struct Part {
    path: PathBuf,
    side: Sidecar,
    shard: ShardRecord,
    header_len: u64,
    /// The rows' checksum, as checked.
    checksum: String,
}

fn dtype_of(side: &Sidecar, path: &Path) -> Result<Dtype, Error> {
    Dtype::from_descr(&side.dtype).ok_or_else(|| {
        Error::Refused(format!(
            "{}: unknown dtype {:?} in its sidecar",
            path.display(),
            side.dtype
        ))
    })
}

/// Reads and checks one shard's output: a sidecar with a shard record, and an NPY file of
/// exactly the sidecar's rows.
fn part(path: &Path) -> Result<Part, Error> {
    if !path.exists() {
        let partial = io::temp_path(path);
        return Err(Error::Refused(if partial.exists() {
            format!(
                "{}: the shard has not finished (its partial output {} is there); run it again with `--resume`",
                path.display(),
                partial.display()
            )
        } else {
            format!(
                "{}: no such shard output; the shard has not run (or ran elsewhere): run `sweep --shard I/N` for it",
                path.display()
            )
        }));
    }
    let side_path = io::sidecar_path(path);
    let side = Sidecar::read(&side_path)?;
    let Some(shard) = side.shard.clone() else {
        return Err(Error::Refused(format!(
            "{}: not a shard's output (its sidecar {} has no \"shard\" record; `sweep --shard I/N` writes one)",
            path.display(),
            side_path.display()
        )));
    };
    if shard.spec_hash != spec_hash(&side.spec) {
        return Err(Error::Refused(format!(
            "{}: its sidecar's shard record has spec_hash {}, but its spec text hashes to {}: the sidecar was edited or damaged",
            shard_name(path, &shard),
            shard.spec_hash,
            spec_hash(&side.spec)
        )));
    }
    if io::Format::from_path(path).ok() != Some(io::Format::Npy) {
        return Err(Error::Refused(format!(
            "{}: a shard to merge is an .npy file",
            shard_name(path, &shard)
        )));
    }
    let dtype = dtype_of(&side, path)?;
    let header = io::npy_header(dtype, side.rows, side.columns.len());
    let checked = io::check_table(path, &side).map_err(|e| {
        Error::Refused(format!(
            "{} is not a complete shard: {e}; run it again with `--resume`",
            shard_name(path, &shard)
        ))
    })?;
    Ok(Part {
        path: path.to_path_buf(),
        side,
        header_len: header.len() as u64,
        shard,
        checksum: checked.checksum,
    })
}

/// Refuses shards that are not of one sweep, or that do not cover it exactly once.
fn check(parts: &[Part]) -> Result<(), Error> {
    let first = &parts[0];
    let name = |p: &Part| shard_name(&p.path, &p.shard);
    for p in &parts[1..] {
        let differs = |what: &str| {
            Err(Error::Refused(format!(
                "{} and {} are not shards of one sweep: their {what} differ",
                name(first),
                name(p)
            )))
        };
        if p.shard.spec_hash != first.shard.spec_hash || p.side.spec != first.side.spec {
            return differs("specs");
        }
        if p.side.backend.short_name() != first.side.backend.short_name() {
            return differs(&format!(
                "backends ({} and {})",
                first.side.backend.short_name(),
                p.side.backend.short_name()
            ));
        }
        if p.side.dtype != first.side.dtype || p.side.columns != first.side.columns {
            return differs("element types or columns");
        }
        if p.shard.count != first.shard.count || p.shard.total != first.shard.total {
            return differs("shard counts or sweep sizes");
        }
        if p.side.crate_version != first.side.crate_version {
            return differs("flapsweep versions");
        }
    }
    let cover: Vec<_> = parts.iter().map(|p| (&p.shard, p.path.as_path())).collect();
    check_cover(&cover, "files")
}

/// `PATH (shard I of N, combinations A..B)`, as a refusal names a shard.
pub(crate) fn shard_name(path: &Path, s: &ShardRecord) -> String {
    format!(
        "{} (shard {} of {}, combinations {}..{})",
        path.display(),
        s.index,
        s.count,
        s.start,
        s.end
    )
}

/// Refuses shards of one sweep (each its record and path) that do not cover it exactly once,
/// each with its own range; `given` names what the shards were given as ("files").
pub(crate) fn check_cover(parts: &[(&ShardRecord, &Path)], given: &str) -> Result<(), Error> {
    let (count, total) = (parts[0].0.count, parts[0].0.total);
    for i in 0..count {
        let want = Shard::new(i, count).map_err(Error::Refused)?.range(total);
        let of_i: Vec<_> = parts.iter().filter(|(s, _)| s.index == i).collect();
        match of_i.as_slice() {
            [] => {
                return Err(Error::Refused(format!(
                    "shard {i} of {count} is missing: combinations {}..{} are not in any of the {given} given",
                    want.start, want.end
                )))
            }
            [(s, path)] if s.start != want.start || s.end != want.end => {
                return Err(Error::Refused(format!(
                    "{}: shard {i} of {count} must hold combinations {}..{}",
                    shard_name(path, s),
                    want.start,
                    want.end
                )))
            }
            [_] => {}
            [(_, a), (_, b), ..] => {
                return Err(Error::Refused(format!(
                    "combinations {}..{} overlap: shard {i} of {count} is given twice, as {} and {}",
                    want.start,
                    want.end,
                    a.display(),
                    b.display()
                )))
            }
        }
    }
    Ok(())
}

/// The unsharded sidecar: the shards' own, less the shard record, with every row, and the
/// device-error fallbacks of all shards added up.
fn merged_sidecar(parts: &[Part]) -> Sidecar {
    let mut side = parts[0].side.clone();
    side.shard = None;
    side.rows = parts[0].shard.total;
    let fallbacks: Vec<&Fallback> = parts
        .iter()
        .filter_map(|p| p.side.device_error_fallback.as_ref())
        .collect();
    side.device_error_fallback = fallbacks.first().map(|f| Fallback {
        chunks_on_cpu: fallbacks.iter().map(|f| f.chunks_on_cpu).sum(),
        reason: f.reason.clone(),
    });
    side
}

/// Merges the shard outputs `inputs` into `out`; `force` replaces an existing `out`; `observer`
/// follows the bytes written.
pub fn merge(
    out: &Path,
    inputs: &[PathBuf],
    force: bool,
    observer: &mut dyn Observer,
) -> Result<MergeReport, Error> {
    if inputs.is_empty() {
        return Err(Error::Refused("merge: no shard files given".into()));
    }
    if io::Format::from_path(out)? != io::Format::Npy || io::is_special(out) {
        return Err(Error::Refused(format!(
            "merge: --out {} must be an .npy file",
            out.display()
        )));
    }
    // A glob such as `map.shard-*` also names the sidecars: a .json stands for its .npy.
    let npy_of = |p: &PathBuf| match p.extension().and_then(|e| e.to_str()) {
        Some("json") => p.with_extension("npy"),
        _ => p.clone(),
    };
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter(|p| npy_of(p) == **p || !inputs.contains(&npy_of(p)))
        .map(npy_of)
        .collect();
    let mut parts = inputs
        .iter()
        .map(|p| part(p))
        .collect::<Result<Vec<_>, _>>()?;
    check(&parts)?;
    parts.sort_by_key(|p| p.shard.index);
    let side = merged_sidecar(&parts);
    let dtype = dtype_of(&side, out)?;
    let cols = side.columns.len();

    let _lock = io::OutputLock::acquire(out)?;
    let shard_paths: Vec<&Path> = parts.iter().map(|p| p.path.as_path()).collect();
    io::check_output(out, force, &shard_paths, true)?;
    let header = io::npy_header(dtype, side.rows, cols);
    let expect = io::npy_len(dtype, side.rows, cols);
    observer.start(expect, 0);
    let temp = io::temp_path(&io::resolve(out));
    let fail = |e: std::io::Error| format!("writing {}: {e}", out.display());
    let mut merged = io::RowHash::new();
    let result = (|| -> Result<u64, String> {
        let file = io::create_new(&temp).map_err(fail)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        w.write_all(&header).map_err(fail)?;
        let mut copied = header.len() as u64;
        let mut buf = vec![0u8; 1 << 20];
        for p in &parts {
            let mut f = File::open(&p.path).map_err(|e| format!("{}: {e}", p.path.display()))?;
            f.seek(SeekFrom::Start(p.header_len))
                .map_err(|e| format!("{}: {e}", p.path.display()))?;
            let mut own = io::RowHash::new();
            loop {
                let k = f
                    .read(&mut buf)
                    .map_err(|e| format!("{}: {e}", p.path.display()))?;
                if k == 0 {
                    break;
                }
                own.update(&buf[..k]);
                merged.update(&buf[..k]);
                w.write_all(&buf[..k]).map_err(fail)?;
                copied += k as u64;
                observer.advance(copied);
            }
            if own.text() != p.checksum {
                return Err(format!(
                    "{}: its rows changed while they were merged (checksum {}, {} when checked)",
                    p.path.display(),
                    own.text(),
                    p.checksum
                ));
            }
        }
        let file = w.into_inner().map_err(|e| fail(e.into_error()))?;
        file.sync_all().map_err(fail)?;
        Ok(copied)
    })();
    observer.end(result.is_ok());
    let bytes = match result {
        Ok(b) => b,
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            return Err(Error::Output(format!(
                "{e}; nothing was written to {}",
                out.display()
            )));
        }
    };
    if bytes != expect {
        let _ = std::fs::remove_file(&temp);
        return Err(Error::Output(format!(
            "merge: {bytes} bytes copied, {expect} expected (a shard changed while it was read?); nothing was written to {}",
            out.display()
        )));
    }
    // The commit, as a sweep's (`io::TableWriter::finish`): the sidecar with the rows'
    // checksum first, then the rows.
    let mut side = side;
    side.rows_checksum = Some(merged.text());
    let fail = |e| Error::Output(fail(e));
    let real = io::resolve(out);
    io::write_sidecar(&real, &side.to_json()).map_err(fail)?;
    std::fs::rename(&temp, &real).map_err(fail)?;
    let dir = real.parent().filter(|d| !d.as_os_str().is_empty());
    io::sync_dir(dir.unwrap_or(Path::new("."))).map_err(fail)?;
    Ok(MergeReport {
        shards: parts.len(),
        rows: side.rows,
        bytes,
    })
}
