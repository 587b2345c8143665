//! One time-series panel inside its chart: limit and marker lines, the
//! decimated series (references on top of actual values, markers on top
//! of both), marker labels, the panel's legend entries and its data ranges.

use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use super::decimate::{decimate_minmax, finite_runs};
use super::draw::{boxes_overlap, label_box, to_px, Occupancy, Pens, PxBox};
use super::layout::{self, Chart};
use super::legend::{self, LegendEntry, Swatch};
use super::output::{Canvas, DrawResult};
use super::plot::{LinePlot, SeriesStyle};
use super::style::{
    finite_bounds, font, format_value, series_colors, union, Bounds, Sizes, LIMIT, MARK, MUTED,
};

/// Legend rows of a panel: every series when there is more than one or any
/// limit, then each distinct limit label.
pub(crate) fn legend_entries(p: &LinePlot, pens: &Pens) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    if p.series.len() > 1 || !p.hlines.is_empty() {
        for (s, c) in p.series.iter().zip(colors(p)) {
            entries.push(LegendEntry {
                label: s.label.clone(),
                swatch: pens.swatch(s.style, c),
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

/// The colour each series of `p` is drawn in.
fn colors(p: &LinePlot) -> Vec<RGBColor> {
    let keys: Vec<_> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| (s.style, s.color.unwrap_or(i)))
        .collect();
    series_colors(&keys)
}

/// "off scale: min -90.2, max 110" for the values of `p` (at times in `x`)
/// outside the y range `y`, if any.
fn off_scale_note(p: &LinePlot, x: (f64, f64), y: (f64, f64)) -> Option<String> {
    p.y_range?;
    let (lo, hi) = (y.0.min(y.1), y.0.max(y.1));
    let (xlo, xhi) = (x.0.min(x.1), x.0.max(x.1));
    let values = p.series.iter().flat_map(|s| {
        s.t.iter()
            .zip(&s.y)
            .filter(|(t, y)| **t >= xlo && **t <= xhi && y.is_finite())
            .map(|(_, &y)| y)
    });
    let (below, above) = values.fold((None::<f64>, None::<f64>), |(b, a), v| {
        (
            if v < lo {
                Some(b.map_or(v, |b| b.min(v)))
            } else {
                b
            },
            if v > hi {
                Some(a.map_or(v, |a| a.max(v)))
            } else {
                a
            },
        )
    });
    let parts: Vec<String> = [("min", below), ("max", above)]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| format!("{k} {}", format_value(v))))
        .collect();
    (!parts.is_empty()).then(|| format!("off scale: {}", parts.join(", ")))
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

/// Whether `v` lies in the range from `lo` to `hi` (either way round).
fn visible(v: f64, lo: f64, hi: f64) -> bool {
    v >= lo.min(hi) && v <= lo.max(hi)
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
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (x0, x1) = (xr.start, xr.end);
    let yr = (yr.start, yr.end);
    draw_lines(chart, p, pens, (x0, x1), yr)?;
    let (any, mut drawn) = draw_data(area, chart, p, pens)?;
    for hl in p.hlines.iter().filter(|h| visible(h.y, yr.0, yr.1)) {
        drawn.add_polyline(&[
            to_px(area, chart, (x0, hl.y)),
            to_px(area, chart, (x1, hl.y)),
        ]);
    }
    draw_notes(area, chart, p, &drawn, sizes, (x0, x1), yr)?;
    if !any {
        let (cx, cy) = to_px(area, chart, ((x0 + x1) / 2.0, (yr.0 + yr.1) / 2.0));
        let style = font(sizes.label, false).color(&MUTED);
        layout::text_at(area, "no data", &style, (cx, cy), HPos::Center)?;
    }
    Ok(())
}

/// The limit lines (horizontal) and marker lines (vertical) in the chart's
/// ranges (`x0` to `x1`, `yr`), dashed.
fn draw_lines(
    chart: &mut Chart<'_, '_>,
    p: &LinePlot,
    pens: &Pens,
    (x0, x1): (f64, f64),
    yr: (f64, f64),
) -> DrawResult {
    for hl in p.hlines.iter().filter(|h| visible(h.y, yr.0, yr.1)) {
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
            vec![(vl.x, yr.0), (vl.x, yr.1)],
            on,
            off,
            style,
        ))?;
    }
    Ok(())
}

