//! Equal-aspect figures, where one metre is as long across as up: x-y
//! paths ([`XyPlot`], [`render_xy`]) and the shared equal-aspect frame that
//! arm drawings (`arm`) use too. A circle comes out round.
//!
//! Paths are thinned to pixel resolution with [`thin_polyline`].

use std::path::Path;

use super::decimate::{finite_runs, thin_polyline};
use super::draw::Pens;
use super::layout::{self, Axes, Chart};
use super::legend::{self, LegendEntry};
use super::output::{render_png, Canvas, DrawResult};
use super::plot::SeriesStyle;
use super::style::{finite_bounds, padded, series_colors, Bounds, Sizes};
use super::{FigureError, Result, DEFAULT_HEIGHT, DEFAULT_WIDTH};

/// One x-y curve; non-finite points break it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct XySeries {
    /// Legend label.
    pub label: String,
    /// Abscissae, in the unit of the x label.
    pub x: Vec<f64>,
    /// Ordinates, in the unit of the y label; same length as `x`.
    pub y: Vec<f64>,
    /// Line style (dashed for references, drawn on top of solid ones).
    pub style: SeriesStyle,
    /// Index into [`PALETTE`](super::PALETTE); `None` uses the series' position.
    pub color: Option<usize>,
}

/// An x-y figure with equal scales on both axes (paths in a plane).
#[derive(Clone, Debug, PartialEq)]
pub struct XyPlot {
    /// Figure title.
    pub title: String,
    /// x axis label with unit.
    pub x_label: String,
    /// y axis label with unit.
    pub y_label: String,
    /// The curves; a legend is drawn when there is more than one.
    pub series: Vec<XySeries>,
    /// Text written under the plot.
    pub caption: Option<String>,
    /// Width in pixels (default 1600).
    pub width: u32,
    /// Height in pixels (default 1000).
    pub height: u32,
}

impl Default for XyPlot {
    fn default() -> Self {
        XyPlot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            caption: None,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }
}

/// Renders `plot` to a PNG at `path` (atomically).
pub fn render_xy(plot: &XyPlot, path: &Path) -> Result<()> {
    for s in &plot.series {
        if s.x.len() != s.y.len() {
            return Err(FigureError::LengthMismatch {
                path: path.to_path_buf(),
                series: s.label.clone(),
                x_len: s.x.len(),
                y_len: s.y.len(),
            });
        }
    }
    render_png(path, plot.width, plot.height, |root| {
        let sizes = Sizes::new(plot.width, plot.height);
        let pens = Pens::new(&sizes);
        let keys: Vec<_> = plot
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.style, s.color.unwrap_or(i)))
            .collect();
        let colors = series_colors(&keys);
        let mut entries = Vec::new();
        if plot.series.len() > 1 {
            for (s, &c) in plot.series.iter().zip(&colors) {
                let swatch = pens.swatch(s.style, c);
                entries.push(LegendEntry {
                    label: s.label.clone(),
                    swatch,
                });
            }
        }
        let xb = finite_bounds(
            plot.series
                .iter()
                .flat_map(|s| finite_pairs(&s.x, &s.y).map(|p| p.0)),
        );
        let yb = finite_bounds(
            plot.series
                .iter()
                .flat_map(|s| finite_pairs(&s.x, &s.y).map(|p| p.1)),
        );
        let caption: Vec<String> = plot.caption.iter().cloned().collect();
        let labels = (plot.x_label.as_str(), plot.y_label.as_str());
        let frame = Frame {
            title: &plot.title,
            labels,
            caption: &caption,
            entries: &entries,
            pad_px: sizes.px(8),
        };
        equal_aspect_chart(root, &frame, (xb, yb), &sizes, |area, chart| {
            let (ux, uy) = units_per_px(chart);
            // Actual paths first, references (thinner, dashed) on top.
            let mut order: Vec<usize> = (0..plot.series.len()).collect();
            order.sort_by_key(|&i| match plot.series[i].style {
                SeriesStyle::Solid => 0,
                SeriesStyle::Dashed => 1,
                SeriesStyle::Markers => 2,
            });
            for i in order {
                let s = &plot.series[i];
                let (tx, ty) = thin_polyline(&s.x, &s.y, ux, uy);
                for run in finite_runs(&tx, &ty) {
                    pens.draw_run(area, chart, &run, s.style, colors[i])?;
                }
            }
            Ok(())
        })
    })
}

