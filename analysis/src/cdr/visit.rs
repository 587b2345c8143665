//! [`visit`]: one message's values handed to a [`Visitor`] in decode order,
//! without building the tree (the export fast path).

use super::cursor::{load, CdrWire, Cursor, Format, Res, Ros1Wire};
use super::Result;
use crate::ros2msg::{ArrayKind, ElementType, Field, MessageType, Primitive, Schema, TypeId, Wire};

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

/// Walks one message (in the schema's [`Wire`] format) as [`decode`] does,
/// calling `v` for each value: it fails exactly when [`decode`] fails, with
/// the same error, and values reported before an error are to be discarded.
pub fn visit(schema: &Schema, bytes: &[u8], v: &mut impl Visitor) -> Result<()> {
    match schema.wire() {
        Wire::Cdr => visit_in::<CdrWire>(schema, bytes, v),
        Wire::Ros1 => visit_in::<Ros1Wire>(schema, bytes, v),
    }
}

fn visit_in<W: Format>(schema: &Schema, bytes: &[u8], v: &mut impl Visitor) -> Result<()> {
    let mut cur = Cursor::<W>::open(bytes)?;
    visit_struct(schema, schema.top_id(), &mut cur, v)
        .map_err(|f| f.finish(schema.name(), bytes.len()))
}

fn visit_struct<W: Format>(
    schema: &Schema,
    id: TypeId,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
) -> Res<()> {
    let ty: &MessageType = schema.get(id);
    if ty.fields.is_empty() {
        cur.empty()?;
    }
    for f in &ty.fields {
        visit_field(schema, f, cur, v).map_err(|e| e.in_field(&f.name))?;
    }
    Ok(())
}

fn visit_field<W: Format>(
    schema: &Schema,
    f: &Field,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
) -> Res<()> {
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

fn visit_one<W: Format>(
    schema: &Schema,
    f: &Field,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
) -> Res<()> {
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

fn visit_many<W: Format>(
    schema: &Schema,
    f: &Field,
    n: usize,
    cur: &mut Cursor<'_, W>,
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
