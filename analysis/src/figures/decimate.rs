//! Reducing long series to what a pixel grid can show, without losing peaks.
//!
//! [`decimate_minmax`] bins a time series into pixel columns and keeps the
//! first, last, minimum and maximum sample of each column, so a one-sample
//! spike in an hour of 1 kHz data still reaches its full height.
//! [`thin_polyline`] drops points of an x-y path that move less than a pixel.
//! Both keep missing samples (NaN or infinite) as line breaks. This module
//! does no drawing.

/// Per-column bookkeeping: sample indices, `usize::MAX` when unset.
#[derive(Clone, Copy)]
struct Column {
    first: usize,
    last: usize,
    min: usize,
    max: usize,
    gap: usize,
}

const UNSET: usize = usize::MAX;

impl Column {
    const EMPTY: Column = Column {
        first: UNSET,
        last: UNSET,
        min: UNSET,
        max: UNSET,
        gap: UNSET,
    };
}

/// Reduces a time series to at most 4 samples per pixel column.
///
/// `t` and `y` are sample times and values (extra elements of the longer
/// slice are ignored); `t_range = (t_min, t_max)` is the visible time span,
/// split into `columns` equal columns (one per pixel of the plot width).
/// For every column the first, minimum, maximum and last finite samples are
/// kept, in their original order, so every peak survives.
///
/// Samples whose `t` is not finite or lies outside `t_range` are dropped.
/// A sample whose `y` is NaN or infinite is missing data: the output holds a
/// NaN at that time so a renderer breaks the line there (at most one such
/// marker per column, consecutive ones collapsed). The output therefore has
/// at most `4 * columns` samples, plus one per column that contains missing
/// samples. Input with no more than `4 * columns` samples in range is
/// returned as is (apart from the filtering above). Output is in time order
/// when the input is; unsorted input comes out sorted by column.
pub fn decimate_minmax(
    t: &[f64],
    y: &[f64],
    t_range: (f64, f64),
    columns: usize,
) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = t_range;
    let n = t.len().min(y.len());
    if columns == 0 || !lo.is_finite() || !hi.is_finite() || hi < lo {
        return (Vec::new(), Vec::new());
    }
    let in_range = |i: usize| t[i].is_finite() && t[i] >= lo && t[i] <= hi;
    let count = (0..n).filter(|&i| in_range(i)).count();
    if count <= 4 * columns {
        let mut out = (Vec::with_capacity(count), Vec::with_capacity(count));
        for i in (0..n).filter(|&i| in_range(i)) {
            let gap = !y[i].is_finite();
            if gap && out.1.last().is_some_and(|v: &f64| v.is_nan()) {
                continue;
            }
            out.0.push(t[i]);
            out.1.push(if gap { f64::NAN } else { y[i] });
        }
        return out;
    }

    let span = hi - lo;
    let scale = if span > 0.0 {
        columns as f64 / span
    } else {
        0.0
    };
    let mut cols = vec![Column::EMPTY; columns];
    for i in (0..n).filter(|&i| in_range(i)) {
        // `as usize` saturates; the min keeps t == hi in the last column.
        let c = (((t[i] - lo) * scale) as usize).min(columns - 1);
        let col = &mut cols[c];
        let v = y[i];
        if !v.is_finite() {
            if col.gap == UNSET {
                col.gap = i;
            }
            continue;
        }
        if col.first == UNSET {
            *col = Column {
                first: i,
                last: i,
                min: i,
                max: i,
                gap: col.gap,
            };
            continue;
        }
        col.last = i;
        if v < y[col.min] {
            col.min = i;
        }
        if v > y[col.max] {
            col.max = i;
        }
    }

    let mut out_t = Vec::with_capacity(4 * columns);
    let mut out_y = Vec::with_capacity(4 * columns);
    for col in &cols {
        let mut idx = [col.first, col.min, col.max, col.last, col.gap];
        idx.sort_unstable();
        let mut prev = UNSET;
        for &i in &idx {
            if i == UNSET || i == prev {
                continue;
            }
            prev = i;
            out_t.push(t[i]);
            out_y.push(if y[i].is_finite() { y[i] } else { f64::NAN });
        }
    }
    (out_t, out_y)
}

