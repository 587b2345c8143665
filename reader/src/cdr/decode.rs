//! [`decode`]: one message into a [`Value`] tree.

use std::sync::Arc;

use super::cursor::{min_element_bytes, prim_value, CdrWire, Cursor, Format, Res, Ros1Wire};
use super::value::{Struct, Value};
use super::Result;
use crate::ros2msg::{ArrayKind, ElementType, Field, MessageType, Primitive, Schema, TypeId, Wire};

/// Decode one message of the schema's top-level type, in the schema's
/// [`Wire`] format (a CDR message includes its encapsulation header).
pub fn decode(schema: &Schema, bytes: &[u8]) -> Result<Value> {
    match schema.wire() {
        Wire::Cdr => decode_in::<CdrWire>(schema, bytes),
        Wire::Ros1 => decode_in::<Ros1Wire>(schema, bytes),
    }
}

fn decode_in<W: Format>(schema: &Schema, bytes: &[u8]) -> Result<Value> {
    let mut cur = Cursor::<W>::open(bytes)?;
    decode_struct(schema, schema.top_id(), &mut cur)
        .map(Value::Struct)
        .map_err(|f| f.finish(schema.name(), bytes.len()))
}

pub(super) fn decode_struct<W: Format>(
    schema: &Schema,
    id: TypeId,
    cur: &mut Cursor<'_, W>,
) -> Res<Struct> {
    let ty: &MessageType = schema.get(id);
    if ty.fields.is_empty() {
        cur.empty()?;
    }
    let mut values = Vec::with_capacity(ty.fields.len());
    for f in &ty.fields {
        values.push(decode_field(schema, f, cur).map_err(|e| e.in_field(&f.name))?);
    }
    Ok(Struct {
        names: Arc::clone(ty.field_names()),
        values,
    })
}

pub(super) fn decode_field<W: Format>(
    schema: &Schema,
    f: &Field,
    cur: &mut Cursor<'_, W>,
) -> Res<Value> {
    match f.ty.array {
        ArrayKind::Single => decode_one(schema, &f.ty.element, cur),
        ArrayKind::Fixed(n) => decode_many(schema, &f.ty.element, n, cur),
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => {
            let n = cur.seq_len(schema, &f.ty)?;
            decode_many(schema, &f.ty.element, n, cur)
        }
    }
}

pub(super) fn decode_one<W: Format>(
    schema: &Schema,
    element: &ElementType,
    cur: &mut Cursor<'_, W>,
) -> Res<Value> {
    Ok(match element {
        ElementType::Primitive(p) => prim_value(*p, cur.prim(p.size_bytes())?, cur.le),
        ElementType::String { max_len } => Value::String(cur.string(*max_len)?),
        ElementType::WString { max_len } => Value::String(cur.wstring(*max_len)?),
        ElementType::Nested(id) => Value::Struct(decode_struct(schema, *id, cur)?),
    })
}

pub(super) fn decode_many<W: Format>(
    schema: &Schema,
    element: &ElementType,
    n: usize,
    cur: &mut Cursor<'_, W>,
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
