//! Private temporary copies an opened input is read from instead of the
//! user's file, owned by the input and removed with it; never anything
//! beside the bag.
//!
//! Two inputs need one:
//! - a split rosbag2 compressed whole (`compression_mode: file`,
//!   `NAME_0.mcap.zstd`, `NAME_0.db3.zstd`; told by the zstd frame magic,
//!   whatever its name): the readers seek (MCAP's summary, chunk index and
//!   read-ahead; SQLite's pages), so it is decompressed, streaming, once,
//!   when the log is opened;
//! - a WAL database whose `-wal` has no `-shm` beside it (a copy from
//!   another machine; rosbag2's exclusive-locking recorder): SQLite would
//!   create the `-shm` beside the bag to read the WAL's frames, so the
//!   database and its WAL are copied and read together elsewhere.
//!
//! [`Scratch`] is the one mechanism: it lives in the system's temporary
//! directory (`TMPDIR`), is private to the user (a 0700 directory, 0600
//! files), and is held by the [`super::FileSummary`] through an `Arc`, so
//! it lasts while any reader of the file does and is removed when the last
//! one is dropped.
//! - A decompressed MCAP or ROS 1 file is [`Scratch::Unlinked`]: written into
//!   [`tempfile::tempfile`] (`O_TMPFILE` on Linux: it never has a name), so
//!   nothing is left behind even if the process is killed. Every reader
//!   opens its own view of the one handle with positioned reads (`pread`),
//!   so the prefetch worker and the stream do not share a file position.
//! - SQLite opens files by name, and opens a database again for each
//!   connection (the summary's, the stream's), so a database is a
//!   [`Scratch::Dir`]: a private directory holding it (and its `-wal`, and
//!   the `-shm` SQLite makes there), removed on drop. Opening an unlinked
//!   file through `/proc/self/fd/N` with `immutable=1` was considered:
//!   Linux only, and it cannot read a WAL (that needs a `-shm` next to a
//!   name); the directory works everywhere for both. Its cost: a process
//!   killed by SIGKILL leaves the directory in the temporary directory.
//!
//! Size: the bytes written are bounded by [`ReadOptions::scratch_bytes`]
//! (`--scratch-limit`, default [`DEFAULT_SCRATCH_BYTES`]). A split that
//! decompresses to more is refused, naming it and the limit; a WAL copy
//! that would exceed it, or a temporary directory that cannot be written,
//! leaves the WAL unread with an issue that makes the log partial.
//!
//! Damage: a whole-file zstd stream that fails to decompress part way is
//! read as far as it decompressed, with an issue naming the split and the
//! byte count (the format reader then says where its data stops, as for a
//! file cut short).

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::error::{IngestError, Result};
use super::format::Format;
use super::options::ReadOptions;

/// The first four bytes of every zstd frame.
pub(crate) const ZSTD_MAGIC: [u8; 4] = [0x28, 0xB5, 0x2F, 0xFD];

/// How rosbag2 compressed a file (`compression_mode` in `metadata.yaml`;
/// the format is always zstd).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CompressionMode {
    /// The whole split is one zstd stream (read from a private decompressed copy).
    File,
    /// Each message's data is a zstd frame (decompressed as it is streamed).
    Message,
}

/// A private temporary copy of one input file (see the module doc).
#[derive(Debug)]
pub(crate) enum Scratch {
    /// A nameless file, read through positioned reads of this handle.
    Unlinked(File),
    /// A private directory holding the database `db`, removed on drop.
    Dir {
        /// Kept for its `Drop`, which removes the directory.
        _dir: tempfile::TempDir,
        /// The database inside it.
        db: PathBuf,
    },
}

impl Scratch {
    /// The path SQLite opens, for a [`Scratch::Dir`].
    pub(crate) fn db_path(&self) -> Option<&Path> {
        match self {
            Scratch::Dir { db, .. } => Some(db),
            Scratch::Unlinked(_) => None,
        }
    }
}

/// What opening one input file needed: its private copy, if any, the
/// compression found, and the issues met.
#[derive(Debug, Default)]
pub(crate) struct Prepared {
    pub scratch: Option<Scratch>,
    pub compression: Option<CompressionMode>,
    pub issues: Vec<IngestError>,
}

