//! Rest-to-rest moves of a joint reference and their minimum execution
//! times: the cubic's velocity and acceleration bounds (pumalab's
//! trajectory module), the quintic and trapezoidal profiles, and a
//! jerk-limited time-optimal profile from `rsruckig` (the Rust port of
//! Ruckig), beside the time the recorded move took.
//!
//! A move starts at the last reference sample where every joint's
//! reference velocity is within `rest_tol` of zero and ends at the next such
//! sample. Angles rad, times s.

use pumalab::trajectory::{cubic_min_time, quintic_min_time, trapezoid_min_time, Bound};
use rsruckig::prelude::*;
use serde::Serialize;

/// One move of the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Move {
    /// Start time (last rest sample), s.
    pub t_start: f64,
    /// End time (first rest sample after motion), s.
    pub t_end: f64,
    /// Reference at the start, rad.
    pub q_start: Vec<f64>,
    /// Reference at the end, rad.
    pub q_end: Vec<f64>,
    /// Peak |qdot_d| per joint during the move.
    pub peak_qd_ref: Vec<f64>,
    /// Peak |qddot_d| per joint.
    pub peak_qdd_ref: Vec<f64>,
    /// Peak |qdot| of the actual per joint.
    pub peak_qd: Vec<f64>,
    /// Peak |qddot| of the actual per joint.
    pub peak_qdd: Vec<f64>,
}

/// Finds moves in a stream of reference samples.
#[derive(Debug, Clone)]
pub struct MoveDetector {
    rest_tol: Vec<f64>,
    last_rest: Option<(f64, Vec<f64>, Vec<f64>)>,
    current: Option<Move>,
    moves: Vec<Move>,
}

impl MoveDetector {
    /// A detector with per-joint rest tolerances on |qdot_d|, rad/s.
    pub fn new(rest_tol: Vec<f64>) -> Self {
        MoveDetector {
            rest_tol,
            last_rest: None,
            current: None,
            moves: Vec::new(),
        }
    }

    /// Adds a reference sample.
    pub fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        let n = self.rest_tol.len();
        if q.len() < n
            || qd.len() < n
            || !q.iter().chain(qd.iter()).take(2 * n).all(|v| v.is_finite())
        {
            return;
        }
        let rest = (0..n).all(|j| qd[j].abs() <= self.rest_tol[j]);
        if rest {
            if let Some(mut m) = self.current.take() {
                m.t_end = t;
                m.q_end = q[..n].to_vec();
                self.moves.push(m);
            }
            let a = (0..n)
                .map(|j| {
                    qdd.get(j)
                        .copied()
                        .filter(|a| a.is_finite())
                        .unwrap_or(0.0)
                        .abs()
                })
                .collect();
            self.last_rest = Some((t, q[..n].to_vec(), a));
            return;
        }
        let m = match (&mut self.current, &self.last_rest) {
            (Some(m), _) => m,
            // The rest sample that starts the move already accelerates.
            (None, Some((t0, q0, a0))) => self.current.insert(Move {
                t_start: *t0,
                t_end: f64::NAN,
                q_start: q0.clone(),
                q_end: Vec::new(),
                peak_qd_ref: vec![0.0; n],
                peak_qdd_ref: a0.clone(),
                peak_qd: vec![0.0; n],
                peak_qdd: vec![0.0; n],
            }),
            // Moving from the first sample: not a rest-to-rest move.
            (None, None) => return,
        };
        for j in 0..n {
            m.peak_qd_ref[j] = m.peak_qd_ref[j].max(qd[j].abs());
            if let Some(a) = qdd.get(j).filter(|a| a.is_finite()) {
                m.peak_qdd_ref[j] = m.peak_qdd_ref[j].max(a.abs());
            }
        }
    }

    /// Adds an actual sample (peaks count while a move is open).
    pub fn actual(&mut self, qd: &[f64], qdd: &[f64]) {
        if let Some(m) = &mut self.current {
            for j in 0..m.peak_qd.len() {
                if let Some(v) = qd.get(j).filter(|v| v.is_finite()) {
                    m.peak_qd[j] = m.peak_qd[j].max(v.abs());
                }
                if let Some(a) = qdd.get(j).filter(|a| a.is_finite()) {
                    m.peak_qdd[j] = m.peak_qdd[j].max(a.abs());
                }
            }
        }
    }

    /// The completed moves (a move still open at the end is dropped).
    pub fn finish(self) -> Vec<Move> {
        self.moves
    }
}

