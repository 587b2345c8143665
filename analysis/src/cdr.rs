//! Decoding of ROS 2 CDR messages (XCDR1, as rmw implementations write it)
//! for any parsed [`Schema`].
//!
//! Owns: the encapsulation header, alignment, the dynamic [`Value`] tree
//! ([`decode`]), its JSON form ([`Value::to_json`]), and the allocation-free
//! fast path for numeric and string fields ([`Extractor`]).
//!
//! Does not own: schema text (see [`crate::ros2msg`]), MCAP records.
//!
//! # Wire format
//! A message starts with a 4-byte encapsulation header: bytes 0-1 are the
//! representation id, big endian (`0x0000` CDR big endian, `0x0001` CDR
//! little endian; other ids are rejected), bytes 2-3 are options and are
//! ignored. Every primitive is aligned to its size (8 for 64-bit types)
//! relative to the byte after the header. Sequences and strings carry a
//! `uint32` length; a string's length counts its NUL terminator. A type with
//! no fields is one dummy byte.
//!
//! # Choices
//! - Byte offsets in errors count from the start of the message, header
//!   included.
//! - Strings that are not UTF-8 decode lossily (U+FFFD), never an error.
//!   A missing NUL terminator is tolerated; a length of 0 is an empty string.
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

use std::borrow::Cow;
use std::sync::Arc;

use crate::ros2msg::{
    ArrayKind, ElementType, Field, FieldType, MessageType, Primitive, Schema, TypeId,
};

/// Result of decoding.
pub type Result<T, E = CdrError> = std::result::Result<T, E>;

/// Size of the encapsulation header; alignment counts from its end.
const HEADER: usize = 4;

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

// ---------------------------------------------------------------------------
// Values.

/// A decoded value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `bool`.
    Bool(bool),
    /// `int8` to `int64`.
    I64(i64),
    /// `uint8` to `uint64`, `byte`, `char`.
    U64(u64),
    /// `float32` (widened) and `float64`.
    F64(f64),
    /// `string` and `wstring`.
    String(String),
    /// Arrays and sequences of `uint8` or `byte`.
    Bytes(Vec<u8>),
    /// Any other array or sequence.
    Array(Vec<Value>),
    /// A message.
    Struct(Struct),
}

/// A decoded message: field values in schema order, names shared with the
/// schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Struct {
    names: Arc<[String]>,
    values: Vec<Value>,
}

impl Struct {
    /// Value of the field `name`.
    pub fn get(&self, name: &str) -> Option<&Value> {
        let i = self.names.iter().position(|n| n == name)?;
        self.values.get(i)
    }

    /// `(name, value)` pairs in schema order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Value)> {
        self.names.iter().map(String::as_str).zip(&self.values)
    }

    /// Number of fields.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True for a message without fields.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

impl Value {
    /// Field `name` of a struct; `None` for other values.
    pub fn get(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Struct(s) => s.get(name),
            _ => None,
        }
    }

    /// Element `i` of an [`Value::Array`]; `None` otherwise (see
    /// [`Value::as_bytes`] for byte arrays).
    pub fn index(&self, i: usize) -> Option<&Value> {
        match self {
            Value::Array(a) => a.get(i),
            _ => None,
        }
    }

    /// Any number as `f64` (`bool` as 0 or 1; large integers round).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Bool(b) => Some(f64::from(u8::from(b))),
            Value::I64(v) => Some(v as f64),
            Value::U64(v) => Some(v as f64),
            Value::F64(v) => Some(v),
            _ => None,
        }
    }

    /// An integer that fits `i64`.
    pub fn as_i64(&self) -> Option<i64> {
        match *self {
            Value::I64(v) => Some(v),
            Value::U64(v) => i64::try_from(v).ok(),
            _ => None,
        }
    }

    /// An integer that fits `u64`.
    pub fn as_u64(&self) -> Option<u64> {
        match *self {
            Value::U64(v) => Some(v),
            Value::I64(v) => u64::try_from(v).ok(),
            _ => None,
        }
    }

    /// A string.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    /// The bytes of a `uint8`/`byte` array.
    pub fn as_bytes(&self) -> Option<&[u8]> {
        match self {
            Value::Bytes(b) => Some(b),
            _ => None,
        }
    }

    /// A struct.
    pub fn as_struct(&self) -> Option<&Struct> {
        match self {
            Value::Struct(s) => Some(s),
            _ => None,
        }
    }

    /// The JSON form described in the [module docs](self#json).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        match self {
            Value::Bool(b) => J::Bool(*b),
            Value::I64(v) => J::from(*v),
            Value::U64(v) => J::from(*v),
            Value::F64(v) => float_json(*v),
            Value::String(s) => J::String(s.clone()),
            Value::Bytes(b) => J::Array(b.iter().map(|&x| J::from(x)).collect()),
            Value::Array(a) => J::Array(a.iter().map(Value::to_json).collect()),
            Value::Struct(s) => {
                J::Object(s.iter().map(|(k, v)| (k.to_owned(), v.to_json())).collect())
            }
        }
    }
}

fn non_finite_name(x: f64) -> &'static str {
    if x.is_nan() {
        "NaN"
    } else if x > 0.0 {
        "Infinity"
    } else {
        "-Infinity"
    }
}

fn float_json(x: f64) -> serde_json::Value {
    match serde_json::Number::from_f64(x) {
        Some(n) => serde_json::Value::Number(n),
        None => serde_json::Value::String(non_finite_name(x).to_owned()),
    }
}

