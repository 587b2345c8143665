//! Opening a rosbag2 `.db3` database read-only, without writing a byte
//! beside it, with SQLite's memory bounded; and SQLite's errors as
//! [`IngestError::Sqlite`] naming the file and what was being read.
//!
//! - Flags: `SQLITE_OPEN_READ_ONLY | SQLITE_OPEN_NO_MUTEX | SQLITE_OPEN_URI`,
//!   `mode=ro`, and `PRAGMA query_only`: no statement can write.
//! - A rollback-journal database is read as is (readers create no journal).
//! - A WAL database without a `-wal` file beside it is opened with
//!   `immutable=1`: there is nothing to merge, and a plain read-only open
//!   would create `-wal` and `-shm` files in the bag directory. With a
//!   `-wal` and `-shm` (a recorder still writing, or one that died) it is
//!   opened normally, using both, creating neither. With a `-wal` but no
//!   `-shm` (a copy from another machine; a recorder in exclusive locking
//!   mode), SQLite would create the `-shm` beside the bag: the database and
//!   its WAL are read from a private copy instead ([`wal_without_shm`] tells
//!   `scratch` to make one), where SQLite makes its `-shm`. Where no copy
//!   could be made (over the size limit, no writable temporary directory)
//!   the database is read with `immutable=1`, without the WAL's frames, and
//!   the issue `scratch` recorded makes the log partial.
//! - A database decompressed from a whole-file zstd split is opened in its
//!   private directory; errors still name the split.
//! - Locks: a database another connection holds an exclusive lock on is
//!   waited for [`BUSY_TIMEOUT`], then refused with an error naming the file.
//!   Not `immutable=1`: a writer mid-transaction leaves pages half-written,
//!   and reading them would give wrong data without saying so.
//! - Memory: an 8 MiB page cache, no memory map, temporary B-trees (the
//!   sort of a database without `timestamp_idx`) in temporary files in the
//!   system's temporary directory, never in the bag's.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, OpenFlags};

use crate::ingest::error::IngestError;
use crate::ingest::scratch::Scratch;

/// How long a locked database is waited for.
pub(super) const BUSY_TIMEOUT: Duration = Duration::from_millis(1000);

/// SQLite's page cache per connection, KiB.
const CACHE_KIB: i64 = 8 * 1024;

/// An [`IngestError::Sqlite`] for `path`.
pub(super) fn error(
    path: &Path,
    what: impl Into<String>,
    e: impl std::fmt::Display,
) -> IngestError {
    let mut reason = e.to_string();
    if reason.contains("database is locked") || reason.contains("database table is locked") {
        reason.push_str(" (another process holds a lock on it, e.g. a recorder still writing; retry when it is done, or read a copy)");
    }
    IngestError::Sqlite {
        path: path.to_owned(),
        what: what.into(),
        reason,
    }
}

/// An open database and what opening it found worth saying.
pub(super) struct Db {
    pub conn: Connection,
    pub issues: Vec<IngestError>,
}

fn side(path: &Path, suffix: &str) -> PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push(suffix);
    PathBuf::from(p)
}

/// The `-wal` of the database `path` when it is a WAL database whose
/// `-wal` has no `-shm` beside it (reading its frames in place would
/// create one); `None` for any other file.
pub(crate) fn wal_without_shm(path: &Path) -> Result<Option<PathBuf>, IngestError> {
    let wal = side(path, "-wal");
    if !wal.is_file() || side(path, "-shm").exists() || !is_wal(path, path)? {
        return Ok(None);
    }
    Ok(Some(wal))
}

/// Opens `path` read-only (see the module doc), or its private copy.
pub(super) fn open(path: &Path, scratch: Option<&Scratch>) -> Result<Db, IngestError> {
    let issues = Vec::new();
    let file = scratch.and_then(Scratch::db_path).unwrap_or(path);
    let wal_mode = is_wal(path, file)?;
    let immutable = if wal_mode {
        match (side(file, "-wal").exists(), side(file, "-shm").exists()) {
            (false, _) => true,
            (true, true) => false,
            // A private copy: SQLite makes its -shm there. In place: the
            // WAL is left unread (`scratch` said so; see the module doc).
            (true, false) => scratch.is_none(),
        }
    } else {
        false
    };
    let uri = format!(
        "file:{}?mode=ro{}",
        uri_escape(file),
        if immutable { "&immutable=1" } else { "" }
    );
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
        | OpenFlags::SQLITE_OPEN_NO_MUTEX
        | OpenFlags::SQLITE_OPEN_URI;
    let conn = Connection::open_with_flags(&uri, flags)
        .map_err(|e| error(path, "opening the database", e))?;
    conn.busy_timeout(BUSY_TIMEOUT)
        .map_err(|e| error(path, "opening the database", e))?;
    for (pragma, value) in [
        ("query_only", 1i64),
        ("cache_size", -CACHE_KIB),
        ("mmap_size", 0),
        ("temp_store", 1),
    ] {
        conn.pragma_update(None, pragma, value)
            .map_err(|e| error(path, "opening the database", e))?;
    }
    Ok(Db { conn, issues })
}

/// Whether the SQLite header of `file` (the database `path` or its
/// private copy) says WAL mode (file format read/write versions 2).
fn is_wal(path: &Path, file: &Path) -> Result<bool, IngestError> {
    use std::io::Read as _;
    let mut head = [0u8; 20];
    let mut f = std::fs::File::open(file).map_err(|e| IngestError::io(path, e))?;
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(IngestError::io(path, e)),
        }
    }
    Ok(n == head.len() && head.starts_with(b"SQLite format 3\0") && head[18] == 2 && head[19] == 2)
}

/// `path` as the path part of a `file:` URI: every byte but unreserved
/// ones and `/` percent-encoded.
fn uri_escape(path: &Path) -> String {
    let bytes = path.as_os_str().as_encoded_bytes();
    let mut out = String::with_capacity(bytes.len());
    for &b in bytes {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::uri_escape;
    use std::path::Path;

    #[test]
    fn uri_escapes_what_sqlite_would_read_as_syntax() {
        assert_eq!(
            uri_escape(Path::new("/a b/c?d#e%f.db3")),
            "/a%20b/c%3Fd%23e%25f.db3"
        );
    }
}
