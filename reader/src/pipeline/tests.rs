//! The pipeline's guarantees: bounded, ordered, clean shutdown from either
//! side, errors and panics carried to the caller. (Cancellation sets the
//! process-wide flag, so it is tested in its own binary:
//! `reader/tests/pipeline_cancel.rs`.)

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use super::{bounded, Batches, Filler, Stage, Stopped};

/// A batch that counts how many of its kind are alive, in the static it
/// is given (one per test: the tests run in parallel).
struct Counted {
    live: &'static AtomicUsize,
    items: Vec<u64>,
}

impl Counted {
    fn new(live: &'static AtomicUsize, most: &'static AtomicUsize) -> Self {
        let now = live.fetch_add(1, Ordering::SeqCst) + 1;
        most.fetch_max(now, Ordering::SeqCst);
        Counted {
            live,
            items: Vec::new(),
        }
    }
}

impl Drop for Counted {
    fn drop(&mut self) {
        self.live.fetch_sub(1, Ordering::SeqCst);
    }
}

#[test]
fn never_more_than_in_flight_plus_two_batches_alive() {
    static LIVE: AtomicUsize = AtomicUsize::new(0);
    static MOST: AtomicUsize = AtomicUsize::new(0);
    const IN_FLIGHT: usize = 3;
    const BATCHES: u64 = 200;
    let (filler, batches) = bounded(IN_FLIGHT);
    let stage = Stage::spawn("test-bounded", batches, move || {
        for i in 0..BATCHES {
            let mut b = filler.spent().unwrap_or_else(|| Counted::new(&LIVE, &MOST));
            b.items.clear();
            b.items.extend(i * 10..i * 10 + 10);
            if filler.send(b).is_err() {
                return false;
            }
        }
        true
    })
    .unwrap();
    let mut seen = 0u64;
    while let Some(b) = stage.next().unwrap() {
        assert_eq!(b.items.first(), Some(&(seen * 10)));
        seen += 1;
        // A slow consumer: the producer runs ahead and waits on the bound.
        if seen % 16 == 0 {
            std::thread::sleep(Duration::from_millis(2));
        }
        stage.give_back(b);
    }
    assert_eq!(seen, BATCHES);
    assert!(stage.finish().unwrap());
    let most = MOST.load(Ordering::SeqCst);
    assert!(most <= IN_FLIGHT + 2, "{most} batches alive at once");
    // The batches were reused, not made anew for each send.
    assert!(most >= 2, "{most}");
    assert_eq!(LIVE.load(Ordering::SeqCst), 0, "every batch dropped");
}

#[test]
fn batches_come_in_order_and_the_output_after() {
    let (filler, batches) = bounded(2);
    let stage = Stage::spawn("test-order", batches, move || {
        for i in 0..10_000u32 {
            let mut b: Vec<u32> = filler.fresh();
            b.clear();
            b.extend([i, i + 1]);
            filler.send(b).unwrap();
        }
        "done"
    })
    .unwrap();
    let mut next = 0u32;
    while let Some(b) = stage.next().unwrap() {
        assert_eq!(b, [next, next + 1]);
        next += 1;
        stage.give_back(b);
    }
    assert_eq!(next, 10_000);
    assert_eq!(stage.finish(), Ok("done"));
}

#[test]
fn dropping_the_stage_stops_and_joins_the_producer() {
    static STOPPED: AtomicBool = AtomicBool::new(false);
    let (filler, batches) = bounded(2);
    let stage = Stage::spawn("test-early-drop", batches, move || {
        // Endless: only the consumer's hanging up ends it.
        loop {
            let b: Vec<u8> = filler.fresh();
            if filler.send(b) == Err(Stopped) {
                STOPPED.store(true, Ordering::SeqCst);
                return;
            }
        }
    })
    .unwrap();
    for _ in 0..3 {
        let b = stage.next().unwrap().unwrap();
        stage.give_back(b);
    }
    drop(stage);
    // Joined: the producer has seen `Stopped` and returned.
    assert!(STOPPED.load(Ordering::SeqCst));
}

#[test]
fn dropping_a_consumer_stage_ends_its_batches() {
    let total = AtomicUsize::new(0);
    std::thread::scope(|s| {
        let total = &total;
        let (filler, batches) = bounded(2);
        let stage = Stage::scoped(s, "test-consumer", filler, move || {
            let mut n = 0;
            while let Some(b) = batches.next().unwrap() {
                n += 1;
                batches.give_back(b);
            }
            total.store(n, Ordering::SeqCst);
        })
        .unwrap();
        for i in 0..5u8 {
            let mut b: Vec<u8> = stage.fresh();
            b.clear();
            b.push(i);
            stage.send(b).unwrap();
        }
        drop(stage);
        // Joined by the drop, not by the scope's end.
        assert_eq!(total.load(Ordering::SeqCst), 5);
    });
}

#[test]
fn a_producer_error_ends_the_batches_and_comes_from_finish() {
    let (filler, batches): (Filler<u32>, _) = bounded(2);
    let stage = Stage::spawn("test-producer-error", batches, move || {
        for i in 0..3u32 {
            filler.send(i).map_err(|e| e.to_string())?;
        }
        Err::<(), String>("row 3 is malformed".into())
    })
    .unwrap();
    let mut got = Vec::new();
    while let Some(i) = stage.next().unwrap() {
        got.push(i);
    }
    assert_eq!(got, [0, 1, 2]);
    assert_eq!(stage.finish().unwrap(), Err("row 3 is malformed".into()));
}

#[test]
fn a_consumer_error_stops_the_caller_sending() {
    std::thread::scope(|s| {
        let (filler, batches): (_, Batches<u32>) = bounded(1);
        let stage = Stage::scoped(s, "test-consumer-error", filler, move || {
            let first: Option<u32> = batches.next().unwrap();
            Err::<(), String>(format!("cannot write {first:?}"))
        })
        .unwrap();
        // The worker took one and stopped: a later send fails, not hangs.
        let mut sent = 0;
        while stage.send(sent).is_ok() {
            sent += 1;
            assert!(sent < 1_000_000, "sending never failed");
        }
        assert_eq!(stage.finish().unwrap(), Err("cannot write Some(0)".into()));
    });
}

#[test]
fn a_worker_panic_is_an_error_not_a_hang() {
    let (filler, batches): (Filler<u8>, _) = bounded(2);
    let stage = Stage::spawn("test-panic", batches, move || {
        filler.send(1u8).unwrap();
        if filler.spent().is_none() {
            panic!("index out of bounds: the len is 3 but the index is 7");
        }
    })
    .unwrap();
    assert_eq!(stage.next().unwrap(), Some(1));
    assert_eq!(stage.next().unwrap(), None);
    let e = stage.finish().unwrap_err();
    assert_eq!(e.thread, "test-panic");
    assert!(e.message.contains("the index is 7"), "{e}");
    assert!(e.to_string().contains("test-panic thread stopped"), "{e}");

    // A scoped consumer's panic, too.
    std::thread::scope(|s| {
        let (filler, b): (_, Batches<u8>) = bounded(1);
        let stage = Stage::scoped(s, "test-panic-consumer", filler, move || {
            let _: Option<u8> = b.next().unwrap();
            panic!("{} bytes short", 12);
        })
        .unwrap();
        while stage.send(0u8).is_ok() {}
        let e = stage.finish().unwrap_err();
        assert_eq!(e.message, "12 bytes short");
    });
}