impl serde::Serialize for Value {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::{SerializeMap, SerializeSeq};
        match self {
            Value::Bool(b) => s.serialize_bool(*b),
            Value::I64(v) => s.serialize_i64(*v),
            Value::U64(v) => s.serialize_u64(*v),
            Value::F64(v) if v.is_finite() => s.serialize_f64(*v),
            Value::F64(v) => s.serialize_str(non_finite_name(*v)),
            Value::String(v) => s.serialize_str(v),
            Value::Bytes(b) => {
                let mut seq = s.serialize_seq(Some(b.len()))?;
                for x in b {
                    seq.serialize_element(x)?;
                }
                seq.end()
            }
            Value::Array(a) => {
                let mut seq = s.serialize_seq(Some(a.len()))?;
                for x in a {
                    seq.serialize_element(x)?;
                }
                seq.end()
            }
            Value::Struct(st) => {
                let mut map = s.serialize_map(Some(st.len()))?;
                for (k, v) in st.iter() {
                    map.serialize_entry(k, v)?;
                }
                map.end()
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Cursor and internal errors.

/// One step of a field path, recorded while an error travels up.
#[derive(Debug)]
enum Seg {
    Field(String),
    Index(usize),
}

#[derive(Debug)]
enum FailKind {
    Short {
        needed: usize,
        offset: usize,
    },
    TooLong {
        declared: u32,
        offset: usize,
        needed: u64,
        remaining: usize,
    },
    Bound {
        declared: usize,
        bound: usize,
        offset: usize,
    },
}

/// An error inside the message; the path is collected innermost first.
#[derive(Debug)]
struct Fail {
    kind: FailKind,
    path: Vec<Seg>,
}

type Res<T> = std::result::Result<T, Box<Fail>>;

fn fail(kind: FailKind) -> Box<Fail> {
    Box::new(Fail {
        kind,
        path: Vec::new(),
    })
}

impl Fail {
    fn in_field(mut self: Box<Self>, name: &str) -> Box<Self> {
        self.path.push(Seg::Field(name.to_owned()));
        self
    }

    fn in_index(mut self: Box<Self>, i: usize) -> Box<Self> {
        self.path.push(Seg::Index(i));
        self
    }

    fn finish(self, type_name: &str, len: usize) -> CdrError {
        let mut path = String::new();
        for seg in self.path.iter().rev() {
            match seg {
                Seg::Field(name) => {
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(name);
                }
                Seg::Index(i) => path.push_str(&format!("[{i}]")),
            }
        }
        let type_name = type_name.to_owned();
        match self.kind {
            FailKind::Short { needed, offset } => CdrError::TooShort {
                type_name,
                path,
                needed,
                offset,
                len,
            },
            FailKind::TooLong {
                declared,
                offset,
                needed,
                remaining,
            } => CdrError::LengthTooLarge {
                type_name,
                path,
                declared,
                offset,
                needed,
                remaining,
            },
            FailKind::Bound {
                declared,
                bound,
                offset,
            } => CdrError::BoundExceeded {
                type_name,
                path,
                declared,
                bound,
                offset,
            },
        }
    }
}

/// Read position in one message.
#[derive(Debug, Clone, Copy)]
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    le: bool,
}

impl<'a> Cursor<'a> {
    /// Check the encapsulation header and position after it.
    fn open(buf: &'a [u8]) -> Result<Self> {
        let Some(&[a, b, _, _]) = buf.first_chunk::<HEADER>() else {
            return Err(CdrError::NoHeader { len: buf.len() });
        };
        let le = match u16::from_be_bytes([a, b]) {
            0x0000 => false,
            0x0001 => true,
            id => return Err(CdrError::UnsupportedEncapsulation { id }),
        };
        Ok(Self {
            buf,
            pos: HEADER,
            le,
        })
    }

    #[inline]
    fn align(&mut self, n: usize) {
        let pad = self.pos.wrapping_sub(HEADER).wrapping_neg() & (n - 1);
        self.pos = self.pos.saturating_add(pad);
    }

    #[inline]
    fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }

    #[inline]
    fn take(&mut self, n: usize) -> Res<&'a [u8]> {
        let start = self.pos;
        match start
            .checked_add(n)
            .and_then(|end| self.buf.get(start..end))
        {
            Some(s) => {
                self.pos = start + n;
                Ok(s)
            }
            None => Err(fail(FailKind::Short {
                needed: n,
                offset: start,
            })),
        }
    }

    #[inline]
    fn u32(&mut self) -> Res<u32> {
        self.align(4);
        let b = self.take(4)?;
        Ok(load_u32(b, self.le))
    }

    /// One primitive of `size` bytes, aligned.
    #[inline]
    fn prim(&mut self, size: usize) -> Res<&'a [u8]> {
        self.align(size);
        self.take(size)
    }

    /// `n` array elements of `size` bytes, aligned (unless `n` is 0). The
    /// error names the first element that does not fit.
    #[inline]
    fn block(&mut self, size: usize, n: usize) -> Res<&'a [u8]> {
        if n == 0 {
            return Ok(&[]);
        }
        self.align(size);
        let fit = self.remaining() / size;
        if fit < n {
            let offset = self.pos.saturating_add(fit * size);
            return Err(fail(FailKind::Short {
                needed: size,
                offset,
            })
            .in_index(fit));
        }
        self.take(n * size)
    }

    /// A single primitive (`count` `None`) or an array of them.
    #[inline]
    fn prims(&mut self, size: usize, count: Option<usize>) -> Res<&'a [u8]> {
        match count {
            None => self.prim(size),
            Some(n) => self.block(size, n),
        }
    }

    /// Length of a sequence of `element`, checked against its bound and
    /// against the bytes left before anything is allocated. A length that
    /// even the whole message could not hold is [`CdrError::LengthTooLarge`];
    /// a plausible one that the bytes left cannot hold is left to the
    /// element reads, which name the first element that is cut off.
    fn seq_len(&mut self, schema: &Schema, ty: &FieldType) -> Res<usize> {
        self.align(4);
        let offset = self.pos;
        let declared = self.u32()?;
        let n = declared as usize;
        if let ArrayKind::Bounded(bound) = ty.array {
            if n > bound {
                return Err(fail(FailKind::Bound {
                    declared: n,
                    bound,
                    offset,
                }));
            }
        }
        let needed = u64::from(declared) * min_element_bytes(schema, &ty.element) as u64;
        let remaining = self.remaining();
        if needed > self.buf.len() as u64 {
            return Err(fail(FailKind::TooLong {
                declared,
                offset,
                needed,
                remaining,
            }));
        }
        Ok(n)
    }

    /// Start and length of a string's text (NUL excluded).
    fn string_span(&mut self, max_len: Option<usize>) -> Res<(usize, usize)> {
        self.align(4);
        let offset = self.pos;
        let declared = self.u32()?;
        let remaining = self.remaining();
        if declared as usize > self.buf.len() {
            return Err(fail(FailKind::TooLong {
                declared,
                offset,
                needed: u64::from(declared),
                remaining,
            }));
        }
        let start = self.pos;
        let raw = self.take(declared as usize)?;
        let len = if raw.last() == Some(&0) {
            raw.len() - 1
        } else {
            raw.len()
        };
        if let Some(bound) = max_len {
            // rosidl bounds strings in characters: count UTF-8 lead bytes.
            let chars = raw[..len].iter().filter(|&&b| b & 0xc0 != 0x80).count();
            if chars > bound {
                return Err(fail(FailKind::Bound {
                    declared: chars,
                    bound,
                    offset,
                }));
            }
        }
        Ok((start, len))
    }

    fn string(&mut self, max_len: Option<usize>) -> Res<String> {
        let (start, len) = self.string_span(max_len)?;
        Ok(String::from_utf8_lossy(&self.buf[start..start + len]).into_owned())
    }

    fn wstring(&mut self, max_len: Option<usize>) -> Res<String> {
        self.align(4);
        let offset = self.pos;
        let declared = self.u32()?;
        let remaining = self.remaining();
        let needed = u64::from(declared) * 2;
        if needed > self.buf.len() as u64 {
            return Err(fail(FailKind::TooLong {
                declared,
                offset,
                needed,
                remaining,
            }));
        }
        let raw = self.block(2, declared as usize)?;
        let le = self.le;
        let mut units: Vec<u16> = raw.chunks_exact(2).map(|c| load_u16(c, le)).collect();
        if units.last() == Some(&0) {
            units.pop();
        }
        if let Some(bound) = max_len {
            if units.len() > bound {
                return Err(fail(FailKind::Bound {
                    declared: units.len(),
                    bound,
                    offset,
                }));
            }
        }
        Ok(char::decode_utf16(units)
            .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
            .collect())
    }
}

