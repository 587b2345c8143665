//! The fast path's view of one CDR message: its leaf values in the order
//! [`super::flatten::flatten`] emits cells, read by [`crate::cdr::visit`]
//! without building a tree, and its *shape*: the bytes that decide the
//! column names of those leaves (the channel, every sequence length, and
//! the strings of `name`/`joint_names` arrays). Two messages of one shape
//! have the same column names in the same order, so the names are worked
//! out once per shape (see [`super::table`]).

use crate::cdr::{Scalar, Visitor};
use crate::ros2msg::{ArrayKind, Field};

/// One leaf value; strings are spans of [`Scan::text`].
#[derive(Debug, Clone, Copy)]
pub enum Leaf {
    /// A float.
    F(f64),
    /// A signed integer.
    I(i64),
    /// An unsigned integer (or a byte blob's length).
    U(u64),
    /// A bool.
    B(bool),
    /// A string: start and end in [`Scan::text`].
    S(u32, u32),
}

/// Leaves and shape of the last message visited; reused across messages.
#[derive(Debug, Default)]
pub struct Scan {
    /// Leaf values in message order.
    pub leaves: Vec<Leaf>,
    /// The text of the string leaves, back to back.
    pub text: String,
    /// The shape (see the module docs).
    pub shape: Vec<u8>,
}

impl Scan {
    /// Clears the scan for a message of channel `channel`.
    pub fn reset(&mut self, channel: usize) {
        self.leaves.clear();
        self.text.clear();
        self.shape.clear();
        self.shape
            .extend_from_slice(&(channel as u64).to_le_bytes());
    }

    /// The text of a string leaf.
    pub fn str(&self, start: u32, end: u32) -> &str {
        self.text.get(start as usize..end as usize).unwrap_or("")
    }
}

impl Visitor for Scan {
    #[inline]
    fn prim(&mut self, v: Scalar) {
        self.leaves.push(match v {
            Scalar::Bool(b) => Leaf::B(b),
            Scalar::I64(i) => Leaf::I(i),
            Scalar::U64(u) => Leaf::U(u),
            Scalar::F64(f) => Leaf::F(f),
        });
    }

    #[inline]
    fn text(&mut self, field: &Field, s: &str) {
        if field.ty.array != ArrayKind::Single
            && matches!(field.name.as_str(), "name" | "joint_names")
        {
            // Joint names become column names: they are part of the shape.
            self.shape
                .extend_from_slice(&(s.len() as u32).to_le_bytes());
            self.shape.extend_from_slice(s.as_bytes());
        }
        let start = self.text.len() as u32;
        self.text.push_str(s);
        self.leaves.push(Leaf::S(start, self.text.len() as u32));
    }

    #[inline]
    fn bytes(&mut self, len: usize) {
        self.leaves.push(Leaf::U(len as u64));
    }

    #[inline]
    fn seq(&mut self, len: usize) {
        self.shape.extend_from_slice(&(len as u32).to_le_bytes());
    }
}
