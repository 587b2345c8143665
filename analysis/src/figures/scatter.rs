//! Labelled scatter plots ([`ScatterPlot`], [`render_scatter`]): points that
//! are highlighted or greyed out, with an optional front polyline (e.g. a
//! Pareto front). Point labels are placed greedily where they overlap
//! neither other labels nor points; a greyed label that fits nowhere is left
//! out, a highlighted one never is.

use std::path::Path;

use plotters::prelude::*;

use super::draw::{self, label_box};
use super::layout::{self, Axes};
use super::legend::{self, LegendEntry, Swatch};
use super::output::{render_png, Canvas, DrawResult};
use super::style::{color, finite_bounds, font, padded, union, Sizes, GREY, INK, MUTED};
use super::{Result, DEFAULT_HEIGHT, DEFAULT_WIDTH};

/// One point of a scatter plot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScatterPoint {
    /// Abscissa, in the unit of the x label.
    pub x: f64,
    /// Ordinate, in the unit of the y label.
    pub y: f64,
    /// Text written next to the point (may be empty).
    pub label: String,
    /// Drawn in colour and on top when true, in grey otherwise.
    pub highlighted: bool,
}

/// A labelled polyline through data points, drawn in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyline {
    /// Legend label.
    pub label: String,
    /// Vertices, in data units.
    pub points: Vec<(f64, f64)>,
}

/// A scatter plot with optional front line.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterPlot {
    /// Figure title.
    pub title: String,
    /// x axis label with unit.
    pub x_label: String,
    /// y axis label with unit.
    pub y_label: String,
    /// The points; non-finite ones are skipped.
    pub points: Vec<ScatterPoint>,
    /// A line through some points (e.g. the Pareto front).
    pub front: Option<Polyline>,
    /// Legend label of highlighted points (empty: not in the legend).
    pub highlighted_label: String,
    /// Legend label of greyed points (empty: not in the legend).
    pub other_label: String,
    /// Text written under the plot.
    pub caption: Option<String>,
    /// Width in pixels (default 1600).
    pub width: u32,
    /// Height in pixels (default 1000).
    pub height: u32,
}

impl Default for ScatterPlot {
    fn default() -> Self {
        ScatterPlot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            points: Vec::new(),
            front: None,
            highlighted_label: String::new(),
            other_label: String::new(),
            caption: None,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }
}

/// Renders `plot` to a PNG at `path` (atomically).
pub fn render_scatter(plot: &ScatterPlot, path: &Path) -> Result<()> {
    render_png(path, plot.width, plot.height, |root| {
        draw_scatter(root, plot)
    })
}

/// Colour of highlighted points and of the front.
const HIGHLIGHT: usize = 0;
const FRONT: usize = 1;

