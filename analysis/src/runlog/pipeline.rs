//! Decoding on a thread of its own: the decoding loop (read, extract, match
//! joints) runs on a worker and records what it would have given the
//! analyzer (samples and warnings, in order) into batches; the calling
//! thread replays each batch into the analyzer and the series. Replaying
//! calls the same [`Sink`] methods with the same values in the same order,
//! so the statistics are unchanged to the last bit (`tests/parallel.rs`).
//!
//! The batches travel through a [`bag_reader::pipeline::Stage`]
//! ([`super::stream`] starts it): memory stays at
//! [`bag_reader::pipeline::IN_FLIGHT`] batches of [`BATCH_OPS`] samples
//! whatever the log's length, spent batches go back to the worker to be
//! refilled.

use bag_reader::pipeline::Filler;

use crate::feed::{Sample, Sink};

/// Samples in one batch.
pub(super) const BATCH_OPS: usize = 4096;

/// Where the decoding loop sends samples and warnings.
pub(super) trait Target: Sink {
    /// A warning, in its place among the samples.
    fn warn(&mut self, w: String);
}

/// One recorded call; the vectors' values are in [`Batch::nums`], in order.
#[derive(Debug)]
enum Op {
    /// q, qd, qdd, tau lengths.
    Actual(f64, [u32; 4]),
    /// q, qd, qdd lengths.
    Reference(f64, [u32; 3]),
    CommandedTorque(f64, u32),
    Pose(f64, [f64; 3]),
    PoseReference(f64, [f64; 3]),
    TwistReference(f64, [f64; 3]),
    Warn(String),
}

/// Recorded calls.
#[derive(Debug, Default)]
pub(super) struct Batch {
    ops: Vec<Op>,
    nums: Vec<f64>,
}

/// Reads a batch's numbers back in order.
struct Nums<'a> {
    nums: &'a [f64],
    at: usize,
}

impl<'a> Nums<'a> {
    fn take(&mut self, n: u32) -> &'a [f64] {
        let end = (self.at + n as usize).min(self.nums.len());
        let s = &self.nums[self.at.min(end)..end];
        self.at = end;
        s
    }
}

impl Batch {
    fn len(&mut self, v: &[f64]) -> u32 {
        self.nums.extend_from_slice(v);
        v.len() as u32
    }

    /// Makes the recorded calls on `to`, in order.
    pub(super) fn replay(&mut self, to: &mut impl Target) {
        let mut n = Nums {
            nums: &self.nums,
            at: 0,
        };
        for op in &mut self.ops {
            let s = match op {
                Op::Actual(t, lens) => Sample::Actual(*t, lens.map(|l| n.take(l))),
                Op::Reference(t, lens) => Sample::Reference(*t, lens.map(|l| n.take(l))),
                Op::CommandedTorque(t, l) => Sample::CommandedTorque(*t, n.take(*l)),
                Op::Pose(t, x) => Sample::Pose(*t, *x),
                Op::PoseReference(t, x) => Sample::PoseReference(*t, *x),
                Op::TwistReference(t, v) => Sample::TwistReference(*t, *v),
                Op::Warn(w) => {
                    to.warn(std::mem::take(w));
                    continue;
                }
            };
            s.send(to);
        }
    }

    /// Empties the batch, keeping its memory for the next.
    pub(super) fn clear(&mut self) {
        self.ops.clear();
        self.nums.clear();
    }
}

/// The worker's [`Target`]: records calls, sends full batches on.
pub(super) struct Recorder {
    batch: Batch,
    filler: Filler<Batch>,
}

impl Recorder {
    pub(super) fn new(filler: Filler<Batch>) -> Self {
        Recorder {
            batch: Batch::default(),
            filler,
        }
    }

    fn push(&mut self, op: Op) {
        self.batch.ops.push(op);
        if self.batch.ops.len() >= BATCH_OPS {
            self.flush();
        }
    }

    /// Sends what is recorded (a replaying thread that has gone drops it).
    pub(super) fn flush(&mut self) {
        if self.batch.ops.is_empty() {
            return;
        }
        let _ = self.filler.send(std::mem::take(&mut self.batch));
        self.batch = self.filler.fresh();
        self.batch.clear();
    }
}

impl Sink for Recorder {
    fn sample(&mut self, s: Sample<'_>) {
        let b = &mut self.batch;
        let op = match s {
            Sample::Actual(t, v) => Op::Actual(t, v.map(|v| b.len(v))),
            Sample::Reference(t, v) => Op::Reference(t, v.map(|v| b.len(v))),
            Sample::CommandedTorque(t, tau) => Op::CommandedTorque(t, b.len(tau)),
            Sample::Pose(t, x) => Op::Pose(t, x),
            Sample::PoseReference(t, x) => Op::PoseReference(t, x),
            Sample::TwistReference(t, v) => Op::TwistReference(t, v),
        };
        self.push(op);
    }
}

impl Target for Recorder {
    fn warn(&mut self, w: String) {
        self.push(Op::Warn(w));
    }
}

/// Whether decoding gets a thread of its own when not told: with more than
/// one core.
pub(super) fn default_decode_thread() -> bool {
    std::thread::available_parallelism().map_or(1, |n| n.get()) > 1
}
