//! The allocation-free fast path: [`Extractor`] reads a few numeric and
//! string fields of each message, skipping the rest; a message of the
//! layout met last is read from the offsets noted then ([`super::plan`]).

use std::borrow::Cow;
use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use super::cursor::{prim_f64, CdrWire, Cursor, Fail, Format, Guard, Res, Ros1Wire};
use super::plan::{Plan, Recording};
use super::select::{add_path, plain_layouts, Pick, SelField, SelNode, SlotKind};
use super::{CdrError, Result};
use crate::ros2msg::{ArrayKind, ElementType, Field, Primitive, Schema, TypeId, Wire};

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
    /// Tells apart the extractors whose [`Plan`]s an [`Extracted`] keeps
    /// (a clone, being the same extractor, keeps the id).
    id: u64,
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
    /// The layout of the last message walked into it.
    plan: Plan,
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

    /// The raw bytes of the strings of path `slot`, read from `msg` (no
    /// UTF-8 check, no allocation: for comparing with what was seen before).
    pub fn string_bytes<'m>(
        &'m self,
        slot: usize,
        msg: &'m [u8],
    ) -> impl ExactSizeIterator<Item = &'m [u8]> + 'm {
        self.spans
            .get(slot)
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .map(move |&(start, len)| msg.get(start..start + len).unwrap_or_default())
    }

    /// Where the strings of path `slot` are in the message: (start, length)
    /// in bytes.
    pub fn spans(&self, slot: usize) -> &[(usize, usize)] {
        self.spans.get(slot).map_or(&[], Vec::as_slice)
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.nums.len()
    }

    /// True before the first extraction.
    pub fn is_empty(&self) -> bool {
        self.nums.is_empty()
    }

    /// Whether `ex` would read `msg` from the layout kept here.
    #[cfg(test)]
    pub(super) fn has_plan_for(&self, ex: &Extractor, msg: &[u8]) -> bool {
        self.plan.layout.fits(ex.id, msg)
    }

    fn reset(&mut self, n: usize) {
        self.nums.resize_with(n, Vec::new);
        self.spans.resize_with(n, Vec::new);
        self.nums.iter_mut().for_each(Vec::clear);
        self.spans.iter_mut().for_each(Vec::clear);
    }
}

/// Where the extractor's values go, by slot (an [`Extracted`], the last
/// scalars, a [`Recording`] of where each was read); not the analyzer's
/// `feed::Sink`, which takes samples.
pub(super) trait SlotSink {
    fn num(&mut self, slot: usize, v: f64);
    fn nums(&mut self, slot: usize, v: impl Iterator<Item = f64>);
    fn text(&mut self, slot: usize, span: (usize, usize));
    /// Where the values of the next `num`/`nums` call are read: `n`
    /// primitives `p` from offset `at` (noted by [`Recording`]).
    #[inline]
    fn read_at(&mut self, _slot: usize, _p: Primitive, _at: usize, _n: usize) {}
}

impl SlotSink for Extracted {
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
pub(super) struct Scalars<'o>(&'o mut [f64]);

