//! Resume: the manifest beside a partial output (which spec, backend and output made it, and how
//! many rows are durable), and what `--resume` finds at an output — a partial run to continue,
//! a complete output of the same spec and backend, or nothing.

use super::sink::{Progress, Resume};
use super::Error;
use crate::backend::Backend;
use crate::io;
use crate::io::sidecar::{columns, Fallback, Sidecar};
use crate::sampling::shard::{fnv1a, ShardRecord};
use crate::spec::Spec;
use std::path::{Path, PathBuf};

/// The manifest of a partial output: which spec made it and how far it got.
#[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
pub struct Manifest {
    pub fingerprint: String,
    pub rows_done: u64,
    pub bytes_done: u64,
    /// A device error after which the chunks went to the CPU (`--on-device-error cpu`): a
    /// resumed run stays on the CPU and the sidecar still records it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback_reason: Option<String>,
    #[serde(default)]
    pub fallback_chunks: u64,
    /// The checksum of the durable rows (`io::checksum`), checked before they are continued.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows_checksum: Option<String>,
}

impl Manifest {
    /// The manifest of a partial output after `progress` (`rows_done` rows of it, `bytes_done`
    /// bytes of the file where it has one).
    pub fn new(fingerprint: &str, rows_done: u64, bytes_done: u64, progress: &Progress) -> Self {
        Manifest {
            fingerprint: fingerprint.to_string(),
            rows_done,
            bytes_done,
            fallback_reason: progress.fallback.as_ref().map(|f| f.reason.clone()),
            fallback_chunks: progress.fallback.as_ref().map_or(0, |f| f.chunks_on_cpu),
            rows_checksum: None,
        }
    }

    /// Where a run continues from this manifest.
    pub fn resume(&self) -> Resume {
        Resume::At {
            rows: self.rows_done,
            fallback: self.fallback_reason.clone().map(|reason| Fallback {
                chunks_on_cpu: self.fallback_chunks,
                reason,
            }),
        }
    }

    /// Writes it to `path`, atomically.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        io::write_atomic(path, serde_json::to_string(self).unwrap().as_bytes())
    }
}

/// The manifest beside `out`: `map.npy` → `.map.npy.manifest.json`.
pub fn manifest_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    out.with_file_name(format!(".{name}.manifest.json"))
}

/// What a partial output must match to be continued: the spec's text, the backend, the columns
/// and the output path.
pub fn fingerprint(spec: &Spec, backend: &dyn Backend, out: &Path) -> String {
    let (names, _) = columns(spec);
    // `./o.npy` is `o.npy`: the path without its `.` components.
    let out: PathBuf = out
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect();
    format!(
        "{:016x}",
        fnv1a(
            format!(
                "{}\u{0}{}\u{0}{}\u{0}{}",
                spec.text,
                backend.short_name(),
                names.join(","),
                out.display()
            )
            .as_bytes()
        )
    )
}

/// What `--resume` found at an output.
#[derive(Debug)]
pub enum Found {
    /// No partial run and no complete output of this spec: start from row 0.
    Nothing,
    /// A partial run of this spec, backend and output.
    Partial(Manifest),
    /// A complete output whose sidecar records this spec and backend.
    Complete,
}

/// Looks at `out` for `--resume`. A manifest of another spec, backend or output, and a complete
/// output of another spec, backend or shard, are errors (nothing is touched). `shard` is the
/// shard this run is to write (`None`: the whole sweep).
pub fn find(
    spec: &Spec,
    backend: &dyn Backend,
    out: &Path,
    shard: Option<&ShardRecord>,
) -> Result<Found, Error> {
    if io::is_special(out) {
        return Err(Error::Refused(format!(
            "--resume: --out {} is a device or pipe, which keeps no partial output to resume",
            out.display()
        )));
    }
    let manifest_file = manifest_path(out);
    // Read as bytes: a manifest that is there but not UTF-8 is damaged, not absent.
    if let Ok(text) = std::fs::read(&manifest_file) {
        let m: Manifest = serde_json::from_slice(&text).map_err(|e| {
            Error::Refused(format!(
                "--resume: {} is damaged ({e}); delete it to start over",
                manifest_file.display()
            ))
        })?;
        if m.fingerprint != fingerprint(spec, backend, out) {
            return Err(Error::Refused(format!(
                "--resume: the partial output beside {} was made by a different spec, backend or output; run without --resume (with --force) to start over",
                out.display()
            )));
        }
        // A commit cut short after the rows' rename leaves the manifest without its partial
        // file: the output is then complete (checked below), and the manifest stale.
        let partial = io::temp_path(&io::resolve(out));
        if std::fs::symlink_metadata(&partial).is_ok() || !out.is_file() {
            return Ok(Found::Partial(m));
        }
        let complete = complete(spec, backend, out, shard)?;
        let _ = std::fs::remove_file(&manifest_file);
        return Ok(complete);
    }
    complete(spec, backend, out, shard)
}

/// What `--resume` finds at an output without a partial run: nothing of this spec, or this
/// spec's complete output (checked against its sidecar, checksum included).
fn complete(
    spec: &Spec,
    backend: &dyn Backend,
    out: &Path,
    shard: Option<&ShardRecord>,
) -> Result<Found, Error> {
    if !out.is_file() {
        return Ok(Found::Nothing);
    }
    // An output without a readable sweep sidecar is left to the usual "exists" refusal.
    let Ok(side) = Sidecar::read(&io::sidecar_path(out)) else {
        return Ok(Found::Nothing);
    };
    if !made_by(&side, spec, backend, shard) {
        return Err(Error::Refused(format!(
            "--resume: {} is complete, but its sidecar records a different spec, backend or shard; run without --resume (with --force) to replace it",
            out.display()
        )));
    }
    if let Err(e) = io::check_table(out, &side) {
        return Err(Error::Refused(format!(
            "--resume: {e}; run without --resume (with --force) to replace it"
        )));
    }
    Ok(Found::Complete)
}

/// True when `side` records a sweep (or the shard `shard` of one) of `spec` on `backend`, with
/// `spec`'s columns.
fn made_by(
    side: &Sidecar,
    spec: &Spec,
    backend: &dyn Backend,
    shard: Option<&ShardRecord>,
) -> bool {
    let (names, _) = columns(spec);
    let rows = shard.map_or(spec.combinations(), |s| s.end - s.start);
    side.spec == spec.text
        && side.backend.short_name() == backend.short_name()
        && side.shard.as_ref() == shard
        && side.rows == rows
        && side.dtype == backend.dtype().descr()
        && side.columns.iter().map(|c| &c.name).eq(names.iter())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::Reference;

    /// `./o.npy` names the output `o.npy` names (a `--resume` through either continues the
    /// other's partial output); another name is another output.
    #[test]
    fn the_fingerprint_ignores_dot_components() {
        let spec = Spec::hover_map();
        let f = |p: &str| fingerprint(&spec, &Reference, Path::new(p));
        assert_eq!(f("./o.npy"), f("o.npy"));
        assert_eq!(f("out/./o.npy"), f("out/o.npy"));
        assert_ne!(f("o.npy"), f("p.npy"));
        assert_ne!(f("o.npy"), f("out/o.npy"));
    }
}