/// One joint of one move in the t_f table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TfRow {
    /// Move number, from 0.
    #[serde(rename = "move")]
    pub move_index: usize,
    /// Move start, s.
    pub t_start: f64,
    /// Move end, s.
    pub t_end: f64,
    /// Joint name.
    pub joint: String,
    /// Displacement, rad.
    pub dq: f64,
    /// Cubic's velocity bound 1.5 |dq| / qd_max, s.
    pub tf_vel: f64,
    /// Cubic's acceleration bound sqrt(6 |dq| / qdd_max), s.
    pub tf_acc: f64,
    /// This joint's binding bound; `None` (JSON null) for a joint that does
    /// not move, whose bounds are both 0.
    pub binding: Option<Bound>,
    /// Whether this joint sets the move's minimum t_f.
    pub binding_joint: bool,
    /// The move's minimum cubic t_f (max over joints), s.
    pub tf_min: f64,
    /// The time the recorded move took, s.
    pub tf_recorded: f64,
    /// tf_recorded / tf_min - 1.
    pub margin: f64,
    /// Minimum time of a quintic under the same limits, s.
    pub tf_quintic: f64,
    /// Minimum time of a trapezoidal (LSPB) profile, s.
    pub tf_trapezoid: f64,
    /// Minimum time of a jerk-limited profile (Ruckig), s; null if it failed.
    pub tf_jerk_limited: Option<f64>,
    /// Peak |qdot| of the actual / qd_max.
    pub peak_qd_share: f64,
    /// Peak |qddot| of the actual / qdd_max.
    pub peak_qdd_share: f64,
    /// Peak |qdot_d| / qd_max.
    pub peak_qd_ref_share: f64,
    /// Peak |qddot_d| / qdd_max.
    pub peak_qdd_ref_share: f64,
}

/// Time-optimal rest-to-rest duration of one joint under velocity,
/// acceleration and jerk limits, from Ruckig.
pub fn jerk_limited_min_time(dq: f64, qd_max: f64, qdd_max: f64, qddd_max: f64) -> Option<f64> {
    if !(dq.is_finite() && qd_max > 0.0 && qdd_max > 0.0 && qddd_max > 0.0) {
        return None;
    }
    if dq == 0.0 {
        return Some(0.0);
    }
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, 1e-3);
    let mut input = InputParameter::new(None);
    input.current_position[0] = 0.0;
    input.target_position[0] = dq;
    input.max_velocity[0] = qd_max;
    input.max_acceleration[0] = qdd_max;
    input.max_jerk[0] = qddd_max;
    let mut traj = Trajectory::new(None);
    otg.calculate(&input, &mut traj).ok()?;
    Some(traj.get_duration())
}

