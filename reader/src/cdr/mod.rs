//! Decoding of ROS 2 CDR messages (XCDR1, as rmw implementations write it)
//! and of ROS 1 messages, for any parsed [`Schema`](crate::ros2msg::Schema):
//! the schema's [`Wire`] says which (see [`crate::ros2msg`]).
//!
//! Owns: the encapsulation header, alignment, the dynamic [`Value`] tree
//! ([`decode`]), its JSON form ([`Value::to_json`]), the allocation-free
//! fast path for numeric and string fields ([`Extractor`]), and the walk
//! that hands values to a [`Visitor`] ([`visit`]). Each of the three is
//! generic over the wire format inside (`cursor`), so a message costs one
//! test of the format and each field none.
//!
//! Does not own: schema text (see [`crate::ros2msg`]), MCAP records, bags.
//!
//! # Wire format: CDR ([`Wire::Cdr`])
//! A message starts with a 4-byte encapsulation header: bytes 0-1 are the
//! representation id, big endian (`0x0000` CDR big endian, `0x0001` CDR
//! little endian; other ids are rejected), bytes 2-3 are options and are
//! ignored. Every primitive is aligned to its size (8 for 64-bit types)
//! relative to the byte after the header. Sequences and strings carry a
//! `uint32` length; a string's length counts its NUL terminator. A type with
//! no fields is one dummy byte.
//!
//! # Wire format: ROS 1 ([`Wire::Ros1`])
//! No header, little endian, no alignment. Sequences and strings carry a
//! `uint32` length; a string's length counts its bytes only (a NUL in it is
//! kept, as rosbags keeps it). `bool` is one byte, fixed arrays have no
//! length. A type with no fields takes no bytes; since such values cost
//! nothing to declare, a message may hold at most one per byte plus
//! [`EMPTIES_ALLOWED`] of them ([`CdrError::TooManyEmpty`]).
//!
//! # Choices
//! - Byte offsets in errors count from the start of the message, header
//!   included. Errors name the top-level type and the field path.
//! - Strings that are not UTF-8 decode lossily (U+FFFD), never an error.
//!   In CDR a missing NUL terminator is tolerated; a length of 0 is an
//!   empty string.
//! - Bounds are enforced: a bounded sequence or string (`string<=N` counts
//!   characters, as rosidl defines it) longer than its bound is an error.
//! - `wstring` is a `uint32` count of UTF-16 code units followed by the
//!   units (as Fast-CDR 2 and Cyclone DDS write it); Fast-CDR 1's 4-byte
//!   characters are not decoded.
//! - A declared length is checked against the bytes left (times the fewest
//!   bytes one element can take) before anything is allocated.
//!
//! # JSON
//! [`Value::to_json`] (and the [`serde::Serialize`] impl, which keeps field
//! order) map structs to objects, arrays to arrays, `uint8[]`/`byte[]` to
//! arrays of numbers (as rosbags' numpy arrays become lists), integers to
//! JSON integers (exact, also beyond 2^53), and floats to numbers, except
//! NaN and ±infinity, which become the strings `"NaN"`, `"Infinity"` and
//! `"-Infinity"`: the tokens Python's `json.dumps` writes, quoted so that
//! the output is valid JSON. `float32` values are widened to `f64` exactly,
//! as Python does.

mod cursor;
mod decode;
mod extract;
mod fail;
mod plan;
mod select;
#[cfg(test)]
mod tests;
mod value;
mod visit;

pub use crate::ros2msg::Wire;
pub use cursor::EMPTIES_ALLOWED;
pub use decode::decode;
pub use extract::{Extracted, Extractor};
pub use select::SlotKind;
pub use value::{Struct, Value};
pub use visit::{visit, visit_planned, Scalar, VisitPlan, Visitor};

/// Result of decoding.
pub type Result<T, E = CdrError> = std::result::Result<T, E>;
/// Why a message could not be decoded. Paths look like `position[3]` or
/// `header.stamp.sec`, offsets count from the first byte of the message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CdrError {
    /// Fewer than 4 bytes: no encapsulation header.
    #[error("message of {len} bytes has no 4-byte CDR encapsulation header")]
    NoHeader {
        /// Message size.
        len: usize,
    },
    /// The representation id is not plain CDR.
    #[error("unsupported CDR representation {id:#06x}: only 0x0000 (CDR big endian) and 0x0001 (CDR little endian) are decoded")]
    UnsupportedEncapsulation {
        /// Bytes 0-1 of the message, big endian.
        id: u16,
    },
    /// The message ends inside a field.
    #[error("message too short: field `{path}` of {type_name} needs {needed} bytes at offset {offset}, message has {len}")]
    TooShort {
        /// Top-level type.
        type_name: String,
        /// Field path.
        path: String,
        /// Bytes the read needed.
        needed: usize,
        /// Where the read started.
        offset: usize,
        /// Message size.
        len: usize,
    },
    /// A sequence or string declares more elements than the bytes left can hold.
    #[error("field `{path}` of {type_name}: declared length {declared} at offset {offset} needs at least {needed} bytes, {remaining} remain")]
    LengthTooLarge {
        /// Top-level type.
        type_name: String,
        /// Field path.
        path: String,
        /// The declared length.
        declared: u32,
        /// Offset of the length.
        offset: usize,
        /// Fewest bytes the elements need.
        needed: u64,
        /// Bytes left after the length.
        remaining: usize,
    },
    /// A bounded sequence or string is longer than its bound.
    #[error("field `{path}` of {type_name}: length {declared} at offset {offset} exceeds the bound {bound}")]
    BoundExceeded {
        /// Top-level type.
        type_name: String,
        /// Field path.
        path: String,
        /// The length found.
        declared: usize,
        /// The bound of the schema.
        bound: usize,
        /// Offset of the length.
        offset: usize,
    },
    /// A ROS 1 message holds more messages without fields (which take no
    /// bytes) than [`EMPTIES_ALLOWED`] beyond one per byte of the message.
    #[error("field `{path}` of {type_name}: more than {count} empty messages at offset {offset} in a message of {len} bytes (at most one per byte plus {EMPTIES_ALLOWED})")]
    TooManyEmpty {
        /// Top-level type.
        type_name: String,
        /// Field path.
        path: String,
        /// Empty messages read when the limit was passed.
        count: usize,
        /// Where.
        offset: usize,
        /// Message size.
        len: usize,
    },
    /// An [`Extractor`] path does not name a decodable field.
    #[error("bad field path `{path}` for {type_name}: {reason}")]
    BadPath {
        /// Top-level type.
        type_name: String,
        /// The path given.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
}