/// Fewest bytes one element can take on the wire; at least 1, so that a
/// declared length can be checked against the bytes left.
fn min_element_bytes(schema: &Schema, element: &ElementType) -> usize {
    match element {
        ElementType::Primitive(p) => p.size_bytes(),
        ElementType::String { .. } | ElementType::WString { .. } => 4,
        ElementType::Nested(id) => schema.get(*id).min_wire_bytes.max(1),
    }
}

#[inline]
fn load<const N: usize>(b: &[u8], le: bool) -> [u8; N] {
    let mut a = [0u8; N];
    if let Some(src) = b.get(..N) {
        a.copy_from_slice(src);
    }
    if !le {
        a.reverse();
    }
    a
}

#[inline]
fn load_u16(b: &[u8], le: bool) -> u16 {
    u16::from_le_bytes(load(b, le))
}

#[inline]
fn load_u32(b: &[u8], le: bool) -> u32 {
    u32::from_le_bytes(load(b, le))
}

/// One primitive from exactly its bytes.
#[inline]
fn prim_value(p: Primitive, b: &[u8], le: bool) -> Value {
    match p {
        Primitive::Bool => Value::Bool(b.first().is_some_and(|&x| x != 0)),
        Primitive::Byte | Primitive::Char | Primitive::Uint8 => {
            Value::U64(u64::from(load::<1>(b, le)[0]))
        }
        Primitive::Int8 => Value::I64(i64::from(i8::from_le_bytes(load(b, le)))),
        Primitive::Int16 => Value::I64(i64::from(i16::from_le_bytes(load(b, le)))),
        Primitive::Uint16 => Value::U64(u64::from(u16::from_le_bytes(load(b, le)))),
        Primitive::Int32 => Value::I64(i64::from(i32::from_le_bytes(load(b, le)))),
        Primitive::Uint32 => Value::U64(u64::from(u32::from_le_bytes(load(b, le)))),
        Primitive::Int64 => Value::I64(i64::from_le_bytes(load(b, le))),
        Primitive::Uint64 => Value::U64(u64::from_le_bytes(load(b, le))),
        Primitive::Float32 => Value::F64(f64::from(f32::from_le_bytes(load(b, le)))),
        Primitive::Float64 => Value::F64(f64::from_le_bytes(load(b, le))),
    }
}

/// One primitive as `f64` (what [`Extractor`] yields).
#[inline]
fn prim_f64(p: Primitive, b: &[u8], le: bool) -> f64 {
    match p {
        Primitive::Float64 => f64::from_le_bytes(load(b, le)),
        Primitive::Float32 => f64::from(f32::from_le_bytes(load(b, le))),
        Primitive::Int32 => f64::from(i32::from_le_bytes(load(b, le))),
        Primitive::Uint32 => f64::from(u32::from_le_bytes(load(b, le))),
        _ => prim_value(p, b, le).as_f64().unwrap_or(f64::NAN),
    }
}

// ---------------------------------------------------------------------------
// Dynamic decoding.

/// Decode one CDR message (header included) of the schema's top-level type.
pub fn decode(schema: &Schema, bytes: &[u8]) -> Result<Value> {
    let mut cur = Cursor::open(bytes)?;
    decode_struct(schema, schema.top_id(), &mut cur)
        .map(Value::Struct)
        .map_err(|f| f.finish(schema.name(), bytes.len()))
}

fn decode_struct(schema: &Schema, id: TypeId, cur: &mut Cursor<'_>) -> Res<Struct> {
    let ty: &MessageType = schema.get(id);
    if ty.fields.is_empty() {
        cur.take(1)
            .map_err(|e| e.in_field("structure_needs_at_least_one_member"))?;
    }
    let mut values = Vec::with_capacity(ty.fields.len());
    for f in &ty.fields {
        values.push(decode_field(schema, f, cur).map_err(|e| e.in_field(&f.name))?);
    }
    Ok(Struct {
        names: Arc::clone(&ty.field_names),
        values,
    })
}

fn decode_field(schema: &Schema, f: &Field, cur: &mut Cursor<'_>) -> Res<Value> {
    match f.ty.array {
        ArrayKind::Single => decode_one(schema, &f.ty.element, cur),
        ArrayKind::Fixed(n) => decode_many(schema, &f.ty.element, n, cur),
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => {
            let n = cur.seq_len(schema, &f.ty)?;
            decode_many(schema, &f.ty.element, n, cur)
        }
    }
}

fn decode_one(schema: &Schema, element: &ElementType, cur: &mut Cursor<'_>) -> Res<Value> {
    Ok(match element {
        ElementType::Primitive(p) => prim_value(*p, cur.prim(p.size_bytes())?, cur.le),
        ElementType::String { max_len } => Value::String(cur.string(*max_len)?),
        ElementType::WString { max_len } => Value::String(cur.wstring(*max_len)?),
        ElementType::Nested(id) => Value::Struct(decode_struct(schema, *id, cur)?),
    })
}

fn decode_many(
    schema: &Schema,
    element: &ElementType,
    n: usize,
    cur: &mut Cursor<'_>,
) -> Res<Value> {
    match element {
        ElementType::Primitive(Primitive::Uint8 | Primitive::Byte) => {
            Ok(Value::Bytes(cur.block(1, n)?.to_vec()))
        }
        ElementType::Primitive(p) => {
            let size = p.size_bytes();
            let le = cur.le;
            let block = cur.block(size, n)?;
            Ok(Value::Array(
                block
                    .chunks_exact(size)
                    .map(|c| prim_value(*p, c, le))
                    .collect(),
            ))
        }
        _ => {
            // Every element takes at least one byte, so this loop and the
            // capacity are bounded by the message size.
            let cap = n.min(cur.remaining() / min_element_bytes(schema, element));
            let mut items = Vec::with_capacity(cap);
            for i in 0..n {
                items.push(decode_one(schema, element, cur).map_err(|e| e.in_index(i))?);
            }
            Ok(Value::Array(items))
        }
    }
}

// ---------------------------------------------------------------------------
// Fast path.

/// Which elements of an array a path takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pick {
    All,
    At(usize),
}

impl Pick {
    fn takes(self, i: usize) -> bool {
        match self {
            Pick::All => true,
            Pick::At(k) => k == i,
        }
    }
}

/// What one path yields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotKind {
    /// Numbers (any primitive, as `f64`).
    Numeric,
    /// Strings, as spans of the message.
    Text,
}

/// Selected fields of one struct occurrence, by field position.
#[derive(Debug, Clone)]
struct SelNode {
    ty: TypeId,
    sels: Vec<SelField>,
}

#[derive(Debug, Clone)]
struct SelField {
    field: usize,
    /// `(slot, pick)` for primitive and string fields.
    captures: Vec<(usize, Pick)>,
    /// Sub-selections for message fields.
    descend: Vec<(Pick, SelNode)>,
}