/// The t_f table of `moves` for joints `names` under the limits (per joint).
pub fn tf_table(
    moves: &[Move],
    names: &[String],
    qd_max: &[f64],
    qdd_max: &[f64],
    qddd_max: &[f64],
) -> Vec<TfRow> {
    let n = names.len().min(qd_max.len()).min(qdd_max.len());
    let mut rows = Vec::new();
    for (k, m) in moves.iter().enumerate() {
        // pumalab's cubic_min_time is 3-DOF; the per-joint formulas are its.
        let per_joint: Vec<(f64, f64)> = (0..n)
            .map(|j| {
                let dq = m.q_end[j] - m.q_start[j];
                let mt = cubic_min_time(
                    &nalgebra::Vector3::new(dq, 0.0, 0.0),
                    &nalgebra::Vector3::repeat(qd_max[j]),
                    &nalgebra::Vector3::repeat(qdd_max[j]),
                    0.0,
                );
                (mt.joints[0].tf_vel, mt.joints[0].tf_acc)
            })
            .collect();
        let tf_min = per_joint.iter().fold(0.0f64, |a, (v, c)| a.max(v.max(*c)));
        let binder = (0..n).fold(0, |b, j| {
            if per_joint[j].0.max(per_joint[j].1) > per_joint[b].0.max(per_joint[b].1) {
                j
            } else {
                b
            }
        });
        let tf_rec = m.t_end - m.t_start;
        for j in 0..n {
            let dq = m.q_end[j] - m.q_start[j];
            let (tv, ta) = per_joint[j];
            rows.push(TfRow {
                move_index: k,
                t_start: m.t_start,
                t_end: m.t_end,
                joint: names[j].clone(),
                dq,
                tf_vel: tv,
                tf_acc: ta,
                binding: if dq == 0.0 {
                    None
                } else if ta >= tv {
                    Some(Bound::Acceleration)
                } else {
                    Some(Bound::Velocity)
                },
                binding_joint: j == binder,
                tf_min,
                tf_recorded: tf_rec,
                margin: if tf_min > 0.0 {
                    tf_rec / tf_min - 1.0
                } else {
                    f64::NAN
                },
                tf_quintic: quintic_min_time(dq, qd_max[j], qdd_max[j]),
                tf_trapezoid: trapezoid_min_time(dq, qd_max[j], qdd_max[j]),
                tf_jerk_limited: jerk_limited_min_time(
                    dq,
                    qd_max[j],
                    qdd_max[j],
                    qddd_max.get(j).copied().unwrap_or(f64::NAN),
                ),
                peak_qd_share: m.peak_qd[j] / qd_max[j],
                peak_qdd_share: m.peak_qdd[j] / qdd_max[j],
                peak_qd_ref_share: m.peak_qd_ref[j] / qd_max[j],
                peak_qdd_ref_share: m.peak_qdd_ref[j] / qdd_max[j],
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jerk_limited_time_lies_between_the_trapezoid_and_longer() {
        let (v, a) = (std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_3);
        let trap = trapezoid_min_time(1.061, v, a);
        let jerk = jerk_limited_min_time(1.061, v, a, 10.0 * a).unwrap();
        assert!(jerk > trap && jerk < trap + 0.5, "{jerk} vs {trap}");
        // With a huge jerk limit it tends to the trapezoid.
        let hard = jerk_limited_min_time(1.061, v, a, 1e6).unwrap();
        assert!((hard - trap).abs() < 1e-2, "{hard} vs {trap}");
    }

    #[test]
    fn a_cubic_reference_is_one_move() {
        let mut d = MoveDetector::new(vec![1e-6; 1]);
        let c = pumalab::trajectory::Cubic::new(0.0, 2.0, 0.0, 1.0, 0.0, 0.0);
        for i in 0..=3000 {
            let t = i as f64 * 1e-3;
            let (q, qd, qdd) = if t <= 2.0 { c.eval(t) } else { (1.0, 0.0, 0.0) };
            d.reference(t, &[q], &[qd], &[qdd]);
        }
        let m = d.finish();
        assert_eq!(m.len(), 1);
        assert!((m[0].t_end - m[0].t_start - 2.0).abs() < 1.5e-3);
        assert!((m[0].peak_qd_ref[0] - 0.75).abs() < 1e-6, "1.5 dq / t_f");
    }

    #[test]
    fn a_joint_that_does_not_move_has_no_binding_bound() {
        let mut d = MoveDetector::new(vec![1e-6; 2]);
        let c = pumalab::trajectory::Cubic::new(0.0, 2.0, 0.0, 1.0, 0.0, 0.0);
        for i in 0..=3000 {
            let t = i as f64 * 1e-3;
            let (q, qd, qdd) = if t <= 2.0 { c.eval(t) } else { (1.0, 0.0, 0.0) };
            d.reference(t, &[q, 0.5], &[qd, 0.0], &[qdd, 0.0]);
        }
        let (v, a) = (std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_3);
        let names = ["moving".to_string(), "still".to_string()];
        let rows = tf_table(&d.finish(), &names, &[v; 2], &[a; 2], &[10.0 * a; 2]);
        assert_eq!(rows.len(), 2);
        let (moving, still) = (&rows[0], &rows[1]);
        assert!(moving.binding_joint && !still.binding_joint);
        // 1 rad: velocity bound 1.5 / (pi/4) = 1.91 s, acceleration bound
        // sqrt(6 / (pi/3)) = 2.39 s.
        assert_eq!(moving.binding, Some(Bound::Acceleration));
        assert_eq!((still.dq, still.tf_vel, still.tf_acc), (0.0, 0.0, 0.0));
        assert_eq!(still.binding, None);
        assert_eq!(moving.tf_min, still.tf_min);
    }
}
