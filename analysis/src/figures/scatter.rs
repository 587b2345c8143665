//! Labelled scatter plots ([`ScatterPlot`], [`render_scatter`]): points that
//! are highlighted or greyed out, with an optional front polyline (e.g. a
//! Pareto front), labelled vertical marker lines (e.g. a limit) and an
//! optional logarithmic y axis. Point labels are placed greedily where they
//! overlap neither other labels nor points, and cross the front and marker
//! lines as little as possible; a greyed label that fits nowhere is left
//! out, a highlighted one never is.

use std::path::Path;

use plotters::prelude::*;

use super::draw::{self, boxes_overlap, label_box, Occupancy, PxBox};
use super::layout::{self, Axes, Chart};
use super::legend::{self, LegendEntry, Swatch};
use super::output::{render_png, Canvas, DrawResult};
use super::plot::VLine;
use super::style::{color, finite_bounds, font, padded, union, Sizes, GREY, INK, MARK, MUTED};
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
    /// Vertical marker lines, dashed and labelled (e.g. a limit at x = 1).
    pub vlines: Vec<VLine>,
    /// Logarithmic y axis (values spanning decades); points with y <= 0
    /// are then skipped.
    pub log_y: bool,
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
            vlines: Vec::new(),
            log_y: false,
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
    let scene = Scene::new(plot, sizes);
    let entries = scene.legend_entries(plot);

    let (area, legend_area) =
        legend::plot_and_legend_areas(root, &plot.title, plot.caption.as_ref(), &entries, &sizes)?;

    let mut chart = scene.draw_axes(&area, plot)?;
    let drawn = scene.draw_marks(&area, &mut chart)?;
    scene.draw_labels(&area, &chart, &drawn)?;
    legend::draw_legend(&legend_area, &entries, &sizes)?;
    Ok(())
}

/// What a scatter plot draws, in plotted coordinates (y is log10 of the
/// value on a log axis; non-finite points left out), with its sizes.
struct Scene<'a> {
    /// The points with their plotted coordinates.
    pts: Vec<(&'a ScatterPoint, (f64, f64))>,
    /// The front's vertices.
    front: Vec<(f64, f64)>,
    /// The marker lines at a finite x.
    vlines: Vec<&'a VLine>,
    /// Whether the y axis is logarithmic.
    log: bool,
    sizes: Sizes,
    /// Radii of highlighted and greyed points, px.
    r_hi: u32,
    r_lo: u32,
    /// The marker lines' dash and gap, px.
    dash: (u32, u32),
}

impl<'a> Scene<'a> {
    fn new(plot: &'a ScatterPlot, sizes: Sizes) -> Self {
        let log = plot.log_y
            && plot
                .points
                .iter()
                .any(|p| p.x.is_finite() && p.y.is_finite() && p.y > 0.0);
        let to_axis = |(x, y): (f64, f64)| -> Option<(f64, f64)> {
            let y = if log {
                (y > 0.0).then(|| y.log10())?
            } else {
                y
            };
            (x.is_finite() && y.is_finite()).then_some((x, y))
        };
        Scene {
            pts: plot
                .points
                .iter()
                .filter_map(|p| Some((p, to_axis((p.x, p.y))?)))
                .collect(),
            front: plot
                .front
                .iter()
                .flat_map(|f| f.points.iter().copied())
                .filter_map(to_axis)
                .collect(),
            vlines: plot.vlines.iter().filter(|v| v.x.is_finite()).collect(),
            log,
            sizes,
            r_hi: sizes.px(9.0),
            r_lo: sizes.px(7.0),
            dash: (sizes.px(10.0), sizes.px(7.0)),
        }
    }

