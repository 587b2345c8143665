//! Legends, drawn in a column to the right of the plot so they never cover
//! data: one row per series (or limit, arrow, bar group) with a swatch in
//! the style it is drawn in. Labels longer than the column wrap.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::layout::{self, fit, text_at, text_size, wrap};
use super::output::{Canvas, DrawResult};
use super::style::{font, Sizes, AXIS, MUTED};

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Swatch {
    /// A line segment; `dash` is (on, off) in pixels.
    Line {
        color: RGBColor,
        width: u32,
        dash: Option<(u32, u32)>,
    },
    /// A filled circle.
    Marker { color: RGBColor, radius: u32 },
    /// A short arrow.
    Arrow { color: RGBColor, width: u32 },
    /// A filled box (bars).
    Block { color: RGBColor },
}

/// One row of a legend.
#[derive(Clone, Debug)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub swatch: Swatch,
}

/// Adds `entry` unless an entry with the same label is already there.
pub(crate) fn push_unique(entries: &mut Vec<LegendEntry>, entry: LegendEntry) {
    if !entries.iter().any(|e| e.label == entry.label) {
        entries.push(entry);
    }
}

/// The bands of a figure with a legend at its right: the title (bold) on
/// top, the caption under, and the rest split into the plot's area and the
/// legend's column (as wide as `entries` need, at most 3/10 of `root`).
pub(crate) fn plot_and_legend_areas<'b>(
    root: &Canvas<'b>,
    title: &str,
    caption: Option<&String>,
    entries: &[LegendEntry],
    sizes: &Sizes,
) -> DrawResult<(Canvas<'b>, Canvas<'b>)> {
    let body = layout::title_band(root, title, sizes.title, true)?;
    let caption: Vec<String> = caption.into_iter().cloned().collect();
    let body = layout::caption_band(&body, &caption, sizes)?;
    let legend_w = legend_width(root, entries, sizes, root.dim_in_pixel().0 * 3 / 10);
    let (bw, _) = body.dim_in_pixel();
    Ok(body.split_horizontally(bw.saturating_sub(legend_w)))
}

/// Width of the legend column for `entries`, at most `max_w` (0 if none).
/// Labels wider than that wrap onto more lines in [`draw_legend`].
pub(crate) fn legend_width(
    area: &Canvas<'_>,
    entries: &[LegendEntry],
    sizes: &Sizes,
    max_w: u32,
) -> u32 {
    let style = font(sizes.legend, false);
    let text_w = entries
        .iter()
        .map(|e| text_size(area, &e.label, &style).0)
        .max();
    match text_w {
        None => 0,
        Some(tw) => (tw + chrome(sizes)).min(max_w),
    }
}

/// Legend column width that is not label text. Mirrors draw_legend: gap,
/// pad, swatch, pad, text, pad, frame.
fn chrome(sizes: &Sizes) -> u32 {
    sizes.px(14) + 3 * sizes.px(12) + sizes.px(48) + 6
}

/// The lines of each entry's label wrapped to `text_w`; a word wider than
/// that is shortened with an ellipsis.
fn label_lines(
    area: &Canvas<'_>,
    entries: &[LegendEntry],
    style: &TextStyle<'_>,
    text_w: u32,
) -> Vec<Vec<String>> {
    entries
        .iter()
        .map(|e| {
            wrap(area, &e.label, style, text_w)
                .iter()
                .map(|l| fit(area, l, style, text_w))
                .collect()
        })
        .collect()
}

/// Draws the legend box at the top of the legend column `area`, level with
/// the plot (the plot's top margin down). Long labels wrap onto several
/// lines; entries that do not fit become a "+ n more" row.
pub(crate) fn draw_legend(area: &Canvas<'_>, entries: &[LegendEntry], sizes: &Sizes) -> DrawResult {
    let top = layout::margins(sizes).0 as i32;
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = area.dim_in_pixel();
    let style = font(sizes.legend, false);
    let (gap, pad, sw) = (
        sizes.px(14) as i32,
        sizes.px(12) as i32,
        sizes.px(48) as i32,
    );
    let row = (sizes.legend * 1.6).round() as i32;
    let line = (sizes.legend * 1.2).round() as i32;
    let (x0, x1) = (gap, w as i32 - 2);
    let text_x = x0 + 2 * pad + sw;
    let text_w = (x1 - pad - text_x).max(0) as u32;
    let lines = label_lines(area, entries, &style, text_w);
    let height = |n: usize| row + (n.max(1) as i32 - 1) * line;
    // As many entries as fit, keeping a row for "+ n more" if some do not.
    let room = h as i32 - top - 2 * pad;
    let mut shown = 0;
    let mut used = 0;
    for (i, l) in lines.iter().enumerate() {
        let need = height(l.len());
        let reserve = if i + 1 < lines.len() { row } else { 0 };
        if used + need + reserve > room {
            break;
        }
        used += need;
        shown += 1;
    }
    let rest = entries.len() - shown;
    let total = used + if rest > 0 { row } else { 0 };
    let (y0, y1) = (top, top + total + 2 * pad);
    area.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.filled()))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        AXIS.mix(0.5).stroke_width(1),
    ))?;
    let mut y = y0 + pad;
    for (e, l) in entries.iter().zip(&lines).take(shown) {
        let cy = y + row / 2;
        draw_swatch(area, &e.swatch, (x0 + pad, cy), sw, sizes)?;
        for (k, text) in l.iter().enumerate() {
            text_at(
                area,
                text,
                &style,
                (text_x, cy + k as i32 * line),
                HPos::Left,
            )?;
        }
        y += height(l.len());
    }
    if rest > 0 {
        let more = format!("+ {rest} more");
        text_at(
            area,
            &more,
            &style.color(&MUTED),
            (text_x, y + row / 2),
            HPos::Left,
        )?;
    }
    Ok(())
}

/// Draws one swatch `sw` pixels wide with its left end at `(x, cy)`.
fn draw_swatch(
    area: &Canvas<'_>,
    s: &Swatch,
    (x, cy): (i32, i32),
    sw: i32,
    sizes: &Sizes,
) -> DrawResult {
    match *s {
        Swatch::Line { color, width, dash } => {
            let style = color.stroke_width(width);
            let pts = vec![(x, cy), (x + sw, cy)];
            match dash {
                Some((on, off)) => area.draw(&DashedPathElement::new(pts, on, off, style))?,
                None => area.draw(&PathElement::new(pts, style))?,
            }
        }
        Swatch::Marker { color, radius } => {
            area.draw(&Circle::new((x + sw / 2, cy), radius, color.filled()))?;
        }
        Swatch::Arrow { color, width } => {
            let head = sizes.px(14) as i32;
            let tip = x + sw;
            area.draw(&PathElement::new(
                vec![(x, cy), (tip - head / 2, cy)],
                color.stroke_width(width),
            ))?;
            let poly = vec![
                (tip, cy),
                (tip - head, cy - head / 2),
                (tip - head, cy + head / 2),
            ];
            area.draw(&Polygon::new(poly, color.filled()))?;
        }
        Swatch::Block { color } => {
            let hh = sizes.px(9) as i32;
            area.draw(&Rectangle::new(
                [(x + sw / 4, cy - hh), (x + 3 * sw / 4, cy + hh)],
                color.filled(),
            ))?;
        }
    }
    Ok(())
}