/// The series, decimated to the plot's columns: actual values first,
/// references (thinner, dashed) on top so they show where the two
/// coincide, markers last. Returns whether any point was drawn, and the
/// lines drawn.
fn draw_data(
    area: &Canvas<'_>,
    chart: &mut Chart<'_, '_>,
    p: &LinePlot,
    pens: &Pens,
) -> DrawResult<(bool, Occupancy)> {
    let xr = chart.x_range();
    let columns = chart.plotting_area().dim_in_pixel().0.max(1) as usize;
    let mut order: Vec<usize> = (0..p.series.len()).collect();
    order.sort_by_key(|&i| match p.series[i].style {
        SeriesStyle::Solid => 0,
        SeriesStyle::Dashed => 1,
        SeriesStyle::Markers => 2,
    });
    let colors = colors(p);
    let mut any = false;
    let mut drawn = Occupancy::default();
    for i in order {
        let s = &p.series[i];
        let c = colors[i];
        let (dt, dy) = decimate_minmax(&s.t, &s.y, (xr.start, xr.end), columns);
        for run in finite_runs(&dt, &dy) {
            any = true;
            pens.draw_run(area, chart, &run, s.style, c)?;
            let px: Vec<(i32, i32)> = run.iter().map(|&q| to_px(area, chart, q)).collect();
            drawn.add_polyline(&px);
        }
    }
    Ok((any, drawn))
}

/// The marker lines' labels, at the top or bottom of their line, right or
/// left of it, wherever they hide the fewest data and other labels; then
/// the note of values beyond a fixed range, where it hides least. The
/// chart's ranges are `x0` to `x1` and `yr`.
fn draw_notes(
    area: &Canvas<'_>,
    chart: &Chart<'_, '_>,
    p: &LinePlot,
    drawn: &Occupancy,
    sizes: &Sizes,
    (x0, x1): (f64, f64),
    yr: (f64, f64),
) -> DrawResult {
    let style = font(sizes.caption, false);
    let (left, top) = to_px(area, chart, (x0, yr.1));
    let (right, bottom) = to_px(area, chart, (x1, yr.0));
    let (gap, pad) = (sizes.px(8.0) as i32, sizes.px(4.0) as i32);
    let mut labels: Vec<PxBox> = Vec::new();
    for vl in p
        .vlines
        .iter()
        .filter(|v| visible(v.x, x0, x1) && !v.label.is_empty())
    {
        let (px, _) = to_px(area, chart, (vl.x, yr.1));
        let (tw, th) = layout::text_size(area, &vl.label, &style);
        let (tw, th) = (tw as i32, th as i32);
        let (cy_top, cy_bottom) = (top + th / 2 + gap, bottom - th / 2 - gap);
        let candidates = [
            (px + gap, cy_top),
            (px - gap - tw, cy_top),
            (px + gap, cy_bottom),
            (px - gap - tw, cy_bottom),
        ];
        let boxed =
            |(x, cy): (i32, i32)| (x - pad, cy - th / 2 - pad, x + tw + pad, cy + th / 2 + pad);
        let score = |at: (i32, i32)| {
            let b = boxed(at);
            let outside = b.0 < left || b.2 > right;
            let clash = labels.iter().any(|&l| boxes_overlap(l, b));
            usize::from(outside) * 100_000 + usize::from(clash) * 10_000 + drawn.hits(b)
        };
        let best = candidates
            .into_iter()
            .min_by_key(|&at| score(at))
            .unwrap_or(candidates[0]);
        labels.push(label_box(area, &vl.label, &style, best, sizes)?);
    }
    if let Some(note) = off_scale_note(p, (x0, x1), (yr.0, yr.1)) {
        let (tw, th) = layout::text_size(area, &note, &style);
        let (tw, th) = (tw as i32, th as i32);
        let (cy_top, cy_bottom) = (top + th / 2 + gap, bottom - th / 2 - gap);
        let (xl, xr) = (left + gap, right - gap - tw);
        let candidates = [(xr, cy_top), (xr, cy_bottom), (xl, cy_top), (xl, cy_bottom)];
        let boxed =
            |(x, cy): (i32, i32)| (x - pad, cy - th / 2 - pad, x + tw + pad, cy + th / 2 + pad);
        let best = candidates
            .into_iter()
            .min_by_key(|&at| {
                let b = boxed(at);
                usize::from(labels.iter().any(|&l| boxes_overlap(l, b))) * 10_000 + drawn.hits(b)
            })
            .unwrap_or(candidates[0]);
        label_box(area, &note, &style.color(&MUTED), best, sizes)?;
    }
    Ok(())
}
