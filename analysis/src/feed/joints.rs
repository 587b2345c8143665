//! What the joint message types share: the joint map (the message's names
//! matched to the analyzed joints, kept while the names stay the same) and
//! the reader that turns a message's vectors into actual and reference
//! samples and commanded torques, given where the type keeps them
//! ([`Layout`]).
//!
//! Every joint type reads slot 2 (the names) and 3, 4 (positions,
//! velocities): the extractor paths after the header stamp.

use super::{MessageReader, Role, Sink};
use crate::cdr::Extracted;

/// Where a joint type keeps its vectors among the extracted slots, and what
/// it gives.
pub(super) struct Layout {
    /// The accelerations' slot, `None` when the type has none.
    pub(super) accelerations: Option<usize>,
    /// The efforts' slot.
    pub(super) effort: usize,
    /// The reference's positions, velocities and accelerations, read besides
    /// the feedback in [`Role::Both`].
    pub(super) reference: Option<[usize; 3]>,
    /// Each message holds points of `width` values per field (a
    /// trajectory), not one.
    pub(super) points: bool,
    /// The efforts are commanded torques.
    pub(super) gives_torque: bool,
}

/// A topic of a joint type in `role`: its paths, its layout, its joint map.
pub(super) struct JointReader {
    role: Role,
    paths: Vec<String>,
    layout: Layout,
    map: JointMap,
    /// q, qd, qdd, tau of the point being read, in the analyzed joints'
    /// order (reused).
    buf: [Vec<f64>; 4],
}

impl JointReader {
    /// A reader of `paths` (names, positions, velocities first) laid out as
    /// `layout`, in `role`, for `joints`.
    pub(super) fn boxed(
        role: Role,
        joints: &[String],
        paths: Vec<String>,
        layout: Layout,
    ) -> Box<dyn MessageReader> {
        Box::new(JointReader {
            role,
            paths,
            layout,
            map: JointMap::new(joints),
            buf: Default::default(),
        })
    }
}

impl MessageReader for JointReader {
    fn paths(&self) -> Vec<String> {
        self.paths.clone()
    }

    fn read(&mut self, t: f64, out: &Extracted, data: &[u8], to: &mut dyn Sink) -> bool {
        self.map.update(out, data);
        if self.map.map.iter().all(Option::is_none) {
            return false;
        }
        let n = self.map.joints.len();
        let width = self.map.names.len().max(n);
        // Multi-point trajectories: each point holds `width` values per field.
        let points = if self.layout.points {
            (out.numbers(3).len() / width.max(1)).max(1)
        } else {
            1
        };
        let map = &self.map.map;
        let l = &self.layout;
        for p in 0..points {
            let pick = |buf: &mut Vec<f64>, slot: Option<usize>| {
                let src = slot.map_or(&[][..], |s| out.numbers(s));
                buf.clear();
                if src.len() >= width * (p + 1) {
                    buf.extend(
                        map.iter()
                            .map(|m| m.map_or(f64::NAN, |i| src[p * width + i])),
                    );
                }
            };
            let [q, qd, qdd, tau] = &mut self.buf;
            pick(q, Some(3));
            pick(qd, Some(4));
            pick(qdd, l.accelerations);
            pick(tau, Some(l.effort));
            if q.len() < n {
                continue;
            }
            match self.role {
                Role::Actual => to.actual(t, q, qd, qdd, tau),
                Role::Reference => to.reference(t, q, qd, qdd),
                Role::Both => {
                    to.actual(t, q, qd, qdd, &[]);
                    if let Some([rq_slot, rqd_slot, rqdd_slot]) = l.reference {
                        pick(q, Some(rq_slot));
                        pick(qd, Some(rqd_slot));
                        pick(qdd, Some(rqdd_slot));
                        if q.len() >= n {
                            to.reference(t, q, qd, qdd);
                        }
                    }
                }
                _ => {}
            }
            if l.gives_torque && tau.len() >= n {
                to.commanded_torque(t, tau);
            }
        }
        true
    }
}

/// The message's joint names (slot 2) matched to the analyzed joints.
struct JointMap {
    /// The analyzed joints.
    joints: Vec<String>,
    /// The last message's names.
    names: Vec<String>,
    /// The same names as bytes, as in the message.
    names_raw: Vec<Vec<u8>>,
    /// Where the names were in the last message, and its bytes from the
    /// first name's start to the last one's end: a message with the same
    /// spans and the same bytes there has the same names.
    names_spans: Vec<(usize, usize)>,
    names_block: Vec<u8>,
    /// Per analyzed joint, its index among the names (`None`: absent).
    map: Vec<Option<usize>>,
}

impl JointMap {
    fn new(joints: &[String]) -> Self {
        JointMap {
            joints: joints.to_vec(),
            names: Vec::new(),
            names_raw: Vec::new(),
            names_spans: Vec::new(),
            names_block: Vec::new(),
            map: Vec::new(),
        }
    }

    /// The joint map for this message's names: recomputed only when the
    /// names differ from the last message's (compared as raw bytes, no
    /// allocation per message).
    fn update(&mut self, out: &Extracted, data: &[u8]) {
        let spans = out.spans(2);
        let block = match (spans.first(), spans.last()) {
            (Some(&(start, _)), Some(&(last, len))) => data.get(start..last + len),
            _ => Some(&[][..]),
        };
        if !self.map.is_empty()
            && spans == self.names_spans.as_slice()
            && block == Some(self.names_block.as_slice())
        {
            return;
        }
        self.names_spans.clear();
        self.names_spans.extend_from_slice(spans);
        self.names_block.clear();
        self.names_block
            .extend_from_slice(block.unwrap_or_default());
        let names = out.string_bytes(2, data);
        if names.len() == self.names_raw.len()
            && !self.map.is_empty()
            && names.zip(&self.names_raw).all(|(a, b)| a == b.as_slice())
        {
            return;
        }
        self.names_raw = out.string_bytes(2, data).map(<[u8]>::to_vec).collect();
        self.names = out.strings(2, data).map(|s| s.into_owned()).collect();
        self.map = if self.names.is_empty() {
            (0..self.joints.len()).map(Some).collect()
        } else {
            self.joints
                .iter()
                .map(|j| self.names.iter().position(|n| n == j))
                .collect()
        };
    }
}
