//! [`visit`]: one message's values handed to a [`Visitor`] in decode order,
//! without building the tree (the export fast path); [`visit_planned`]
//! does the same for a message of the layout visited last from the offsets
//! noted then (see [`super::plan`] for why that is exact).

use std::cell::RefCell;

use super::cursor::{load, CdrWire, Cursor, Format, Guard, Res, Ros1Wire};
use super::plan::Layout;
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

/// One call a walk made on its [`Visitor`], with where its value was read.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    /// `n` primitives `p` from offset `at`.
    Prims {
        p: Primitive,
        at: usize,
        n: usize,
    },
    /// The text at `start..start + len` of field `field` of type `ty`.
    Text {
        ty: TypeId,
        field: usize,
        start: usize,
        len: usize,
    },
    Bytes(usize),
    Seq(usize),
}

/// The layout of the last message [`visit_planned`] walked, and the calls
/// it made.
#[derive(Debug, Clone, Default)]
pub struct VisitPlan {
    layout: Layout,
    events: Vec<Event>,
}

impl VisitPlan {
    /// Whether [`visit_planned`] would read `msg` under `key` from this plan.
    #[cfg(test)]
    pub(super) fn fits(&self, key: u64, msg: &[u8]) -> bool {
        self.layout.fits(key, msg)
    }
}

/// Where the walk notes its calls (a no-op unless a plan is being made).
trait Note {
    fn note(&mut self, e: Event);
}

impl Note for () {
    #[inline]
    fn note(&mut self, _: Event) {}
}

impl Note for Vec<Event> {
    #[inline]
    fn note(&mut self, e: Event) {
        self.push(e);
    }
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
    visit_struct(schema, schema.top_id(), &mut cur, v, &mut ())
        .map_err(|f| f.finish(schema.name(), bytes.len()))
}

/// [`visit`], for a stream of messages of `schema`: a message of the
/// layout of the last one walked with `plan` gets the same calls made from
/// the offsets noted then, without the walk; any other message is walked
/// (and its layout kept). `key` (not 0) tells apart what `plan` is used
/// for: a plan made under another key is not used.
pub fn visit_planned(
    schema: &Schema,
    key: u64,
    bytes: &[u8],
    v: &mut impl Visitor,
    plan: &mut VisitPlan,
) -> Result<()> {
    if plan.layout.fits(key, bytes) {
        replay(schema, bytes, plan, v);
        return Ok(());
    }
    plan.layout.forget();
    plan.events.clear();
    let log = RefCell::new(std::mem::take(&mut plan.layout.guards));
    let walked = match schema.wire() {
        Wire::Cdr => visit_logged::<CdrWire>(schema, bytes, v, &log, &mut plan.events),
        Wire::Ros1 => visit_logged::<Ros1Wire>(schema, bytes, v, &log, &mut plan.events),
    };
    plan.layout.guards = log.into_inner();
    let le = walked?;
    plan.layout.keep(key, bytes, le, schema.wire());
    Ok(())
}

fn visit_logged<W: Format>(
    schema: &Schema,
    bytes: &[u8],
    v: &mut impl Visitor,
    log: &RefCell<Vec<Guard>>,
    events: &mut Vec<Event>,
) -> Result<bool> {
    let mut cur = Cursor::<W>::open_logged(bytes, log)?;
    visit_struct(schema, schema.top_id(), &mut cur, v, events)
        .map_err(|f| f.finish(schema.name(), bytes.len()))?;
    Ok(cur.le)
}

/// The calls of `plan`'s walk, with the values of `bytes`.
fn replay(schema: &Schema, bytes: &[u8], plan: &VisitPlan, v: &mut impl Visitor) {
    let le = plan.layout.le;
    for e in &plan.events {
        match *e {
            Event::Prims { p, at, n } => {
                let size = p.size_bytes();
                let block = bytes.get(at..at + n * size).unwrap_or_default();
                for c in block.chunks_exact(size) {
                    v.prim(prim_scalar(p, c, le));
                }
            }
            Event::Text {
                ty,
                field,
                start,
                len,
            } => {
                if let Some(f) = schema.get(ty).fields.get(field) {
                    let raw = bytes.get(start..start + len).unwrap_or_default();
                    v.text(f, &String::from_utf8_lossy(raw));
                }
            }
            Event::Bytes(n) => v.bytes(n),
            Event::Seq(n) => v.seq(n),
        }
    }
}

fn visit_struct<W: Format>(
    schema: &Schema,
    id: TypeId,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
    note: &mut impl Note,
) -> Res<()> {
    let ty: &MessageType = schema.get(id);
    if ty.fields.is_empty() {
        cur.empty()?;
    }
    for (i, f) in ty.fields.iter().enumerate() {
        visit_field(schema, (id, i), f, cur, v, note).map_err(|e| e.in_field(&f.name))?;
    }
    Ok(())
}

fn visit_field<W: Format>(
    schema: &Schema,
    at: (TypeId, usize),
    f: &Field,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
    note: &mut impl Note,
) -> Res<()> {
    match f.ty.array {
        ArrayKind::Single => visit_one(schema, at, f, cur, v, note),
        ArrayKind::Fixed(n) => visit_many(schema, at, f, n, cur, v, note),
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => {
            let n = cur.seq_len(schema, &f.ty)?;
            note.note(Event::Seq(n));
            v.seq(n);
            visit_many(schema, at, f, n, cur, v, note)
        }
    }
}

fn visit_one<W: Format>(
    schema: &Schema,
    (ty, field): (TypeId, usize),
    f: &Field,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
    note: &mut impl Note,
) -> Res<()> {
    match &f.ty.element {
        ElementType::Primitive(p) => {
            let b = cur.prim(p.size_bytes())?;
            note.note(Event::Prims {
                p: *p,
                at: cur.pos - b.len(),
                n: 1,
            });
            v.prim(prim_scalar(*p, b, cur.le))
        }
        ElementType::String { max_len } => {
            let (start, len) = cur.string_span(*max_len)?;
            note.note(Event::Text {
                ty,
                field,
                start,
                len,
            });
            v.text(f, &String::from_utf8_lossy(&cur.buf[start..start + len]));
        }
        ElementType::WString { max_len } => {
            // Decoded from UTF-16, not a span of the bytes: never planned.
            cur.note(Guard::Never);
            v.text(f, &cur.wstring(*max_len)?)
        }
        ElementType::Nested(id) => visit_struct(schema, *id, cur, v, note)?,
    }
    Ok(())
}

fn visit_many<W: Format>(
    schema: &Schema,
    at: (TypeId, usize),
    f: &Field,
    n: usize,
    cur: &mut Cursor<'_, W>,
    v: &mut impl Visitor,
    note: &mut impl Note,
) -> Res<()> {
    match &f.ty.element {
        ElementType::Primitive(Primitive::Uint8 | Primitive::Byte) => {
            let len = cur.block(1, n)?.len();
            note.note(Event::Bytes(len));
            v.bytes(len);
        }
        ElementType::Primitive(p) => {
            let size = p.size_bytes();
            let le = cur.le;
            let block = cur.block(size, n)?;
            note.note(Event::Prims {
                p: *p,
                at: cur.pos - block.len(),
                n,
            });
            for c in block.chunks_exact(size) {
                v.prim(prim_scalar(*p, c, le));
            }
        }
        _ => {
            for i in 0..n {
                visit_one(schema, at, f, cur, v, note).map_err(|e| e.in_index(i))?;
            }
        }
    }
    Ok(())
}
