//! Output targets and atomic files: checking a target before any work, the temporary file an
//! output is written to, whole-file writes through a rename, and the one way every side file
//! (a temporary `.NAME.partial`, a sidecar's or manifest's temporary, the lock, the probe) is
//! opened: never through a symbolic link, never onto a file that is not this user's own
//! ([`create_new`], [`open_own`]).

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use super::{sidecar_path, Error};

/// This process's effective user.
fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Why a side file's name cannot be used: something other than a file of this user's is there.
fn not_ours(path: &Path, what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!(
            "{} is {what}, not a file of this user's; flapsweep never writes through it (remove it if it is not someone's)",
            path.display()
        ),
    )
}

/// What a name holds, for [`not_ours`], or `None` when it is a plain file of this user's with one
/// link (safe to replace or reopen).
fn foreign(m: &fs::Metadata) -> Option<&'static str> {
    let t = m.file_type();
    if t.is_symlink() {
        Some("a symbolic link")
    } else if !t.is_file() {
        Some("not a regular file")
    } else if m.uid() != euid() {
        Some("another user's file")
    } else if m.nlink() != 1 {
        Some("a file with several hard links")
    } else {
        None
    }
}

/// Creates `path` as a new, empty file of this process's, read-write: `O_CREAT | O_EXCL |
/// O_NOFOLLOW`, so that nothing already at the name (a planted symbolic link, another user's
/// file) is ever opened, followed or truncated. A leftover of an earlier run of this user's (a
/// plain file, one link) is removed first; anything else there is refused, naming it.
pub fn create_new(path: &Path) -> io::Result<File> {
    match fs::symlink_metadata(path) {
        Ok(m) => match foreign(&m) {
            None => fs::remove_file(path)?,
            Some(what) => return Err(not_ours(path, what)),
        },
        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    exclusive(path)
}

/// `open(path, O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666)`.
fn exclusive(path: &Path) -> io::Result<File> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .mode(0o666)
        .open(path)
}

/// Opens an existing side file of this user's read-write (a partial file to resume): never
/// through a symbolic link, and only a plain file of this user's with one link.
pub fn open_own(path: &Path) -> io::Result<File> {
    let f = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => not_ours(path, "a symbolic link"),
            _ => e,
        })?;
    match foreign(&f.metadata()?) {
        None => Ok(f),
        Some(what) => Err(not_ours(path, what)),
    }
}

/// Opens (creating if need be) a shared side file that is never truncated by name (the lock):
/// `O_CREAT | O_NOFOLLOW`, and only a plain file with one link, so that a planted link can
/// neither be followed nor its target truncated.
pub fn open_shared(path: &Path) -> io::Result<File> {
    let f = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
        .mode(0o666)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => not_ours(path, "a symbolic link"),
            _ => e,
        })?;
    let m = f.metadata()?;
    if !m.file_type().is_file() {
        return Err(not_ours(path, "not a regular file"));
    }
    if m.nlink() != 1 {
        return Err(not_ours(path, "a file with several hard links"));
    }
    Ok(f)
}

/// Syncs a folder, so that the renames in it are durable.
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}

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
    check(path, force, true)
}

/// [`check_target`] for an output written from `inputs` (the files it reads: a map and its
/// sidecar, shards, a forces file), which it must never replace, `--force` or not; `sidecar`:
/// whether the output gets a sidecar (`NAME.json`), which must not exist either unless `force`
/// and must not be an input.
pub fn check_output(
    path: &Path,
    force: bool,
    inputs: &[&Path],
    sidecar: bool,
) -> Result<(), Error> {
    let mut outs = vec![path.to_path_buf()];
    if sidecar {
        outs.push(sidecar_path(path));
    }
    for input in inputs {
        let mut ins = vec![input.to_path_buf()];
        if input.extension().is_some_and(|e| e != "json") {
            ins.push(sidecar_path(input));
        }
        for o in &outs {
            if let Some(i) = ins.iter().find(|i| same_file(o, i)) {
                return Err(Error::Invalid(format!(
                    "--out {}: {} is the same file as {}, an input of this command; write the output elsewhere",
                    path.display(),
                    o.display(),
                    i.display()
                )));
            }
        }
    }
    check(path, force, sidecar)
}

/// True when `a` and `b` both exist and are one file (after symbolic links).
fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

fn check(path: &Path, force: bool, sidecar: bool) -> Result<(), Error> {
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
    if sidecar && !force && side != path && side.exists() {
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
    // Probe that the folder takes a new file (the temporary one is made the same way), under a
    // name of its own: a name someone else holds is skipped, never opened.
    let mut last = None;
    for attempt in 0..8u32 {
        let probe = dir.join(format!(".flapsweep-probe-{}-{attempt}", std::process::id()));
        match exclusive(&probe) {
            Ok(_) => {
                let _ = fs::remove_file(&probe);
                return Ok(());
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => {
                last = Some(e);
                break;
            }
        }
    }
    Err(Error::Os {
        context: Some(format!(
            "--out {}: cannot write in {}",
            path.display(),
            dir.display()
        )),
        path: dir,
        source: last.expect("at least one attempt"),
    })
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

/// Writes a whole file through a temporary file ([`create_new`]) and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let temp = temp_path(path);
    let mut f = create_new(&temp)?;
    let result = (|| {
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}
