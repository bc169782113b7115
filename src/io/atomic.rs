//! Output targets and atomic files: checking a target before any work, the temporary file an
//! output is written to, and whole-file writes through a rename.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::{sidecar_path, Error};

/// True when `path` exists and is neither a regular file nor a folder: a device (`/dev/full`,
/// `/dev/null`), a pipe, a socket. Such a target is written straight to — no temporary file, no
/// rename, no sidecar, no manifest — so nothing is ever created beside it (e.g. in `/dev`).
pub fn is_special(path: &Path) -> bool {
    fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Checks an output path before any work starts: its folder exists and is writable, it is not a
/// folder, and it does not exist unless `force`. A special file (see [`is_special`]) is only
/// opened for writing, to check that it can be.
pub fn check_target(path: &Path, force: bool) -> Result<(), Error> {
    if path.is_dir() {
        return Err(Error::Invalid(format!(
            "--out {}: is a directory; give a file name",
            path.display()
        )));
    }
    if path.exists() && !force {
        return Err(Error::Exists {
            path: path.to_path_buf(),
            sidecar: None,
        });
    }
    let side = sidecar_path(path);
    if !force && side != path && side.exists() {
        return Err(Error::Exists {
            path: path.to_path_buf(),
            sidecar: Some(side),
        });
    }
    if is_special(path) {
        return match OpenOptions::new().write(true).open(path) {
            Ok(_) => Ok(()),
            Err(source) => Err(Error::Os {
                path: path.to_path_buf(),
                context: Some(format!("--out {}: cannot write to it", path.display())),
                source,
            }),
        };
    }
    let dir = parent_dir(&resolve(path));
    if !dir.is_dir() {
        return Err(Error::Invalid(format!(
            "--out {}: the folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    // Probe that the folder takes a new file (the temporary one is made the same way).
    let probe = dir.join(format!(".flapsweep-probe-{}", std::process::id()));
    match File::create(&probe) {
        Ok(_) => {
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(source) => Err(Error::Os {
            context: Some(format!(
                "--out {}: cannot write in {}",
                path.display(),
                dir.display()
            )),
            path: dir,
            source,
        }),
    }
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The file a path names: a symbolic link is followed (so that the temporary file goes beside the
/// real file and the rename replaces that file, not the link); anything else is returned as is.
pub fn resolve(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path).unwrap_or(path.to_path_buf()),
        _ => path.to_path_buf(),
    }
}

/// The temporary file an output is written to before the rename.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    parent_dir(path).join(format!(".{name}.partial"))
}

/// Writes a whole file through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let temp = temp_path(path);
    let result = (|| {
        let mut f = File::create(&temp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}
