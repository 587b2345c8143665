//! The shared look of all figures: colour palette, font sizes scaled to the
//! canvas, tick formatting and axis ranges.
//!
//! Layout (titles, legends, captions, axes) lives in `layout`; this module
//! holds only the constants and pure helpers it and the figure kinds use.

use plotters::prelude::*;

use super::plot::SeriesStyle;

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

/// `c` darkened towards black: a dashed reference drawn on top of a solid
/// line of the same palette colour stays visible where the two coincide.
pub(crate) fn darker(c: RGBColor) -> RGBColor {
    let f = |v: u8| (f64::from(v) * 0.55).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// The colours series are drawn in, given each one's style and palette
/// index: the palette colour, darkened (see [`darker`]) for a dashed
/// series that shares its index with a solid one.
pub(crate) fn series_colors(series: &[(SeriesStyle, usize)]) -> Vec<RGBColor> {
    series
        .iter()
        .map(|&(style, i)| {
            let shared = style == SeriesStyle::Dashed
                && series.iter().any(|&(s, j)| {
                    s == SeriesStyle::Solid && j % PALETTE.len() == i % PALETTE.len()
                });
            if shared {
                darker(color(i))
            } else {
                color(i)
            }
        })
        .collect()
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

/// Tick values for `range`: every multiple of a "nice" step (1, 2 or 5
/// times a power of ten, 2.5 on short axes) inside it, at most about `n` of them and never
/// fewer than 3, whatever the span (a span too small to tick gives its
/// single start value).
pub(crate) fn ticks(range: (f64, f64), n: usize) -> Vec<f64> {
    tick_step(range, n)
        .map(|(step, k0, k1)| (k0..=k1).map(|k| step.value(k)).collect())
        .unwrap_or_else(|| vec![range.0])
}

/// A tick step `m * 10^e`, with the tick value for multiple `k` computed
/// without accumulating rounding errors.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Step {
    m: f64,
    e: i32,
}

impl Step {
    fn size(self) -> f64 {
        self.value(1)
    }

    /// Decimals the mantissa needs beyond the exponent: 1 for 2.5, else 0.
    fn extra(self) -> i32 {
        i32::from(self.m == 2.5)
    }

    fn value(self, k: i64) -> f64 {
        let a = k as f64 * self.m;
        if self.e >= 0 {
            a * 10f64.powi(self.e)
        } else {
            a / 10f64.powi(-self.e)
        }
    }
}

/// The step and the first and last tick multiples for `range` and about
/// `n` ticks (at least 3), or `None` if the range cannot be ticked.
fn tick_step(range: (f64, f64), n: usize) -> Option<(Step, i64, i64)> {
    let (lo, hi) = (range.0.min(range.1), range.0.max(range.1));
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) || span <= lo.abs().max(hi.abs()) * 1e-12 {
        return None;
    }
    let n = n.max(3);
    let count = |s: Step| {
        let size = s.size();
        let k0 = (lo / size - 1e-9).ceil();
        let k1 = (hi / size + 1e-9).floor();
        (k0 as i64, k1 as i64, (k1 - k0 + 1.0).max(0.0) as usize)
    };
    let e0 = (span / n as f64).log10().floor() as i32 - 1;
    let steps = (e0..=e0 + 3).flat_map(|e| [1.0, 2.0, 2.5, 5.0].map(|m| Step { m, e }));
    let candidates: Vec<(Step, i64, i64, usize)> = steps
        .map(|s| {
            let (k0, k1, c) = count(s);
            (s, k0, k1, c)
        })
        .filter(|c| c.3 >= 3)
        .collect();
    // The finest 1, 2 or 5 step within the cap; if every step within it
    // leaves fewer than 3 ticks (a short panel), the one closest to the cap
    // above it, where a 2.5 step counts as one tick more.
    let within = candidates
        .iter()
        .filter(|c| c.3 <= n && c.0.m != 2.5)
        .max_by_key(|c| c.3);
    let over = || {
        candidates
            .iter()
            .min_by_key(|c| c.3 - n + usize::from(c.0.m == 2.5))
    };
    within.or_else(over).map(|&(s, k0, k1, _)| (s, k0, k1))
}

/// How the tick labels of an axis are written: with the decimals the tick
/// step needs, the same for every tick ("0.0 0.5 1.0", never
/// "0.30000000000000004"); in scientific notation ("-2e-5 0 2e-5") when
/// plain decimals would be too long; and relative to an offset, written
/// once as a note ("value = label + 1.5708"), when the ticks differ only
/// in far decimals. Every tick of an axis gets a distinct label.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TickFormat {
    /// Exponent of the tick step.
    step_exp: i32,
    /// Extra mantissa decimals (a 2.5 step).
    extra: i32,
    /// Half the tick step: labels of smaller magnitude are "0".
    half_step: f64,
    scientific: bool,
    /// Subtracted from every tick before it is written.
    offset: f64,
}