/// Precompiled reader of a few fields: walks a message once, skipping
/// unselected fields without allocating, and stops after the last selected
/// top-level field (so bytes past it are not validated).
///
/// A path is field names joined by `.`, each optionally indexed: `[N]`
/// takes element N, `[*]` or no index takes every element:
/// `header.stamp.sec`, `position`, `position[2]`,
/// `transforms[*].transform.translation.x`. It must end at a primitive or
/// string field (or an array of them). An index past the end of a sequence
/// yields no value.
#[derive(Debug, Clone)]
pub struct Extractor {
    schema: Schema,
    paths: Vec<String>,
    slots: Vec<SlotKind>,
    root: SelNode,
    /// Wire size of field-only-primitive types by start phase (mod 8).
    plain: Vec<Option<[usize; 8]>>,
}

/// Values found by [`Extractor::extract`], one slot per path. Reuse it across
/// messages: the buffers keep their capacity.
#[derive(Debug, Clone, Default)]
pub struct Extracted {
    nums: Vec<Vec<f64>>,
    spans: Vec<Vec<(usize, usize)>>,
}

impl Extracted {
    /// An empty set of slots.
    pub fn new() -> Self {
        Self::default()
    }

    /// Numbers of path `slot`, in message order (empty for text slots).
    pub fn numbers(&self, slot: usize) -> &[f64] {
        self.nums.get(slot).map_or(&[], Vec::as_slice)
    }

    /// The first number of path `slot`, NaN if there is none.
    pub fn scalar(&self, slot: usize) -> f64 {
        self.numbers(slot).first().copied().unwrap_or(f64::NAN)
    }

    /// Strings of path `slot`, read from `msg`: pass the message given to
    /// [`Extractor::extract`]. Non-UTF-8 text is replaced lossily.
    pub fn strings<'m>(
        &'m self,
        slot: usize,
        msg: &'m [u8],
    ) -> impl Iterator<Item = Cow<'m, str>> + 'm {
        self.spans
            .get(slot)
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .map(move |&(start, len)| {
                String::from_utf8_lossy(msg.get(start..start + len).unwrap_or_default())
            })
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.nums.len()
    }

    /// True before the first extraction.
    pub fn is_empty(&self) -> bool {
        self.nums.is_empty()
    }

    fn reset(&mut self, n: usize) {
        self.nums.resize_with(n, Vec::new);
        self.spans.resize_with(n, Vec::new);
        self.nums.iter_mut().for_each(Vec::clear);
        self.spans.iter_mut().for_each(Vec::clear);
    }
}

/// Where extracted values go.
trait Sink {
    fn num(&mut self, slot: usize, v: f64);
    fn nums(&mut self, slot: usize, v: impl Iterator<Item = f64>);
    fn text(&mut self, slot: usize, span: (usize, usize));
}

impl Sink for Extracted {
    #[inline]
    fn num(&mut self, slot: usize, v: f64) {
        if let Some(out) = self.nums.get_mut(slot) {
            out.push(v);
        }
    }

    #[inline]
    fn nums(&mut self, slot: usize, v: impl Iterator<Item = f64>) {
        if let Some(out) = self.nums.get_mut(slot) {
            out.extend(v);
        }
    }

    #[inline]
    fn text(&mut self, slot: usize, span: (usize, usize)) {
        if let Some(out) = self.spans.get_mut(slot) {
            out.push(span);
        }
    }
}

/// Scalar output: each slot keeps the last number found.
struct Scalars<'o>(&'o mut [f64]);

impl Sink for Scalars<'_> {
    #[inline]
    fn num(&mut self, slot: usize, v: f64) {
        if let Some(out) = self.0.get_mut(slot) {
            *out = v;
        }
    }

    #[inline]
    fn nums(&mut self, slot: usize, v: impl Iterator<Item = f64>) {
        if let Some(last) = v.last() {
            self.num(slot, last);
        }
    }

    #[inline]
    fn text(&mut self, _: usize, _: (usize, usize)) {}
}

impl Extractor {
    /// Compile `paths` against `schema`.
    pub fn new<S: AsRef<str>>(schema: &Schema, paths: &[S]) -> Result<Self> {
        let mut root = SelNode {
            ty: schema.top_id(),
            sels: Vec::new(),
        };
        let mut slots = Vec::with_capacity(paths.len());
        for (slot, path) in paths.iter().enumerate() {
            let path = path.as_ref();
            let kind =
                add_path(schema, &mut root, slot, path).map_err(|reason| CdrError::BadPath {
                    type_name: schema.name().to_owned(),
                    path: path.to_owned(),
                    reason,
                })?;
            slots.push(kind);
        }
        let plain = plain_layouts(schema);
        Ok(Self {
            schema: schema.clone(),
            paths: paths.iter().map(|p| p.as_ref().to_owned()).collect(),
            slots,
            root,
            plain,
        })
    }

    /// The paths, in slot order.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }

    /// What each slot yields.
    pub fn slot_kinds(&self) -> &[SlotKind] {
        &self.slots
    }

    /// Read the selected fields of `msg` into `out` (cleared first).
    pub fn extract(&self, msg: &[u8], out: &mut Extracted) -> Result<()> {
        out.reset(self.slots.len());
        self.run(msg, out)
    }

    /// Read one number per path into `out` (which must have one entry per
    /// path): the last value found, or NaN when the message has none. Text
    /// slots are left NaN.
    pub fn extract_scalars(&self, msg: &[u8], out: &mut [f64]) -> Result<()> {
        out.iter_mut().for_each(|v| *v = f64::NAN);
        self.run(msg, &mut Scalars(out))
    }

    fn run(&self, msg: &[u8], sink: &mut impl Sink) -> Result<()> {
        let mut cur = Cursor::open(msg)?;
        self.walk(&self.root, &mut cur, sink, true)
            .map_err(|f| f.finish(self.schema.name(), msg.len()))
    }

    fn walk(
        &self,
        node: &SelNode,
        cur: &mut Cursor<'_>,
        sink: &mut impl Sink,
        top: bool,
    ) -> Res<()> {
        let ty = self.schema.get(node.ty);
        if ty.fields.is_empty() {
            cur.take(1)
                .map_err(|e| e.in_field("structure_needs_at_least_one_member"))?;
            return Ok(());
        }
        if top && node.sels.is_empty() {
            return Ok(());
        }
        let mut sels = node.sels.iter().peekable();
        for (i, f) in ty.fields.iter().enumerate() {
            let result = match sels.next_if(|s| s.field == i) {
                Some(sel) => self.visit(sel, f, cur, sink),
                None => self.skip_field(f, cur),
            };
            result.map_err(|e| e.in_field(&f.name))?;
            if top && sels.peek().is_none() {
                break;
            }
        }
        Ok(())
    }

    fn count(&self, f: &Field, cur: &mut Cursor<'_>) -> Res<Option<usize>> {
        Ok(match f.ty.array {
            ArrayKind::Single => None,
            ArrayKind::Fixed(n) => Some(n),
            ArrayKind::Bounded(_) | ArrayKind::Unbounded => Some(cur.seq_len(&self.schema, &f.ty)?),
        })
    }

