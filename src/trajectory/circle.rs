//! The operational-space circle of Section 3 in the display frame (y up) and
//! its timing law beta(t): constant rate (proj2) or parabolic blends (proj3).
//! Positions m, angles rad, times s.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kinematics::OpVector;

/// Sense of travel in the display frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Counter-clockwise (positive beta).
    Anticlockwise,
    /// Clockwise.
    Clockwise,
}

impl Direction {
    fn sign(self) -> f64 {
        match self {
            Direction::Anticlockwise => 1.0,
            Direction::Clockwise => -1.0,
        }
    }
}

/// beta(t), the angle travelled along the circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TimingLaw {
    /// beta = rate t on [0, total/rate], then hold.
    Constant {
        /// rad/s.
        rate: f64,
        /// Total angle, rad.
        total: f64,
    },
    /// Accelerate at beta_dd_max for t_b, cruise, decelerate; ends at t_f.
    ParabolicBlend {
        /// Total angle, rad.
        total: f64,
        /// rad/s^2.
        beta_dd_max: f64,
        /// s.
        tf: f64,
        /// Blend time, s (from [`blend_time`]).
        tb: f64,
    },
}

/// The shortest t_f of a parabolic-blend law: two blends and no cruise,
/// t_f,min = sqrt(4 total / beta_dd_max).
pub fn blend_min_time(total: f64, beta_dd_max: f64) -> f64 {
    (4.0 * total.abs() / beta_dd_max).sqrt()
}

/// Blend time for a given t_f: t_b = (t_f - sqrt(t_f^2 - 4 total/beta_dd_max)) / 2
/// (the report's printed formula drops the 4; see ERRATA). Fails below
/// t_f,min, naming both.
pub fn blend_time(total: f64, beta_dd_max: f64, tf: f64) -> Result<f64> {
    let disc = tf * tf - 4.0 * total.abs() / beta_dd_max;
    if !(disc >= 0.0) || !(beta_dd_max > 0.0) {
        return Err(Error::invalid(
            "trajectory",
            "trajectory.tf",
            format!("t_f = {tf} s is below the blend law's minimum t_f,min = sqrt(4 beta_total / beta_dd_max) = {:.4} s", blend_min_time(total, beta_dd_max)),
        ));
    }
    Ok((tf - disc.sqrt()) / 2.0)
}

impl TimingLaw {
    /// (beta, betadot, betaddot) at t.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            TimingLaw::Constant { rate, total } => {
                // Moving on [0, t_end] (the report's proj2 starts at full
                // rate from rest: the torque spike it discusses), held after.
                let t_end = total / rate;
                if t < 0.0 {
                    (0.0, 0.0, 0.0)
                } else if t <= t_end {
                    (rate * t, rate, 0.0)
                } else {
                    (total, 0.0, 0.0)
                }
            }
            TimingLaw::ParabolicBlend {
                total,
                beta_dd_max: a,
                tf,
                tb,
            } => {
                let cruise = a * tb;
                if t <= 0.0 {
                    (0.0, 0.0, 0.0)
                } else if t < tb {
                    (0.5 * a * t * t, a * t, a)
                } else if t < tf - tb {
                    (0.5 * a * tb * tb + cruise * (t - tb), cruise, 0.0)
                } else if t < tf {
                    let s = tf - t;
                    (total - 0.5 * a * s * s, a * s, -a)
                } else {
                    (total, 0.0, 0.0)
                }
            }
        }
    }

    /// Time at which the law ends, s.
    pub fn end_time(&self) -> f64 {
        match *self {
            TimingLaw::Constant { rate, total } => total / rate,
            TimingLaw::ParabolicBlend { tf, .. } => tf,
        }
    }
}

/// A circle in the display frame with the tool angle held.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CirclePath {
    /// Centre (x, y), display frame, m.
    pub centre: Vector2<f64>,
    /// Radius, m.
    pub radius: f64,
    /// Angle of the start point from the centre, rad (0: start at centre + (r, 0)).
    pub start_angle: f64,
    /// Sense of travel.
    pub direction: Direction,
    /// Tool angle alpha held along the path, display frame, rad.
    pub alpha: f64,
    /// beta(t).
    pub timing: TimingLaw,
}

impl CirclePath {
    /// Desired (x_d, xdot_d, xddot_d) at t, display frame: (x, y, alpha).
    pub fn eval(&self, t: f64) -> (OpVector, OpVector, OpVector) {
        let (b, bd, bdd) = self.timing.eval(t);
        let s = self.direction.sign();
        let th = self.start_angle + s * b;
        let (sn, cs) = th.sin_cos();
        let r = self.radius;
        let p = OpVector::new(self.centre.x + r * cs, self.centre.y + r * sn, self.alpha);
        let v = OpVector::new(-r * sn * s * bd, r * cs * s * bd, 0.0);
        let a = OpVector::new(
            r * (-sn * s * bdd - cs * bd * bd),
            r * (cs * s * bdd - sn * bd * bd),
            0.0,
        );
        (p, v, a)
    }

    /// Points along the whole circle, display frame (for reach checks and plots).
    pub fn sample_points(&self, n: usize) -> impl Iterator<Item = OpVector> + '_ {
        (0..n).map(move |k| {
            let th = self.start_angle + std::f64::consts::TAU * k as f64 / n as f64;
            OpVector::new(
                self.centre.x + self.radius * th.cos(),
                self.centre.y + self.radius * th.sin(),
                self.alpha,
            )
        })
    }
}