/// Look at `path`'s first bytes and make the private copy it needs: a
/// decompressed copy of a split compressed whole, or a copy of a database
/// with `wal`, its write-ahead log without a `-shm` (the sqlite3 reader
/// tells: `sqlite::wal_without_shm`).
pub(crate) fn prepare(path: &Path, wal: Option<PathBuf>, opts: &ReadOptions) -> Result<Prepared> {
    let mut head = [0u8; 4];
    let n = read_head(path, &mut head)?;
    if n == head.len() && head == ZSTD_MAGIC {
        return decompress(path, opts.scratch_bytes);
    }
    let mut out = Prepared::default();
    if let Some(wal) = wal {
        match copy_database(path, &wal, opts.scratch_bytes) {
            Ok(s) => out.scratch = Some(s),
            Err(reason) => out.issues.push(IngestError::Scratch {
                path: wal,
                what: "the write-ahead log (a -wal without its -shm)".into(),
                reason: format!(
                    "not read, so the messages in its frames are missing: {reason} \
                     (reading it in place would create a -shm file beside the bag)"
                ),
            }),
        }
    }
    Ok(out)
}

fn read_head(path: &Path, head: &mut [u8]) -> Result<usize> {
    let mut f = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(IngestError::io(path, e)),
        }
    }
    Ok(n)
}

/// A new private directory in the system's temporary directory.
fn private_dir() -> io::Result<tempfile::TempDir> {
    let mut b = tempfile::Builder::new();
    b.prefix("puma-analyze-");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        b.permissions(std::fs::Permissions::from_mode(0o700));
    }
    b.tempdir()
}

/// A new file at `path`, readable and writable by the user only.
fn create_private(path: &Path) -> io::Result<File> {
    let mut o = std::fs::OpenOptions::new();
    o.read(true).write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        o.mode(0o600);
    }
    o.open(path)
}

fn scratch_error(path: &Path, what: &str, reason: impl std::fmt::Display) -> IngestError {
    IngestError::Scratch {
        path: path.to_owned(),
        what: what.to_owned(),
        reason: reason.to_string(),
    }
}

const WHAT_FILE: &str = "its whole-file zstd compression (rosbag2 `compression_mode: file`)";

/// Decompress the zstd stream `path` into a private copy, at most `limit`
/// bytes: into a nameless file, then, when it turns out to be a SQLite
/// database (which needs a name), copied into a private directory.
fn decompress(path: &Path, limit: u64) -> Result<Prepared> {
    let tmp = |e: io::Error| {
        scratch_error(
            path,
            WHAT_FILE,
            format!(
                "cannot make a private temporary file in {} to decompress it into: {e}",
                std::env::temp_dir().display()
            ),
        )
    };
    let named = path.file_name().is_some_and(|n| {
        n.to_string_lossy()
            .to_ascii_lowercase()
            .ends_with(".db3.zstd")
    });
    let mut issues = Vec::new();
    let (file, db, dir) = if named {
        let dir = private_dir().map_err(tmp)?;
        let db = dir.path().join("bag.db3");
        (create_private(&db).map_err(tmp)?, Some(db), Some(dir))
    } else {
        (tempfile::tempfile().map_err(tmp)?, None, None)
    };
    let mut file = file;
    let src = File::open(path).map_err(|e| IngestError::io(path, e))?;
    let written = stream_into(path, src, &mut file, limit, &mut issues)?;
    let mut head = [0u8; 16];
    file.seek(SeekFrom::Start(0)).map_err(tmp)?;
    let got = file.read(&mut head).map_err(tmp)?;
    let is_db = Format::sniff(&head[..got]) == Some(Format::Sqlite3);
    let scratch = match (is_db, dir, db) {
        (true, Some(dir), Some(db)) => Scratch::Dir { _dir: dir, db },
        (true, _, _) => {
            // A database under another name: it needs one after all.
            let dir = private_dir().map_err(tmp)?;
            let db = dir.path().join("bag.db3");
            let mut to = create_private(&db).map_err(tmp)?;
            file.seek(SeekFrom::Start(0)).map_err(tmp)?;
            io::copy(&mut (&mut file).take(written), &mut to).map_err(tmp)?;
            Scratch::Dir { _dir: dir, db }
        }
        // Not a database: drop the name (and directory), keep the handle.
        (false, _, _) => Scratch::Unlinked(file),
    };
    Ok(Prepared {
        scratch: Some(scratch),
        compression: Some(CompressionMode::File),
        issues,
    })
}

