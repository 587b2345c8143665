//! The shared look of all figures: colour palette, font sizes scaled to the
//! canvas, tick formatting and axis ranges.
//!
//! Layout (titles, legends, captions, axes) lives in `layout`; this module
//! holds only the constants and pure helpers it and the figure kinds use.

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The Okabe-Ito colour-blind safe palette, reordered so the first colours
/// contrast best on white (yellow last). A series' `color` indexes it,
/// modulo its length.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// Palette colour `i` (wrapping).
pub(crate) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Text colour.
pub(crate) const INK: RGBColor = RGBColor(25, 25, 25);
/// Secondary text (captions).
pub(crate) const MUTED: RGBColor = RGBColor(90, 90, 90);
/// Limit lines (`HLine`): neutral, so no series colour is mistaken for one.
pub(crate) const LIMIT: RGBColor = RGBColor(85, 85, 85);
/// Marker lines (`VLine`).
pub(crate) const MARK: RGBColor = RGBColor(40, 40, 40);
/// De-emphasised points.
pub(crate) const GREY: RGBColor = RGBColor(185, 185, 185);
/// Major grid lines.
pub(crate) const GRID: RGBColor = RGBColor(222, 222, 222);
/// Minor grid lines.
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(242, 242, 242);
/// Axis lines and legend frame.
pub(crate) const AXIS: RGBColor = RGBColor(60, 60, 60);

/// Font sizes and line widths in pixels for one canvas.
///
/// Tuned for 1600 x 1000 and scaled with the smaller of the two ratios to
/// that size, so a half-size figure keeps its proportions.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sizes {
    /// Scale relative to 1600 x 1000.
    pub scale: f64,
    /// Figure title.
    pub title: f64,
    /// Panel titles in stacked figures.
    pub panel_title: f64,
    /// Axis labels.
    pub label: f64,
    /// Tick labels.
    pub tick: f64,
    /// Legend entries.
    pub legend: f64,
    /// Captions and annotations.
    pub caption: f64,
}

impl Sizes {
    /// Sizes for a `width` x `height` canvas.
    pub fn new(width: u32, height: u32) -> Self {
        let scale = (f64::from(width) / 1600.0)
            .min(f64::from(height) / 1000.0)
            .clamp(0.5, 4.0);
        Sizes {
            scale,
            title: 36.0 * scale,
            panel_title: 27.0 * scale,
            label: 25.0 * scale,
            tick: 22.0 * scale,
            legend: 22.0 * scale,
            caption: 21.0 * scale,
        }
    }

    /// `v` pixels at 1600 x 1000, scaled (at least 1).
    pub fn px(&self, v: impl Into<f64>) -> u32 {
        (v.into() * self.scale).round().max(1.0) as u32
    }
}

/// The sans-serif (DejaVu Sans) text style at `size` px.
pub(crate) fn font(size: f64, bold: bool) -> TextStyle<'static> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    FontDesc::new(FontFamily::SansSerif, size, style).color(&INK)
}

/// The tick values plotters will label for `range` with at most `n` labels.
pub(crate) fn ticks(range: (f64, f64), n: usize) -> Vec<f64> {
    RangedCoordf64::from(range.0..range.1).key_points(n)
}

/// Formats tick labels with the decimals the tick step needs, the same for
/// every tick of an axis ("0.0 0.5 1.0", never "0.30000000000000004").
#[derive(Clone, Copy, Debug)]
pub(crate) struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// The format for the ticks of `range` with at most `n` labels.
    pub fn new(range: (f64, f64), n: usize) -> Self {
        let t = ticks(range, n);
        let step = match t.as_slice() {
            [a, b, ..] => (b - a).abs(),
            _ => (range.1 - range.0).abs() / n.max(1) as f64,
        };
        let big = range.0.abs().max(range.1.abs());
        if big >= 1e6 || (step > 0.0 && step < 1e-4) {
            return TickFormat {
                decimals: 2,
                scientific: true,
            };
        }
        let mut decimals = 0;
        if step > 0.0 && step.is_finite() {
            while decimals < 6 {
                let scaled = step * 10f64.powi(decimals as i32);
                if (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0) {
                    break;
                }
                decimals += 1;
            }
        }
        TickFormat {
            decimals,
            scientific: false,
        }
    }

    /// The label for tick value `v`.
    pub fn format(&self, v: f64) -> String {
        if self.scientific {
            return format!("{:.*e}", self.decimals, v);
        }
        let half_ulp = 0.5 * 10f64.powi(-(self.decimals as i32));
        let v = if v.abs() < half_ulp { 0.0 } else { v };
        format!("{:.*}", self.decimals, v)
    }
}