fn draw_scatter(root: &Canvas<'_>, plot: &ScatterPlot) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let sizes = Sizes::new(w, h);
    let (r_hi, r_lo) = (sizes.px(9.0), sizes.px(7.0));
    let pts: Vec<&ScatterPoint> = plot
        .points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let front: Vec<(f64, f64)> = plot
        .front
        .iter()
        .flat_map(|f| f.points.iter().copied())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();

    let mut entries = Vec::new();
    let marker = |c, r| Swatch::Marker {
        color: c,
        radius: r,
    };
    if pts.iter().any(|p| p.highlighted) && !plot.highlighted_label.is_empty() {
        entries.push(LegendEntry {
            label: plot.highlighted_label.clone(),
            swatch: marker(color(HIGHLIGHT), r_hi),
        });
    }
    if pts.iter().any(|p| !p.highlighted) && !plot.other_label.is_empty() {
        entries.push(LegendEntry {
            label: plot.other_label.clone(),
            swatch: marker(GREY, r_lo),
        });
    }
    if let Some(f) = plot.front.as_ref().filter(|f| !f.label.is_empty()) {
        let swatch = Swatch::Line {
            color: color(FRONT),
            width: sizes.px(3.0),
            dash: None,
        };
        entries.push(LegendEntry {
            label: f.label.clone(),
            swatch,
        });
    }

    let body = layout::title_band(root, &plot.title, sizes.title, true)?;
    let caption: Vec<String> = plot.caption.iter().cloned().collect();
    let body = layout::caption_band(&body, &caption, &sizes)?;
    let legend_w = legend::legend_width(root, &entries, &sizes, w * 3 / 10);
    let (bw, _) = body.dim_in_pixel();
    let (area, legend_area) = body.split_horizontally(bw.saturating_sub(legend_w));

    let xb = union(
        finite_bounds(pts.iter().map(|p| p.x)),
        finite_bounds(front.iter().map(|p| p.0)),
    );
    let yb = union(
        finite_bounds(pts.iter().map(|p| p.y)),
        finite_bounds(front.iter().map(|p| p.1)),
    );
    let mut ax = Axes {
        x: padded(xb, 0.08),
        y: padded(yb, 0.1),
        x_label: &plot.x_label,
        y_label: &plot.y_label,
        y_area: 0,
        x_ticks: true,
        x_extra: 0,
    };
    let (_, ny) = layout::tick_counts(layout::plot_size(&area, &ax, &sizes), &sizes);
    ax.y_area = layout::y_area(&area, ax.y, ny, &sizes);
    let mut chart = layout::draw_axes(&area, &ax, &sizes)?;

    if front.len() > 1 {
        chart.draw_series(LineSeries::new(
            front.iter().map(|&q| draw::clamp_in(&chart, q)),
            color(FRONT).stroke_width(sizes.px(3.0)),
        ))?;
    }
    for p in pts.iter().filter(|p| !p.highlighted) {
        chart.draw_series(std::iter::once(Circle::new(
            draw::clamp_in(&chart, (p.x, p.y)),
            r_lo,
            GREY.filled(),
        )))?;
    }
    for p in pts.iter().filter(|p| p.highlighted) {
        chart.draw_series(std::iter::once(Circle::new(
            draw::clamp_in(&chart, (p.x, p.y)),
            r_hi,
            color(HIGHLIGHT).filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            draw::clamp_in(&chart, (p.x, p.y)),
            r_hi,
            INK.stroke_width(sizes.px(1.5)),
        )))?;
    }

    // Labels: highlighted first, each at the first free spot around its point.
    let px = |p: &ScatterPoint| draw::to_px(&area, &chart, (p.x, p.y));
    let (pr_x, pr_y) = chart.plotting_area().get_pixel_range();
    let base = area.get_base_pixel();
    let bounds = (
        pr_x.start - base.0,
        pr_y.start - base.1,
        pr_x.end - base.0,
        pr_y.end - base.1,
    );
    let mut taken: Vec<(i32, i32, i32, i32)> = pts
        .iter()
        .map(|p| {
            let (x, y) = px(p);
            let r = if p.highlighted { r_hi } else { r_lo } as i32;
            (x - r, y - r, x + r, y + r)
        })
        .collect();
    let mut order: Vec<&&ScatterPoint> = pts.iter().filter(|p| !p.label.is_empty()).collect();
    order.sort_by_key(|p| !p.highlighted);
    for p in order {
        let style = if p.highlighted {
            font(sizes.legend, true)
        } else {
            font(sizes.caption, false).color(&MUTED)
        };
        let (tw, th) = layout::text_size(&area, &p.label, &style);
        let (x, y) = px(p);
        let spot = place(
            &taken,
            bounds,
            (x, y),
            (tw as i32, th as i32),
            r_hi as i32 + sizes.px(5.0) as i32,
        );
        let spot = match spot {
            Some(s) => Some(s),
            None if p.highlighted => Some((x + r_hi as i32 + sizes.px(5.0) as i32, y)),
            None => None,
        };
        if let Some(at) = spot {
            taken.push(label_box(&area, &p.label, &style, at, &sizes)?);
        }
    }
    legend::draw_legend(
        &legend_area,
        &entries,
        &sizes,
        layout::margins(&sizes).0 as i32,
    )?;
    Ok(())
}

/// The first of eight spots around `(x, y)` where a `size` label (left
/// end, vertical centre) fits inside `bounds` without touching `taken`.
fn place(
    taken: &[(i32, i32, i32, i32)],
    bounds: (i32, i32, i32, i32),
    (x, y): (i32, i32),
    (w, h): (i32, i32),
    gap: i32,
) -> Option<(i32, i32)> {
    let pad = 4;
    let candidates = [
        (x + gap, y),
        (x + gap, y - h),
        (x + gap, y + h),
        (x - gap - w, y),
        (x - gap - w, y - h),
        (x - gap - w, y + h),
        (x - w / 2, y - gap - h / 2),
        (x - w / 2, y + gap + h / 2),
    ];
    candidates.into_iter().find(|&(lx, cy)| {
        let b = (lx - pad, cy - h / 2 - pad, lx + w + pad, cy + h / 2 + pad);
        let inside = b.0 >= bounds.0 && b.1 >= bounds.1 && b.2 <= bounds.2 && b.3 <= bounds.3;
        inside
            && !taken
                .iter()
                .any(|t| b.0 < t.2 && t.0 < b.2 && b.1 < t.3 && t.1 < b.3)
    })
}
