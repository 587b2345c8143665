//! The [`super::Extractor`]'s memo of one message layout. Messages of a
//! topic mostly repeat one layout (the same string and sequence lengths),
//! so after a walk the extractor keeps a [`Plan`]: the bytes that steered
//! the walk (the [`Guard`]s: every length prefix, whether each string ends
//! in NUL, the message's length and encapsulation id) and where each value
//! was read. A later message whose guards hold is walked the same way by
//! construction (same offsets, same values, no error), so the plan reads
//! its values straight from those offsets; any other message is walked.

use super::cursor::{prim_f64, Guard};
use super::extract::Sink;
use crate::ros2msg::Primitive;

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

/// One walked layout (see the module docs).
#[derive(Debug, Clone, Default)]
pub(super) struct Plan {
    /// The extractor that made it ([`super::Extractor`] ids).
    pub extractor: u64,
    /// The message's length in bytes.
    pub len: usize,
    /// Its first bytes that the wire format checks (CDR's representation
    /// id; none in ROS 1).
    pub head: [u8; 2],
    pub head_len: usize,
    /// Byte order of the values.
    pub le: bool,
    pub guards: Vec<Guard>,
    pub reads: Vec<Read>,
}

impl Plan {
    /// Whether `msg` walks as the message the plan was made of did.
    #[inline]
    pub fn fits(&self, extractor: u64, msg: &[u8]) -> bool {
        self.extractor == extractor
            && msg.len() == self.len
            && msg.get(..self.head_len) == self.head.get(..self.head_len)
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

    /// Whether a plan can stand for its walk (no [`Guard::Never`]).
    pub fn usable(&self) -> bool {
        !self.guards.contains(&Guard::Never)
    }

    /// Hands `msg`'s values to `sink` as the walk would (`msg` fits).
    #[inline]
    pub fn replay(&self, msg: &[u8], sink: &mut impl Sink) {
        let le = self.le;
        for r in &self.reads {
            match *r {
                Read::Nums { slot, p, at, n } => {
                    let size = p.size_bytes();
                    let block = msg.get(at..at + n * size).unwrap_or_default();
                    if n == 1 {
                        sink.num(slot, prim_f64(p, block, le));
                    } else {
                        sink.nums(slot, block.chunks_exact(size).map(|c| prim_f64(p, c, le)));
                    }
                }
                Read::Text { slot, span } => sink.text(slot, span),
            }
        }
    }
}

/// A [`Sink`] that passes values on and notes where each was read.
pub(super) struct Recording<'a, S> {
    pub inner: &'a mut S,
    pub reads: &'a mut Vec<Read>,
}

impl<S: Sink> Sink for Recording<'_, S> {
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
