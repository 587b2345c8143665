//! The memo of one message layout that [`super::Extractor`] and
//! [`super::visit_planned`] keep. Messages of a topic mostly repeat one
//! layout (the same string and sequence lengths), so after a walk they
//! keep a [`Layout`]: the bytes that steered the walk (the [`Guard`]s:
//! every length prefix, whether each string ends in NUL, the message's
//! length and encapsulation id). A later message whose guards hold is
//! walked the same way by construction (same offsets, same bounds checks
//! passed, no error), so its values are read straight from the offsets the
//! walk noted: the extractor's [`Plan`] of reads, the visit's events. Any
//! other message is walked, and its layout kept instead.

use super::cursor::{prim_f64, Guard};
use super::extract::SlotSink;
use crate::ros2msg::{Primitive, Wire};

/// One value read, in walk order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Read {
    /// `n` primitives of type `p` from offset `at`, for `slot`.
    Nums {
        slot: usize,
        p: Primitive,
        at: usize,
        n: usize,
    },
    /// A string's text span, for `slot`.
    Text { slot: usize, span: (usize, usize) },
}

/// The bytes that steered one walk (see the module docs).
#[derive(Debug, Clone, Default)]
pub(super) struct Layout {
    /// What the walk was for (an extractor's id, a channel); 0: nothing
    /// kept.
    key: u64,
    /// The message's length in bytes.
    len: usize,
    /// Its first bytes that the wire format checks (CDR's representation
    /// id; none in ROS 1: `head_len` 0).
    head: [u8; 2],
    head_len: usize,
    /// Byte order of the values.
    pub le: bool,
    pub guards: Vec<Guard>,
}

impl Layout {
    /// Whether `msg`, walked for `key`, walks as the message kept did.
    #[inline]
    pub fn fits(&self, key: u64, msg: &[u8]) -> bool {
        self.key != 0
            && self.key == key
            && msg.len() == self.len
            && (self.head_len == 0 || msg.first_chunk::<2>() == Some(&self.head))
            && self.guards.iter().all(|g| match *g {
                Guard::Length { at, value } => {
                    msg.get(at..at + 4)
                        .and_then(|b| b.try_into().ok())
                        .map(|b: [u8; 4]| {
                            if self.le {
                                u32::from_le_bytes(b)
                            } else {
                                u32::from_be_bytes(b)
                            }
                        })
                        == Some(value)
                }
                Guard::Nul { at, nul } => msg.get(at).map(|&b| b == 0) == Some(nul),
                Guard::Never => false,
            })
    }

    /// Nothing kept (before a walk).
    pub fn forget(&mut self) {
        self.key = 0;
        self.guards.clear();
    }

    /// Keeps the walk of `msg` (whose guards are in `self.guards`) for
    /// `key`, unless one of its reads depended on more than lengths.
    pub fn keep(&mut self, key: u64, msg: &[u8], le: bool, wire: Wire) {
        if self.guards.contains(&Guard::Never) {
            return;
        }
        self.key = key;
        self.len = msg.len();
        self.le = le;
        self.head_len = match wire {
            Wire::Cdr => 2,
            Wire::Ros1 => 0,
        };
        for (h, b) in self.head.iter_mut().zip(msg) {
            *h = *b;
        }
    }
}

/// An extractor's walk of one layout: its guards, and where each value
/// was read.
#[derive(Debug, Clone, Default)]
pub(super) struct Plan {
    pub layout: Layout,
    pub reads: Vec<Read>,
}

impl Plan {
    /// Hands `msg`'s values to `sink` as the walk would (`msg` fits).
    #[inline]
    pub fn replay(&self, msg: &[u8], sink: &mut impl SlotSink) {
        let le = self.layout.le;
        for r in &self.reads {
            match *r {
                Read::Nums { slot, p, at, n } => {
                    let size = p.size_bytes();
                    let block = msg.get(at..at + n * size).unwrap_or_default();
                    match (p, le) {
                        // The common case, without the per-value dispatch.
                        (Primitive::Float64, true) => sink.nums(
                            slot,
                            block
                                .chunks_exact(8)
                                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default())),
                        ),
                        _ if n == 1 => sink.num(slot, prim_f64(p, block, le)),
                        _ => sink.nums(slot, block.chunks_exact(size).map(|c| prim_f64(p, c, le))),
                    }
                }
                Read::Text { slot, span } => sink.text(slot, span),
            }
        }
    }
}

/// A [`SlotSink`] that passes values on and notes where each was read.
pub(super) struct Recording<'a, S> {
    pub inner: &'a mut S,
    pub reads: &'a mut Vec<Read>,
}

impl<S: SlotSink> SlotSink for Recording<'_, S> {
    #[inline]
    fn num(&mut self, slot: usize, v: f64) {
        self.inner.num(slot, v)
    }

    #[inline]
    fn nums(&mut self, slot: usize, v: impl Iterator<Item = f64>) {
        self.inner.nums(slot, v)
    }

    #[inline]
    fn text(&mut self, slot: usize, span: (usize, usize)) {
        self.reads.push(Read::Text { slot, span });
        self.inner.text(slot, span)
    }

    #[inline]
    fn read_at(&mut self, slot: usize, p: Primitive, at: usize, n: usize) {
        self.reads.push(Read::Nums { slot, p, at, n });
    }
}