    /// The legend: highlighted and greyed points (those drawn), the front,
    /// each marker line's label once.
    fn legend_entries(&self, plot: &ScatterPlot) -> Vec<LegendEntry> {
        let sizes = &self.sizes;
        let mut entries = Vec::new();
        let marker = |c, r| Swatch::Marker {
            color: c,
            radius: r,
        };
        if self.pts.iter().any(|p| p.0.highlighted) && !plot.highlighted_label.is_empty() {
            entries.push(LegendEntry {
                label: plot.highlighted_label.clone(),
                swatch: marker(color(HIGHLIGHT), self.r_hi),
            });
        }
        if self.pts.iter().any(|p| !p.0.highlighted) && !plot.other_label.is_empty() {
            entries.push(LegendEntry {
                label: plot.other_label.clone(),
                swatch: marker(GREY, self.r_lo),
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
        for v in &self.vlines {
            let swatch = Swatch::Line {
                color: MARK,
                width: sizes.px(2.0),
                dash: Some(self.dash),
            };
            legend::push_unique(
                &mut entries,
                LegendEntry {
                    label: v.label.clone(),
                    swatch,
                },
            );
        }
        entries
    }

    /// The axes around every point, front vertex and marker line.
    fn draw_axes<'c, 'd>(
        &self,
        area: &'c Canvas<'d>,
        plot: &ScatterPlot,
    ) -> DrawResult<Chart<'c, 'd>> {
        let xb = union(
            union(
                finite_bounds(self.pts.iter().map(|p| p.1 .0)),
                finite_bounds(self.front.iter().map(|p| p.0)),
            ),
            finite_bounds(self.vlines.iter().map(|v| v.x)),
        );
        let yb = union(
            finite_bounds(self.pts.iter().map(|p| p.1 .1)),
            finite_bounds(self.front.iter().map(|p| p.1)),
        );
        let mut ax = Axes {
            x: padded(xb, 0.08),
            y: padded(yb, 0.1),
            x_label: &plot.x_label,
            y_label: &plot.y_label,
            y_area: 0,
            x_ticks: true,
            x_extra: 0,
            y_log: self.log,
        };
        let sizes = &self.sizes;
        let (_, ny) = layout::tick_counts(layout::plot_size(area, &ax, sizes), sizes);
        ax.y_area = layout::y_area(area, ax.y, ny, ax.y_log, sizes);
        layout::draw_axes(area, &ax, sizes)
    }

    /// The marker lines, the front, the greyed points, then the highlighted
    /// ones on top; returns the lines drawn, which labels should not cover.
    fn draw_marks(&self, area: &Canvas<'_>, chart: &mut Chart<'_, '_>) -> DrawResult<Occupancy> {
        let sizes = &self.sizes;
        let yr = chart.y_range();
        let mut drawn = Occupancy::default();
        for v in &self.vlines {
            let (p0, p1) = (
                draw::to_px(area, chart, (v.x, yr.start)),
                draw::to_px(area, chart, (v.x, yr.end)),
            );
            area.draw(&plotters::element::DashedPathElement::new(
                vec![p0, p1],
                self.dash.0,
                self.dash.1,
                MARK.stroke_width(sizes.px(2.0)),
            ))?;
            drawn.add_polyline(&[p0, p1]);
        }
        if self.front.len() > 1 {
            let mut px: Vec<(i32, i32)> = self
                .front
                .iter()
                .map(|&q| draw::to_px(area, chart, q))
                .collect();
            px.dedup();
            draw::polyline(area, &px, color(FRONT), sizes.px(3.0))?;
            drawn.add_polyline(&px);
        }
        for (_, q) in self.pts.iter().filter(|p| !p.0.highlighted) {
            chart.draw_series(std::iter::once(Circle::new(
                draw::clamp_in(chart, *q),
                self.r_lo,
                GREY.filled(),
            )))?;
        }
        for (_, q) in self.pts.iter().filter(|p| p.0.highlighted) {
            let q = draw::clamp_in(chart, *q);
            chart.draw_series(std::iter::once(Circle::new(
                q,
                self.r_hi,
                color(HIGHLIGHT).filled(),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                q,
                self.r_hi,
                INK.stroke_width(sizes.px(1.5)),
            )))?;
        }
        Ok(drawn)
    }

    /// The marker lines' labels at the top of their line, then the points'
    /// labels, highlighted first, each at the best spot around its point.
    fn draw_labels(
        &self,
        area: &Canvas<'_>,
        chart: &Chart<'_, '_>,
        drawn: &Occupancy,
    ) -> DrawResult {
        let sizes = &self.sizes;
        let (pr_x, pr_y) = chart.plotting_area().get_pixel_range();
        let base = area.get_base_pixel();
        let bounds = (
            pr_x.start - base.0,
            pr_y.start - base.1,
            pr_x.end - base.0,
            pr_y.end - base.1,
        );
        let mut taken: Vec<PxBox> = self
            .pts
            .iter()
            .map(|(p, q)| {
                let (x, y) = draw::to_px(area, chart, *q);
                let r = if p.highlighted { self.r_hi } else { self.r_lo } as i32;
                (x - r, y - r, x + r, y + r)
            })
            .collect();
        let note = font(sizes.caption, false);
        let yr = chart.y_range();
        for v in self.vlines.iter().filter(|v| !v.label.is_empty()) {
            let (x, y) = draw::to_px(area, chart, (v.x, yr.end));
            let (tw, th) = layout::text_size(area, &v.label, &note);
            let gap = sizes.px(8.0) as i32;
            let cy = y + th as i32 / 2 + gap;
            let spots = [(x + gap, cy), (x - gap - tw as i32, cy)];
            let at = best_spot(&spots, &taken, drawn, bounds, (tw as i32, th as i32))
                .map_or(spots[0], |(at, _)| at);
            taken.push(label_box(area, &v.label, &note, at, sizes)?);
        }
        let mut order: Vec<&(&ScatterPoint, (f64, f64))> =
            self.pts.iter().filter(|p| !p.0.label.is_empty()).collect();
        order.sort_by_key(|p| !p.0.highlighted);
        for (p, q) in order {
            let style = if p.highlighted {
                font(sizes.legend, true)
            } else {
                font(sizes.caption, false).color(&MUTED)
            };
            let (tw, th) = layout::text_size(area, &p.label, &style);
            let (tw, th) = (tw as i32, th as i32);
            let (x, y) = draw::to_px(area, chart, *q);
            let gap = self.r_hi as i32 + sizes.px(5.0) as i32;
            let spots = [
                (x + gap, y),
                (x + gap, y - th),
                (x + gap, y + th),
                (x - gap - tw, y),
                (x - gap - tw, y - th),
                (x - gap - tw, y + th),
                (x - tw / 2, y - gap - th / 2),
                (x - tw / 2, y + gap + th / 2),
            ];
            let spot = match best_spot(&spots, &taken, drawn, bounds, (tw, th)) {
                Some((at, clean)) if clean || p.highlighted => Some(at),
                None if p.highlighted => Some(spots[0]),
                _ => None,
            };
            if let Some(at) = spot {
                taken.push(label_box(area, &p.label, &style, at, sizes)?);
            }
        }
        Ok(())
    }
}

/// The spot (left end, vertical centre) among `spots` where a `size`
/// label fits inside `bounds` without touching `taken`, crossing the
/// fewest `drawn` lines; with whether it crosses none. `None` if every
/// spot leaves the bounds or touches a taken box.
fn best_spot(
    spots: &[(i32, i32)],
    taken: &[PxBox],
    drawn: &Occupancy,
    bounds: PxBox,
    (w, h): (i32, i32),
) -> Option<((i32, i32), bool)> {
    let pad = 4;
    spots
        .iter()
        .filter_map(|&(lx, cy)| {
            let b = (lx - pad, cy - h / 2 - pad, lx + w + pad, cy + h / 2 + pad);
            let inside = b.0 >= bounds.0 && b.1 >= bounds.1 && b.2 <= bounds.2 && b.3 <= bounds.3;
            (inside && !taken.iter().any(|&t| boxes_overlap(t, b)))
                .then(|| ((lx, cy), drawn.hits(b)))
        })
        .min_by_key(|&(_, hits)| hits)
        .map(|(at, hits)| (at, hits == 0))
}
