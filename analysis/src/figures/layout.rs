//! Page layout shared by all figure kinds: text measuring and placement,
//! title and caption bands, and axes with readable ticks and labelled
//! units. Legends live in `legend`.
//!
//! Coordinates here are pixels; data ranges come from the figure kinds.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;
use plotters::style::FontTransform;

use super::output::{Canvas, DrawResult};
use super::style::{axis_ticks, font, AxisTicks, Sizes, AXIS, GRID, GRID_LIGHT, MUTED};

/// A chart with f64 axes on the bitmap backend, ticked by [`ticks`].
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>;

/// An f64 axis with given major ticks (labelled, bold grid lines) and
/// minor ones (light grid lines). Labels are formatted by the mesh's
/// formatter, so the default formatting is never used.
#[derive(Clone)]
pub(crate) struct TickedAxis {
    coord: RangedCoordf64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.coord.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.coord.range()
    }
}

/// Size of `text` in `style`, or a generous guess if it cannot be measured.
pub(crate) fn text_size(area: &Canvas<'_>, text: &str, style: &TextStyle<'_>) -> (u32, u32) {
    let size = style.font.get_size();
    let (w, h) = area.estimate_text_size(text, style).unwrap_or((
        (text.chars().count() as f64 * size * 0.62) as u32,
        size as u32,
    ));
    (super::text::width(text, style).unwrap_or(w), h)
}

/// Draws `text` with its capital letters centred vertically on `y`.
///
/// The ab_glyph font path in plotters places text about a fifth of the font
/// size higher than the requested anchor; this compensates.
pub(crate) fn text_at(
    area: &Canvas<'_>,
    text: &str,
    style: &TextStyle<'_>,
    (x, y): (i32, i32),
    h: HPos,
) -> DrawResult {
    let size = style.font.get_size();
    let top = y - (0.19 * size).round() as i32;
    super::text::draw(area, text, style, (x, top), h)
}

/// Shortens `text` with an ellipsis until it fits in `max_w` pixels.
pub(crate) fn fit(area: &Canvas<'_>, text: &str, style: &TextStyle<'_>, max_w: u32) -> String {
    if text_size(area, text, style).0 <= max_w {
        return text.to_owned();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let s: String = chars.iter().collect::<String>() + "…";
        if text_size(area, &s, style).0 <= max_w {
            return s;
        }
    }
    String::new()
}

/// Breaks `text` into lines no wider than `max_w` pixels, at spaces.
pub(crate) fn wrap(
    area: &Canvas<'_>,
    text: &str,
    style: &TextStyle<'_>,
    max_w: u32,
) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            let candidate = if line.is_empty() {
                word.to_owned()
            } else {
                format!("{line} {word}")
            };
            if line.is_empty() || text_size(area, &candidate, style).0 <= max_w {
                line = candidate;
            } else {
                lines.push(std::mem::replace(&mut line, word.to_owned()));
            }
        }
        lines.push(line);
    }
    lines
}

/// Draws `title` centred in a band at the top of `area` and returns the
/// area below it. An empty title takes no space.
pub(crate) fn title_band<'b>(
    area: &Canvas<'b>,
    title: &str,
    size: f64,
    bold: bool,
) -> DrawResult<Canvas<'b>> {
    let band = title_height(title, size);
    if band == 0 {
        return Ok(area.clone());
    }
    let (top, rest) = area.split_vertically(band);
    let (w, _) = top.dim_in_pixel();
    let style = font(size, bold);
    let text = fit(&top, title, &style, w.saturating_sub((size * 1.0) as u32));
    text_at(
        &top,
        &text,
        &style,
        (w as i32 / 2, band as i32 / 2),
        HPos::Center,
    )?;
    Ok(rest)
}

/// Caption `lines` wrapped to the width of `area`, and the band height.
fn caption_layout(area: &Canvas<'_>, lines: &[String], sizes: &Sizes) -> (Vec<String>, u32) {
    let style = font(sizes.caption, false);
    let (w, _) = area.dim_in_pixel();
    let pad = sizes.px(24);
    let wrapped: Vec<String> = lines
        .iter()
        .filter(|l| !l.trim().is_empty())
        .flat_map(|l| wrap(area, l, &style, w.saturating_sub(2 * pad)))
        .collect();
    if wrapped.is_empty() {
        return (wrapped, 0);
    }
    let line_h = (sizes.caption * 1.4).round() as u32;
    let band = line_h * wrapped.len() as u32 + sizes.px(10);
    (wrapped, band)
}

/// Height the caption `lines` take at the bottom of `area`.
pub(crate) fn caption_height(area: &Canvas<'_>, lines: &[String], sizes: &Sizes) -> u32 {
    caption_layout(area, lines, sizes).1
}

/// Height of a title band for `title` at `size` (0 for an empty title).
pub(crate) fn title_height(title: &str, size: f64) -> u32 {
    if title.trim().is_empty() {
        0
    } else {
        (size * 1.75).round() as u32
    }
}

