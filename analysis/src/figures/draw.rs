//! Drawing pieces shared by the figure kinds: line pens, runs of points in
//! a series style, arrows in pixel space and boxed annotation labels.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::layout::{self, Chart};
use super::legend::Swatch;
use super::output::{Canvas, DrawResult};
use super::plot::SeriesStyle;
use super::style::Sizes;

/// Pixel sizes of the line styles for one canvas.
pub(crate) struct Pens {
    pub solid: u32,
    pub dashed: u32,
    pub dash: (u32, u32),
    pub limit: u32,
    pub limit_dash: (u32, u32),
    pub mark_dash: (u32, u32),
    pub marker: u32,
}

impl Pens {
    /// Pens scaled for `s`.
    pub fn new(s: &Sizes) -> Self {
        Pens {
            solid: s.px(3.0),
            dashed: s.px(2.0),
            dash: (s.px(10.0), s.px(9.0)),
            limit: s.px(2.0),
            limit_dash: (s.px(18.0), s.px(8.0)),
            mark_dash: (s.px(5.0), s.px(6.0)),
            marker: s.px(6.0),
        }
    }

    /// The legend swatch of a series drawn in `style` and `color`.
    pub fn swatch(&self, style: SeriesStyle, color: RGBColor) -> Swatch {
        match style {
            SeriesStyle::Solid => Swatch::Line {
                color,
                width: self.solid,
                dash: None,
            },
            SeriesStyle::Dashed => Swatch::Line {
                color,
                width: self.dashed,
                dash: Some(self.dash),
            },
            SeriesStyle::Markers => Swatch::Marker {
                color,
                radius: self.marker + 1,
            },
        }
    }

    /// Draws one unbroken run of data points in `style`; a lone point of a
    /// line becomes a dot. Drawn in pixel space on `area`, the chart's area,
    /// clipped to the plotting area (a fixed range may leave data outside).
    pub fn draw_run(
        &self,
        area: &Canvas<'_>,
        chart: &Chart<'_, '_>,
        run: &[(f64, f64)],
        style: SeriesStyle,
        c: RGBColor,
    ) -> DrawResult {
        let mut px: Vec<(i32, i32)> = run.iter().map(|&q| to_px(area, chart, q)).collect();
        px.dedup();
        let plot = plot_box(area, chart);
        let inside =
            |p: &(i32, i32)| p.0 >= plot.0 && p.0 <= plot.2 && p.1 >= plot.1 && p.1 <= plot.3;
        if style == SeriesStyle::Markers {
            for p in px.iter().filter(|p| inside(p)) {
                area.draw(&Circle::new(*p, self.marker, c.filled()))?;
            }
            return Ok(());
        }
        if px.len() == 1 {
            if inside(&px[0]) {
                area.draw(&Circle::new(px[0], self.solid, c.filled()))?;
            }
            return Ok(());
        }
        for part in clip_polyline(&px, plot) {
            match style {
                SeriesStyle::Dashed => {
                    let (on, off) = self.dash;
                    let pen = c.stroke_width(self.dashed);
                    for part in first_pass(&part, self.dashed.max(2) as i32) {
                        area.draw(&DashedPathElement::new(part, on, off, pen))?;
                    }
                }
                _ => polyline(area, &part, c, self.solid)?,
            }
        }
        Ok(())
    }
}

/// The plotting area of `chart` as a box in pixels relative to `area`.
pub(crate) fn plot_box(area: &Canvas<'_>, chart: &Chart<'_, '_>) -> PxBox {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    (xr.start - bx, yr.start - by, xr.end - bx, yr.end - by)
}

