//! The read position in one message and the wire reads every decoder
//! shares: primitives, alignment, sequence lengths checked before any
//! allocation, strings. The decoders are generic over the wire format
//! ([`Format`]: [`CdrWire`] or [`Ros1Wire`]), so each is compiled once per
//! format and the per-field reads carry no test of the format.

use std::cell::RefCell;
use std::marker::PhantomData;

pub(super) use super::fail::{fail, Fail, FailKind, Res};
use super::value::Value;
use super::{CdrError, Result};
use crate::ros2msg::{ArrayKind, ElementType, FieldType, Primitive, Schema};

/// Size of the CDR encapsulation header; alignment counts from its end.
pub(super) const HEADER: usize = 4;

/// Empty messages (no fields) a ROS 1 message may hold beyond one per byte
/// of it: they take no bytes, so without a limit a schema of nested or
/// fixed arrays of them could make a tiny message cost any time.
pub const EMPTIES_ALLOWED: usize = 4096;

/// One wire format, as constants the compiler folds.
pub(super) trait Format: Copy + std::fmt::Debug {
    /// Primitives are aligned to their size (CDR) or packed (ROS 1).
    const ALIGN: bool;
    /// Where the data starts, and alignment counts from.
    const BASE: usize;
    /// A string's length counts a NUL terminator (CDR), which is dropped.
    const NUL: bool;
    /// Bytes a message without fields takes.
    const EMPTY: usize;
    /// Check the start of `buf`; its byte order (true: little endian).
    fn open(buf: &[u8]) -> Result<bool>;
}

/// XCDR1 with its 4-byte encapsulation header, both byte orders.
#[derive(Debug, Clone, Copy)]
pub(super) struct CdrWire;

/// ROS 1: no header, little endian, packed, strings without NUL.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ros1Wire;

impl Format for CdrWire {
    const ALIGN: bool = true;
    const BASE: usize = HEADER;
    const NUL: bool = true;
    const EMPTY: usize = 1;
    fn open(buf: &[u8]) -> Result<bool> {
        let Some(&[a, b, _, _]) = buf.first_chunk::<HEADER>() else {
            return Err(CdrError::NoHeader { len: buf.len() });
        };
        match u16::from_be_bytes([a, b]) {
            0x0000 => Ok(false),
            0x0001 => Ok(true),
            id => Err(CdrError::UnsupportedEncapsulation { id }),
        }
    }
}

impl Format for Ros1Wire {
    const ALIGN: bool = false;
    const BASE: usize = 0;
    const NUL: bool = false;
    const EMPTY: usize = 0;
    fn open(_: &[u8]) -> Result<bool> {
        Ok(true)
    }
}

/// Read position in one message.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cursor<'a, W> {
    pub(super) buf: &'a [u8],
    pub(super) pos: usize,
    pub(super) le: bool,
    /// Empty messages read so far (ROS 1 only; see [`EMPTIES_ALLOWED`]).
    empties: usize,
    /// Where the bytes that steer the walk are noted, when a
    /// [`super::plan::Plan`] is being made of it.
    log: Option<&'a RefCell<Vec<Guard>>>,
    wire: PhantomData<W>,
}

/// Bytes of a message that steered its walk: another message of the same
/// length with the same guards is walked the same way (same offsets, same
/// values read, no error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Guard {
    /// A sequence or string length prefix at this offset, and its value.
    Length { at: usize, value: u32 },
    /// Whether the byte at this offset (a string's last) is NUL.
    Nul { at: usize, nul: bool },
    /// A read whose outcome depends on more than lengths (a bounded
    /// string's characters): no plan can stand for it.
    Never,
}

impl<'a, W: Format> Cursor<'a, W> {
    /// Check the start of the message and position after any header.
    pub(super) fn open(buf: &'a [u8]) -> Result<Self> {
        let le = W::open(buf)?;
        Ok(Self {
            buf,
            pos: W::BASE,
            le,
            empties: 0,
            log: None,
            wire: PhantomData,
        })
    }

    /// [`Cursor::open`], noting each [`Guard`] in `log`.
    pub(super) fn open_logged(buf: &'a [u8], log: &'a RefCell<Vec<Guard>>) -> Result<Self> {
        let mut cur = Self::open(buf)?;
        cur.log = Some(log);
        Ok(cur)
    }

    /// Notes `g` when a layout is being kept.
    #[inline]
    pub(super) fn note(&self, g: Guard) {
        if let Some(log) = self.log {
            log.borrow_mut().push(g);
        }
    }

    /// Offset from the start of the data, modulo 8 (alignment phase).
    #[inline]
    pub(super) fn phase(&self) -> usize {
        self.pos.wrapping_sub(W::BASE) & 7
    }

    #[inline]
    pub(super) fn align(&mut self, n: usize) {
        if W::ALIGN {
            let pad = self.pos.wrapping_sub(W::BASE).wrapping_neg() & (n - 1);
            self.pos = self.pos.saturating_add(pad);
        }
    }

