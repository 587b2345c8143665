//! Time series of a run for plotting, kept bounded however long the log:
//! each signal is stored raw while it is short and, past
//! [`RAW_LIMIT_FACTOR`] x `columns` samples, as the first, min, max and last
//! sample of each of `columns` time bins (so every peak survives, as the
//! figures need), and x-y paths are thinned to at most [`PATH_POINTS`].
//! No I/O: `runlog` fills a [`RunData`] from a log.

use std::collections::BTreeMap;

use serde::Serialize;

/// Samples kept raw up to this many times the bin count.
pub const RAW_LIMIT_FACTOR: usize = 4;

/// Most points kept for an x-y path.
pub const PATH_POINTS: usize = 20_000;

/// A plottable signal: times s, values in the signal's unit.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Signal {
    /// Times, s, non-decreasing.
    pub t: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Bin {
    first: (f64, f64),
    min: (f64, f64),
    max: (f64, f64),
    last: (f64, f64),
}

/// Builds a [`Signal`] from a stream of samples over a known time range.
#[derive(Debug, Clone)]
pub struct SignalBuilder {
    t0: f64,
    t1: f64,
    columns: usize,
    raw: Signal,
    bins: Option<Vec<Option<Bin>>>,
}

impl SignalBuilder {
    /// A builder for samples in [t0, t1] s, to be drawn `columns` wide.
    pub fn new(t0: f64, t1: f64, columns: usize) -> Self {
        SignalBuilder {
            t0,
            t1: if t1 > t0 { t1 } else { t0 + 1.0 },
            columns: columns.max(1),
            raw: Signal::default(),
            bins: None,
        }
    }

    /// Adds a sample (NaN values are kept: the plot breaks the line there).
    pub fn push(&mut self, t: f64, y: f64) {
        match &mut self.bins {
            None => {
                self.raw.t.push(t);
                self.raw.y.push(y);
                if self.raw.t.len() > RAW_LIMIT_FACTOR * self.columns {
                    let raw = std::mem::take(&mut self.raw);
                    self.bins = Some(vec![None; self.columns]);
                    for (t, y) in raw.t.into_iter().zip(raw.y) {
                        self.bin(t, y);
                    }
                }
            }
            Some(_) => self.bin(t, y),
        }
    }

    fn bin(&mut self, t: f64, y: f64) {
        let Some(bins) = &mut self.bins else { return };
        let k = (((t - self.t0) / (self.t1 - self.t0)) * self.columns as f64).floor();
        let k = if k.is_finite() {
            (k.max(0.0) as usize).min(self.columns - 1)
        } else {
            0
        };
        let b = &mut bins[k];
        match b {
            None => {
                *b = Some(Bin {
                    first: (t, y),
                    min: (t, y),
                    max: (t, y),
                    last: (t, y),
                })
            }
            Some(b) => {
                if y < b.min.1 || b.min.1.is_nan() {
                    b.min = (t, y);
                }
                if y > b.max.1 || b.max.1.is_nan() {
                    b.max = (t, y);
                }
                b.last = (t, y);
            }
        }
    }

    /// The signal: raw, or per bin its first, min, max and last samples in
    /// time order.
    pub fn finish(self) -> Signal {
        let Some(bins) = self.bins else {
            return self.raw;
        };
        let mut s = Signal::default();
        for b in bins.into_iter().flatten() {
            let mut pts = [b.first, b.min, b.max, b.last];
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut prev_t = f64::NAN;
            for (t, y) in pts {
                if t != prev_t {
                    s.t.push(t);
                    s.y.push(y);
                    prev_t = t;
                }
            }
        }
        s
    }
}

/// An x-y path thinned to at most [`PATH_POINTS`] by keeping every k-th point.
#[derive(Debug, Clone)]
pub struct PathBuilder {
    every: u64,
    n: u64,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
}

impl PathBuilder {
    /// A path expected to receive about `expected` points.
    pub fn new(expected: u64) -> Self {
        PathBuilder {
            every: expected.div_ceil(PATH_POINTS as u64).max(1),
            n: 0,
            x: Vec::new(),
            y: Vec::new(),
        }
    }

    /// Adds a point.
    pub fn push(&mut self, x: f64, y: f64) {
        if self.n % self.every == 0 {
            self.x.push(x);
            self.y.push(y);
        }
        self.n += 1;
    }
}

/// Everything the figures of one run need, read from its log.
#[derive(Debug, Clone, Default)]
pub struct RunData {
    /// Run name (pumalab scenario name, or the file stem).
    pub name: String,
    /// The `pumalab` metadata record (empty for foreign logs).
    pub parameters: BTreeMap<String, String>,
    /// The model, when the log carries one.
    pub model: Option<pumalab::model::Model>,
    /// The scenario as recorded, when the log carries one.
    pub scenario: Option<pumalab::scenario::Scenario>,
    /// Joint names.
    pub joints: Vec<String>,
    /// The limits the analysis used, per joint (rad, rad/s, rad/s^2, N m;
    /// ±inf: none for that joint): those of `runlog`'s one precedence
    /// (flag, then pumalab metadata, then the URDF), so that the figures
    /// draw exactly the limits `analyze` checked.
    pub limits: crate::metrics::Limits,
    /// Signals by name: per joint j (1-based) `q{j}`, `qd{j}`, `qdd{j}`,
    /// `tau{j}` (applied), `q_d{j}`, `qd_d{j}`, `qdd_d{j}`, `tau_cmd{j}`;
    /// operational `x`, `y`, `alpha`, `x_d`, `y_d`, `alpha_d`, `xd_d`, `yd_d`,
    /// errors `e_x`, `e_y`, `e_alpha` (desired - actual, at equal stamps),
    /// for circle runs `beta_d` (rad) and `betadot_d` (rad/s), and with
    /// singularity measures `manipulability` and `sigma_min`.
    pub signals: BTreeMap<String, Signal>,
    /// Actual x-y path of the tool (m).
    pub path: Option<(Vec<f64>, Vec<f64>)>,
    /// Desired x-y path of the tool (m).
    pub path_desired: Option<(Vec<f64>, Vec<f64>)>,
    /// Tool path FK(q) of a URDF chain, for logs without pose topics:
    /// x, y, z in the chain's root frame (m), thinned.
    pub tool_path: Option<[Vec<f64>; 3]>,
    /// Desired tool path FK(q_d), likewise.
    pub tool_path_desired: Option<[Vec<f64>; 3]>,
    /// Duration of the log, s.
    pub duration_s: f64,
}

impl RunData {
    /// A signal by name.
    pub fn signal(&self, name: &str) -> Option<&Signal> {
        self.signals.get(name).filter(|s| !s.t.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_signals_stay_raw_and_long_ones_keep_their_peaks() {
        let mut b = SignalBuilder::new(0.0, 1.0, 100);
        for i in 0..300 {
            b.push(i as f64 / 300.0, i as f64);
        }
        assert_eq!(b.finish().t.len(), 300);
        let n = 3_600_000;
        let mut b = SignalBuilder::new(0.0, 3600.0, 1500);
        for i in 0..n {
            let t = i as f64 * 1e-3;
            b.push(
                t,
                if i == 1_234_567 {
                    99.0
                } else {
                    (t * 0.1).sin()
                },
            );
        }
        let s = b.finish();
        assert!(s.t.len() <= 4 * 1500);
        assert!(s.y.contains(&99.0));
        assert!(s.t.windows(2).all(|w| w[0] <= w[1]));
    }
}
