//! Time-series figures: [`LinePlot`] panels of [`Series`] with limit lines
//! ([`HLine`]) and time markers ([`VLine`]), stacked vertically in a
//! [`Figure`] and written by [`render_figure`].
//!
//! Long series are reduced per pixel column with
//! [`decimate_minmax`](super::decimate_minmax), so an
//! hour of 1 kHz data renders quickly and keeps every peak. References
//! (dashed, thinner) are drawn on top of actual values (solid), so both
//! show where they coincide; a reference in the colour of a solid series
//! is darkened. Markers go on top of both.

use std::path::Path;

use super::draw::Pens;
use super::layout::{self, Axes};
use super::legend::{self, LegendEntry};
use super::output::{render_png, Canvas, DrawResult};
use super::panel::{draw_panel, finite_union, legend_entries, x_bounds, y_bounds};
use super::style::{padded, Sizes};
use super::{FigureError, Result, DEFAULT_HEIGHT, DEFAULT_WIDTH};

/// How a series is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A solid line: measured or actual values.
    #[default]
    Solid,
    /// A thinner dashed line, drawn on top of solid ones (darkened when it
    /// shares a solid series' colour): references, commands.
    Dashed,
    /// Unconnected dots, drawn on top: sparse samples, events.
    Markers,
}

/// One curve of a time-series panel: `y` against `t`.
///
/// Non-finite values are missing data and break the line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Sample times (or any abscissa), in the unit of the panel's x label.
    pub t: Vec<f64>,
    /// Sample values, in the unit of the panel's y label; same length as `t`.
    pub y: Vec<f64>,
    /// Line style.
    pub style: SeriesStyle,
    /// Index into [`PALETTE`](super::PALETTE); `None` uses the series' position.
    pub color: Option<usize>,
}

impl Series {
    /// A solid series with an automatic colour.
    pub fn new(label: impl Into<String>, t: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            t,
            y,
            ..Series::default()
        }
    }

    /// Sets the style.
    pub fn style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// Sets the palette index.
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }
}

/// A horizontal dashed line, typically a limit (pass `+limit` and `-limit`
/// as two lines with the same label; the legend lists the label once).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HLine {
    /// Legend label, e.g. "velocity limit".
    pub label: String,
    /// Value, in the unit of the panel's y label.
    pub y: f64,
}

/// A vertical marker line with its label written at the top, e.g. the end
/// of a blend phase.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VLine {
    /// Text written next to the line.
    pub label: String,
    /// Position, in the unit of the panel's x label.
    pub x: f64,
}

/// One panel: series against time with optional limits and markers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinePlot {
    /// Panel title (may be empty in a single-panel figure).
    pub title: String,
    /// x axis label with unit, e.g. `"t [s]"`.
    pub x_label: String,
    /// y axis label with unit, e.g. `"q₁ [rad]"`.
    pub y_label: String,
    /// The curves; a legend is drawn when there is more than one or any limit.
    pub series: Vec<Series>,
    /// Limit lines, dashed.
    pub hlines: Vec<HLine>,
    /// Marker lines, dashed, labelled at the top.
    pub vlines: Vec<VLine>,
    /// Text written under the panel.
    pub caption: Option<String>,
    /// A fixed y range instead of one fitting all values (e.g. to keep a
    /// start-up spike from flattening the rest). Values outside are cut at
    /// the plot's edge and their extremes are written in the panel.
    pub y_range: Option<(f64, f64)>,
}

/// A figure of [`LinePlot`] panels stacked vertically under one title.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Figure title.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<LinePlot>,
    /// Width in pixels (default 1600).
    pub width: u32,
    /// Height in pixels (default 1000).
    pub height: u32,
    /// Give all panels the same x range (default true); the x label is then
    /// written only under the last of consecutive panels that share it.
    pub share_x: bool,
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            panels: Vec::new(),
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            share_x: true,
        }
    }
}

/// The least height of a panel's plot area (px at 1600 wide) that
/// [`Figure::new`] keeps, growing the figure for more panels: a curve in a
/// lower panel is no longer readable (six joints in 1000 px left 30).
pub const MIN_PLOT_HEIGHT: u32 = 150;

