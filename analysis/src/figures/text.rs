//! Horizontal text drawn glyph by glyph, each where the font puts it.
//!
//! plotters' ab_glyph path draws every glyph with its bounding box at the
//! pen position, ignoring the glyph's left side bearing: "1", "." and ":"
//! land up to 2 px left of where they belong, so "joint 1" reads "joint1"
//! and "0.433" reads "0. 433". This module reads the advance widths, side
//! bearings, character map and kerning pairs of the two embedded DejaVu
//! faces from their TrueType tables and hands plotters one glyph at a time,
//! shifted by its bearing. If the tables cannot be read, text is drawn by
//! plotters as before.

use std::collections::HashMap;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::font;
use super::output::{Canvas, DrawResult};

/// Horizontal metrics of one face, in font units.
pub(crate) struct Metrics {
    /// ascent - descent: ab_glyph scales a font so this is the text size.
    height: f64,
    /// Advance width and left side bearing per glyph id.
    h_metrics: Vec<(u16, i16)>,
    /// Glyph id per character (the Unicode BMP subtable).
    cmap: HashMap<char, u16>,
    /// Kerning (left glyph, right glyph) -> adjustment.
    kern: HashMap<(u16, u16), i16>,
}

impl Metrics {
    fn glyph(&self, c: char) -> u16 {
        self.cmap.get(&c).copied().unwrap_or(0)
    }

    fn h_metric(&self, g: u16) -> (f64, f64) {
        let i = usize::from(g).min(self.h_metrics.len().saturating_sub(1));
        self.h_metrics
            .get(i)
            .map_or((0.0, 0.0), |&(a, l)| (f64::from(a), f64::from(l)))
    }

    /// Pixel offsets of each glyph's bounding box from the start of `text`
    /// at `size` px, and the total advance.
    pub(crate) fn layout(&self, text: &str, size: f64) -> (Vec<(char, i32)>, f64) {
        let scale = size / self.height;
        let mut pen = 0.0;
        let mut prev: Option<u16> = None;
        let mut out = Vec::with_capacity(text.len());
        for c in text.chars() {
            let g = self.glyph(c);
            if let Some(p) = prev {
                pen += f64::from(self.kern.get(&(p, g)).copied().unwrap_or(0)) * scale;
            }
            let (advance, lsb) = self.h_metric(g);
            out.push((c, (pen + lsb * scale).floor() as i32));
            pen += advance * scale;
            prev = Some(g);
        }
        (out, pen)
    }
}

/// The metrics of the regular or bold face, if its tables could be read.
pub(crate) fn metrics(bold: bool) -> Option<&'static Metrics> {
    static REGULAR: OnceLock<Option<Metrics>> = OnceLock::new();
    static BOLD: OnceLock<Option<Metrics>> = OnceLock::new();
    let (cell, bytes) = if bold {
        (&BOLD, font::BOLD)
    } else {
        (&REGULAR, font::REGULAR)
    };
    cell.get_or_init(|| parse(bytes)).as_ref()
}

/// Draws `text` in `style` with the top of its layout box at `y` and its
/// left end, centre or right end (per `h`) at `x`, like plotters'
/// `draw_text` with `VPos::Top`, but with every glyph at its bearing.
///
/// Text rotated by 270° (reading upwards) starts at `(x, y)` and runs up
/// from there (`h` then places its start, centre or end at `y`), the top
/// of its layout box to the left at `x`. Other rotations go to plotters
/// unchanged.
pub(crate) fn draw(
    area: &Canvas<'_>,
    text: &str,
    style: &TextStyle<'_>,
    (x, y): (i32, i32),
    h: HPos,
) -> DrawResult {
    let bold = matches!(style.font.get_style(), FontStyle::Bold);
    let up = match style.font.get_transform() {
        FontTransform::None => false,
        FontTransform::Rotate270 => true,
        _ => {
            area.draw_text(text, &style.pos(Pos::new(h, VPos::Top)), (x, y))?;
            return Ok(());
        }
    };
    let Some(m) = metrics(bold) else {
        area.draw_text(text, &style.pos(Pos::new(h, VPos::Top)), (x, y))?;
        return Ok(());
    };
    let (glyphs, width) = m.layout(text, style.font.get_size());
    let shift = match h {
        HPos::Left => 0,
        HPos::Center => (width / 2.0).round() as i32,
        HPos::Right => width.round() as i32,
    };
    let glyph_style = style.pos(Pos::new(HPos::Left, VPos::Top));
    let mut buf = [0u8; 4];
    for (c, dx) in glyphs {
        if c.is_whitespace() {
            continue;
        }
        let at = if up {
            (x, y + shift - dx)
        } else {
            (x - shift + dx, y)
        };
        area.draw_text(c.encode_utf8(&mut buf), &glyph_style, at)?;
    }
    Ok(())
}

/// Width of `text` in `style` in pixels, from the same metrics as [`draw`].
pub(crate) fn width(text: &str, style: &TextStyle<'_>) -> Option<u32> {
    let bold = matches!(style.font.get_style(), FontStyle::Bold);
    let m = metrics(bold)?;
    Some(m.layout(text, style.font.get_size()).1.ceil() as u32)
}

/// Big-endian readers over a byte slice, `None` past its end.
fn u16_at(d: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*d.get(at)?, *d.get(at + 1)?]))
}

fn i16_at(d: &[u8], at: usize) -> Option<i16> {
    u16_at(d, at).map(|v| v as i16)
}

fn u32_at(d: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *d.get(at)?,
        *d.get(at + 1)?,
        *d.get(at + 2)?,
        *d.get(at + 3)?,
    ]))
}