    fn visit(
        &self,
        sel: &SelField,
        f: &Field,
        cur: &mut Cursor<'_>,
        sink: &mut impl Sink,
    ) -> Res<()> {
        let count = self.count(f, cur)?;
        let n = count.unwrap_or(1);
        match &f.ty.element {
            ElementType::Primitive(p) => {
                let size = p.size_bytes();
                let le = cur.le;
                let block = cur.prims(size, count)?;
                for &(slot, pick) in &sel.captures {
                    match pick {
                        Pick::All => {
                            sink.nums(slot, block.chunks_exact(size).map(|c| prim_f64(*p, c, le)))
                        }
                        Pick::At(k) => {
                            let start = k.saturating_mul(size);
                            if let Some(c) = block.get(start..start.saturating_add(size)) {
                                sink.num(slot, prim_f64(*p, c, le));
                            }
                        }
                    }
                }
            }
            ElementType::String { max_len } => {
                for i in 0..n {
                    let span = cur
                        .string_span(*max_len)
                        .map_err(|e| at_index(e, count, i))?;
                    for &(slot, pick) in &sel.captures {
                        if pick.takes(i) {
                            sink.text(slot, span);
                        }
                    }
                }
            }
            ElementType::WString { max_len } => {
                for i in 0..n {
                    cur.wstring(*max_len).map_err(|e| at_index(e, count, i))?;
                }
            }
            ElementType::Nested(id) => {
                for i in 0..n {
                    let mut end = None;
                    for (pick, node) in &sel.descend {
                        if pick.takes(i) {
                            let mut c = *cur;
                            self.walk(node, &mut c, sink, false)
                                .map_err(|e| at_index(e, count, i))?;
                            end = Some(c.pos);
                        }
                    }
                    match end {
                        Some(pos) => cur.pos = pos,
                        None => self
                            .skip_struct(*id, cur)
                            .map_err(|e| at_index(e, count, i))?,
                    }
                }
            }
        }
        Ok(())
    }

    fn skip_field(&self, f: &Field, cur: &mut Cursor<'_>) -> Res<()> {
        let count = self.count(f, cur)?;
        let n = count.unwrap_or(1);
        match &f.ty.element {
            ElementType::Primitive(p) => {
                cur.prims(p.size_bytes(), count)?;
            }
            ElementType::String { max_len } => {
                for i in 0..n {
                    cur.string_span(*max_len)
                        .map_err(|e| at_index(e, count, i))?;
                }
            }
            ElementType::WString { max_len } => {
                for i in 0..n {
                    cur.wstring(*max_len).map_err(|e| at_index(e, count, i))?;
                }
            }
            ElementType::Nested(id) => {
                for i in 0..n {
                    self.skip_struct(*id, cur)
                        .map_err(|e| at_index(e, count, i))?;
                }
            }
        }
        Ok(())
    }

    fn skip_struct(&self, id: TypeId, cur: &mut Cursor<'_>) -> Res<()> {
        if let Some(Some(sizes)) = self.plain.get(id.index()) {
            let phase = cur.pos.wrapping_sub(HEADER) & 7;
            cur.take(sizes[phase])?;
            return Ok(());
        }
        let ty = self.schema.get(id);
        if ty.fields.is_empty() {
            cur.take(1)
                .map_err(|e| e.in_field("structure_needs_at_least_one_member"))?;
        }
        for f in &ty.fields {
            self.skip_field(f, cur).map_err(|e| e.in_field(&f.name))?;
        }
        Ok(())
    }
}

fn at_index(e: Box<Fail>, count: Option<usize>, i: usize) -> Box<Fail> {
    if count.is_some() {
        e.in_index(i)
    } else {
        e
    }
}

/// For each type made of primitives and such types only (no strings or
/// sequences), its wire size for each start phase modulo 8.
fn plain_layouts(schema: &Schema) -> Vec<Option<[usize; 8]>> {
    // Dependencies come first in `types()`, so one pass suffices.
    let mut out: Vec<Option<[usize; 8]>> = Vec::with_capacity(schema.types().len());
    for ty in schema.types() {
        let mut sizes = [0usize; 8];
        let mut plain = !ty.fields.is_empty();
        for (phase, size) in sizes.iter_mut().enumerate() {
            let mut off = phase;
            for f in &ty.fields {
                let n = match f.ty.array {
                    ArrayKind::Single => 1,
                    ArrayKind::Fixed(n) => n,
                    _ => {
                        plain = false;
                        break;
                    }
                };
                match &f.ty.element {
                    ElementType::Primitive(p) => {
                        let s = p.size_bytes();
                        // Saturated sizes (a type larger than memory) stay
                        // saturated: no read of that size can succeed.
                        off = off.saturating_add(off.wrapping_neg() & (s - 1));
                        off = off.saturating_add(s.saturating_mul(n));
                    }
                    ElementType::Nested(id) => match out.get(id.index()).copied().flatten() {
                        Some(inner) => {
                            for _ in 0..n.min(8) {
                                off = off.saturating_add(inner[off & 7]);
                            }
                            if n > 8 {
                                plain = false;
                            }
                        }
                        None => plain = false,
                    },
                    _ => plain = false,
                }
                if !plain {
                    break;
                }
            }
            *size = off - phase;
            if !plain {
                break;
            }
        }
        out.push(plain.then_some(sizes));
    }
    out
}

/// Add one path to the selection tree; returns its slot kind.
fn add_path(
    schema: &Schema,
    root: &mut SelNode,
    slot: usize,
    path: &str,
) -> std::result::Result<SlotKind, String> {
    if path.is_empty() {
        return Err("empty path".into());
    }
    let segs: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (k, seg) in segs.iter().enumerate() {
        let (name, pick) = parse_segment(seg)?;
        let ty = schema.get(node.ty);
        let (index, field) = ty.field(name).ok_or_else(|| {
            let names: Vec<&str> = ty.fields.iter().map(|f| f.name.as_str()).collect();
            format!(
                "no field `{name}` in {} (fields: {})",
                ty.name,
                names.join(", ")
            )
        })?;
        let pick = check_pick(field, pick)?;
        let last = k + 1 == segs.len();
        let pos = match node.sels.binary_search_by_key(&index, |s| s.field) {
            Ok(p) => p,
            Err(p) => {
                node.sels.insert(
                    p,
                    SelField {
                        field: index,
                        captures: Vec::new(),
                        descend: Vec::new(),
                    },
                );
                p
            }
        };
        let sel = &mut node.sels[pos];
        match (&field.ty.element, last) {
            (ElementType::Nested(id), false) => {
                let d = match sel.descend.iter().position(|(p, _)| *p == pick) {
                    Some(d) => d,
                    None => {
                        sel.descend.push((
                            pick,
                            SelNode {
                                ty: *id,
                                sels: Vec::new(),
                            },
                        ));
                        sel.descend.len() - 1
                    }
                };
                node = &mut sel.descend[d].1;
            }
            (ElementType::Nested(_), true) => {
                return Err(format!("`{name}` is a message: name a field inside it"));
            }
            (ElementType::WString { .. }, true) => {
                return Err(format!("`{name}` is a wstring, which only `decode` reads"));
            }
            (element, true) => {
                sel.captures.push((slot, pick));
                return Ok(match element {
                    ElementType::String { .. } => SlotKind::Text,
                    _ => SlotKind::Numeric,
                });
            }
            (_, false) => {
                return Err(format!("`{name}` is a {}, it has no fields", field.ty));
            }
        }
    }
    Err("path ends at a message".into())
}

