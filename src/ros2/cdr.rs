//! CDR encoder: the little-endian XCDR1 ("plain CDR") bytes that ROS 2's
//! rmw layer (Fast-CDR) writes and that rosbag2 stores in MCAP messages.
//!
//! Owns [`CdrWriter`], its error [`CdrError`] and [`CdrField`], how one
//! field value (a primitive, a string, a sequence of them or a nested
//! message) goes through the writer. It knows primitives, strings,
//! sequences and fixed arrays; it knows nothing about message types (those
//! live in the per-package modules, whose `ros_message!` writes the fields
//! in `.msg` order) and it does no decoding (that is `puma-analyze`'s job).
//!
//! The rules, as Fast-CDR applies them:
//! - 4-byte encapsulation header `00 01 00 00` (CDR, little-endian).
//! - An n-byte primitive is aligned to n bytes, counted from the first byte
//!   after the header; 8-byte primitives align to 8. Padding bytes are 0.
//! - A string is a `u32` length that counts the trailing NUL, the UTF-8
//!   bytes, then the NUL.
//! - A sequence is a `u32` element count, then the elements. An empty
//!   sequence of primitives adds no alignment padding (Fast-CDR returns
//!   before aligning when there are no elements).
//! - A fixed-size array is its elements with no count.
//! - Structs add no padding of their own and nothing trails the last field.

use super::RosMessage;

/// The encapsulation header of little-endian plain CDR (`CDR_LE`).
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Bytes of the encapsulation header; alignment counts from its end.
const HEADER_LEN: usize = ENCAPSULATION_CDR_LE.len();

/// Zero bytes to pad from (padding is never more than 7 bytes).
const ZEROS: [u8; 8] = [0; 8];

/// What can make a CDR encoding invalid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CdrError {
    /// A sequence had more elements than a `u32` count can hold.
    #[error("sequence of {len} elements does not fit a CDR u32 count (max {max})", max = u32::MAX)]
    SequenceTooLong {
        /// Number of elements in the sequence.
        len: usize,
    },
    /// A string was too long for a `u32` length (which includes the NUL).
    #[error("string of {len} bytes does not fit a CDR u32 length (max {max} bytes)", max = u32::MAX - 1)]
    StringTooLong {
        /// Length of the string in bytes, without the NUL.
        len: usize,
    },
}

