//! One time-series panel inside its chart: limit and marker lines, the
//! decimated series (references under actual values, markers on top),
//! marker labels, the panel's legend entries and its data ranges.

use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::decimate::{decimate_minmax, finite_runs};
use super::draw::{label_box, to_px, Pens};
use super::layout::{self, Chart};
use super::legend::{self, LegendEntry, Swatch};
use super::output::{Canvas, DrawResult};
use super::plot::{LinePlot, SeriesStyle};
use super::style::{color, finite_bounds, font, union, Bounds, Sizes, LIMIT, MARK, MUTED};

/// Legend rows of a panel: every series when there is more than one or any
/// limit, then each distinct limit label.
pub(crate) fn legend_entries(p: &LinePlot, pens: &Pens) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    if p.series.len() > 1 || !p.hlines.is_empty() {
        for (i, s) in p.series.iter().enumerate() {
            entries.push(LegendEntry {
                label: s.label.clone(),
                swatch: pens.swatch(s.style, color(s.color.unwrap_or(i))),
            });
        }
    }
    for h in &p.hlines {
        let swatch = Swatch::Line {
            color: LIMIT,
            width: pens.limit,
            dash: Some(pens.limit_dash),
        };
        legend::push_unique(
            &mut entries,
            LegendEntry {
                label: h.label.clone(),
                swatch,
            },
        );
    }
    entries
}

/// Range of the panel's finite times and marker lines.
pub(crate) fn x_bounds(p: &LinePlot) -> Bounds {
    let data = finite_bounds(p.series.iter().flat_map(|s| s.t.iter().copied()));
    union(data, finite_bounds(p.vlines.iter().map(|v| v.x)))
}

/// Range of the panel's finite values (at finite times) and limits.
pub(crate) fn y_bounds(p: &LinePlot) -> Bounds {
    let data = p.series.iter().flat_map(|s| {
        s.t.iter()
            .zip(&s.y)
            .filter(|(t, _)| t.is_finite())
            .map(|(_, &y)| y)
    });
    union(
        finite_bounds(data),
        finite_bounds(p.hlines.iter().map(|h| h.y)),
    )
}

/// Union of optional ranges.
pub(crate) fn finite_union(bounds: impl Iterator<Item = Bounds>) -> Bounds {
    bounds.fold(None, union)
}

/// Draws limits, marker lines, the decimated series and marker labels of
/// `p` into `chart`, whose axes are already drawn on `area`.
pub(crate) fn draw_panel(
    area: &Canvas<'_>,
    chart: &mut Chart<'_, '_>,
    p: &LinePlot,
    pens: &Pens,
    sizes: &Sizes,
) -> DrawResult {
    let xr = chart.x_range();
    let yr = chart.y_range();
    let (x0, x1) = (xr.start, xr.end);
    let visible = |v: f64, lo: f64, hi: f64| v >= lo.min(hi) && v <= lo.max(hi);
    for hl in p.hlines.iter().filter(|h| visible(h.y, yr.start, yr.end)) {
        let style = LIMIT.stroke_width(pens.limit);
        let (on, off) = pens.limit_dash;
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, hl.y), (x1, hl.y)],
            on,
            off,
            style,
        ))?;
    }
    for vl in p.vlines.iter().filter(|v| visible(v.x, x0, x1)) {
        let style = MARK.stroke_width(pens.limit);
        let (on, off) = pens.mark_dash;
        chart.draw_series(DashedLineSeries::new(
            vec![(vl.x, yr.start), (vl.x, yr.end)],
            on,
            off,
            style,
        ))?;
    }
    let columns = chart.plotting_area().dim_in_pixel().0.max(1) as usize;
    let mut order: Vec<usize> = (0..p.series.len()).collect();
    order.sort_by_key(|&i| match p.series[i].style {
        SeriesStyle::Dashed => 0,
        SeriesStyle::Solid => 1,
        SeriesStyle::Markers => 2,
    });
    let mut any = false;
    for i in order {
        let s = &p.series[i];
        let c = color(s.color.unwrap_or(i));
        let (dt, dy) = decimate_minmax(&s.t, &s.y, (x0, x1), columns);
        for run in finite_runs(&dt, &dy) {
            any = true;
            pens.draw_run(area, chart, &run, s.style, c)?;
        }
    }
    let style = font(sizes.caption, false);
    for vl in p
        .vlines
        .iter()
        .filter(|v| visible(v.x, x0, x1) && !v.label.is_empty())
    {
        let (px, py) = to_px(area, chart, (vl.x, yr.end));
        let (tw, th) = layout::text_size(area, &vl.label, &style);
        let gap = sizes.px(8.0) as i32;
        let cy = py + th as i32 / 2 + gap;
        // Flip to the left of the line near the right edge.
        let right_edge = to_px(area, chart, (x1, yr.end)).0;
        let x = if px + gap + tw as i32 + gap > right_edge {
            px - gap - tw as i32
        } else {
            px + gap
        };
        label_box(area, &vl.label, &style, (x, cy), sizes)?;
    }
    if !any {
        let (cx, cy) = to_px(area, chart, ((x0 + x1) / 2.0, (yr.start + yr.end) / 2.0));
        let style = font(sizes.label, false).color(&MUTED);
        layout::text_at(area, "no data", &style, (cx, cy), HPos::Center)?;
    }
    Ok(())
}
