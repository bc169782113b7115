//! What can go wrong reading and writing outputs, by what the caller may do about it: an
//! operating-system failure ([`Error::Os`], a full disk among them: [`is_disk_full`]), a
//! Zarr store the library could not read or write ([`Error::Zarr`]), an output another process is
//! writing ([`Error::Locked`]), an output that exists ([`Error::Exists`]: pass `--force`), a file
//! that is not what it should be ([`Error::Format`]), or an argument that cannot be used
//! ([`Error::Invalid`]). Each displays as the message the command line prints.

use std::fmt;
use std::path::{Path, PathBuf};

/// An error of the io layer.
#[derive(Debug)]
pub enum Error {
    /// The operating system refused an operation on `path` (read, create, write, rename, lock).
    Os {
        path: PathBuf,
        /// The text shown before the OS message: the path, or what was being done (`--out
        /// map.npy: cannot lock …`); `None` where the caller names the file itself.
        context: Option<String>,
        source: std::io::Error,
    },
    /// The Zarr library failed on a store; `context` names it (and the array).
    Zarr {
        context: String,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Another process holds the lock on the output `path`: wait for it or stop it.
    Locked {
        path: PathBuf,
        lock_file: PathBuf,
        /// The holder's pid and host as its lock file records them (`None` until written).
        pid: Option<u32>,
        host: Option<String>,
    },
    /// The output `path` exists (or, where `sidecar` is set, its sidecar does): pass `--force`
    /// to replace it.
    Exists {
        path: PathBuf,
        sidecar: Option<PathBuf>,
    },
    /// The file or store at `path` is not what it should be: a bad NPY header, not a sweep's
    /// sidecar, an incomplete Zarr store, …
    Format { path: PathBuf, message: String },
    /// An argument that cannot be used: an output name of no known format, a folder where a
    /// file is wanted, a spec a Zarr store cannot hold, a resume point the partial file lacks.
    Invalid(String),
}

/// True when `e` (or an error it wraps) is the operating system's "no space left on the device".
pub fn is_disk_full(e: &(dyn std::error::Error + 'static)) -> bool {
    let mut next = Some(e);
    while let Some(e) = next {
        if let Some(os) = e.downcast_ref::<std::io::Error>() {
            if os.raw_os_error() == Some(libc::ENOSPC)
                || os.kind() == std::io::ErrorKind::StorageFull
            {
                return true;
            }
        }
        next = e.source();
    }
    false
}

impl Error {
    /// An OS error on `path`, shown after the path.
    pub(crate) fn os(path: &Path, source: std::io::Error) -> Error {
        Error::Os {
            path: path.to_path_buf(),
            context: Some(path.display().to_string()),
            source,
        }
    }

    /// A Zarr library error on the store (or file) at `path`, shown after the path.
    pub(crate) fn zarr(
        path: &Path,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Error {
        Error::Zarr {
            context: path.display().to_string(),
            source: Box::new(source),
        }
    }

    /// `path` is not what it should be: `message` says why.
    pub(crate) fn format(path: &Path, message: impl Into<String>) -> Error {
        Error::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Os {
                context: Some(c),
                source,
                ..
            } => write!(f, "{c}: {source}"),
            Error::Os { source, .. } => source.fmt(f),
            Error::Zarr { context, source } => write!(f, "{context}: {source}"),
            Error::Locked {
                path,
                lock_file,
                pid,
                host,
            } => {
                let who = match (pid, host) {
                    (Some(pid), Some(host)) => format!("pid {pid} on {host}"),
                    _ => "whose pid is not yet written".into(),
                };
                let shown = path
                    .file_name()
                    .map_or(path.display().to_string(), |n| n.to_string_lossy().into());
                write!(
                    f,
                    "another flapsweep ({who}) is writing {shown}; wait for it or stop it (lock file {})",
                    lock_file.display()
                )
            }
            Error::Exists {
                path,
                sidecar: None,
            } => write!(
                f,
                "--out {}: exists; pass --force to replace it (it is left as it is)",
                path.display()
            ),
            Error::Exists {
                path,
                sidecar: Some(side),
            } => write!(
                f,
                "--out {}: its sidecar {} exists; pass --force to replace both (they are left as they are)",
                path.display(),
                side.display()
            ),
            Error::Format { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Invalid(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Os { source, .. } => Some(source),
            Error::Zarr { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{check_target, Format};
    use super::*;

    /// Each kind displays as the text the command line has always printed: the texts of
    /// tests/bad_input.rs, tests/sensitivity.rs and tests/signals.rs.
    #[test]
    fn errors_display_as_todays_messages() {
        let e = Format::from_path(Path::new("o.txt")).unwrap_err();
        assert!(matches!(e, Error::Invalid(_)), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("--out o.txt: the file name must end in .npy or .csv"),
            "{e}"
        );
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        let e = check_target(&manifest, false).unwrap_err();
        assert!(matches!(e, Error::Exists { sidecar: None, .. }), "{e:?}");
        assert_eq!(
            e.to_string(),
            format!(
                "--out {}: exists; pass --force to replace it (it is left as it is)",
                manifest.display()
            )
        );
        let locked = Error::Locked {
            path: "run/o.npy".into(),
            lock_file: "run/.o.npy.lock".into(),
            pid: Some(4242),
            host: Some("node12".into()),
        };
        assert_eq!(
            locked.to_string(),
            "another flapsweep (pid 4242 on node12) is writing o.npy; wait for it or stop it (lock file run/.o.npy.lock)"
        );
    }

    /// A full disk is recognised through the OS error, whatever the message around it.
    #[test]
    fn a_full_disk_is_recognised() {
        let full = Error::os(
            Path::new("map.json"),
            std::io::Error::from_raw_os_error(libc::ENOSPC),
        );
        assert!(is_disk_full(&full));
        assert!(full.to_string().starts_with("map.json: "), "{full}");
        let other = Error::os(
            Path::new("map.json"),
            std::io::Error::from_raw_os_error(libc::EACCES),
        );
        assert!(!is_disk_full(&other));
    }
}
