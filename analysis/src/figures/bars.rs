//! Grouped bar charts ([`BarChart`], [`render_bars`]) with the value written
//! on every bar: one bar per group in each category, zero always in range.
//!
//! Category labels wrap onto up to three lines; value labels turn vertical
//! when they are wider than their bar.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::draw::{clamp_in, to_px};
use super::layout::{self, Axes, Chart};
use super::legend::{self, LegendEntry, Swatch};
use super::output::{render_png, Canvas, DrawResult};
use super::style::{color, finite_bounds, font, format_value, usable, Sizes, AXIS, INK, MUTED};
use super::{FigureError, Result, DEFAULT_HEIGHT, DEFAULT_WIDTH};

/// One set of bars, one value per category (e.g. one controller).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarGroup {
    /// Legend label (a legend is drawn when there is more than one group).
    pub label: String,
    /// One value per category, in the unit of the y label; NaN is "n/a".
    pub values: Vec<f64>,
    /// Index into [`PALETTE`](super::PALETTE); `None` uses the group's position.
    pub color: Option<usize>,
}

/// A bar chart: `categories` along x, a bar per group in each.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Figure title.
    pub title: String,
    /// x axis label (may be empty: the categories speak for themselves).
    pub x_label: String,
    /// y axis label with unit.
    pub y_label: String,
    /// Category names, left to right.
    pub categories: Vec<String>,
    /// Bar groups; each has one value per category.
    pub groups: Vec<BarGroup>,
    /// Text written under the chart.
    pub caption: Option<String>,
    /// Width in pixels (default 1600).
    pub width: u32,
    /// Height in pixels (default 1000).
    pub height: u32,
}

impl Default for BarChart {
    fn default() -> Self {
        BarChart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            categories: Vec::new(),
            groups: Vec::new(),
            caption: None,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }
}

/// Renders `chart` to a PNG at `path` (atomically).
pub fn render_bars(chart: &BarChart, path: &Path) -> Result<()> {
    if chart.categories.is_empty() || chart.groups.is_empty() {
        return Err(FigureError::Empty {
            path: path.to_path_buf(),
            reason: format!("bar chart {:?} needs categories and groups", chart.title),
        });
    }
    for g in &chart.groups {
        if g.values.len() != chart.categories.len() {
            return Err(FigureError::LengthMismatch {
                path: path.to_path_buf(),
                series: g.label.clone(),
                x_len: chart.categories.len(),
                y_len: g.values.len(),
            });
        }
    }
    render_png(path, chart.width, chart.height, |root| {
        draw_bars(root, chart)
    })
}

/// Share of a category's width taken by its bars.
const FILL: f64 = 0.8;

fn draw_bars(root: &Canvas<'_>, bc: &BarChart) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let sizes = Sizes::new(w, h);
    let entries: Vec<LegendEntry> = if bc.groups.len() > 1 {
        bc.groups
            .iter()
            .enumerate()
            .map(|(i, g)| LegendEntry {
                label: g.label.clone(),
                swatch: Swatch::Block {
                    color: color(g.color.unwrap_or(i)),
                },
            })
            .collect()
    } else {
        Vec::new()
    };
    let (area, legend_area) =
        legend::plot_and_legend_areas(root, &bc.title, bc.caption.as_ref(), &entries, &sizes)?;

    let labels: Vec<Vec<String>> = bc
        .groups
        .iter()
        .map(|g| g.values.iter().map(|&v| format_value(v)).collect())
        .collect();
    let fit = fit_axes(&area, bc, &labels, &sizes);
    let mut chart = layout::draw_axes(&area, &fit.ax, &sizes)?;
    if fit.ax.y.0 < 0.0 {
        chart.draw_series(LineSeries::new(
            vec![(fit.ax.x.0, 0.0), (fit.ax.x.1, 0.0)],
            AXIS.stroke_width(sizes.px(1.5)),
        ))?;
    }
    draw_values(&area, &mut chart, bc, &labels, fit.vertical, &sizes)?;
    // Category labels under the axis.
    let cat_style = font(sizes.tick, false);
    let (_, pr_y) = chart.plotting_area().get_pixel_range();
    let top = pr_y.end - area.get_base_pixel().1 + sizes.px(8.0) as i32;
    let line_h = (sizes.tick * 1.25).round() as i32;
    for (k, lines) in fit.cats.iter().enumerate() {
        let (px, _) = to_px(&area, &chart, (k as f64, 0.0));
        for (i, l) in lines.iter().enumerate() {
            let cy = top + line_h / 2 + i as i32 * line_h;
            layout::text_at(&area, l, &cat_style.color(&INK), (px, cy), HPos::Center)?;
        }
    }
    legend::draw_legend(&legend_area, &entries, &sizes)?;
    Ok(())
}

/// The axes of a bar chart, fitted to its labels.
struct Fitted<'s> {
    ax: Axes<'s>,
    /// Each category's label lines (at most three).
    cats: Vec<Vec<String>>,
    /// Whether the value labels are written upwards (wider than a bar).
    vertical: bool,
}