/// Thins an x-y path to the points that move at least a pixel.
///
/// `px_x` and `px_y` are the data units one pixel spans along x and y. A
/// point is kept when it is at least one pixel (along x or y) away from the
/// last kept point; the first and last point of every unbroken run are
/// always kept. Points with a non-finite coordinate are missing data and
/// become a single NaN break marker, as in [`decimate_minmax`]. Order is
/// kept. Non-positive or non-finite pixel sizes keep every finite point.
pub fn thin_polyline(x: &[f64], y: &[f64], px_x: f64, px_y: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let valid = |p: f64| p.is_finite() && p > 0.0;
    let (sx, sy) = if valid(px_x) && valid(px_y) {
        (1.0 / px_x, 1.0 / px_y)
    } else {
        (0.0, 0.0)
    };
    let thin = sx > 0.0;
    let mut out = (Vec::new(), Vec::new());
    // Index of the last kept point and of the last point seen in the run.
    let mut kept: Option<usize> = None;
    let mut seen: Option<usize> = None;
    let flush = |out: &mut (Vec<f64>, Vec<f64>), kept: Option<usize>, seen: Option<usize>| {
        if let (Some(k), Some(s)) = (kept, seen) {
            if s != k {
                out.0.push(x[s]);
                out.1.push(y[s]);
            }
        }
    };
    for i in 0..n {
        if !(x[i].is_finite() && y[i].is_finite()) {
            flush(&mut out, kept, seen);
            if out.1.last().is_some_and(|v| !v.is_nan()) {
                out.0.push(f64::NAN);
                out.1.push(f64::NAN);
            }
            kept = None;
            seen = None;
            continue;
        }
        seen = Some(i);
        let keep = match kept {
            None => true,
            Some(k) => {
                !thin || ((x[i] - x[k]) * sx).abs() >= 1.0 || ((y[i] - y[k]) * sy).abs() >= 1.0
            }
        };
        if keep {
            out.0.push(x[i]);
            out.1.push(y[i]);
            kept = Some(i);
        }
    }
    flush(&mut out, kept, seen);
    out
}

/// Splits paired samples into runs of finite points (the pieces of a line
/// between missing samples).
pub(crate) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            run.push((a, b));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One hour at 1 kHz: 3.6 M samples of a small sine.
    fn hour_at_1khz() -> (Vec<f64>, Vec<f64>) {
        let n = 3_600_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| 0.1 * (0.5 * t).sin()).collect();
        (t, y)
    }

    #[test]
    fn single_sample_spike_in_3_6_m_points_survives() {
        let (t, mut y) = hour_at_1khz();
        y[1_234_567] = 5.0;
        y[2_345_678] = -4.0;
        let cols = 1400;
        let (dt, dy) = decimate_minmax(&t, &y, (0.0, 3600.0), cols);
        assert!(
            dy.len() <= 4 * cols,
            "{} samples for {cols} columns",
            dy.len()
        );
        assert!(dt.len() == dy.len());
        assert!(dy.contains(&5.0), "positive spike lost");
        assert!(dy.contains(&-4.0), "negative spike lost");
        assert!(dt.windows(2).all(|w| w[0] < w[1]), "time order lost");
        assert_eq!(dt.first(), Some(&0.0));
        assert_eq!(dt.last(), t.last());
    }

    #[test]
    fn short_series_pass_through() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, -1.0, 2.0, 0.5];
        assert_eq!(
            decimate_minmax(&t, &y, (0.0, 3.0), 10),
            (t.to_vec(), y.to_vec())
        );
    }

    #[test]
    fn missing_samples_become_one_break_per_column() {
        let (t, mut y) = hour_at_1khz();
        for v in &mut y[1000..1500] {
            *v = f64::NAN;
        }
        y[2_000_000] = f64::INFINITY;
        let cols = 1000;
        let (dt, dy) = decimate_minmax(&t, &y, (0.0, 3600.0), cols);
        let breaks = dy.iter().filter(|v| v.is_nan()).count();
        assert_eq!(breaks, 2);
        assert!(dy.len() <= 4 * cols + breaks);
        assert!(dt.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(finite_runs(&dt, &dy).len(), 3);
    }

    #[test]
    fn out_of_range_and_degenerate_inputs() {
        let t = [0.0, 1.0, f64::NAN, 3.0, 4.0];
        let y = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(decimate_minmax(&t, &y, (0.5, 3.5), 1).0, vec![1.0, 3.0]);
        assert!(decimate_minmax(&t, &y, (0.0, 4.0), 0).0.is_empty());
        assert!(decimate_minmax(&t, &y, (4.0, 0.0), 10).0.is_empty());
        assert!(decimate_minmax(&[], &[], (0.0, 1.0), 10).0.is_empty());
        // A zero-length span puts everything in one column.
        let many_t = vec![2.0; 100];
        let many_y: Vec<f64> = (0..100).map(f64::from).collect();
        let (_, dy) = decimate_minmax(&many_t, &many_y, (2.0, 2.0), 3);
        assert_eq!(dy, vec![0.0, 99.0]);
    }

    #[test]
    fn thin_polyline_keeps_spikes_ends_and_breaks() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 1e-4).cos()).collect();
        let mut y: Vec<f64> = (0..n).map(|i| (i as f64 * 1e-4).sin()).collect();
        y[50_000] = 3.0;
        y[70_000] = f64::NAN;
        let (tx, ty) = thin_polyline(&x, &y, 0.01, 0.01);
        assert!(tx.len() < 3_000, "{} points kept", tx.len());
        assert!(ty.contains(&3.0));
        assert_eq!(ty.iter().filter(|v| v.is_nan()).count(), 1);
        assert_eq!(tx[0], x[0]);
        assert_eq!(tx.last(), x.last());
        assert_eq!(ty[ty.len() - 1], y[n - 1]);
        // The point just before the break is kept as a run end.
        assert!(ty.contains(&y[69_999]));
    }
}