/// Decompress `src` into `to`; returns the bytes written. A stream that
/// fails part way keeps what came before, with an issue.
fn stream_into(
    path: &Path,
    src: File,
    to: &mut File,
    limit: u64,
    issues: &mut Vec<IngestError>,
) -> Result<u64> {
    let mut dec = zstd::stream::read::Decoder::new(src)
        .map_err(|e| scratch_error(path, WHAT_FILE, format!("zstd init failed: {e}")))?;
    let mut buf = vec![0u8; 256 << 10];
    let mut total = 0u64;
    loop {
        let n = match dec.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => {
                issues.push(IngestError::Compression {
                    path: path.to_owned(),
                    what: WHAT_FILE.into(),
                    reason: if total == 0 {
                        format!(
                            "the zstd stream is damaged before its first decompressed byte ({e})"
                        )
                    } else {
                        format!(
                            "the zstd stream is damaged after {total} decompressed bytes ({e}): \
                             read as far as it decompresses"
                        )
                    },
                });
                break;
            }
        };
        if total + n as u64 > limit {
            return Err(scratch_error(
                path,
                WHAT_FILE,
                format!(
                    "it decompresses to more than the limit of {limit} bytes for private \
                     temporary copies; raise it with --scratch-limit, or decompress the \
                     split yourself (`zstd -d`) and read that"
                ),
            ));
        }
        to.write_all(&buf[..n]).map_err(|e| {
            scratch_error(
                path,
                WHAT_FILE,
                format!(
                    "writing the decompressed copy in {} failed after {total} bytes: {e}",
                    std::env::temp_dir().display()
                ),
            )
        })?;
        total += n as u64;
    }
    Ok(total)
}

/// Copy the database `db` and its `wal` into a private directory, together
/// at most `limit` bytes; why not, as a sentence.
fn copy_database(db: &Path, wal: &Path, limit: u64) -> std::result::Result<Scratch, String> {
    let size = |p: &Path| {
        std::fs::metadata(p)
            .map(|m| m.len())
            .map_err(|e| format!("{}: {e}", p.display()))
    };
    let total = size(db)? + size(wal)?;
    if total > limit {
        return Err(format!(
            "the database and its WAL are {total} bytes together, more than the limit of \
             {limit} bytes for private temporary copies (--scratch-limit)"
        ));
    }
    let dir = private_dir().map_err(|e| {
        format!(
            "cannot make a private temporary directory in {} to copy them into: {e}",
            std::env::temp_dir().display()
        )
    })?;
    let to_db = dir.path().join("bag.db3");
    let to_wal = dir.path().join("bag.db3-wal");
    for (from, to) in [(db, &to_db), (wal, &to_wal)] {
        let copy = || -> io::Result<()> {
            let mut out = create_private(to)?;
            let src = File::open(from)?;
            // The sizes were checked: a file still growing is cut there.
            io::copy(&mut src.take(limit), &mut out)?;
            Ok(())
        };
        copy().map_err(|e| {
            format!(
                "copying {} into {} failed: {e}",
                from.display(),
                dir.path().display()
            )
        })?;
    }
    Ok(Scratch::Dir {
        _dir: dir,
        db: to_db,
    })
}

/// A view of a [`Scratch::Unlinked`] file with its own position: reads
/// are positioned (`pread`), so several views of one handle never share
/// an offset.
pub(crate) struct View {
    file: File,
    pos: u64,
    len: u64,
}

impl View {
    pub(crate) fn of(file: &File) -> io::Result<View> {
        let file = file.try_clone()?;
        let len = file.metadata()?.len();
        Ok(View { file, pos: 0, len })
    }

    pub(crate) fn len(&self) -> u64 {
        self.len
    }
}

impl Read for View {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        #[cfg(unix)]
        let n = std::os::unix::fs::FileExt::read_at(&self.file, buf, self.pos)?;
        #[cfg(windows)]
        let n = std::os::windows::fs::FileExt::seek_read(&self.file, buf, self.pos)?;
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for View {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        let target = match to {
            SeekFrom::Start(o) => Some(o),
            SeekFrom::End(d) => self.len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos = target
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "seek before the start"))?;
        Ok(self.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_of_one_handle_keep_their_own_positions() {
        let mut f = tempfile::tempfile().unwrap();
        f.write_all(b"0123456789").unwrap();
        let (mut a, mut b) = (View::of(&f).unwrap(), View::of(&f).unwrap());
        let mut x = [0u8; 3];
        a.seek(SeekFrom::Start(5)).unwrap();
        a.read_exact(&mut x).unwrap();
        assert_eq!(&x, b"567");
        b.read_exact(&mut x).unwrap();
        assert_eq!(&x, b"012");
        a.read_exact(&mut x[..2]).unwrap();
        assert_eq!(&x[..2], b"89");
        assert_eq!(a.read(&mut x).unwrap(), 0);
        assert_eq!(b.seek(SeekFrom::End(-1)).unwrap(), 9);
    }
}
