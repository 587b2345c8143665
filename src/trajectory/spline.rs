//! Cubic polynomial segments and multi-segment via-point splines (report
//! Section 2.1). Positions rad, times s.

use serde::Serialize;

use crate::model::{JointVector, N_JOINTS};

/// q(t) = a1 + a2 (t - t0) + a3 (t - t0)^2 + a4 (t - t0)^3 on [t0, t1], with
/// the report's coefficient names (Eqs. 2.1.1-2.1.10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cubic {
    /// Segment start time, s.
    pub t0: f64,
    /// Segment end time, s.
    pub t1: f64,
    /// Coefficients a1..a4 (rad, rad/s, rad/s^2, rad/s^3).
    pub a: [f64; 4],
}

impl Cubic {
    /// The cubic from (q0, v0) at t0 to (q1, v1) at t1 (t1 > t0).
    pub fn new(t0: f64, t1: f64, q0: f64, q1: f64, v0: f64, v1: f64) -> Self {
        let h = t1 - t0;
        let dq = q1 - q0;
        let a3 = 3.0 * dq / (h * h) - 2.0 * v0 / h - v1 / h;
        let a4 = -2.0 * dq / (h * h * h) + (v0 + v1) / (h * h);
        Cubic {
            t0,
            t1,
            a: [q0, v0, a3, a4],
        }
    }

    /// Position, velocity and acceleration at time t (extrapolates outside
    /// [t0, t1]; [`ViaSpline`] clamps).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let s = t - self.t0;
        let [a1, a2, a3, a4] = self.a;
        (
            a1 + s * (a2 + s * (a3 + s * a4)),
            a2 + s * (2.0 * a3 + 3.0 * a4 * s),
            2.0 * a3 + 6.0 * a4 * s,
        )
    }
}

/// The report's heuristic via velocity: the mean of the adjacent segments'
/// slopes when they have the same sign, else zero.
pub fn heuristic_via_velocity(slope_in: f64, slope_out: f64) -> f64 {
    if slope_in * slope_out > 0.0 {
        0.5 * (slope_in + slope_out)
    } else {
        0.0
    }
}

/// A joint-space spline through via points at given times: one cubic per
/// joint and segment, at rest at both ends, via velocities by
/// [`heuristic_via_velocity`]. The knot times themselves belong to the
/// segments (so the acceleration at t0 is the cubic's); before the first
/// time it holds the first point, after the last it holds the last.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViaSpline {
    /// Knot times, s, strictly increasing.
    pub times: Vec<f64>,
    /// Knot positions, rad.
    pub points: Vec<[f64; N_JOINTS]>,
    /// segments[k][j]: the cubic of joint j between knots k and k+1.
    pub segments: Vec<[Cubic; N_JOINTS]>,
}

impl ViaSpline {
    /// Builds the spline. `times` must be strictly increasing and as long as
    /// `points` (at least two); the caller (scenario validation) checks that.
    pub fn new(times: &[f64], points: &[JointVector]) -> Self {
        let n = times.len().min(points.len());
        let mut vel = vec![JointVector::zeros(); n];
        for k in 1..n.saturating_sub(1) {
            for j in 0..N_JOINTS {
                let s_in = (points[k][j] - points[k - 1][j]) / (times[k] - times[k - 1]);
                let s_out = (points[k + 1][j] - points[k][j]) / (times[k + 1] - times[k]);
                vel[k][j] = heuristic_via_velocity(s_in, s_out);
            }
        }
        let segments = (0..n.saturating_sub(1))
            .map(|k| {
                std::array::from_fn(|j| {
                    Cubic::new(
                        times[k],
                        times[k + 1],
                        points[k][j],
                        points[k + 1][j],
                        vel[k][j],
                        vel[k + 1][j],
                    )
                })
            })
            .collect();
        ViaSpline {
            times: times[..n].to_vec(),
            points: points[..n].iter().map(|p| [p[0], p[1], p[2]]).collect(),
            segments,
        }
    }

    /// The rest-to-rest cubic from `q0` at t = 0 to `q1` at `tf`.
    pub fn rest_to_rest(q0: &JointVector, q1: &JointVector, tf: f64) -> Self {
        Self::new(&[0.0, tf], &[*q0, *q1])
    }

    /// End time, s.
    pub fn end_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Desired (q, qdot, qddot) at time t, rad, rad/s, rad/s^2.
    pub fn eval(&self, t: f64) -> (JointVector, JointVector, JointVector) {
        let (mut q, mut qd, mut qdd) = (
            JointVector::zeros(),
            JointVector::zeros(),
            JointVector::zeros(),
        );
        let Some(first) = self.points.first() else {
            return (q, qd, qdd);
        };
        if self.segments.is_empty() || t < self.times[0] {
            return (JointVector::from(*first), qd, qdd);
        }
        if t > self.end_time() {
            let last = self.points.last().copied().unwrap_or(*first);
            return (JointVector::from(last), qd, qdd);
        }
        let k = self
            .times
            .partition_point(|&tk| tk <= t)
            .saturating_sub(1)
            .min(self.segments.len() - 1);
        for j in 0..N_JOINTS {
            (q[j], qd[j], qdd[j]) = self.segments[k][j].eval(t);
        }
        (q, qd, qdd)
    }
}