impl SlotSink for Scalars<'_> {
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
        static NEXT_ID: AtomicU64 = AtomicU64::new(1);
        Ok(Self {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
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

    /// Read the selected fields of `msg` into `out` (cleared first). When
    /// `msg` has the layout of the last message this extractor walked into
    /// `out`, its values are read from the offsets found then.
    pub fn extract(&self, msg: &[u8], out: &mut Extracted) -> Result<()> {
        out.reset(self.slots.len());
        let mut plan = std::mem::take(&mut out.plan);
        if plan.layout.fits(self.id, msg) {
            plan.replay(msg, out);
            out.plan = plan;
            return Ok(());
        }
        plan.layout.forget();
        plan.reads.clear();
        let log = RefCell::new(std::mem::take(&mut plan.layout.guards));
        let mut sink = Recording {
            inner: out,
            reads: &mut plan.reads,
        };
        let walked = match self.schema.wire() {
            Wire::Cdr => self.run_in::<CdrWire>(msg, &mut sink, Some(&log)),
            Wire::Ros1 => self.run_in::<Ros1Wire>(msg, &mut sink, Some(&log)),
        };
        plan.layout.guards = log.into_inner();
        let result = walked.map(|le| plan.layout.keep(self.id, msg, le, self.schema.wire()));
        out.plan = plan;
        result
    }

    /// Read one number per path into `out` (which must have one entry per
    /// path): the last value found, or NaN when the message has none. Text
    /// slots are left NaN.
    pub fn extract_scalars(&self, msg: &[u8], out: &mut [f64]) -> Result<()> {
        out.iter_mut().for_each(|v| *v = f64::NAN);
        self.run(msg, &mut Scalars(out))
    }

    /// The one test of the wire format per message: each format has its
    /// own compiled walk.
    fn run(&self, msg: &[u8], sink: &mut impl SlotSink) -> Result<()> {
        match self.schema.wire() {
            Wire::Cdr => self.run_in::<CdrWire>(msg, sink, None),
            Wire::Ros1 => self.run_in::<Ros1Wire>(msg, sink, None),
        }
        .map(|_| ())
    }

    /// Walks `msg` (noting its guards in `log`, if given); its byte order.
    fn run_in<W: Format>(
        &self,
        msg: &[u8],
        sink: &mut impl SlotSink,
        log: Option<&RefCell<Vec<Guard>>>,
    ) -> Result<bool> {
        let mut cur = match log {
            Some(log) => Cursor::<W>::open_logged(msg, log)?,
            None => Cursor::<W>::open(msg)?,
        };
        let le = cur.le;
        self.walk(&self.root, &mut cur, sink, true)
            .map_err(|f| f.finish(self.schema.name(), msg.len()))?;
        Ok(le)
    }

    fn walk<W: Format>(
        &self,
        node: &SelNode,
        cur: &mut Cursor<'_, W>,
        sink: &mut impl SlotSink,
        top: bool,
    ) -> Res<()> {
        let ty = self.schema.get(node.ty);
        if ty.fields.is_empty() {
            cur.empty()?;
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

    fn count<W: Format>(&self, f: &Field, cur: &mut Cursor<'_, W>) -> Res<Option<usize>> {
        Ok(match f.ty.array {
            ArrayKind::Single => None,
            ArrayKind::Fixed(n) => Some(n),
            ArrayKind::Bounded(_) | ArrayKind::Unbounded => Some(cur.seq_len(&self.schema, &f.ty)?),
        })
    }

    fn visit<W: Format>(
        &self,
        sel: &SelField,
        f: &Field,
        cur: &mut Cursor<'_, W>,
        sink: &mut impl SlotSink,
    ) -> Res<()> {
        let count = self.count(f, cur)?;
        let n = count.unwrap_or(1);
        match &f.ty.element {
            ElementType::Primitive(p) => {
                let size = p.size_bytes();
                let le = cur.le;
                let block = cur.prims(size, count)?;
                let at = cur.pos - block.len();
                for &(slot, pick) in &sel.captures {
                    match pick {
                        Pick::All => {
                            sink.read_at(slot, *p, at, block.len() / size);
                            sink.nums(slot, block.chunks_exact(size).map(|c| prim_f64(*p, c, le)))
                        }
                        Pick::At(k) => {
                            let start = k.saturating_mul(size);
                            if let Some(c) = block.get(start..start.saturating_add(size)) {
                                sink.read_at(slot, *p, at + start, 1);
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
                            end = Some(c);
                        }
                    }
                    match end {
                        Some(c) => *cur = c,
                        None => self
                            .skip_struct(*id, cur)
                            .map_err(|e| at_index(e, count, i))?,
                    }
                }
            }
        }
        Ok(())
    }

    fn skip_field<W: Format>(&self, f: &Field, cur: &mut Cursor<'_, W>) -> Res<()> {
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

    fn skip_struct<W: Format>(&self, id: TypeId, cur: &mut Cursor<'_, W>) -> Res<()> {
        if let Some(Some(sizes)) = self.plain.get(id.index()) {
            let phase = cur.phase();
            cur.take(sizes[phase])?;
            return Ok(());
        }
        let ty = self.schema.get(id);
        if ty.fields.is_empty() {
            cur.empty()?;
        }
        for f in &ty.fields {
            self.skip_field(f, cur).map_err(|e| e.in_field(&f.name))?;
        }
        Ok(())
    }
}

pub(super) fn at_index(e: Box<Fail>, count: Option<usize>, i: usize) -> Box<Fail> {
    if count.is_some() {
        e.in_index(i)
    } else {
        e
    }
}