/// Title, axis labels, caption and legend of an equal-aspect figure.
pub(crate) struct Frame<'s> {
    pub title: &'s str,
    /// x and y axis labels.
    pub labels: (&'s str, &'s str),
    pub caption: &'s [String],
    pub entries: &'s [LegendEntry],
    /// Pixels kept free around the data (room for drawn shapes).
    pub pad_px: u32,
}

fn finite_pairs<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    x.iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
}

/// Data units per pixel along x and y of `chart`.
fn units_per_px(chart: &Chart<'_, '_>) -> (f64, f64) {
    let (w, h) = chart.plotting_area().dim_in_pixel();
    let (xr, yr) = (chart.x_range(), chart.y_range());
    (
        (xr.end - xr.start) / f64::from(w.max(1)),
        (yr.end - yr.start) / f64::from(h.max(1)),
    )
}

/// Widens `x` and `y` about their centres so one unit spans the same
/// number of pixels on both axes of a `plot`-sized area and the data keeps
/// at least `pad` pixels from every edge.
pub(crate) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    plot: (u32, u32),
    pad: u32,
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(plot.0.max(1)), f64::from(plot.1.max(1)));
    let p = f64::from(pad).min(w / 4.0).min(h / 4.0);
    let u = ((x.1 - x.0) / (w - 2.0 * p)).max((y.1 - y.0) / (h - 2.0 * p));
    let grow = |r: (f64, f64), px: f64| {
        let (c, half) = ((r.0 + r.1) / 2.0, u * px / 2.0);
        (c - half, c + half)
    };
    (grow(x, w), grow(y, h))
}

/// Lays out title, caption and legend, builds an equal-aspect chart for
/// the bounds and hands it to `draw`, then draws the legend.
pub(crate) fn equal_aspect_chart(
    root: &Canvas<'_>,
    frame: &Frame<'_>,
    (xb, yb): (Bounds, Bounds),
    sizes: &Sizes,
    draw: impl FnOnce(&Canvas<'_>, &mut Chart<'_, '_>) -> DrawResult,
) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let body = layout::title_band(root, frame.title, sizes.title, true)?;
    let body = layout::caption_band(&body, frame.caption, sizes)?;
    let legend_w = legend::legend_width(root, frame.entries, sizes, w * 3 / 10);
    let (bw, _) = body.dim_in_pixel();
    let (area, legend_area) = body.split_horizontally(bw.saturating_sub(legend_w));
    let (x, y) = (padded(xb, 0.06), padded(yb, 0.06));
    let (x, y) = square(x, y);
    let mut ax = Axes {
        x,
        y,
        x_label: frame.labels.0,
        y_label: frame.labels.1,
        y_area: 0,
        x_ticks: true,
        x_extra: 0,
        y_log: false,
    };
    // The y tick labels set the plot width, which sets the ranges: iterate.
    for _ in 0..3 {
        let (_, ny) = layout::tick_counts(layout::plot_size(&area, &ax, sizes), sizes);
        ax.y_area = ax.y_area.max(layout::y_area(&area, ax.y, ny, false, sizes));
        (ax.x, ax.y) = equal_aspect(x, y, layout::plot_size(&area, &ax, sizes), frame.pad_px);
    }
    let mut chart = layout::draw_axes(&area, &ax, sizes)?;
    draw(&area, &mut chart)?;
    legend::draw_legend(&legend_area, frame.entries, sizes)?;
    Ok(())
}

/// Gives a degenerate (zero-span) axis the span of the other one.
fn square(x: (f64, f64), y: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let (sx, sy) = (x.1 - x.0, y.1 - y.0);
    let fix = |r: (f64, f64), s: f64| {
        let c = (r.0 + r.1) / 2.0;
        (c - s / 2.0, c + s / 2.0)
    };
    if sx < sy * 1e-3 {
        (fix(x, sy), y)
    } else if sy < sx * 1e-3 {
        (x, fix(y, sx))
    } else {
        (x, y)
    }
}
