//! Minimum execution times of rest-to-rest moves under per-joint velocity and
//! acceleration limits (report Section 2.2): the cubic's velocity and
//! acceleration bounds, and for comparison the quintic and the trapezoidal
//! (LSPB) profile. Angles rad, rates rad/s, rad/s^2, times s.

use serde::Serialize;

use crate::model::{JointVector, N_JOINTS};

/// Which limit decides a minimum time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Bound {
    /// The velocity limit.
    Velocity,
    /// The acceleration limit.
    Acceleration,
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Bound::Velocity => "velocity",
            Bound::Acceleration => "acceleration",
        })
    }
}

/// One joint's minimum times for a rest-to-rest cubic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointMinTime {
    /// Joint displacement, rad.
    pub dq: f64,
    /// 1.5 |dq| / qd_max, s: the cubic's peak velocity 1.5 dq / t_f at t_f/2.
    pub tf_vel: f64,
    /// sqrt(6 |dq| / qdd_max), s: its peak acceleration 6 dq / t_f^2 at the ends.
    pub tf_acc: f64,
    /// The larger of the two.
    pub tf: f64,
    /// Which bound is larger.
    pub binding: Bound,
}

/// Minimum time of a synchronised multi-joint move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinTime {
    /// Per joint.
    pub joints: [JointMinTime; N_JOINTS],
    /// The maximum over joints, s.
    pub tf_min: f64,
    /// The joint (0-based) that sets it.
    pub binding_joint: usize,
    /// Its binding bound.
    pub binding: Bound,
    /// Margin applied (0.05 = 5 %).
    pub margin: f64,
    /// tf_min (1 + margin), s.
    pub tf: f64,
}

/// Cubic rest-to-rest minimum times for displacement `dq_rad` under the
/// limits, with a relative `margin` (the report's 5 % is 0.05).
pub fn cubic_min_time(
    dq_rad: &JointVector,
    qd_max: &JointVector,
    qdd_max: &JointVector,
    margin: f64,
) -> MinTime {
    let joints: [JointMinTime; N_JOINTS] = std::array::from_fn(|i| {
        let dq = dq_rad[i];
        let tf_vel = 1.5 * dq.abs() / qd_max[i];
        let tf_acc = (6.0 * dq.abs() / qdd_max[i]).sqrt();
        let binding = if tf_acc >= tf_vel {
            Bound::Acceleration
        } else {
            Bound::Velocity
        };
        JointMinTime {
            dq,
            tf_vel,
            tf_acc,
            tf: tf_vel.max(tf_acc),
            binding,
        }
    });
    let binding_joint =
        (0..N_JOINTS).fold(0, |b, i| if joints[i].tf > joints[b].tf { i } else { b });
    let tf_min = joints[binding_joint].tf;
    MinTime {
        joints,
        tf_min,
        binding_joint,
        binding: joints[binding_joint].binding,
        margin,
        tf: tf_min * (1.0 + margin),
    }
}

/// Quintic rest-to-rest (zero end accelerations) minimum time for one joint:
/// peak velocity 15/8 dq/t_f, peak acceleration 10/sqrt(3) dq/t_f^2.
pub fn quintic_min_time(dq_rad: f64, qd_max: f64, qdd_max: f64) -> f64 {
    let tv = 1.875 * dq_rad.abs() / qd_max;
    let ta = (10.0 / 3f64.sqrt() * dq_rad.abs() / qdd_max).sqrt();
    tv.max(ta)
}

/// Trapezoidal (LSPB, bang-coast-bang) minimum time for one joint: the
/// triangle 2 sqrt(|dq|/qdd_max) when the velocity limit is not reached,
/// else |dq|/qd_max + qd_max/qdd_max.
pub fn trapezoid_min_time(dq_rad: f64, qd_max: f64, qdd_max: f64) -> f64 {
    let d = dq_rad.abs();
    if d * qdd_max <= qd_max * qd_max {
        2.0 * (d / qdd_max).sqrt()
    } else {
        d / qd_max + qd_max / qdd_max
    }
}