/// Draws caption `lines` (wrapped to the width) at the bottom of `area` and
/// returns the area above them. No lines take no space.
pub(crate) fn caption_band<'b>(
    area: &Canvas<'b>,
    lines: &[String],
    sizes: &Sizes,
) -> DrawResult<Canvas<'b>> {
    let (wrapped, band) = caption_layout(area, lines, sizes);
    if wrapped.is_empty() {
        return Ok(area.clone());
    }
    let (_, h) = area.dim_in_pixel();
    let band = band.min(h / 2);
    let style = font(sizes.caption, false).color(&MUTED);
    let (pad, line_h) = (sizes.px(24) as i32, (sizes.caption * 1.4).round() as i32);
    let (rest, bottom) = area.split_vertically(h - band);
    for (i, line) in wrapped.iter().enumerate() {
        let y = line_h * i as i32 + line_h / 2;
        text_at(&bottom, line, &style, (pad, y), HPos::Left)?;
    }
    Ok(rest)
}

/// Axis ranges, labels and label-area sizes for one plot.
#[derive(Clone, Debug)]
pub(crate) struct Axes<'s> {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_label: &'s str,
    pub y_label: &'s str,
    /// Width of the left label area (tick labels and y label).
    pub y_area: u32,
    /// Draw x tick labels (bar charts draw their own).
    pub x_ticks: bool,
    /// Extra height of the bottom label area (multi-line category labels).
    pub x_extra: u32,
    /// The y range is log10 of the values; ticks are labelled with values.
    pub y_log: bool,
}

/// Margins around the plot inside its area: top, right, bottom, left.
pub(crate) fn margins(sizes: &Sizes) -> (u32, u32, u32, u32) {
    (sizes.px(14), sizes.px(30), sizes.px(8), sizes.px(12))
}

/// Height of the bottom label area.
pub(crate) fn x_area(sizes: &Sizes, with_label: bool) -> u32 {
    let ticks = (sizes.tick * 1.9).round() as u32;
    if with_label {
        ticks + (sizes.label * 1.5).round() as u32
    } else {
        ticks
    }
}

/// Width of the left label area needed for the `n` ticks of `y` (log10
/// units if `log`) and a label.
pub(crate) fn y_area(area: &Canvas<'_>, y: (f64, f64), n: usize, log: bool, sizes: &Sizes) -> u32 {
    let style = font(sizes.tick, false);
    let widest = axis_ticks(y, n, log)
        .labels
        .iter()
        .map(|l| text_size(area, l, &style).0)
        .max()
        .unwrap_or(0);
    widest + (sizes.label * 1.6).round() as u32 + sizes.px(20)
}

/// Pixel size of the plotting area `ax` will get inside `area`.
pub(crate) fn plot_size(area: &Canvas<'_>, ax: &Axes<'_>, sizes: &Sizes) -> (u32, u32) {
    let (w, h) = area.dim_in_pixel();
    let (t, r, b, l) = margins(sizes);
    let xa = x_area(sizes, !ax.x_label.is_empty()) + ax.x_extra;
    (
        w.saturating_sub(l + r + ax.y_area).max(1),
        h.saturating_sub(t + b + xa).max(1),
    )
}

/// Numbers of x and y tick labels that fit a plot of `plot` pixels.
pub(crate) fn tick_counts(plot: (u32, u32), sizes: &Sizes) -> (usize, usize) {
    let nx = (f64::from(plot.0) / (sizes.tick * 6.5)).clamp(3.0, 12.0) as usize;
    let ny = (f64::from(plot.1) / (sizes.tick * 2.8)).clamp(3.0, 10.0) as usize;
    (nx, ny)
}

/// Builds the chart for `ax` in `area` and draws grid, axes and labels.
///
/// Ticks come from [`ticks`](super::style::ticks), so every axis shows at
/// least three labels; an axis whose labels are relative to an offset gets
/// the offset written once, above the plot (y) or under its right end (x).
pub(crate) fn draw_axes<'a, 'b>(
    area: &'a Canvas<'b>,
    ax: &Axes<'_>,
    sizes: &Sizes,
) -> DrawResult<Chart<'a, 'b>> {
    let plot = plot_size(area, ax, sizes);
    let (nx, ny) = tick_counts(plot, sizes);
    let (xt, yt) = (axis_ticks(ax.x, nx, false), axis_ticks(ax.y, ny, ax.y_log));
    let chart = draw_mesh(area, ax, sizes, &xt, &yt)?;
    let tick_style = font(sizes.tick, false);
    let (px, py) = chart.plotting_area().get_pixel_range();
    let base = area.get_base_pixel();
    let tick_len = sizes.px(6) as i32;
    let (x_axis, y_axis) = (py.end - base.1, px.start - base.0);
    if ax.x_ticks {
        let cy = x_axis + tick_len + sizes.px(6) as i32 + (sizes.tick * 0.5).round() as i32;
        for (&v, l) in xt.values.iter().zip(&xt.labels) {
            let (x, _) = super::draw::to_px(area, &chart, (v, ax.y.0));
            text_at(area, l, &tick_style, (x, cy), HPos::Center)?;
        }
    }
    let right = y_axis - tick_len - sizes.px(6) as i32;
    for (&v, l) in yt.values.iter().zip(&yt.labels) {
        let (_, y) = super::draw::to_px(area, &chart, (ax.x.0, v));
        text_at(area, l, &tick_style, (right, y), HPos::Right)?;
    }
    draw_descriptions(area, &chart, ax, sizes, (xt.note, yt.note))?;
    Ok(chart)
}

