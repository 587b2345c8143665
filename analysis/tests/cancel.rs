//! `pumalab::cancel` stops a read: once requested, the message stream
//! returns [`IngestError::Cancelled`] (not an input fault) and ends; after
//! `reset` the log reads whole again. A test binary of its own: the flag is
//! process-wide.

use std::sync::atomic::AtomicBool;

use puma_analyze::ingest::{IngestError, Log, MessageFilter};
use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

#[test]
fn a_requested_cancel_stops_the_message_stream_with_cancelled() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let s = Scenario::load("proj1", &["duration=2".to_string()]).unwrap();
    let opts = RecordOptions::default().start_time_ns(1_700_000_000_000_000_000);
    record_to_path(
        &s,
        &path,
        opts,
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    let log = Log::open(&path).unwrap();
    let count = |log: &Log| {
        let mut stream = log.messages(&MessageFilter::new()).unwrap();
        let mut n = 0u64;
        while let Some(m) = stream.next() {
            m.unwrap();
            n += 1;
        }
        n
    };
    let total = count(&log);
    assert!(total > 100);

    let mut stream = log.messages(&MessageFilter::new()).unwrap();
    for _ in 0..10 {
        assert!(stream.next().unwrap().is_ok());
    }
    pumalab::cancel::request();
    match stream.next() {
        Some(Err(e)) => {
            assert!(e.is_cancelled() && !e.is_damage(), "{e}");
            assert!(matches!(e, IngestError::Cancelled(_)), "{e}");
            let source = std::error::Error::source(&e).expect("the cancellation as source");
            assert!(source.is::<pumalab::cancel::Cancelled>());
        }
        other => panic!(
            "expected Cancelled, got {:?}",
            other.map(|r| r.map(|m| m.log_time_ns))
        ),
    }
    assert!(stream.next().is_none(), "the stream ends after the error");
    // A new stream stops at once too.
    let mut again = log.messages(&MessageFilter::new()).unwrap();
    assert!(matches!(again.next(), Some(Err(IngestError::Cancelled(_)))));

    pumalab::cancel::reset();
    assert_eq!(count(&log), total);
}
