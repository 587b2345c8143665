//! The [`Extractor`](super::Extractor)'s compiled selection: paths parsed
//! and checked against the schema into a tree of selected fields, and the
//! fixed wire sizes of types made of primitives only (skipped in one step).

use crate::ros2msg::{ArrayKind, ElementType, Field, Schema, TypeId, Wire};

/// Which elements of an array a path takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Pick {
    All,
    At(usize),
}

impl Pick {
    pub(super) fn takes(self, i: usize) -> bool {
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
pub(super) struct SelNode {
    pub(super) ty: TypeId,
    pub(super) sels: Vec<SelField>,
}

#[derive(Debug, Clone)]
pub(super) struct SelField {
    pub(super) field: usize,
    /// `(slot, pick)` for primitive and string fields.
    pub(super) captures: Vec<(usize, Pick)>,
    /// Sub-selections for message fields.
    pub(super) descend: Vec<(Pick, SelNode)>,
}

/// For each type made of primitives and such types only (no strings or
/// sequences), its wire size for each start phase modulo 8.
pub(super) fn plain_layouts(schema: &Schema) -> Vec<Option<[usize; 8]>> {
    // Dependencies come first in `types()`, so one pass suffices.
    let mut out: Vec<Option<[usize; 8]>> = Vec::with_capacity(schema.types().len());
    // ROS 1 packs: every phase has the same sizes.
    let align = schema.wire() == Wire::Cdr;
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
                        if align {
                            off = off.saturating_add(off.wrapping_neg() & (s - 1));
                        }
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
pub(super) fn add_path(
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

pub(super) fn parse_segment(seg: &str) -> std::result::Result<(&str, Option<Pick>), String> {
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

pub(super) fn check_pick(field: &Field, pick: Option<Pick>) -> std::result::Result<Pick, String> {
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
