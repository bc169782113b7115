//! One writer per output: an exclusive advisory lock (`flock`) on a lock file beside the output
//! that holds the writer's pid and host. The lock is per output *stem* (`map.npy`, `map.csv` and
//! `map.zarr` → `.map.lock`), since they share the sidecar `map.json`. The file is opened
//! without following links ([`super::atomic::open_shared`]). The kernel drops the lock
//! when its holder dies, however it dies, so a lock file left by a killed writer is simply taken
//! over by the next one.

use std::fs::{self, File};
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use super::Error;

/// The exclusive lock on an output; released (and its file removed) when dropped.
#[derive(Debug)]
pub struct OutputLock {
    /// Held open for its flock.
    _file: File,
    path: PathBuf,
}

/// The lock file beside `out`: `map.npy` → `.map.lock`, one for every output that shares the
/// sidecar `map.json` (beside the real file if `out` is a symbolic link).
pub fn lock_path(out: &Path) -> PathBuf {
    let real = super::resolve(out);
    let name = real
        .with_extension("")
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    real.with_file_name(format!(".{name}.lock"))
}

/// This machine's host name (`?` when it cannot be read).
fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most that many bytes.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return "?".into();
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

/// `flock(fd, LOCK_EX | LOCK_NB)`: Ok(true) when taken, Ok(false) when another process holds it.
fn try_flock(file: &File) -> std::io::Result<bool> {
    // SAFETY: the descriptor belongs to `file`, open for the whole call.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

impl OutputLock {
    /// Takes the lock on `out` before anything of it is written. Refused at once, naming the
    /// output and the holder, while another process holds it; a lock file whose holder is gone
    /// is taken over.
    pub fn acquire(out: &Path) -> Result<OutputLock, Error> {
        let path = lock_path(out);
        let err = |source: std::io::Error| Error::Os {
            path: path.clone(),
            context: Some(format!(
                "--out {}: cannot lock {}",
                out.display(),
                path.display()
            )),
            source,
        };
        loop {
            let mut file = super::atomic::open_shared(&path).map_err(err)?;
            if !try_flock(&file).map_err(err)? {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let mut words = holder.split_whitespace();
                let (pid, host) = match (words.next().and_then(|p| p.parse().ok()), words.next()) {
                    (Some(pid), Some(host)) => (Some(pid), Some(host.to_string())),
                    _ => (None, None),
                };
                return Err(Error::Locked {
                    path: out.to_path_buf(),
                    lock_file: path,
                    pid,
                    host,
                });
            }
            // A holder that was finishing may have removed the file between our open and our
            // lock: then the lock is on a file no one else will open, so start again.
            let same = match (fs::symlink_metadata(&path), file.metadata()) {
                (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
                _ => false,
            };
            if !same {
                continue;
            }
            file.set_len(0).map_err(err)?;
            file.seek(SeekFrom::Start(0)).map_err(err)?;
            writeln!(file, "{} {}", std::process::id(), host_name()).map_err(err)?;
            file.sync_all().map_err(err)?;
            return Ok(OutputLock { _file: file, path });
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held, so no one can lock the old file after we let go of it.
        // The flock itself goes with the descriptor, closed after this.
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_and_a_stale_file_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("flapsweep-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let out = dir.join("map.npy");
        // A lock file left by a writer that is gone: nobody holds its flock.
        fs::write(lock_path(&out), "4242 node12\n").unwrap();
        let first = OutputLock::acquire(&out).expect("a stale lock file is taken over");
        let text = fs::read_to_string(first.path()).unwrap();
        assert!(
            text.starts_with(&format!("{} ", std::process::id())),
            "{text}"
        );
        // flock locks belong to the open file, so a second open in this process conflicts too.
        let e = OutputLock::acquire(&out).unwrap_err().to_string();
        assert!(
            e.contains(&format!("pid {} on", std::process::id()))
                && e.contains("is writing map.npy"),
            "{e}"
        );
        drop(first);
        assert!(!lock_path(&out).exists(), "the lock file outlives its lock");
        let again = OutputLock::acquire(&out).expect("a released lock can be taken");
        drop(again);
        let _ = fs::remove_dir_all(&dir);
    }
}