/// The parts of the polyline through `px` inside box `b`: each segment is
/// clipped (Liang-Barsky), and the path breaks where it leaves the box.
pub(crate) fn clip_polyline(px: &[(i32, i32)], b: PxBox) -> Vec<Vec<(i32, i32)>> {
    let mut parts: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut current: Vec<(i32, i32)> = Vec::new();
    for w in px.windows(2) {
        match clip_segment(w[0], w[1], b) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if current.len() > 1 {
                        parts.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(p);
                }
                current.push(q);
                if q != w[1] {
                    // Leaves the box here.
                    parts.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() > 1 {
                    parts.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        parts.push(current);
    }
    for part in &mut parts {
        part.dedup();
    }
    parts.retain(|p| !p.is_empty());
    parts
}

/// The part of segment `p`-`q` inside box `b`, if any.
fn clip_segment(p: (i32, i32), q: (i32, i32), b: PxBox) -> Option<((i32, i32), (i32, i32))> {
    let (t0, t1) = clip_params(p, q, b)?;
    let at = |t: f64| {
        (
            (f64::from(p.0) + t * f64::from(q.0 - p.0)).round() as i32,
            (f64::from(p.1) + t * f64::from(q.1 - p.1)).round() as i32,
        )
    };
    Some((
        if t0 == 0.0 { p } else { at(t0) },
        if t1 == 1.0 { q } else { at(t1) },
    ))
}

/// The parameter interval of segment `p`-`q` inside box `b` (Liang-Barsky).
fn clip_params(p: (i32, i32), q: (i32, i32), b: PxBox) -> Option<(f64, f64)> {
    let (x0, y0) = (f64::from(p.0), f64::from(p.1));
    let (dx, dy) = (f64::from(q.0 - p.0), f64::from(q.1 - p.1));
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (d, lo, hi, v) in [
        (dx, f64::from(b.0), f64::from(b.2), x0),
        (dy, f64::from(b.1), f64::from(b.3), y0),
    ] {
        if d == 0.0 {
            if v < lo || v > hi {
                return None;
            }
            continue;
        }
        let (a, c) = ((lo - v) / d, (hi - v) / d);
        t0 = t0.max(a.min(c));
        t1 = t1.min(a.max(c));
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// The parts of a pixel path that do not retrace where it has already
/// been (cells of `cell` pixels, and their neighbours), so a dashed path
/// that goes round twice (two laps of a circle) keeps its gaps instead of
/// the second lap's dashes filling them. The last few points are not yet
/// "visited", so a path never cuts itself off where it turns.
fn first_pass(px: &[(i32, i32)], cell: i32) -> Vec<Vec<(i32, i32)>> {
    const DELAY: usize = 12;
    let key = |p: (i32, i32)| (p.0.div_euclid(cell), p.1.div_euclid(cell));
    let mut visited = std::collections::HashSet::new();
    let mut parts: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut current: Vec<(i32, i32)> = Vec::new();
    for (i, &p) in px.iter().enumerate() {
        if i >= DELAY {
            visited.insert(key(px[i - DELAY]));
        }
        let (cx, cy) = key(p);
        let seen = (-1..=1).any(|dx| (-1..=1).any(|dy| visited.contains(&(cx + dx, cy + dy))));
        if seen {
            if current.len() > 1 {
                parts.push(std::mem::take(&mut current));
            } else {
                current.clear();
            }
        } else {
            current.push(p);
        }
    }
    if current.len() > 1 {
        parts.push(current);
    }
    parts
}

/// Draws a polyline `width` pixels wide through pixel points without
/// repeated neighbours.
///
/// plotters fills a thick path as one polygon, which turns a path that
/// doubles back on itself (min/max decimated data) into slivers and holes,
/// and leaves spurs where it turns in small steps. Instead every segment is
/// drawn as `width` parallel anti-aliased 1 px lines, offset across its
/// main direction; where the main direction changes, a dot fills the corner.
pub(crate) fn polyline(
    area: &Canvas<'_>,
    px: &[(i32, i32)],
    c: RGBColor,
    width: u32,
) -> DrawResult {
    let pen = c.stroke_width(1);
    let w = width.max(1) as i32;
    let (lo, hi) = (-(w - 1) / 2, w / 2);
    let steep = |a: (i32, i32), b: (i32, i32)| (b.1 - a.1).abs() > (b.0 - a.0).abs();
    let mut prev: Option<bool> = None;
    for (i, seg) in px.windows(2).enumerate() {
        // Left to right: the bitmap backend's fast path for horizontal
        // 1 px lines draws nothing for a one-pixel step to the left, which
        // turned right-to-left paths (the top of a circle) into dots.
        let (a, b) = if seg[0].0 > seg[1].0 {
            (seg[1], seg[0])
        } else {
            (seg[0], seg[1])
        };
        let s = steep(a, b);
        for k in lo..=hi {
            let (dx, dy) = if s { (k, 0) } else { (0, k) };
            area.draw(&PathElement::new(
                vec![(a.0 + dx, a.1 + dy), (b.0 + dx, b.1 + dy)],
                pen,
            ))?;
        }
        if w > 1 && prev.is_some_and(|p| p != s) {
            area.draw(&Circle::new(px[i], (width / 2).max(1), c.filled()))?;
        }
        prev = Some(s);
    }
    Ok(())
}

/// `p` moved into the chart's range widened by ten spans on each side, so
/// far-off values map to pixels without overflowing plotters' i32 maths.
pub(crate) fn clamp_in(chart: &Chart<'_, '_>, (x, y): (f64, f64)) -> (f64, f64) {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let widen = |lo: f64, hi: f64, v: f64| {
        let m = 10.0 * (hi - lo).abs();
        let v = if v.is_nan() { lo } else { v };
        v.clamp(lo.min(hi) - m, lo.max(hi) + m)
    };
    (widen(xr.start, xr.end, x), widen(yr.start, yr.end, y))
}

/// Pixel position of data point `p`, relative to `area` (the chart's area).
pub(crate) fn to_px(area: &Canvas<'_>, chart: &Chart<'_, '_>, p: (f64, f64)) -> (i32, i32) {
    rel(area, chart.backend_coord(&clamp_in(chart, p)))
}

/// Converts absolute backend pixels to pixels relative to `area`.
pub(crate) fn rel(area: &Canvas<'_>, (x, y): (i32, i32)) -> (i32, i32) {
    let (bx, by) = area.get_base_pixel();
    (x - bx, y - by)
}

/// Draws an arrow from `p0` to `p1` (pixels relative to `area`) with a
/// filled head `head` pixels long. Returns false if it is shorter than a pixel.
pub(crate) fn arrow(
    area: &Canvas<'_>,
    p0: (i32, i32),
    p1: (i32, i32),
    c: RGBColor,
    width: u32,
    head: f64,
) -> DrawResult<bool> {
    let (dx, dy) = (f64::from(p1.0 - p0.0), f64::from(p1.1 - p0.1));
    let len = dx.hypot(dy);
    if len < 1.0 {
        return Ok(false);
    }
    let (ux, uy) = (dx / len, dy / len);
    let head = head.min(len * 0.6);
    let half = head * 0.45;
    let base = (f64::from(p1.0) - ux * head, f64::from(p1.1) - uy * head);
    let pt = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
    let shaft_end = pt(base.0 + ux * 1.0, base.1 + uy * 1.0);
    area.draw(&PathElement::new(
        vec![p0, shaft_end],
        c.stroke_width(width),
    ))?;
    let poly = vec![
        p1,
        pt(base.0 - uy * half, base.1 + ux * half),
        pt(base.0 + uy * half, base.1 - ux * half),
    ];
    area.draw(&Polygon::new(poly, c.filled()))?;
    Ok(true)
}

/// Draws `text` on a semi-opaque white box, left end at `x`, centred on `cy`
/// (pixels relative to `area`). Returns the box as (x0, y0, x1, y1).
pub(crate) fn label_box(
    area: &Canvas<'_>,
    text: &str,
    style: &TextStyle<'_>,
    (x, cy): (i32, i32),
    sizes: &Sizes,
) -> DrawResult<(i32, i32, i32, i32)> {
    let (tw, th) = layout::text_size(area, text, style);
    let pad = sizes.px(4.0) as i32;
    let (tw, th) = (tw as i32, th as i32);
    let b = (x - pad, cy - th / 2 - pad, x + tw + pad, cy + th / 2 + pad);
    area.draw(&Rectangle::new(
        [(b.0, b.1), (b.2, b.3)],
        WHITE.mix(0.85).filled(),
    ))?;
    layout::text_at(area, text, style, (x, cy), HPos::Left)?;
    Ok(b)
}

/// A box in pixels: (x0, y0, x1, y1).
pub(crate) type PxBox = (i32, i32, i32, i32);

/// Whether two pixel boxes overlap.
pub(crate) fn boxes_overlap(a: PxBox, b: PxBox) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// What is drawn where, in pixels, so annotations can be placed where they
/// hide the least: line segments (a point is a zero-length one).
#[derive(Default)]
pub(crate) struct Occupancy {
    segments: Vec<((i32, i32), (i32, i32))>,
}

impl Occupancy {
    /// Records a polyline through pixel points.
    pub fn add_polyline(&mut self, px: &[(i32, i32)]) {
        match px {
            [] => {}
            [p] => self.segments.push((*p, *p)),
            _ => self.segments.extend(px.windows(2).map(|w| (w[0], w[1]))),
        }
    }

    /// Number of recorded segments that pass through box `b`.
    pub fn hits(&self, b: PxBox) -> usize {
        self.segments
            .iter()
            .filter(|(p, q)| segment_hits_box(*p, *q, b))
            .count()
    }
}

/// Whether the segment `p`-`q` passes through box `b`.
fn segment_hits_box(p: (i32, i32), q: (i32, i32), b: PxBox) -> bool {
    clip_params(p, q, b).is_some()
}