/// Formats a value for annotation with about 3 significant digits.
pub(crate) fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".to_owned();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = if a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).max(0) as usize
    };
    format!("{v:.decimals$}")
}

/// A data range (min, max), `None` when there is no finite value.
pub(crate) type Bounds = Option<(f64, f64)>;

/// Min and max of the finite values in `values`, if any.
pub(crate) fn finite_bounds(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Merges two optional bounds.
pub(crate) fn union(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Largest magnitude an axis may reach; values beyond it are drawn off
/// the chart rather than turning the axis into nonsense.
const AXIS_LIMIT: f64 = 1e100;

/// `bounds` clamped to `AXIS_LIMIT`, if their span is wide enough to
/// make ticks of (plotters' tick search never ends on a span of a few ulps).
pub(crate) fn usable(bounds: Bounds) -> Bounds {
    let (lo, hi) = bounds?;
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let span = hi - lo;
    (span > lo.abs().max(hi.abs()) * 1e-9 && span > 1e-200).then_some((lo, hi))
}

/// Widens `bounds` by `frac` of its span on each side; an empty,
/// zero-width or unusable range becomes a sensible non-empty one.
pub(crate) fn padded(bounds: Bounds, frac: f64) -> (f64, f64) {
    if let Some((lo, hi)) = usable(bounds) {
        let pad = (hi - lo) * frac;
        return (lo - pad, hi + pad);
    }
    match bounds {
        None => (0.0, 1.0),
        Some((lo, hi)) => {
            let c = ((lo + hi) / 2.0).clamp(-AXIS_LIMIT, AXIS_LIMIT);
            let c = if c.is_finite() { c } else { 0.0 };
            let pad = if c.abs() < 1e-200 { 1.0 } else { c.abs() * 0.1 };
            (c - pad, c + pad)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_share_decimals() {
        let f = TickFormat::new((0.0, 1.0), 10);
        assert_eq!(f.format(0.30000000000000004), "0.3");
        assert_eq!(f.format(-1e-17), "0.0");
        let f = TickFormat::new((0.0, 3600.0), 10);
        assert_eq!(f.format(1000.0), "1000");
        let f = TickFormat::new((0.0, 2.0e7), 5);
        assert!(f.format(1.0e7).contains('e'));
    }

    #[test]
    fn values_get_three_significant_digits() {
        assert_eq!(format_value(0.012345), "0.0123");
        assert_eq!(format_value(123.45), "123");
        assert_eq!(format_value(1.5), "1.50");
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(f64::NAN), "n/a");
        assert_eq!(format_value(-2.0e-5), "-2.00e-5");
    }

    #[test]
    fn padded_ranges_are_never_empty() {
        assert_eq!(padded(None, 0.05), (0.0, 1.0));
        assert_eq!(padded(Some((0.0, 0.0)), 0.05), (-1.0, 1.0));
        assert_eq!(padded(Some((0.0, 10.0)), 0.1), (-1.0, 11.0));
        // A span of one ulp cannot be ticked: treated as a single value.
        assert_eq!(padded(Some((1.0, 1.0 + f64::EPSILON)), 0.05), (0.9, 1.1));
        let (lo, hi) = padded(Some((-f64::MAX, f64::MAX)), 0.05);
        assert!(lo.is_finite() && hi.is_finite() && hi > lo);
    }
}