fn parse_segment(seg: &str) -> std::result::Result<(&str, Option<Pick>), String> {
    let Some(open) = seg.find('[') else {
        return Ok((seg, None));
    };
    let inner = seg[open + 1..]
        .strip_suffix(']')
        .ok_or_else(|| format!("segment `{seg}` must end with `]`"))?;
    let pick = match inner {
        "*" => Pick::All,
        _ => Pick::At(
            inner
                .parse()
                .map_err(|_| format!("bad index `{inner}` in `{seg}`"))?,
        ),
    };
    Ok((&seg[..open], Some(pick)))
}

fn check_pick(field: &Field, pick: Option<Pick>) -> std::result::Result<Pick, String> {
    let limit = match field.ty.array {
        ArrayKind::Single if pick.is_some() => {
            return Err(format!("`{}` is not an array", field.name))
        }
        ArrayKind::Single | ArrayKind::Unbounded => None,
        ArrayKind::Fixed(n) | ArrayKind::Bounded(n) => Some(n),
    };
    let pick = pick.unwrap_or(Pick::All);
    if let (Pick::At(k), Some(n)) = (pick, limit) {
        if k >= n {
            return Err(format!(
                "index {k} is out of range for `{}` ({})",
                field.name, field.ty
            ));
        }
    }
    Ok(pick)
}

// ---------------------------------------------------------------------------
// Visiting.

/// Receives one message's values from [`visit`], in the order [`decode`]
/// builds them (fields in schema order, elements in index order), without
/// the tree being built.
pub trait Visitor {
    /// A `bool`, integer or float, as the [`Value`] [`decode`] would make
    /// of it.
    fn prim(&mut self, v: Scalar);
    /// A string or wstring (decoded lossily) of `field`.
    fn text(&mut self, field: &Field, s: &str);
    /// A `uint8`/`byte` array of `len` bytes ([`Value::Bytes`]).
    fn bytes(&mut self, len: usize);
    /// The length of a (bounded or unbounded) sequence, before its elements.
    fn seq(&mut self, len: usize);
}

/// A primitive value, typed as in [`Value`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
    /// [`Value::Bool`].
    Bool(bool),
    /// [`Value::I64`].
    I64(i64),
    /// [`Value::U64`].
    U64(u64),
    /// [`Value::F64`].
    F64(f64),
}

/// One primitive from exactly its bytes, as [`prim_value`] reads it.
#[inline]
fn prim_scalar(p: Primitive, b: &[u8], le: bool) -> Scalar {
    match p {
        Primitive::Bool => Scalar::Bool(b.first().is_some_and(|&x| x != 0)),
        Primitive::Byte | Primitive::Char | Primitive::Uint8 => {
            Scalar::U64(u64::from(load::<1>(b, le)[0]))
        }
        Primitive::Int8 => Scalar::I64(i64::from(i8::from_le_bytes(load(b, le)))),
        Primitive::Int16 => Scalar::I64(i64::from(i16::from_le_bytes(load(b, le)))),
        Primitive::Uint16 => Scalar::U64(u64::from(u16::from_le_bytes(load(b, le)))),
        Primitive::Int32 => Scalar::I64(i64::from(i32::from_le_bytes(load(b, le)))),
        Primitive::Uint32 => Scalar::U64(u64::from(u32::from_le_bytes(load(b, le)))),
        Primitive::Int64 => Scalar::I64(i64::from_le_bytes(load(b, le))),
        Primitive::Uint64 => Scalar::U64(u64::from_le_bytes(load(b, le))),
        Primitive::Float32 => Scalar::F64(f64::from(f32::from_le_bytes(load(b, le)))),
        Primitive::Float64 => Scalar::F64(f64::from_le_bytes(load(b, le))),
    }
}

/// Walks one CDR message (header included) as [`decode`] does, calling
/// `v` for each value: it fails exactly when [`decode`] fails, with the
/// same error, and values reported before an error are to be discarded.
pub fn visit(schema: &Schema, bytes: &[u8], v: &mut impl Visitor) -> Result<()> {
    let mut cur = Cursor::open(bytes)?;
    visit_struct(schema, schema.top_id(), &mut cur, v)
        .map_err(|f| f.finish(schema.name(), bytes.len()))
}

fn visit_struct(
    schema: &Schema,
    id: TypeId,
    cur: &mut Cursor<'_>,
    v: &mut impl Visitor,
) -> Res<()> {
    let ty: &MessageType = schema.get(id);
    if ty.fields.is_empty() {
        cur.take(1)
            .map_err(|e| e.in_field("structure_needs_at_least_one_member"))?;
    }
    for f in &ty.fields {
        visit_field(schema, f, cur, v).map_err(|e| e.in_field(&f.name))?;
    }
    Ok(())
}

fn visit_field(schema: &Schema, f: &Field, cur: &mut Cursor<'_>, v: &mut impl Visitor) -> Res<()> {
    match f.ty.array {
        ArrayKind::Single => visit_one(schema, f, cur, v),
        ArrayKind::Fixed(n) => visit_many(schema, f, n, cur, v),
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => {
            let n = cur.seq_len(schema, &f.ty)?;
            v.seq(n);
            visit_many(schema, f, n, cur, v)
        }
    }
}

fn visit_one(schema: &Schema, f: &Field, cur: &mut Cursor<'_>, v: &mut impl Visitor) -> Res<()> {
    match &f.ty.element {
        ElementType::Primitive(p) => v.prim(prim_scalar(*p, cur.prim(p.size_bytes())?, cur.le)),
        ElementType::String { max_len } => {
            let (start, len) = cur.string_span(*max_len)?;
            v.text(f, &String::from_utf8_lossy(&cur.buf[start..start + len]));
        }
        ElementType::WString { max_len } => v.text(f, &cur.wstring(*max_len)?),
        ElementType::Nested(id) => visit_struct(schema, *id, cur, v)?,
    }
    Ok(())
}

