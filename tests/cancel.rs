//! `pumalab::cancel`: once requested, an atomic output is not committed,
//! its temporary file is removed and the older file is left as it was.
//!
//! A test binary of its own: the flag is process-wide, and setting it in
//! the unit tests would cancel their neighbours.

use pumalab::atomic::{self, AtomicError, AtomicFile, Replace};
use pumalab::cancel;

#[test]
fn a_cancelled_commit_leaves_the_older_file_and_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out.txt");
    atomic::write(&target, b"older").unwrap();
    assert!(cancel::check().is_ok());

    cancel::request();
    assert!(cancel::is_requested());
    assert_eq!(cancel::check(), Err(cancel::Cancelled));
    let f = AtomicFile::new(&target).unwrap();
    std::fs::write(f.path(), b"newer").unwrap();
    let err = f.commit(Replace::Yes).unwrap_err();
    assert!(
        matches!(err, AtomicError::Cancelled { ref path, .. } if *path == target),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        format!("{}: not written", target.display())
    );
    let source = std::error::Error::source(&err).expect("the cancellation as source");
    assert!(source.is::<cancel::Cancelled>());
    assert!(atomic::write(&target, b"newer").is_err());
    assert_eq!(std::fs::read(&target).unwrap(), b"older");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["out.txt"]);

    cancel::reset();
    assert!(!cancel::is_requested());
    atomic::write(&target, b"newer").unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"newer");
}