    /// A message without fields: CDR's dummy byte, nothing in ROS 1
    /// (counted against [`EMPTIES_ALLOWED`]).
    #[inline]
    pub(super) fn empty(&mut self) -> Res<()> {
        if W::EMPTY > 0 {
            self.take(W::EMPTY)
                .map_err(|e| e.in_field("structure_needs_at_least_one_member"))?;
            return Ok(());
        }
        self.empties += 1;
        if self.empties > self.buf.len().saturating_add(EMPTIES_ALLOWED) {
            return Err(fail(FailKind::Empties {
                count: self.empties,
                offset: self.pos,
            }));
        }
        Ok(())
    }

    #[inline]
    pub(super) fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }

    #[inline]
    pub(super) fn take(&mut self, n: usize) -> Res<&'a [u8]> {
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
    pub(super) fn u32(&mut self) -> Res<u32> {
        self.align(4);
        let b = self.take(4)?;
        Ok(load_u32(b, self.le))
    }

    /// One primitive of `size` bytes, aligned.
    #[inline]
    pub(super) fn prim(&mut self, size: usize) -> Res<&'a [u8]> {
        self.align(size);
        self.take(size)
    }

    /// `n` array elements of `size` bytes, aligned (unless `n` is 0). The
    /// error names the first element that does not fit.
    #[inline]
    pub(super) fn block(&mut self, size: usize, n: usize) -> Res<&'a [u8]> {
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
    pub(super) fn prims(&mut self, size: usize, count: Option<usize>) -> Res<&'a [u8]> {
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
    pub(super) fn seq_len(&mut self, schema: &Schema, ty: &FieldType) -> Res<usize> {
        let (offset, declared) = self.length_prefix()?;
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
        self.room_for(
            offset,
            declared,
            min_element_bytes(schema, &ty.element) as u64,
        )?;
        Ok(n)
    }

    /// A `uint32` length prefix (aligned to 4): where it starts, and its value.
    #[inline]
    fn length_prefix(&mut self) -> Res<(usize, u32)> {
        self.align(4);
        let offset = self.pos;
        let value = self.u32()?;
        self.note(Guard::Length { at: offset, value });
        Ok((offset, value))
    }

    /// `Err` when `declared` elements of at least `element_bytes` each could
    /// not fit even in the whole message (the prefix was at `offset`).
    #[inline]
    fn room_for(&self, offset: usize, declared: u32, element_bytes: u64) -> Res<()> {
        let needed = u64::from(declared) * element_bytes;
        if needed > self.buf.len() as u64 {
            return Err(fail(FailKind::TooLong {
                declared,
                offset,
                needed,
                remaining: self.remaining(),
            }));
        }
        Ok(())
    }

    /// Start and length of a string's text (NUL excluded).
    pub(super) fn string_span(&mut self, max_len: Option<usize>) -> Res<(usize, usize)> {
        let (offset, declared) = self.length_prefix()?;
        self.room_for(offset, declared, 1)?;
        let start = self.pos;
        let raw = self.take(declared as usize)?;
        let nul = raw.last() == Some(&0);
        if W::NUL && !raw.is_empty() {
            self.note(Guard::Nul {
                at: start + raw.len() - 1,
                nul,
            });
        }
        let len = if W::NUL && nul {
            raw.len() - 1
        } else {
            raw.len()
        };
        if let Some(bound) = max_len {
            self.note(Guard::Never);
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

    pub(super) fn string(&mut self, max_len: Option<usize>) -> Res<String> {
        let (start, len) = self.string_span(max_len)?;
        Ok(String::from_utf8_lossy(&self.buf[start..start + len]).into_owned())
    }

    pub(super) fn wstring(&mut self, max_len: Option<usize>) -> Res<String> {
        let (offset, declared) = self.length_prefix()?;
        self.room_for(offset, declared, 2)?;
        let raw = self.block(2, declared as usize)?;
        let le = self.le;
        let mut units: Vec<u16> = raw.chunks_exact(2).map(|c| load_u16(c, le)).collect();
        if units.last() == Some(&0) {
            units.pop();
        }
        if let Some(bound) = max_len {
            self.note(Guard::Never);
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
pub(super) fn min_element_bytes(schema: &Schema, element: &ElementType) -> usize {
    match element {
        ElementType::Primitive(p) => p.size_bytes(),
        ElementType::String { .. } | ElementType::WString { .. } => 4,
        ElementType::Nested(id) => schema.get(*id).min_wire_bytes().max(1),
    }
}

#[inline]
pub(super) fn load<const N: usize>(b: &[u8], le: bool) -> [u8; N] {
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
pub(super) fn load_u16(b: &[u8], le: bool) -> u16 {
    u16::from_le_bytes(load(b, le))
}

#[inline]
pub(super) fn load_u32(b: &[u8], le: bool) -> u32 {
    u32::from_le_bytes(load(b, le))
}

/// One primitive from exactly its bytes.
#[inline]
pub(super) fn prim_value(p: Primitive, b: &[u8], le: bool) -> Value {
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
pub(super) fn prim_f64(p: Primitive, b: &[u8], le: bool) -> f64 {
    match p {
        Primitive::Float64 => f64::from_le_bytes(load(b, le)),
        Primitive::Float32 => f64::from(f32::from_le_bytes(load(b, le))),
        Primitive::Int32 => f64::from(i32::from_le_bytes(load(b, le))),
        Primitive::Uint32 => f64::from(u32::from_le_bytes(load(b, le))),
        _ => prim_value(p, b, le).as_f64().unwrap_or(f64::NAN),
    }
}