/// The hhea, hmtx, cmap (format 4) and kern (format 0) tables of a TTF.
fn parse(d: &[u8]) -> Option<Metrics> {
    let n_tables = usize::from(u16_at(d, 4)?);
    let mut tables = HashMap::new();
    for i in 0..n_tables {
        let rec = 12 + 16 * i;
        let tag = d.get(rec..rec + 4)?;
        tables.insert(
            tag,
            (u32_at(d, rec + 8)? as usize, u32_at(d, rec + 12)? as usize),
        );
    }
    let table = |tag: &[u8]| -> Option<&[u8]> {
        let &(off, len) = tables.get(tag)?;
        d.get(off..off.checked_add(len)?)
    };
    let hhea = table(b"hhea")?;
    let (ascent, descent) = (i16_at(hhea, 4)?, i16_at(hhea, 6)?);
    let n_h = usize::from(u16_at(hhea, 34)?);
    let hmtx = table(b"hmtx")?;
    let mut h_metrics = Vec::with_capacity(n_h);
    for i in 0..n_h {
        h_metrics.push((u16_at(hmtx, 4 * i)?, i16_at(hmtx, 4 * i + 2)?));
    }
    // Glyphs past the last full metric share its advance and list their bearings.
    let n_glyphs = usize::from(u16_at(table(b"maxp")?, 4)?);
    let last_advance = h_metrics.last()?.0;
    for i in 0..n_glyphs.saturating_sub(n_h) {
        let lsb = i16_at(hmtx, 4 * n_h + 2 * i).unwrap_or(0);
        h_metrics.push((last_advance, lsb));
    }
    let cmap = parse_cmap(table(b"cmap")?)?;
    let kern = table(b"kern").and_then(parse_kern).unwrap_or_default();
    let height = f64::from(ascent) - f64::from(descent);
    (height > 0.0).then_some(Metrics {
        height,
        h_metrics,
        cmap,
        kern,
    })
}

/// The Unicode BMP (platform 3, encoding 1, format 4) character map.
fn parse_cmap(cmap: &[u8]) -> Option<HashMap<char, u16>> {
    let n = usize::from(u16_at(cmap, 2)?);
    let sub = (0..n).find_map(|i| {
        let rec = 4 + 8 * i;
        let (platform, encoding) = (u16_at(cmap, rec)?, u16_at(cmap, rec + 2)?);
        let off = u32_at(cmap, rec + 4)? as usize;
        (platform == 3 && encoding == 1 && u16_at(cmap, off)? == 4).then_some(off)
    })?;
    let t = cmap.get(sub..)?;
    let seg = usize::from(u16_at(t, 6)? / 2);
    let (ends, starts) = (14, 16 + 2 * seg);
    let (deltas, ranges) = (16 + 4 * seg, 16 + 6 * seg);
    let mut map = HashMap::new();
    for s in 0..seg {
        let end = u16_at(t, ends + 2 * s)?;
        let start = u16_at(t, starts + 2 * s)?;
        let delta = u16_at(t, deltas + 2 * s)?;
        let range = usize::from(u16_at(t, ranges + 2 * s)?);
        if start == 0xFFFF {
            continue;
        }
        for code in start..=end {
            let g = if range == 0 {
                code.wrapping_add(delta)
            } else {
                let at = ranges + 2 * s + range + 2 * usize::from(code - start);
                match u16_at(t, at)? {
                    0 => 0,
                    g => g.wrapping_add(delta),
                }
            };
            if let Some(c) = char::from_u32(u32::from(code)) {
                if g != 0 {
                    map.insert(c, g);
                }
            }
        }
    }
    Some(map)
}

/// Horizontal kerning pairs of a version 0, format 0 kern table.
fn parse_kern(kern: &[u8]) -> Option<HashMap<(u16, u16), i16>> {
    let n = usize::from(u16_at(kern, 2)?);
    let mut pairs = HashMap::new();
    let mut at = 4;
    for _ in 0..n {
        let len = usize::from(u16_at(kern, at + 2)?);
        let coverage = u16_at(kern, at + 4)?;
        // Format 0, horizontal, not cross-stream.
        if coverage >> 8 == 0 && coverage & 0x7 == 0x1 {
            let count = usize::from(u16_at(kern, at + 6)?);
            for k in 0..count {
                let p = at + 14 + 6 * k;
                pairs.insert(
                    (u16_at(kern, p)?, u16_at(kern, p + 2)?),
                    i16_at(kern, p + 4)?,
                );
            }
        }
        at += len.max(6);
    }
    Some(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::style::font as text_font;

    #[test]
    fn embedded_faces_parse_and_measure_like_plotters() {
        assert!(font::ensure_registered());
        for bold in [false, true] {
            let m = metrics(bold).expect("DejaVu tables");
            assert!(m.cmap.len() > 1000 && !m.kern.is_empty());
            // The same advances as plotters' ab_glyph measure, to rounding.
            let mut buf = vec![0; 300 * 100 * 3];
            let root = BitMapBackend::with_buffer(&mut buf, (300, 100)).into_drawing_area();
            for text in [
                "joint 1: (0.433, -0.272) m/s",
                "AVATAR To",
                "q̇ ±1.047 rad/s²",
            ] {
                let style = text_font(22.0, bold);
                let (pw, _) = root.estimate_text_size(text, &style).expect("estimate");
                let ours = width(text, &style).expect("width");
                assert!(ours.abs_diff(pw) <= 2, "{text}: {ours} vs plotters {pw}");
            }
            // "1" and "." have a wide left bearing: their box starts right of the pen.
            let (glyphs, _) = m.layout("a1.", 22.0);
            let advance_a = m.h_metric(m.glyph('a')).0 * 22.0 / m.height;
            assert!(f64::from(glyphs[1].1) > advance_a + 1.0, "{glyphs:?}");
        }
    }
}