impl TickFormat {
    /// The format for the ticks of `range` with at most about `n` labels.
    pub fn new(range: (f64, f64), n: usize) -> Self {
        let Some((step, k0, k1)) = tick_step(range, n) else {
            return TickFormat {
                step_exp: 0,
                extra: 0,
                half_step: 0.0,
                scientific: range.0.abs().max(range.1.abs()) >= 1e6,
                offset: 0.0,
            };
        };
        let size = step.size();
        let big = step.value(k0).abs().max(step.value(k1).abs());
        // Labels that would need more than 5 significant digits to tell
        // neighbours apart are written relative to a tick near the middle.
        let offset = if big / size >= 1e4 {
            step.value((k0 + k1) / 2)
        } else {
            0.0
        };
        let rel_big = (step.value(k0) - offset)
            .abs()
            .max((step.value(k1) - offset).abs());
        let decimals = (step.extra() - step.e).max(0);
        TickFormat {
            step_exp: step.e,
            extra: step.extra(),
            half_step: size / 2.0,
            scientific: rel_big >= 1e6 || decimals > 4,
            offset,
        }
    }

    /// The label for tick value `v`.
    pub fn format(&self, v: f64) -> String {
        let v = v - self.offset;
        let decimals = (self.extra - self.step_exp).max(0) as usize;
        if v.abs() < self.half_step || v == 0.0 {
            return if self.scientific {
                "0".to_owned()
            } else {
                format!("{:.decimals$}", 0.0)
            };
        }
        if self.scientific {
            let exp = (v.abs() * (1.0 + 1e-9)).log10().floor() as i32;
            let decimals = ((exp - self.step_exp).max(0) + self.extra) as usize;
            let mantissa = format!("{:.decimals$}", v / 10f64.powi(exp));
            return format!("{}e{exp}", trim_zeros(&mantissa));
        }
        format!("{v:.decimals$}")
    }

    /// The note that gives the offset the labels are relative to, if any:
    /// "value = label + 1.5708".
    pub fn offset_note(&self) -> Option<String> {
        if self.offset == 0.0 {
            return None;
        }
        let a = self.offset.abs();
        let text = if !(1e-4..1e6).contains(&a) {
            format!("{a:e}")
        } else {
            let decimals = (self.extra - self.step_exp).max(0) as usize;
            trim_zeros(&format!("{a:.decimals$}")).to_owned()
        };
        let sign = if self.offset < 0.0 { '\u{2212}' } else { '+' };
        Some(format!("value = label {sign} {text}"))
    }
}

/// `s` without trailing zeros after its decimal point ("2.50" -> "2.5",
/// "1.0" -> "1").
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The ticks of one axis: positions, their labels and the offset note the
/// labels need, if any.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct AxisTicks {
    /// Tick positions, in axis units (log10 of the value on a log axis).
    pub values: Vec<f64>,
    /// One label per position, all distinct.
    pub labels: Vec<String>,
    /// "value = label + 1.5708" when the labels are relative to an offset.
    pub note: Option<String>,
}

/// Ticks of `range` with about `n` labels (at least 3). On a `log` axis
/// the range is in log10 units and the labels give the values: decades,
/// then 2 and 5 within them, then every digit, when fewer than 3 decades
/// fall in range.
pub(crate) fn axis_ticks(range: (f64, f64), n: usize, log: bool) -> AxisTicks {
    if log {
        if let Some(t) = log_ticks(range, n) {
            return t;
        }
        // Less than a factor of two or so: linear ticks of the values.
        let lin = (10f64.powf(range.0), 10f64.powf(range.1));
        let fmt = TickFormat::new(lin, n);
        let values = ticks(lin, n);
        return AxisTicks {
            labels: values.iter().map(|&v| fmt.format(v)).collect(),
            values: values.iter().map(|v| v.log10()).collect(),
            note: fmt.offset_note(),
        };
    }
    let fmt = TickFormat::new(range, n);
    let values = ticks(range, n);
    AxisTicks {
        labels: values.iter().map(|&v| fmt.format(v)).collect(),
        values,
        note: fmt.offset_note(),
    }
}

/// Decade ticks of a log10 `range`, `None` if fewer than 3 values of the
/// form 1, 2, 5 or any digit times a power of ten fall in it.
fn log_ticks(range: (f64, f64), n: usize) -> Option<AxisTicks> {
    let (lo, hi) = (range.0.min(range.1), range.0.max(range.1));
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 600.0 {
        return None;
    }
    let n = n.max(3);
    let (k0, k1) = (lo.floor() as i32, hi.ceil() as i32);
    for mantissas in [&[1][..], &[1, 2, 5], &[1, 2, 3, 4, 5, 6, 7, 8, 9]] {
        let mut pts: Vec<(i32, i32)> = (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |&m| (m, k)))
            .filter(|&(m, k)| {
                let p = f64::from(m).log10() + f64::from(k);
                p >= lo - 1e-9 && p <= hi + 1e-9
            })
            .collect();
        if pts.len() < 3 {
            continue;
        }
        if mantissas.len() == 1 && pts.len() > n {
            let every = pts.len().div_ceil(n);
            pts = pts.into_iter().step_by(every).collect();
        }
        return Some(AxisTicks {
            values: pts
                .iter()
                .map(|&(m, k)| f64::from(m).log10() + f64::from(k))
                .collect(),
            labels: pts.iter().map(|&(m, k)| power_label(m, k)).collect(),
            note: None,
        });
    }
    None
}

/// `m * 10^k` written plainly ("0.0005", "20") or, far from 1, as "5e-7".
fn power_label(m: i32, k: i32) -> String {
    if (-4..=5).contains(&k) {
        let v = Step {
            m: f64::from(m),
            e: k,
        }
        .value(1);
        format!("{v:.*}", (-k).max(0) as usize)
    } else {
        format!("{m}e{k}")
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