/// Fits the axes to the labels: zero always in range, the category labels
/// wrapped to their slot (taller labels shrink the plot, so three rounds),
/// the value labels vertical when wider than a bar, and headroom beyond
/// the longest bars for them.
fn fit_axes<'s>(
    area: &Canvas<'_>,
    bc: &'s BarChart,
    labels: &[Vec<String>],
    sizes: &Sizes,
) -> Fitted<'s> {
    let n = bc.categories.len();
    let ng = bc.groups.len();
    let bounds = finite_bounds(bc.groups.iter().flat_map(|g| g.values.iter().copied()))
        .map(|(a, b)| (a.min(0.0), b.max(0.0)));
    let (lo, hi) = usable(bounds).unwrap_or((0.0, 1.0));
    let mut ax = Axes {
        x: (-0.5, n as f64 - 0.5),
        y: (lo, hi),
        x_label: &bc.x_label,
        y_label: &bc.y_label,
        y_area: 0,
        x_ticks: false,
        x_extra: 0,
        y_log: false,
    };
    let cat_style = font(sizes.tick, false);
    let val_style = font(sizes.tick, false);
    let widest = labels
        .iter()
        .flatten()
        .map(|s| layout::text_size(area, s, &val_style).0)
        .max()
        .unwrap_or(0);
    let mut cats = Vec::new();
    let mut vertical = false;
    for _ in 0..3 {
        let plot = layout::plot_size(area, &ax, sizes);
        let slot = f64::from(plot.0) / n as f64;
        cats = bc
            .categories
            .iter()
            .map(|c| {
                let mut lines = layout::wrap(area, c, &cat_style, (slot * 0.95) as u32);
                if lines.len() > 3 {
                    // The last shown line ends in an ellipsis (fit adds it).
                    let tail = lines[2..].join(" ");
                    lines.truncate(2);
                    lines.push(tail);
                }
                lines
                    .iter()
                    .map(|l| layout::fit(area, l, &cat_style, (slot * 0.98) as u32))
                    .collect::<Vec<_>>()
            })
            .collect();
        let rows = cats.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
        ax.x_extra = (rows - 1) * (sizes.tick * 1.25).round() as u32;
        let bar_px = slot * FILL / ng as f64;
        vertical = f64::from(widest) > bar_px * 0.98;
        // Headroom for value labels beyond the longest bars.
        let extent = if vertical {
            widest
        } else {
            (sizes.tick * 0.9) as u32
        } + sizes.px(16.0);
        let f = (f64::from(extent) / f64::from(plot.1.max(1))).min(0.4);
        let (ft, fb) = (
            if hi > 0.0 { f } else { 0.0 },
            if lo < 0.0 { f } else { 0.0 },
        );
        let span = (hi - lo) / (1.0 - ft - fb).max(0.2);
        ax.y = (lo - fb * span, hi + ft * span);
        let (_, ny) = layout::tick_counts(plot, sizes);
        ax.y_area = layout::y_area(area, ax.y, ny, ax.y_log, sizes);
    }
    Fitted { ax, cats, vertical }
}

/// The bars, each with its value written beyond its end (n/a, muted, at
/// zero for a missing value).
fn draw_values(
    area: &Canvas<'_>,
    chart: &mut Chart<'_, '_>,
    bc: &BarChart,
    labels: &[Vec<String>],
    vertical: bool,
    sizes: &Sizes,
) -> DrawResult {
    let val_style = font(sizes.tick, false);
    let bar_w = FILL / bc.groups.len() as f64;
    let gap = sizes.px(6.0) as i32;
    let vstyle = if vertical {
        val_style.transform(FontTransform::Rotate270)
    } else {
        val_style.clone()
    };
    for (gi, g) in bc.groups.iter().enumerate() {
        let c = color(g.color.unwrap_or(gi));
        for (k, &v) in g.values.iter().enumerate() {
            let x0 = k as f64 - FILL / 2.0 + gi as f64 * bar_w;
            let x1 = x0 + bar_w * 0.92;
            let text = &labels[gi][k];
            if v.is_finite() {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), clamp_in(chart, (x1, v))],
                    c.filled(),
                )))?;
            }
            let end = if v.is_finite() { v } else { 0.0 };
            let (px, py) = to_px(area, chart, ((x0 + x1) / 2.0, end));
            let (tw, th) = layout::text_size(area, text, &val_style);
            let up = end >= 0.0;
            let style = if v.is_finite() {
                vstyle.clone()
            } else {
                vstyle.color(&MUTED)
            };
            if vertical {
                // Rotated 270°: the anchor is the text's left end, reading upwards.
                let y = if up { py - gap } else { py + gap + tw as i32 };
                let x = px - (0.38 * sizes.tick) as i32;
                super::text::draw(area, text, &style, (x, y), HPos::Left)?;
            } else {
                let cy = if up {
                    py - gap - th as i32 / 2
                } else {
                    py + gap + th as i32 / 2
                };
                layout::text_at(area, text, &style, (px, cy), HPos::Center)?;
            }
        }
    }
    Ok(())
}