impl Figure {
    /// A figure with shared x, 1600 px wide and 1000 px high, higher where
    /// its panels would get plots under [`MIN_PLOT_HEIGHT`] (one panel per
    /// joint of a six- or seven-joint arm).
    pub fn new(title: impl Into<String>, panels: Vec<LinePlot>) -> Self {
        let mut fig = Figure {
            title: title.into(),
            panels,
            ..Figure::default()
        };
        fig.height = fig.height.max(fig.height_for(MIN_PLOT_HEIGHT));
        fig
    }

    /// The height at which every panel's plot is at least `plot_h` px high
    /// at this width (as [`plot_height`] measures it, captions estimated
    /// by their length).
    pub fn height_for(&self, plot_h: u32) -> u32 {
        let sizes = Sizes::new(self.width, DEFAULT_HEIGHT);
        let hidden = hidden_x_labels(self);
        let caption = |p: &LinePlot| {
            p.caption.as_ref().map_or(0, |c| {
                // Characters per line at the caption size, generously.
                let per_line = (f64::from(self.width) / (sizes.caption * 0.62)) as usize;
                let lines = c.chars().count().div_ceil(per_line.max(1)) as u32;
                lines * (sizes.caption * 1.4).round() as u32 + sizes.px(10)
            })
        };
        let overhead: u32 = (0..self.panels.len())
            .map(|i| panel_overhead(self, i, &sizes, &hidden, caption(&self.panels[i])))
            .sum();
        layout::title_height(&self.title, sizes.title)
            + overhead
            + plot_h * self.panels.len() as u32
    }
}

/// Whether each panel's x label is left to the next one (shared x).
fn hidden_x_labels(fig: &Figure) -> Vec<bool> {
    (0..fig.panels.len())
        .map(|i| {
            fig.share_x
                && fig
                    .panels
                    .get(i + 1)
                    .is_some_and(|q| q.x_label == fig.panels[i].x_label)
        })
        .collect()
}

/// Panel `i`'s height besides its plot: title, caption, x labels, margins.
fn panel_overhead(fig: &Figure, i: usize, sizes: &Sizes, hidden: &[bool], caption_h: u32) -> u32 {
    let (mt, _, mb, _) = layout::margins(sizes);
    let p = &fig.panels[i];
    layout::title_height(&p.title, sizes.panel_title)
        + caption_h
        + layout::x_area(sizes, !hidden[i] && !p.x_label.is_empty())
        + mt
        + mb
}

/// Height in pixels of each panel's plot area when `fig` is rendered (all
/// panels get the same); 0 for a figure without panels.
pub fn plot_height(fig: &Figure) -> u32 {
    if fig.panels.is_empty() || !super::font::ensure_registered() {
        return 0;
    }
    let (w, h) = (fig.width.max(1), fig.height.max(1));
    let mut pixels = vec![0u8; w as usize * h as usize * 3];
    let root = plotters::prelude::IntoDrawingArea::into_drawing_area(
        plotters::prelude::BitMapBackend::with_buffer(&mut pixels, (w, h)),
    );
    let sizes = Sizes::new(w, h);
    let body = match layout::title_band(&root, &fig.title, sizes.title, true) {
        Ok(b) => b,
        Err(_) => return 0,
    };
    plot_layout(&body, fig, &sizes).1
}

/// Each panel's overhead and the plot height every panel gets in `body`.
fn plot_layout(body: &Canvas<'_>, fig: &Figure, sizes: &Sizes) -> (Vec<u32>, u32) {
    let hidden = hidden_x_labels(fig);
    let overhead: Vec<u32> = (0..fig.panels.len())
        .map(|i| {
            let caption: Vec<String> = fig.panels[i].caption.iter().cloned().collect();
            let caption_h = layout::caption_height(body, &caption, sizes);
            panel_overhead(fig, i, sizes, &hidden, caption_h)
        })
        .collect();
    let (_, body_h) = body.dim_in_pixel();
    let plot_h = body_h.saturating_sub(overhead.iter().sum()) / fig.panels.len().max(1) as u32;
    (overhead, plot_h)
}

