//! Limit monitoring: for one joint and one kind of limit (position range,
//! velocity, acceleration, commanded torque), the samples outside it, the
//! intervals they form, their total duration, the first time and the peak.

use serde::Serialize;

/// What is limited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitKind {
    /// Joint range, rad.
    Position,
    /// |qdot|, rad/s.
    Velocity,
    /// |qddot|, rad/s^2.
    Acceleration,
    /// |commanded torque|, N m.
    Torque,
}

/// Intervals kept per violation entry (all are counted).
pub const MAX_INTERVALS: usize = 1000;

/// Watches one signal against [lo, hi].
#[derive(Debug, Clone)]
pub struct LimitMonitor {
    joint: String,
    kind: LimitKind,
    lo: f64,
    hi: f64,
    samples: u64,
    intervals: Vec<[f64; 2]>,
    n_intervals: u64,
    open_since: Option<f64>,
    last_t: f64,
    duration: f64,
    peak: f64,
    peak_excess: f64,
    t_peak: f64,
    first: Option<f64>,
    max_abs: f64,
}

/// One joint's violations of one limit (times s, values in the kind's unit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// Joint name.
    pub joint: String,
    /// What was exceeded.
    pub kind: LimitKind,
    /// The bound crossed at the peak (for position: the range end).
    pub limit: f64,
    /// The value farthest outside.
    pub peak: f64,
    /// |peak| / |limit|.
    pub peak_ratio: f64,
    /// When the peak happened.
    pub t_peak: f64,
    /// Samples outside.
    pub samples: u64,
    /// Total time outside, s.
    pub duration_s: f64,
    /// Number of intervals.
    pub n_intervals: u64,
    /// The intervals [t0, t1] (the first [`MAX_INTERVALS`]).
    pub intervals: Vec<[f64; 2]>,
    /// Start of the first interval.
    pub first_s: f64,
}

impl LimitMonitor {
    /// A monitor of |v| <= limit.
    pub fn symmetric(joint: &str, kind: LimitKind, limit: f64) -> Self {
        Self::range(joint, kind, -limit.abs(), limit.abs())
    }

    /// A monitor of lo <= v <= hi.
    pub fn range(joint: &str, kind: LimitKind, lo: f64, hi: f64) -> Self {
        LimitMonitor {
            joint: joint.to_string(),
            kind,
            lo,
            hi,
            samples: 0,
            intervals: Vec::new(),
            n_intervals: 0,
            open_since: None,
            last_t: f64::NAN,
            duration: 0.0,
            peak: f64::NAN,
            peak_excess: 0.0,
            t_peak: f64::NAN,
            first: None,
            max_abs: 0.0,
        }
    }

    /// (joint, kind, max |v|, the limit) for the peak table; for position
    /// the limit is max(|lo|, |hi|).
    pub fn summary(&self) -> (String, LimitKind, f64, f64) {
        (
            self.joint.clone(),
            self.kind,
            self.max_abs,
            self.hi.abs().max(self.lo.abs()),
        )
    }

    /// Largest |v| seen (for peak-share tables).
    pub fn max_abs(&self) -> f64 {
        self.max_abs
    }

    /// Adds v at time t (s). Non-finite values are ignored (counted elsewhere).
    pub fn push(&mut self, t: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.max_abs = self.max_abs.max(v.abs());
        let excess = if v > self.hi {
            v - self.hi
        } else if v < self.lo {
            self.lo - v
        } else {
            0.0
        };
        if excess > 0.0 {
            self.samples += 1;
            if self.open_since.is_none() {
                self.open_since = Some(t);
                self.first.get_or_insert(t);
            }
            if excess > self.peak_excess {
                self.peak_excess = excess;
                self.peak = v;
                self.t_peak = t;
            }
        } else if let Some(t0) = self.open_since.take() {
            self.close(t0, t);
        }
        self.last_t = t;
    }

    fn close(&mut self, t0: f64, t1: f64) {
        self.n_intervals += 1;
        self.duration += t1 - t0;
        if self.intervals.len() < MAX_INTERVALS {
            self.intervals.push([t0, t1]);
        }
    }

    /// The violation, if there was any.
    pub fn finish(mut self) -> Option<Violation> {
        if let Some(t0) = self.open_since.take() {
            let t1 = self.last_t;
            self.close(t0, t1);
        }
        if self.samples == 0 {
            return None;
        }
        let limit = if self.peak > self.hi {
            self.hi
        } else {
            self.lo
        };
        Some(Violation {
            joint: self.joint,
            kind: self.kind,
            limit,
            peak: self.peak,
            peak_ratio: if limit != 0.0 {
                (self.peak / limit).abs()
            } else {
                f64::INFINITY
            },
            t_peak: self.t_peak,
            samples: self.samples,
            duration_s: self.duration,
            n_intervals: self.n_intervals,
            intervals: self.intervals,
            first_s: self.first.unwrap_or(f64::NAN),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_crossings_are_counted_in_closed_form() {
        // 1.5 sin(2 pi t) against |v| <= 1 over 10 s at 1 kHz: 20 intervals,
        // each 2 (1/2 - asin(1/1.5)/pi) / 2 s long.
        let mut m = LimitMonitor::symmetric("j", LimitKind::Velocity, 1.0);
        for i in 0..=10_000 {
            let t = i as f64 * 1e-3;
            m.push(t, 1.5 * (std::f64::consts::TAU * t).sin());
        }
        let v = m.finish().unwrap();
        assert_eq!(v.n_intervals, 20);
        let each = 0.5 - (1.0f64 / 1.5).asin() / std::f64::consts::PI;
        assert!(
            (v.duration_s - 20.0 * each).abs() < 20.0 * 2e-3,
            "{}",
            v.duration_s
        );
        assert!((v.peak.abs() - 1.5).abs() < 1e-6 && (v.peak_ratio - 1.5).abs() < 1e-6);
        assert!((v.first_s - (1.0f64 / 1.5).asin() / std::f64::consts::TAU).abs() < 1.5e-3);
    }

    #[test]
    fn range_reports_the_bound_crossed() {
        let mut m = LimitMonitor::range("j", LimitKind::Position, -1.0, 2.0);
        for (t, v) in [(0.0, 0.0), (1.0, -1.5), (2.0, 0.0), (3.0, 2.2), (4.0, 0.0)] {
            m.push(t, v);
        }
        let v = m.finish().unwrap();
        assert_eq!(
            (v.limit, v.peak, v.n_intervals, v.samples),
            (-1.0, -1.5, 2, 2)
        );
        assert_eq!(v.intervals, vec![[1.0, 2.0], [3.0, 4.0]]);
    }
}
