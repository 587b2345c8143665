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

use crate::feed::Sink;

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
            match op {
                Op::Actual(t, [a, b, c, d]) => {
                    let (q, qd, qdd, tau) = (n.take(*a), n.take(*b), n.take(*c), n.take(*d));
                    to.actual(*t, q, qd, qdd, tau)
                }
                Op::Reference(t, [a, b, c]) => {
                    let (q, qd, qdd) = (n.take(*a), n.take(*b), n.take(*c));
                    to.reference(*t, q, qd, qdd)
                }
                Op::CommandedTorque(t, a) => to.commanded_torque(*t, n.take(*a)),
                Op::Pose(t, x) => to.pose(*t, x),
                Op::PoseReference(t, x) => to.pose_reference(*t, x),
                Op::TwistReference(t, v) => to.twist_reference(*t, v),
                Op::Warn(w) => to.warn(std::mem::take(w)),
            }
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
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        let b = &mut self.batch;
        let lens = [b.len(q), b.len(qd), b.len(qdd), b.len(tau)];
        self.push(Op::Actual(t, lens));
    }
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        let b = &mut self.batch;
        let lens = [b.len(q), b.len(qd), b.len(qdd)];
        self.push(Op::Reference(t, lens));
    }
    fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        let n = self.batch.len(tau);
        self.push(Op::CommandedTorque(t, n));
    }
    fn pose(&mut self, t: f64, x: &[f64; 3]) {
        self.push(Op::Pose(t, *x));
    }
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        self.push(Op::PoseReference(t, *x));
    }
    fn twist_reference(&mut self, t: f64, v: &[f64; 3]) {
        self.push(Op::TwistReference(t, *v));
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