/// The chart with its margins (room above the plot for the y offset
/// note), and plotters' grid, axes, tick marks and axis descriptions; the
/// tick labels are drawn after, with correct glyph spacing (`text`).
fn draw_mesh<'a, 'b>(
    area: &'a Canvas<'b>,
    ax: &Axes<'_>,
    sizes: &Sizes,
    xt: &AxisTicks,
    yt: &AxisTicks,
) -> DrawResult<Chart<'a, 'b>> {
    let (t, r, b, l) = margins(sizes);
    let t = match &yt.note {
        Some(_) => t.max((sizes.caption * 1.5).round() as u32),
        None => t,
    };
    let x_coord = TickedAxis {
        coord: (ax.x.0..ax.x.1).into(),
        minor: if ax.x_ticks {
            midpoints(&xt.values)
        } else {
            Vec::new()
        },
        major: if ax.x_ticks {
            xt.values.clone()
        } else {
            Vec::new()
        },
    };
    let y_coord = TickedAxis {
        coord: (ax.y.0..ax.y.1).into(),
        minor: if ax.y_log {
            log_minor(ax.y, &yt.values)
        } else {
            midpoints(&yt.values)
        },
        major: yt.values.clone(),
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(t)
        .margin_right(r)
        .margin_bottom(b)
        .margin_left(l)
        .x_label_area_size(x_area(sizes, !ax.x_label.is_empty()) + ax.x_extra)
        .y_label_area_size(ax.y_area)
        .build_cartesian_2d(x_coord, y_coord)?;
    let blank = |_: &f64| String::new();
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&blank)
        .y_label_formatter(&blank)
        .label_style(font(sizes.tick, false))
        .axis_desc_style(font(sizes.label, false))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(AXIS.stroke_width(sizes.px(1.5)))
        .set_all_tick_mark_size(sizes.px(6));
    mesh.draw()?;
    Ok(chart)
}

/// Axis descriptions: x centred under the tick labels, y reading upwards
/// at the left edge, centred on the plot; then the offset notes (x, y) of
/// labels relative to an offset: y above the plot, x under its right end.
fn draw_descriptions(
    area: &Canvas<'_>,
    chart: &Chart<'_, '_>,
    ax: &Axes<'_>,
    sizes: &Sizes,
    (x_note, y_note): (Option<String>, Option<String>),
) -> DrawResult {
    let (_, _, b, l) = margins(sizes);
    let note_style = font(sizes.caption, false).color(&MUTED);
    let (px, py) = chart.plotting_area().get_pixel_range();
    let base = area.get_base_pixel();
    let desc = font(sizes.label, false);
    let (_, h) = area.dim_in_pixel();
    if !ax.x_label.is_empty() {
        let cy = h as i32 - b as i32 - (sizes.label * 0.75).round() as i32;
        text_at(
            area,
            ax.x_label,
            &desc,
            ((px.start + px.end) / 2 - base.0, cy),
            HPos::Center,
        )?;
    }
    if !ax.y_label.is_empty() {
        let up = desc.transform(FontTransform::Rotate270);
        let cy = (py.start + py.end) / 2 - base.1;
        super::text::draw(
            area,
            ax.y_label,
            &up,
            (l as i32 + sizes.px(4) as i32, cy),
            HPos::Center,
        )?;
    }
    if let Some(note) = y_note {
        let y = py.start - base.1 - (sizes.caption * 0.75).round() as i32;
        text_at(area, &note, &note_style, (px.start - base.0, y), HPos::Left)?;
    }
    if let Some(note) = x_note.filter(|_| ax.x_ticks && !ax.x_label.is_empty()) {
        let y = h as i32 - b as i32 - (sizes.label * 0.75).round() as i32;
        text_at(area, &note, &note_style, (px.end - base.0, y), HPos::Right)?;
    }
    Ok(())
}

/// Minor grid lines of a log10 axis `range`: every digit times a power of
/// ten that is not a major tick, when the majors are whole decades.
fn log_minor(range: (f64, f64), major: &[f64]) -> Vec<f64> {
    let (lo, hi) = (range.0.min(range.1), range.0.max(range.1));
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 12.0 {
        return Vec::new();
    }
    if major.iter().any(|v| (v - v.round()).abs() > 1e-9) {
        return Vec::new();
    }
    (lo.floor() as i32..=hi.ceil() as i32)
        .flat_map(|k| (2..=9).map(move |m| f64::from(m).log10() + f64::from(k)))
        .filter(|p| *p >= lo && *p <= hi)
        .collect()
}

/// Points halfway between consecutive ticks (minor grid lines).
fn midpoints(ticks: &[f64]) -> Vec<f64> {
    ticks.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect()
}