/// Writes one CDR-encoded message into a reusable buffer.
///
/// The buffer always starts with [`ENCAPSULATION_CDR_LE`]. Call
/// [`CdrWriter::encode`] (or [`CdrWriter::clear`] and the `write_*`
/// methods) once per message; the buffer's capacity is kept, so encoding at
/// 1 kHz allocates only until the largest message has been seen.
///
/// The `write_*` methods never fail: a length that does not fit a `u32` is
/// written truncated and remembered, and [`CdrWriter::finish`] (which
/// [`CdrWriter::encode`] calls) reports it.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    /// Header followed by the payload written so far.
    buf: Vec<u8>,
    /// First length that did not fit since the last [`CdrWriter::clear`].
    error: Option<CdrError>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A writer holding just the encapsulation header, with room for a
    /// typical pumalab message (256 bytes).
    pub fn new() -> Self {
        Self::with_capacity(256)
    }

    /// A writer with room for `payload_bytes` after the header before it
    /// has to grow.
    pub fn with_capacity(payload_bytes: usize) -> Self {
        let mut buf = Vec::with_capacity(HEADER_LEN.saturating_add(payload_bytes));
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        Self { buf, error: None }
    }

    /// Forgets the payload (keeps the header and the allocation) and any
    /// remembered error, ready for the next message.
    #[inline]
    pub fn clear(&mut self) {
        self.buf.truncate(HEADER_LEN);
        self.error = None;
    }

    /// Encodes `msg` from scratch and returns the whole serialized message
    /// (header included), borrowed from the writer's buffer.
    ///
    /// # Errors
    /// [`CdrError`] if a sequence or string was too long for CDR.
    #[inline]
    pub fn encode<M: RosMessage>(&mut self, msg: &M) -> Result<&[u8], CdrError> {
        self.clear();
        msg.encode(self);
        self.finish()
    }

    /// The serialized message so far (header included), or the first
    /// length that did not fit since the last [`CdrWriter::clear`].
    ///
    /// # Errors
    /// [`CdrError`] if a sequence or string was too long for CDR.
    #[inline]
    pub fn finish(&self) -> Result<&[u8], CdrError> {
        match &self.error {
            None => Ok(&self.buf),
            Some(e) => Err(e.clone()),
        }
    }

    /// The bytes written so far, header included, whether or not a length
    /// overflowed (see [`CdrWriter::finish`]).
    #[inline]
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// The bytes after the encapsulation header.
    #[inline]
    pub fn payload(&self) -> &[u8] {
        &self.buf[HEADER_LEN..]
    }

    /// Takes the buffer (header included), ending the writer.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Pads with zeros so that the payload length is a multiple of `n`
    /// (a power of two, at most 8).
    #[inline(always)]
    fn align(&mut self, n: usize) {
        debug_assert!(n.is_power_of_two() && n <= ZEROS.len());
        // (-(len - HEADER_LEN)) mod n, without underflow.
        let pad = HEADER_LEN.wrapping_sub(self.buf.len()) & (n - 1);
        if pad != 0 {
            self.buf.extend_from_slice(&ZEROS[..pad]);
        }
    }

    /// Writes a `u32` count or length, remembering `err` if `len` does not
    /// fit (then `u32::MAX` is written).
    #[inline]
    fn write_len(&mut self, len: usize, err: impl FnOnce() -> CdrError) {
        let n = match u32::try_from(len) {
            Ok(n) => n,
            Err(_) => {
                if self.error.is_none() {
                    self.error = Some(err());
                }
                u32::MAX
            }
        };
        self.write_u32(n);
    }

    /// Writes a `bool` as one byte, 0 or 1.
    #[inline]
    pub fn write_bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// Writes a `uint8` (also `byte` and `char`).
    #[inline]
    pub fn write_u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// Writes an `int8`.
    #[inline]
    pub fn write_i8(&mut self, v: i8) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint16`, aligned to 2.
    #[inline]
    pub fn write_u16(&mut self, v: u16) {
        self.align(2);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes an `int16`, aligned to 2.
    #[inline]
    pub fn write_i16(&mut self, v: i16) {
        self.align(2);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint32`, aligned to 4.
    #[inline]
    pub fn write_u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes an `int32`, aligned to 4.
    #[inline]
    pub fn write_i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `uint64`, aligned to 8.
    #[inline]
    pub fn write_u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes an `int64`, aligned to 8.
    #[inline]
    pub fn write_i64(&mut self, v: i64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `float32`, aligned to 4.
    #[inline]
    pub fn write_f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `float64`, aligned to 8.
    #[inline]
    pub fn write_f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Writes a `string`: `u32` length counting the NUL, the bytes, the NUL.
    ///
    /// The bytes go out as they are; a string with an interior NUL is
    /// written whole (Fast-CDR would cut it at the first NUL).
    #[inline]
    pub fn write_string(&mut self, s: &str) {
        let len = s.len();
        self.write_len(len.saturating_add(1), || CdrError::StringTooLong { len });
        self.buf.reserve(len + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// Writes the `u32` element count that starts a sequence; the caller
    /// then writes the `len` elements.
    #[inline]
    pub fn write_sequence_len(&mut self, len: usize) {
        self.write_len(len, || CdrError::SequenceTooLong { len });
    }

    /// Writes a `string[]` sequence.
    pub fn write_string_seq<S: AsRef<str>>(&mut self, v: &[S]) {
        self.write_sequence_len(v.len());
        for s in v {
            self.write_string(s.as_ref());
        }
    }

    /// Writes a `float64[]` sequence: count, then (if there are elements)
    /// padding to 8 and the values.
    #[inline]
    pub fn write_f64_seq(&mut self, v: &[f64]) {
        self.write_sequence_len(v.len());
        self.write_f64_array(v);
    }

    /// Writes a `float64[N]` fixed-size array: no count, padding to 8 (if
    /// `N > 0`), then the values.
    #[inline]
    pub fn write_f64_array(&mut self, v: &[f64]) {
        if v.is_empty() {
            return;
        }
        self.align(8);
        self.buf.reserve(v.len() * 8);
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// Writes a `uint8[]` (or `byte[]`) sequence: count, then the bytes.
    #[inline]
    pub fn write_u8_seq(&mut self, v: &[u8]) {
        self.write_sequence_len(v.len());
        self.buf.extend_from_slice(v);
    }
}

/// A field value a message writes with [`CdrWriter`]: a primitive, a
/// `string`, a sequence (`Vec`) of fields, or a nested message (the
/// `ros_message!` macro implements it for each message type).
pub(crate) trait CdrField {
    /// Writes this value at the writer's position, aligned as CDR wants.
    fn write_field(&self, w: &mut CdrWriter);

    /// Writes `items` as a sequence: the `u32` count, then each item.
    #[inline]
    fn write_sequence(items: &[Self], w: &mut CdrWriter)
    where
        Self: Sized,
    {
        w.write_sequence_len(items.len());
        for item in items {
            item.write_field(w);
        }
    }
}

impl CdrField for i32 {
    #[inline]
    fn write_field(&self, w: &mut CdrWriter) {
        w.write_i32(*self);
    }
}

impl CdrField for u32 {
    #[inline]
    fn write_field(&self, w: &mut CdrWriter) {
        w.write_u32(*self);
    }
}

impl CdrField for f64 {
    #[inline]
    fn write_field(&self, w: &mut CdrWriter) {
        w.write_f64(*self);
    }

    /// One alignment and one reservation for the whole `float64[]`.
    #[inline]
    fn write_sequence(items: &[Self], w: &mut CdrWriter) {
        w.write_f64_seq(items);
    }
}

impl CdrField for String {
    #[inline]
    fn write_field(&self, w: &mut CdrWriter) {
        w.write_string(self);
    }
}

impl<T: CdrField> CdrField for Vec<T> {
    #[inline]
    fn write_field(&self, w: &mut CdrWriter) {
        T::write_sequence(self, w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_writer_holds_only_the_cdr_le_header() {
        let w = CdrWriter::new();
        assert_eq!(w.as_bytes(), [0x00, 0x01, 0x00, 0x00]);
        assert!(w.payload().is_empty());
        assert_eq!(w.finish(), Ok(&[0x00u8, 0x01, 0x00, 0x00][..]));
    }

    #[test]
    fn primitives_align_to_their_size_counted_after_the_header() {
        let mut w = CdrWriter::new();
        w.write_u8(0xAA); // payload 0
        w.write_u16(0x0102); // pad 1, payload 2..4
        w.write_u8(0xBB); // payload 4
        w.write_u32(0x0304_0506); // pad 3, payload 8..12
        w.write_f64(1.0); // pad 4, payload 16..24
        w.write_bool(true); // payload 24
        w.write_i64(-2); // pad 7, payload 32..40
        w.write_f32(0.5); // payload 40..44
        w.write_i8(-1); // payload 44
        w.write_i16(-3); // pad 1, payload 46..48
        w.write_i32(-4); // payload 48..52
        w.write_u64(7); // pad 4, payload 56..64
        let expected: Vec<u8> = [
            &[0xAA, 0x00, 0x02, 0x01][..],
            &[0xBB, 0, 0, 0, 0x06, 0x05, 0x04, 0x03],
            &[0, 0, 0, 0],
            &1.0f64.to_le_bytes(),
            &[1, 0, 0, 0, 0, 0, 0, 0],
            &(-2i64).to_le_bytes(),
            &0.5f32.to_le_bytes(),
            &[0xFF, 0x00, 0xFD, 0xFF],
            &(-4i32).to_le_bytes(),
            &[0, 0, 0, 0],
            &7u64.to_le_bytes(),
        ]
        .concat();
        assert_eq!(w.payload(), expected.as_slice());
    }

    #[test]
    fn strings_count_the_nul_and_empty_string_is_length_one() {
        let mut w = CdrWriter::new();
        w.write_string("ab");
        w.write_string("");
        w.write_u32(9);
        let expected: &[u8] = &[
            3, 0, 0, 0, b'a', b'b', 0, // "ab"
            0, // pad to 8
            1, 0, 0, 0, 0, // ""
            0, 0, 0, // pad to 16
            9, 0, 0, 0,
        ];
        assert_eq!(w.payload(), expected);
    }

    #[test]
    fn empty_f64_sequence_adds_no_padding_like_fastcdr() {
        // Fast-CDR's serialize_array returns before aligning when there are
        // no elements; a writer that padded here would shift every later
        // field of a JointState with an empty `velocity`.
        let mut w = CdrWriter::new();
        w.write_f64_seq(&[]); // payload 0..4
        w.write_f64_seq(&[2.0]); // count 4..8, already aligned, 8..16
        let expected: Vec<u8> = [&[0u8, 0, 0, 0, 1, 0, 0, 0][..], &2.0f64.to_le_bytes()].concat();
        assert_eq!(w.payload(), expected.as_slice());
    }

    #[test]
    fn f64_sequence_pads_between_count_and_values() {
        let mut w = CdrWriter::new();
        w.write_f64_seq(&[1.5, -0.25]);
        let expected: Vec<u8> = [
            &[2u8, 0, 0, 0, 0, 0, 0, 0][..],
            &1.5f64.to_le_bytes(),
            &(-0.25f64).to_le_bytes(),
        ]
        .concat();
        assert_eq!(w.payload(), expected.as_slice());
    }

    #[test]
    fn fixed_array_has_no_count() {
        let mut w = CdrWriter::new();
        w.write_u8(1);
        w.write_f64_array(&[3.0]);
        let expected: Vec<u8> = [&[1u8, 0, 0, 0, 0, 0, 0, 0][..], &3.0f64.to_le_bytes()].concat();
        assert_eq!(w.payload(), expected.as_slice());
    }

    #[test]
    fn string_and_byte_sequences() {
        let mut w = CdrWriter::new();
        w.write_string_seq(&["x"]);
        w.write_u8_seq(&[7, 8]);
        let expected: &[u8] = &[1, 0, 0, 0, 2, 0, 0, 0, b'x', 0, 0, 0, 2, 0, 0, 0, 7, 8];
        assert_eq!(w.payload(), expected);
    }

    #[test]
    fn fields_write_what_the_writer_methods_write() {
        // The messages' encoding goes through CdrField; its sequences must
        // keep Fast-CDR's rules (no padding before an empty float64[]).
        let names = vec!["ab".to_string(), String::new()];
        let values = vec![1.5, -0.25];
        let mut by_field = CdrWriter::new();
        7i32.write_field(&mut by_field);
        names.write_field(&mut by_field);
        Vec::<f64>::new().write_field(&mut by_field);
        3u32.write_field(&mut by_field);
        values.write_field(&mut by_field);
        vec![vec![0.5], vec![]].write_field(&mut by_field);
        let mut by_method = CdrWriter::new();
        by_method.write_i32(7);
        by_method.write_string_seq(&names);
        by_method.write_f64_seq(&[]);
        by_method.write_u32(3);
        by_method.write_f64_seq(&values);
        by_method.write_sequence_len(2);
        by_method.write_f64_seq(&[0.5]);
        by_method.write_f64_seq(&[]);
        assert_eq!(by_field.as_bytes(), by_method.as_bytes());
    }

    #[test]
    fn clear_keeps_header_and_allocation() {
        let mut w = CdrWriter::with_capacity(64);
        w.write_f64_seq(&[1.0; 4]);
        let ptr = w.as_bytes().as_ptr();
        let cap = w.buf.capacity();
        w.clear();
        assert_eq!(w.as_bytes(), ENCAPSULATION_CDR_LE);
        w.write_f64_seq(&[2.0; 4]);
        assert_eq!(w.as_bytes().as_ptr(), ptr, "clear() must not reallocate");
        assert_eq!(w.buf.capacity(), cap);
    }

    #[test]
    #[cfg(target_pointer_width = "64")]
    fn oversized_sequence_count_is_reported_by_finish_and_cleared() {
        let mut w = CdrWriter::new();
        let len = u32::MAX as usize + 1;
        w.write_sequence_len(len);
        assert_eq!(w.finish(), Err(CdrError::SequenceTooLong { len }));
        w.clear();
        assert!(w.finish().is_ok());
    }
}