fn visit_many(
    schema: &Schema,
    f: &Field,
    n: usize,
    cur: &mut Cursor<'_>,
    v: &mut impl Visitor,
) -> Res<()> {
    match &f.ty.element {
        ElementType::Primitive(Primitive::Uint8 | Primitive::Byte) => {
            v.bytes(cur.block(1, n)?.len());
        }
        ElementType::Primitive(p) => {
            let size = p.size_bytes();
            let le = cur.le;
            let block = cur.block(size, n)?;
            for c in block.chunks_exact(size) {
                v.prim(prim_scalar(*p, c, le));
            }
        }
        _ => {
            for i in 0..n {
                visit_one(schema, f, cur, v).map_err(|e| e.in_index(i))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const JOINT_STATE: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";

    /// Minimal CDR writer for building test messages.
    struct W {
        buf: Vec<u8>,
        le: bool,
    }

    impl W {
        fn new(le: bool) -> Self {
            Self {
                buf: vec![0, u8::from(le), 0, 0],
                le,
            }
        }
        fn align(&mut self, n: usize) -> &mut Self {
            while (self.buf.len() - HEADER) % n != 0 {
                self.buf.push(0);
            }
            self
        }
        fn raw<const N: usize>(&mut self, mut b: [u8; N]) -> &mut Self {
            self.align(N);
            if !self.le {
                b.reverse();
            }
            self.buf.extend_from_slice(&b);
            self
        }
        fn u8(&mut self, v: u8) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn u16(&mut self, v: u16) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn i32(&mut self, v: i32) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn u32(&mut self, v: u32) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn i64(&mut self, v: i64) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn f32(&mut self, v: f32) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn f64(&mut self, v: f64) -> &mut Self {
            self.raw(v.to_le_bytes())
        }
        fn str(&mut self, s: &str) -> &mut Self {
            self.u32(s.len() as u32 + 1);
            self.buf.extend_from_slice(s.as_bytes());
            self.buf.push(0);
            self
        }
        fn f64s(&mut self, v: &[f64]) -> &mut Self {
            self.u32(v.len() as u32);
            v.iter().for_each(|&x| {
                self.f64(x);
            });
            self
        }
        fn done(&mut self) -> Vec<u8> {
            std::mem::take(&mut self.buf)
        }
    }

    fn schema(name: &str, text: &str) -> Schema {
        Schema::parse(name, text).unwrap_or_else(|e| panic!("{e}"))
    }

    fn joint_state(le: bool) -> Vec<u8> {
        W::new(le)
            .i32(-7)
            .u32(500)
            .str("base")
            .u32(2)
            .str("j1")
            .str("joint_two")
            .f64s(&[0.5, -1.25])
            .f64s(&[1e-3, f64::NAN])
            .f64s(&[])
            .done()
    }

    #[test]
    fn joint_state_both_endians() {
        let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
        for le in [true, false] {
            let msg = joint_state(le);
            let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
            let json = v.to_json();
            assert_eq!(json["header"]["stamp"]["sec"], -7);
            assert_eq!(json["header"]["stamp"]["nanosec"], 500);
            assert_eq!(json["header"]["frame_id"], "base");
            assert_eq!(json["name"], serde_json::json!(["j1", "joint_two"]));
            assert_eq!(json["position"], serde_json::json!([0.5, -1.25]));
            assert_eq!(json["velocity"], serde_json::json!([0.001, "NaN"]));
            assert_eq!(json["effort"], serde_json::json!([]));
            assert_eq!(
                v.get("position").and_then(|p| p.index(1)),
                Some(&Value::F64(-1.25))
            );
        }
    }

    #[test]
    fn json_non_finite_and_order() {
        let s = schema("p/msg/T", "float32 b\nfloat64 a\nfloat64 c\nuint8[] d\n");
        let msg = W::new(true)
            .f32(f32::INFINITY)
            .f64(f64::NEG_INFINITY)
            .f64(f64::NAN)
            .u32(2)
            .u8(0)
            .u8(255)
            .done();
        let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            v.to_json(),
            serde_json::json!({"b": "Infinity", "a": "-Infinity", "c": "NaN", "d": [0, 255]})
        );
        let text = serde_json::to_string(&v).unwrap_or_default();
        assert_eq!(
            text, r#"{"b":"Infinity","a":"-Infinity","c":"NaN","d":[0,255]}"#,
            "Serialize keeps field order"
        );
    }

    #[test]
    fn alignment_is_relative_to_the_header_and_empty_arrays_do_not_pad() {
        let s = schema(
            "p/msg/T",
            "uint8 a\nfloat64 b\nuint16 c\nint64[] d\nuint8 e\nuint32 k\nfloat64[] none\nuint8 f\nfloat32[2] g\nbool h\nuint64 i\n",
        );
        for le in [true, false] {
            let msg = W::new(le)
                .u8(1)
                .f64(2.5)
                .u16(3)
                .u32(1)
                .i64(-4)
                .u8(5)
                .u32(10)
                .u32(0) // empty float64[]: no padding to 8 after it
                .u8(6)
                .f32(7.0)
                .f32(8.0)
                .u8(1)
                .raw(9u64.to_le_bytes())
                .done();
            // Offsets after the header: a 0, b 8, c 16, len(d) 20, d[0] 24,
            // e 32, k 36, len(none) 40, f 44 (not 48), g 48 and 52, h 56,
            // i 64..72.
            assert_eq!(msg.len(), HEADER + 72);
            assert_eq!(msg[HEADER + 44], 6);
            assert_eq!(msg[HEADER + 56], 1);
            let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
            let got: Vec<String> = v
                .as_struct()
                .map(|st| st.iter().map(|(_, v)| v.to_json().to_string()).collect())
                .unwrap_or_default();
            assert_eq!(
                got,
                [
                    "1",
                    "2.5",
                    "3",
                    "[-4]",
                    "5",
                    "10",
                    "[]",
                    "6",
                    "[7.0,8.0]",
                    "true",
                    "9"
                ],
                "le={le}"
            );
        }
    }

    #[test]
    fn truncated_at_every_length_errors() {
        let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
        for le in [true, false] {
            let msg = joint_state(le);
            for cut in 0..msg.len() {
                let err = decode(&s, &msg[..cut]);
                assert!(err.is_err(), "prefix of {cut} bytes decoded");
            }
        }
        // Cut off effort's length (4 bytes) and velocity[1] (8 bytes).
        let msg = joint_state(true);
        assert_eq!(msg.len(), 104);
        let err = decode(&s, &msg[..92]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "message too short: field `velocity[1]` of sensor_msgs/msg/JointState needs 8 bytes at offset 92, message has 92"
        );
    }

    #[test]
    fn huge_declared_lengths_are_rejected_before_allocating() {
        let s = schema("p/msg/T", "float64[] a\n");
        let msg = W::new(true).u32(u32::MAX).f64(1.0).done();
        let err = decode(&s, &msg).unwrap_err();
        assert_eq!(
            err.to_string(),
            "field `a` of p/msg/T: declared length 4294967295 at offset 4 needs at least 34359738360 bytes, 12 remain"
        );
        for text in [
            "string a\n",
            "string[] a\n",
            "geometry_msgs/Point[] a\n===\nMSG: geometry_msgs/Point\nfloat64 x\n",
            "uint8[] a\n",
            "wstring a\n",
        ] {
            let s = schema("p/msg/T", text);
            let msg = W::new(false).u32(u32::MAX).u32(0).done();
            assert!(
                matches!(decode(&s, &msg), Err(CdrError::LengthTooLarge { .. })),
                "{text}"
            );
            let ex = Extractor::new(&s, &["a"]);
            if let Ok(ex) = ex {
                assert!(ex.extract(&msg, &mut Extracted::new()).is_err(), "{text}");
            }
        }
    }

    #[test]
    fn bounds_are_enforced() {
        let s = schema("p/msg/T", "int32[<=2] a\nstring<=3 b\n");
        let over = W::new(true).u32(3).i32(1).i32(2).i32(3).str("abc").done();
        assert!(matches!(
            decode(&s, &over),
            Err(CdrError::BoundExceeded {
                declared: 3,
                bound: 2,
                ..
            })
        ));
        let long = W::new(true).u32(1).i32(1).str("abcd").done();
        let err = decode(&s, &long).unwrap_err();
        assert_eq!(
            err.to_string(),
            "field `b` of p/msg/T: length 4 at offset 12 exceeds the bound 3"
        );
        let ok = W::new(true).u32(2).i32(1).i32(2).str("abc").done();
        assert!(decode(&s, &ok).is_ok());
        // The bound counts characters, as rosidl does: 3 characters, 6 bytes.
        let wide = W::new(true).u32(0).str("äöü").done();
        assert!(decode(&s, &wide).is_ok());
        let wider = W::new(true).u32(0).str("äöüx").done();
        assert!(matches!(
            decode(&s, &wider),
            Err(CdrError::BoundExceeded {
                declared: 4,
                bound: 3,
                ..
            })
        ));
    }

    #[test]
    fn strings_lossy_unterminated_and_empty() {
        let s = schema("p/msg/T", "string a\nstring b\nstring c\n");
        let mut w = W::new(true);
        w.u32(3);
        w.buf.extend_from_slice(&[b'h', 0xff, 0]);
        w.u32(0); // empty, some writers omit the NUL
        w.u32(2);
        w.buf.extend_from_slice(b"ok"); // no NUL
        let v = decode(&s, &w.done()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            v.to_json(),
            serde_json::json!({"a": "h\u{fffd}", "b": "", "c": "ok"})
        );
    }

    #[test]
    fn wstring_is_utf16() {
        let s = schema("p/msg/T", "wstring w\nuint8 after\n");
        let mut w = W::new(false);
        w.u32(3).u16(0x68).u16(0xe9).u16(0x263a).u8(9);
        let v = decode(&s, &w.done()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            v.to_json(),
            serde_json::json!({"w": "h\u{e9}\u{263a}", "after": 9})
        );
    }

    #[test]
    fn empty_message_is_one_byte() {
        let s = schema("std_msgs/msg/Empty", "");
        assert_eq!(
            decode(&s, &[0, 1, 0, 0, 0]).map(|v| v.to_json()),
            Ok(serde_json::json!({}))
        );
        let err = decode(&s, &[0, 1, 0, 0]).unwrap_err();
        assert!(
            err.to_string()
                .contains("structure_needs_at_least_one_member"),
            "{err}"
        );
    }

    #[test]
    fn header_errors() {
        let s = schema("std_msgs/msg/Empty", "");
        assert_eq!(decode(&s, &[0, 1]), Err(CdrError::NoHeader { len: 2 }));
        assert_eq!(
            decode(&s, &[0, 3, 0, 0, 0]),
            Err(CdrError::UnsupportedEncapsulation { id: 3 })
        );
    }

    #[test]
    fn extractor_reads_selected_fields() {
        let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
        let paths = [
            "header.stamp.sec",
            "position",
            "velocity[1]",
            "effort[0]",
            "name",
            "name[1]",
            "header.stamp.nanosec",
        ];
        let ex = Extractor::new(&s, &paths).unwrap_or_else(|e| panic!("{e}"));
        let mut out = Extracted::new();
        for le in [true, false] {
            let msg = joint_state(le);
            ex.extract(&msg, &mut out).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(out.numbers(0), [-7.0]);
            assert_eq!(out.numbers(1), [0.5, -1.25]);
            assert!(out.scalar(2).is_nan() && out.numbers(2).len() == 1);
            assert!(
                out.numbers(3).is_empty(),
                "index past the end yields nothing"
            );
            assert_eq!(
                out.strings(4, &msg).collect::<Vec<_>>(),
                ["j1", "joint_two"]
            );
            assert_eq!(out.strings(5, &msg).collect::<Vec<_>>(), ["joint_two"]);
            assert_eq!(out.scalar(6), 500.0);
            let mut scalars = [0.0; 7];
            ex.extract_scalars(&msg, &mut scalars)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(scalars[0], -7.0);
            assert_eq!(scalars[1], -1.25, "last value of a multi-valued path");
            assert!(scalars[3].is_nan() && scalars[4].is_nan());
        }
        // Stops after the last selected field: a message cut after `position` is fine.
        let only = Extractor::new(&s, &["position[0]"]).unwrap_or_else(|e| panic!("{e}"));
        let msg = joint_state(true);
        // header 4, stamp 8, frame_id 4+5, pad 3, name: 4, 4+3, pad 1, 4+10,
        // pad 2, position: length 4, pad 4 (8-byte alignment), 16.
        let end_of_position = 76;
        only.extract(&msg[..end_of_position], &mut out)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(out.numbers(0), [0.5]);
    }

    #[test]
    fn extractor_path_errors() {
        let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
        let cases = [
            ("header", "is a message"),
            ("header.stamp.sec[0]", "is not an array"),
            (
                "header.nope",
                "no field `nope` in std_msgs/msg/Header (fields: stamp, frame_id)",
            ),
            ("position.x", "it has no fields"),
            ("position[x]", "bad index"),
            ("position[1", "must end with `]`"),
            ("", "empty path"),
        ];
        for (path, want) in cases {
            let err = Extractor::new(&s, &[path]).unwrap_err();
            assert!(err.to_string().contains(want), "{path}: {err}");
        }
        let f = schema("p/msg/T", "float64[3] a\n");
        let err = Extractor::new(&f, &["a[3]"]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "bad field path `a[3]` for p/msg/T: index 3 is out of range for `a` (float64[3])"
        );
    }

    #[test]
    fn plain_layout_matches_walking() {
        let text = "uint8 pad\nInner[2] a\nInner b\nfloat64 tail\n===\nMSG: p/Inner\nuint8 x\nfloat64 y\nuint16[3] z\n";
        let s = schema("p/msg/T", text);
        let layouts = plain_layouts(&s);
        let inner = s.lookup("p/Inner").map(TypeId::index).unwrap_or(usize::MAX);
        // uint8 at phase 0, pad to 8, float64, 3 x uint16 -> 22 bytes from phase 0.
        assert_eq!(layouts[inner].map(|l| l[0]), Some(22));
        assert_eq!(layouts[inner].map(|l| l[1]), Some(21));
        let top = s.top_id().index();
        assert!(layouts[top].is_some());
        let mut w = W::new(true);
        w.u8(1);
        for k in 0..3 {
            w.u8(k).f64(f64::from(k)).u16(1).u16(2).u16(3);
        }
        let msg = w.f64(42.0).done();
        let ex = Extractor::new(&s, &["tail", "a[1].y"]).unwrap_or_else(|e| panic!("{e}"));
        let mut out = Extracted::new();
        ex.extract(&msg, &mut out).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((out.scalar(0), out.scalar(1)), (42.0, 1.0));
        assert_eq!(
            decode(&s, &msg).ok().and_then(|v| v.get("tail").cloned()),
            Some(Value::F64(42.0))
        );
    }
}
