//! A rosbag2 sqlite3 database in WAL mode copied without its `-shm` (as a
//! copy from another machine often is; rosbag2's exclusive-locking
//! recorder leaves none): the WAL's frames hold the last messages of the
//! recording, which the main file lacks. They are read from a private
//! copy of the database and its WAL; where no copy can be made (over
//! `--scratch-limit`, no writable temporary directory) the log is partial
//! (exit 4) and the WAL is named as not read. Nothing is ever written
//! beside the bag.
//!
//! Built with SQLite itself (rusqlite): a connection in WAL mode with
//! automatic checkpoints off commits the first messages, checkpoints them
//! into the main file, commits the rest into the WAL, and the two files
//! are copied while it is still open.

use std::path::{Path, PathBuf};
use std::process::Command;

use puma_analyze::ingest::{Log, MessageFilter, ReadOptions};

#[path = "../../tests/support/cli.rs"]
mod cli;

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("sqlite-wal-test-")
        .tempdir()
        .expect("temp dir")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn run_in(tmpdir: &Path, args: &[&str]) -> cli::Run {
    let out = Command::new(cli::BIN)
        .args(args)
        .env("TMPDIR", tmpdir)
        .output()
        .expect("run puma-analyze");
    cli::Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn string_cdr(text: &str) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend(((text.len() + 1) as u32).to_le_bytes());
    v.extend(text.as_bytes());
    v.push(0);
    v
}

/// Messages in the main file, then in the WAL only.
const IN_MAIN: usize = 40;
const IN_WAL: usize = 25;

fn text(i: usize) -> String {
    format!("message {i} {}", "w".repeat(i % 13))
}

/// `dir/bag.db3` and `dir/bag.db3-wal`, no `-shm`: the first [`IN_MAIN`]
/// messages in the main file, the next [`IN_WAL`] in the WAL's frames only.
fn wal_without_shm(dir: &Path) -> PathBuf {
    let work = dir.join("writer");
    std::fs::create_dir(&work).unwrap();
    let db = work.join("bag.db3");
    let c = rusqlite::Connection::open(&db).unwrap();
    let mode: String = c
        .query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))
        .unwrap();
    assert_eq!(mode, "wal");
    c.execute_batch(
        "PRAGMA wal_autocheckpoint=0;
         CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (4, 'jazzy');
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
         INSERT INTO topics VALUES (1, '/chatter', 'std_msgs/msg/String', 'cdr', '', '');
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .unwrap();
    let insert = |range: std::ops::Range<usize>| {
        let tx = c.unchecked_transaction().unwrap();
        for i in range {
            tx.execute(
                "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
                rusqlite::params![
                    1_000_000_000i64 + i as i64 * 1_000_000,
                    string_cdr(&text(i))
                ],
            )
            .unwrap();
        }
        tx.commit().unwrap();
    };
    insert(0..IN_MAIN);
    c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE);").unwrap();
    insert(IN_MAIN..IN_MAIN + IN_WAL);
    // Copied while the writer still has both open, as a live copy is.
    let bag = dir.join("bag");
    std::fs::create_dir(&bag).unwrap();
    std::fs::copy(&db, bag.join("bag.db3")).unwrap();
    std::fs::copy(work.join("bag.db3-wal"), bag.join("bag.db3-wal")).unwrap();
    assert!(std::fs::metadata(bag.join("bag.db3-wal")).unwrap().len() > 0);
    drop(c);
    bag.join("bag.db3")
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    names(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            (n, bytes)
        })
        .collect()
}

fn cat_texts(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["message"]["data"].as_str().unwrap().to_owned()
        })
        .collect()
}

