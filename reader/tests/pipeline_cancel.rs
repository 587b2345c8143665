//! A consumer waiting on a stalled worker returns `Cancelled` once
//! `bag_reader::cancel` is requested (the flag is process-wide: this binary
//! holds only this test).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use bag_reader::cancel::{self, Cancelled};
use bag_reader::pipeline::{bounded, Filler, Stage};

#[test]
fn a_waiting_consumer_sees_the_cancel_and_a_waiting_batch_still_comes() {
    let (release_tx, release) = mpsc::channel::<()>();
    let (filler, batches): (Filler<u32>, _) = bounded(2);
    let stage = Stage::spawn("test-cancel", batches, move || {
        filler.send(7u32).unwrap();
        // Stalled (as SQLite sorting, or a huge chunk), until released.
        let _ = release.recv();
        let _ = filler.send(8);
    })
    .unwrap();
    cancel::request();
    // Already waiting: handed out despite the flag.
    assert_eq!(stage.next(), Ok(Some(7)));
    let t = Instant::now();
    assert_eq!(stage.next(), Err(Cancelled));
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    release_tx.send(()).unwrap();
    // Dropping joins the worker (its send fails or lands: either ends it).
    drop(stage);
    cancel::reset();
}