/// Renders `fig` to a PNG at `path` (atomically: temporary file, then rename).
pub fn render_figure(fig: &Figure, path: &Path) -> Result<()> {
    if fig.panels.is_empty() {
        return Err(FigureError::Empty {
            path: path.to_path_buf(),
            reason: format!("figure {:?} has no panels", fig.title),
        });
    }
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if s.t.len() != s.y.len() {
            return Err(FigureError::LengthMismatch {
                path: path.to_path_buf(),
                series: s.label.clone(),
                x_len: s.t.len(),
                y_len: s.y.len(),
            });
        }
    }
    render_png(path, fig.width, fig.height, |root| draw_figure(root, fig))
}

fn draw_figure(root: &Canvas<'_>, fig: &Figure) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let sizes = Sizes::new(w, h);
    let pens = Pens::new(&sizes);
    let body = layout::title_band(root, &fig.title, sizes.title, true)?;
    let n = fig.panels.len();
    let shared_x = finite_union(fig.panels.iter().map(x_bounds));
    let entries: Vec<Vec<LegendEntry>> = fig
        .panels
        .iter()
        .map(|p| legend_entries(p, &pens))
        .collect();
    let legend_w = entries
        .iter()
        .map(|e| legend::legend_width(root, e, &sizes, w * 3 / 10))
        .max()
        .unwrap_or(0);

    // Give every panel the same plot height: titles, captions and x labels
    // come on top of it.
    let hidden = hidden_x_labels(fig);
    let captions: Vec<Vec<String>> = fig
        .panels
        .iter()
        .map(|p| p.caption.iter().cloned().collect())
        .collect();
    let (overhead, plot_h) = plot_layout(&body, fig, &sizes);
    let mut rest = body.clone();
    let mut areas = Vec::with_capacity(n);
    for (i, o) in overhead.iter().enumerate() {
        if i + 1 == n {
            areas.push(rest.clone());
        } else {
            let (a, r) = rest.split_vertically(plot_h + o);
            areas.push(a);
            rest = r;
        }
    }

    // Pass 1: bands, legend column and ranges per panel.
    let mut slots = Vec::with_capacity(n);
    for (i, (p, area)) in fig.panels.iter().zip(&areas).enumerate() {
        let a = layout::title_band(area, &p.title, sizes.panel_title, true)?;
        let a = layout::caption_band(&a, &captions[i], &sizes)?;
        let (aw, _) = a.dim_in_pixel();
        let (chart_area, legend_area) = a.split_horizontally(aw.saturating_sub(legend_w));
        let x = padded(if fig.share_x { shared_x } else { x_bounds(p) }, 0.0);
        let y = match p.y_range {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() && hi > lo => (lo, hi),
            _ => padded(y_bounds(p), 0.06),
        };
        slots.push((chart_area, legend_area, x, y, hidden[i]));
    }
    let y_area = slots
        .iter()
        .zip(&fig.panels)
        .map(|((area, _, x, y, hide), p)| {
            let probe = Axes {
                x: *x,
                y: *y,
                x_label: if *hide { "" } else { &p.x_label },
                y_label: &p.y_label,
                y_area: 0,
                x_ticks: true,
                x_extra: 0,
                y_log: false,
            };
            let (_, ny) = layout::tick_counts(layout::plot_size(area, &probe, &sizes), &sizes);
            layout::y_area(area, *y, ny, false, &sizes)
        })
        .max()
        .unwrap_or(0);

    // Pass 2: axes, data, legends.
    for ((chart_area, legend_area, x, y, hide), (p, entries)) in
        slots.iter().zip(fig.panels.iter().zip(&entries))
    {
        let ax = Axes {
            x: *x,
            y: *y,
            x_label: if *hide { "" } else { &p.x_label },
            y_label: &p.y_label,
            y_area,
            x_ticks: true,
            x_extra: 0,
            y_log: false,
        };
        let mut chart = layout::draw_axes(chart_area, &ax, &sizes)?;
        draw_panel(chart_area, &mut chart, p, &pens, &sizes)?;
        legend::draw_legend(legend_area, entries, &sizes)?;
    }
    Ok(())
}
