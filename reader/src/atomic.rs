//! Atomic output files, the one way pumalab and puma-analyze write a file
//! (recordings, reports, JSON, tables, figures, recovered logs).
//!
//! An [`AtomicFile`] is a temporary file beside its target
//! (`NAME.XXXXXX.partial`, or `NAME.XXXXXX.partial.png` where the writer
//! needs the extension), created with the mode any new file of the user's
//! gets (`0666 & !umask`), synced and renamed onto the target only when
//! complete: a failure midway leaves nothing under the final name, and a
//! killed process leaves only the `.partial` beside it. Once
//! [`crate::cancel`] is requested, [`AtomicFile::commit`] refuses and
//! removes the temporary file, so a cancelled command adds nothing.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

/// Whether [`AtomicFile::commit`] may replace an existing target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replace {
    /// Replace what is there.
    Yes,
    /// Fail with [`AtomicError::Exists`] if the target exists (checked
    /// atomically by the rename).
    No,
}

impl Replace {
    /// `Yes` when `force`.
    pub fn when(force: bool) -> Self {
        if force {
            Replace::Yes
        } else {
            Replace::No
        }
    }
}

/// Why an atomic output failed. The OS error is part of the message (and
/// deliberately not a `source`), so `{:#}` chains print it once.
#[derive(Debug, thiserror::Error)]
pub enum AtomicError {
    /// The target exists and [`Replace::No`] was asked for.
    #[error("{}: exists; pass --force to replace it", path.display())]
    Exists {
        /// The target.
        path: PathBuf,
    },
    /// Creating, syncing or renaming failed.
    #[error("{}: {what}: {error}", path.display())]
    Io {
        /// The target (or its directory, for `creating a temporary file`).
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// What the OS said.
        error: io::Error,
    },
    /// [`crate::cancel::request`] was called before the commit: the
    /// temporary file was removed, the target left as it was.
    #[error("{}: not written", path.display())]
    Cancelled {
        /// The target.
        path: PathBuf,
        /// The cancellation.
        #[source]
        source: crate::cancel::Cancelled,
    },
}

impl AtomicError {
    /// The OS error, if there is one.
    pub fn io_error(&self) -> Option<&io::Error> {
        match self {
            AtomicError::Io { error, .. } => Some(error),
            AtomicError::Exists { .. } | AtomicError::Cancelled { .. } => None,
        }
    }
}

/// A temporary file to be committed to its target.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: NamedTempFile,
    target: PathBuf,
}

impl AtomicFile {
    /// A temporary `NAME.XXXXXX.partial` beside `target` (whose directory
    /// is created if missing).
    pub fn new(target: &Path) -> Result<Self, AtomicError> {
        Self::with_suffix(target, "")
    }

    /// As [`new`](Self::new), with `suffix` after `.partial` (`".png"` for
    /// writers that pick the format by extension).
    pub fn with_suffix(target: &Path, suffix: &str) -> Result<Self, AtomicError> {
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        std::fs::create_dir_all(dir).map_err(|error| AtomicError::Io {
            path: dir.to_path_buf(),
            what: "creating the directory",
            error,
        })?;
        let (prefix, suffix) = (format!("{name}."), format!(".partial{suffix}"));
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(&suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // The mode of open(2), which the umask then restricts.
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(dir).map_err(|error| AtomicError::Io {
            path: dir.to_path_buf(),
            what: "creating a temporary file",
            error,
        })?;
        Ok(AtomicFile {
            tmp,
            target: target.to_path_buf(),
        })
    }

    /// The temporary file's path (for writers that open by name).
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// The target.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The open temporary file.
    pub fn file(&self) -> &File {
        self.tmp.as_file()
    }

    /// A second handle on the temporary file (for writers that own one).
    pub fn try_clone(&self) -> Result<File, AtomicError> {
        self.file()
            .try_clone()
            .map_err(|error| self.err("opening", error))
    }

    fn err(&self, what: &'static str, error: io::Error) -> AtomicError {
        AtomicError::Io {
            path: self.target.clone(),
            what,
            error,
        }
    }

    /// Syncs the file and renames it onto the target; returns its size in
    /// bytes. On failure the temporary file is removed; once
    /// [`crate::cancel`] is requested it fails with
    /// [`AtomicError::Cancelled`].
    pub fn commit(self, replace: Replace) -> Result<u64, AtomicError> {
        if let Err(source) = crate::cancel::check() {
            return Err(AtomicError::Cancelled {
                path: self.target,
                source,
            });
        }
        self.file().sync_all().map_err(|e| self.err("writing", e))?;
        let bytes = self
            .file()
            .metadata()
            .map_err(|e| self.err("writing", e))?
            .len();
        let persisted = match replace {
            Replace::Yes => self.tmp.persist(&self.target),
            Replace::No => self.tmp.persist_noclobber(&self.target),
        };
        match persisted {
            Ok(_) => Ok(bytes),
            Err(e) if replace == Replace::No && e.error.kind() == io::ErrorKind::AlreadyExists => {
                Err(AtomicError::Exists { path: self.target })
            }
            Err(e) => Err(AtomicError::Io {
                path: self.target,
                what: "renaming into place",
                error: e.error,
            }),
        }
    }
}

/// Writes `bytes` to `target` atomically, replacing what is there.
pub fn write(target: &Path, bytes: &[u8]) -> Result<(), AtomicError> {
    use std::io::Write as _;
    let out = AtomicFile::new(target)?;
    let mut file = out.file();
    file.write_all(bytes).map_err(|e| out.err("writing", e))?;
    out.commit(Replace::Yes).map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_renames_and_refuses_to_clobber_unless_asked() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        write(&target, b"one").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        let f = AtomicFile::new(&target).unwrap();
        assert!(f
            .path()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("out.txt."));
        let err = f.commit(Replace::No).unwrap_err();
        assert!(matches!(err, AtomicError::Exists { .. }), "{err}");
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        write(&target, b"two").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"two");
        // Nothing left beside it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_dropped_file_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        drop(AtomicFile::with_suffix(&target, ".png").unwrap());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn the_directory_is_created_or_named_in_the_error() {
        let dir = tempfile::tempdir().unwrap();
        write(&dir.path().join("a/b/out.md"), b"x").unwrap();
        assert_eq!(std::fs::read(dir.path().join("a/b/out.md")).unwrap(), b"x");
        let file = dir.path().join("file");
        write(&file, b"").unwrap();
        let err = AtomicFile::new(&file.join("x.md")).unwrap_err();
        let msg = err.to_string();
        let want = format!("{}: creating the directory: ", file.display());
        assert!(msg.starts_with(&want), "{msg}");
        assert!(msg.contains("(os error"), "{msg}");
    }
}