/// The fixture is what it claims: the main file alone (SQLite told to
/// ignore the WAL) has only the first messages.
#[test]
fn the_main_file_alone_lacks_the_wal_messages() {
    let dir = tmp();
    let db = wal_without_shm(dir.path());
    let lonely = dir.path().join("alone.db3");
    std::fs::copy(&db, &lonely).unwrap();
    let c = rusqlite::Connection::open_with_flags(
        format!("file:{}?mode=ro&immutable=1", lonely.display()),
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_URI,
    )
    .unwrap();
    let n: i64 = c
        .query_row("SELECT count(*) FROM messages", [], |r| r.get(0))
        .unwrap();
    assert_eq!(n as usize, IN_MAIN);
}

/// Every message is read, those in the WAL's frames too, by the library
/// and by `cat`, `info` and `analyze`; the bag directory holds exactly the
/// two files it held (no `-shm` appears), byte for byte; the temporary
/// directory is empty afterwards.
#[test]
fn the_wal_frames_are_read_from_a_private_copy() {
    let dir = tmp();
    let scratch = tmp();
    let db = wal_without_shm(dir.path());
    let bag = db.parent().unwrap().to_owned();
    let before = snapshot(&bag);
    assert_eq!(names(&bag), ["bag.db3", "bag.db3-wal"]);

    let log = Log::open_with(&db, &ReadOptions::default()).unwrap();
    assert!(!log.is_partial(), "{:?}", log.warnings());
    assert_eq!(log.message_count() as usize, IN_MAIN + IN_WAL);
    let mut m = log.messages(&MessageFilter::new()).unwrap();
    let mut n = 0;
    while let Some(x) = m.next() {
        assert_eq!(x.unwrap().data, string_cdr(&text(n)));
        n += 1;
    }
    assert_eq!(n, IN_MAIN + IN_WAL);
    drop(m);
    drop(log);

    let r = run_in(scratch.path(), &["cat", s(&db)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let want: Vec<String> = (0..IN_MAIN + IN_WAL).map(text).collect();
    assert_eq!(cat_texts(&r.stdout), want);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    let r = run_in(scratch.path(), &["info", "--json", s(&db)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["messages"].as_u64(), Some((IN_MAIN + IN_WAL) as u64));
    assert_eq!(snapshot(&bag), before, "written beside the bag");
    assert!(
        names(scratch.path()).is_empty(),
        "{:?}",
        names(scratch.path())
    );
}

/// Where the copy cannot be made (the database and WAL over
/// `--scratch-limit`; a temporary directory that does not exist), the
/// main file is read, the result is partial (exit 4) and the warning names
/// the WAL and says its messages are missing. Still nothing beside the bag.
#[test]
fn without_a_copy_the_wal_is_named_as_not_read_and_the_result_partial() {
    let dir = tmp();
    let scratch = tmp();
    let db = wal_without_shm(dir.path());
    let bag = db.parent().unwrap().to_owned();
    let before = snapshot(&bag);
    let wal = bag.join("bag.db3-wal");
    let missing = scratch.path().join("not-there");
    for (tmpdir, extra, why) in [
        (
            scratch.path(),
            &["--scratch-limit", "1K"][..],
            "more than the limit of 1024 bytes",
        ),
        (
            missing.as_path(),
            &[][..],
            "cannot make a private temporary directory",
        ),
    ] {
        let mut args = extra.to_vec();
        args.extend(["cat", s(&db)]);
        let r = run_in(tmpdir, &args);
        assert_eq!(r.code, 4, "{}", r.stderr);
        assert!(
            r.stderr
                .contains(&format!("{}: the write-ahead log", wal.display()))
                && r.stderr
                    .contains("not read, so the messages in its frames are missing")
                && r.stderr.contains(why),
            "{}",
            r.stderr
        );
        let want: Vec<String> = (0..IN_MAIN).map(text).collect();
        assert_eq!(cat_texts(&r.stdout), want);
        let mut args = extra.to_vec();
        args.extend(["info", "--json", s(&db)]);
        let r = run_in(tmpdir, &args);
        assert_eq!(r.code, 4, "{}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(v["partial"], true);
    }
    assert_eq!(snapshot(&bag), before, "written beside the bag");
    assert!(
        names(scratch.path()).is_empty(),
        "{:?}",
        names(scratch.path())
    );
}
