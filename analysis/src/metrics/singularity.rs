//! Singularity proximity along a run, streaming: the manipulability on
//! every actual sample, the singular values of J on every
//! [`SVD_EVERY`]-th sample and again at the least manipulable
//! configuration, and the time sigma_min spent below a threshold.
//!
//! The Jacobian comes from pumalab's planar model ([`Kinematics::Model`]:
//! `pumalab::kinematics::jacobian`, rows x, y, alpha, the first three
//! joints) or from a URDF chain ([`Kinematics::Chain`]: its task Jacobian,
//! 3 x n planar or 6 x n spatial, in the root frame). For pumalab's arm both
//! give the same numbers.
//!
//! Time below the threshold is counted between consecutive SVD samples,
//! with sigma_min taken as linear between them: an interval wholly below
//! counts whole, one that crosses the threshold up to the crossing. A
//! smooth sigma_min is so counted to within the square of the interval
//! (5e-8 s for pumalab's arm crossing 0.01 at 1 kHz, against up to 10 ms
//! when each SVD sample held its value); a dip below the threshold that
//! begins and ends between two SVD samples is not seen. The stride is in
//! the report ([`SingularityReport::svd_every_samples`]). Every sample
//! would cost 21 % more `analyze` time on a pumalab run and more than twice
//! it for a 6 x 6 chain (BENCHMARKS.md, `benches/singularity.rs`).

use nalgebra::{DMatrix, Point3, Vector3};
use pumalab::kinematics::{self, PlanarChain};
use pumalab::model::{JointVector, Model};
use serde::Serialize;

use crate::chain::{jacobian, Chain};

/// Singular values of J are computed on every this-many-th sample (the
/// manipulability on every sample, and the SVD again at its minimum);
/// [`SingularityTracker::with_svd_every`] takes another stride.
pub const SVD_EVERY: u64 = 10;

/// Default threshold of sigma_min for the time spent near a singularity.
pub const DEFAULT_SIGMA_MIN: f64 = 0.01;

/// Where the Jacobian comes from.
#[derive(Debug, Clone)]
pub enum Kinematics {
    /// pumalab's planar model (3 joints).
    Model(Box<Model>),
    /// A chain from a URDF.
    Chain(Box<Chain>),
}

/// Singularity proximity along the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingularityReport {
    /// Where J came from: "model" (pumalab's planar model, rows x, y,
    /// alpha) or "urdf" (the chain's task Jacobian in its root frame).
    pub source: String,
    /// Rows of J: 3 (planar) or 6 (spatial).
    pub rows: usize,
    /// Smallest manipulability (|det J| for a square J, sqrt(det(J J^T))
    /// otherwise; m^2 for a planar arm of revolute joints, mixed units in
    /// general).
    pub min_manipulability: f64,
    /// When, s.
    pub t_min_manipulability: f64,
    /// q at that time, rad (m for prismatic joints).
    pub q_min_manipulability: Vec<f64>,
    /// Smallest singular value of J seen.
    pub min_sigma: f64,
    /// When, s.
    pub t_min_sigma: f64,
    /// Largest condition number sigma_max / sigma_min seen on the SVD
    /// samples (null when infinite: J lost rank).
    pub max_condition: Option<f64>,
    /// The sigma_min threshold (`--sigma-min`).
    pub sigma_threshold: f64,
    /// Time with sigma_min below the threshold, s: counted between the
    /// SVD samples, sigma_min linear between them (to the crossing).
    pub time_below_threshold_s: f64,
    /// The singular values were computed on every this-many-th actual
    /// sample (the resolution of `min_sigma`, `max_condition` and
    /// `time_below_threshold_s`).
    pub svd_every_samples: u64,
}

/// The share of an interval whose sigma_min goes linearly from `s0` to
/// `s1` that lies below `threshold`.
fn below_fraction(s0: f64, s1: f64, threshold: f64) -> f64 {
    match (s0 < threshold, s1 < threshold) {
        (true, true) => 1.0,
        (false, false) => 0.0,
        // Crossing: the straight line meets the threshold at a share
        // (thr - s0) / (s1 - s0) of the interval; below before it when
        // rising, after it when falling.
        (true, false) => ((threshold - s0) / (s1 - s0)).clamp(0.0, 1.0),
        (false, true) => ((threshold - s1) / (s0 - s1)).clamp(0.0, 1.0),
    }
}

/// The streaming tracker.
#[derive(Debug, Clone)]
pub struct SingularityTracker {
    kin: Kinematics,
    threshold: f64,
    svd_every: u64,
    n: u64,
    min_manip: (f64, f64, Vec<f64>),
    min_sigma: (f64, f64),
    max_condition: f64,
    below_s: f64,
    /// Time and sigma_min of the last SVD sample.
    last_svd: Option<(f64, f64)>,
    frames: Vec<(Point3<f64>, Vector3<f64>)>,
    j: DMatrix<f64>,
}

impl SingularityTracker {
    /// A tracker of J from `kin`, counting time with sigma_min < `threshold`.
    pub fn new(kin: Kinematics, threshold: f64) -> Self {
        Self::with_svd_every(kin, threshold, SVD_EVERY)
    }

    /// As [`SingularityTracker::new`], with the singular values on every
    /// `every`-th sample (at least 1; `analyze` uses [`SVD_EVERY`]).
    pub fn with_svd_every(kin: Kinematics, threshold: f64, every: u64) -> Self {
        SingularityTracker {
            kin,
            threshold,
            svd_every: every.max(1),
            n: 0,
            min_manip: (f64::INFINITY, f64::NAN, Vec::new()),
            min_sigma: (f64::INFINITY, f64::NAN),
            max_condition: 0.0,
            below_s: 0.0,
            last_svd: None,
            frames: Vec::new(),
            j: DMatrix::zeros(0, 0),
        }
    }

    /// The joints J needs.
    fn width(&self) -> usize {
        match &self.kin {
            Kinematics::Model(_) => 3,
            Kinematics::Chain(c) => c.n_q,
        }
    }

    /// An actual sample q at t (s); returns (manipulability, sigma_min on
    /// SVD samples) when q was usable.
    pub fn push(&mut self, t: f64, q: &[f64]) -> Option<(f64, Option<f64>)> {
        let w = self.width();
        if q.len() < w || !q[..w].iter().all(|v| v.is_finite()) {
            return None;
        }
        let svd = self.n % self.svd_every == 0;
        let (manip, sv) = match &self.kin {
            Kinematics::Model(model) => {
                let qv = JointVector::new(q[0], q[1], q[2]);
                let j = kinematics::jacobian_of(&PlanarChain::new(model, &qv));
                let det = j.determinant().abs();
                let sv = svd.then(|| {
                    let s = j.singular_values();
                    (s.min(), s.max())
                });
                (det, sv)
            }
            Kinematics::Chain(c) => {
                c.task_jacobian(&q[..w], &mut self.frames, &mut self.j);
                let m = jacobian::manipulability(&self.j);
                let sv = svd.then(|| {
                    let s = jacobian::measures(&self.j);
                    (s.sigma_min, s.sigma_max)
                });
                (m, sv)
            }
        };
        if manip < self.min_manip.0 {
            let m = &mut self.min_manip;
            (m.0, m.1) = (manip, t);
            m.2.clear();
            m.2.extend_from_slice(&q[..w]);
        }
        if let Some((lo, hi)) = sv {
            if lo < self.min_sigma.0 {
                self.min_sigma = (lo, t);
            }
            let cond = if lo > kinematics::RANK_TOLERANCE * hi {
                hi / lo
            } else {
                f64::INFINITY
            };
            if cond > self.max_condition {
                self.max_condition = cond;
            }
            if let Some((t0, s0)) = self.last_svd {
                if t > t0 {
                    self.below_s += (t - t0) * below_fraction(s0, lo, self.threshold);
                }
            }
            self.last_svd = Some((t, lo));
        }
        self.n += 1;
        Some((manip, sv.map(|s| s.0)))
    }

    /// The report (None without a usable sample).
    pub fn finish(self) -> Option<SingularityReport> {
        if self.n == 0 {
            return None;
        }
        let mut min_sigma = self.min_sigma;
        let q = &self.min_manip.2;
        let (sig, source, rows) = match &self.kin {
            Kinematics::Model(model) => match q.as_slice() {
                [a, b, c, ..] => {
                    let qv = JointVector::new(*a, *b, *c);
                    (kinematics::singularity(model, &qv).sigma_min, "model", 3)
                }
                // No finite manipulability was seen.
                _ => (f64::NAN, "model", 3),
            },
            Kinematics::Chain(c) => (
                c.measures(q).sigma_min,
                "urdf",
                if c.plane.is_some() { 3 } else { 6 },
            ),
        };
        if sig < min_sigma.0 {
            min_sigma = (sig, self.min_manip.1);
        }
        Some(SingularityReport {
            source: source.into(),
            rows,
            min_manipulability: self.min_manip.0,
            t_min_manipulability: self.min_manip.1,
            q_min_manipulability: self.min_manip.2,
            min_sigma: min_sigma.0,
            t_min_sigma: min_sigma.1,
            max_condition: self.max_condition.is_finite().then_some(self.max_condition),
            sigma_threshold: self.threshold,
            time_below_threshold_s: self.below_s,
            svd_every_samples: self.svd_every,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// pumalab's arm at q = (-pi/2, q2(t), 0.3), q2 = pi/2 - 0.25 + 0.125 t
    /// rad: the elbow stretched (singular) at t = 2 s.
    fn q_of(t: f64) -> [f64; 3] {
        use std::f64::consts::FRAC_PI_2;
        [-FRAC_PI_2, FRAC_PI_2 - 0.25 + 0.125 * t, 0.3]
    }

    fn sigma_at(model: &Model, t: f64) -> f64 {
        let q = q_of(t);
        kinematics::singularity(model, &JointVector::new(q[0], q[1], q[2])).sigma_min
    }

    /// Where sigma_min(t) crosses `thr` in [a, b], by bisection (to 1e-13 s).
    fn crossing(model: &Model, thr: f64, (mut a, mut b): (f64, f64)) -> f64 {
        let below_at_a = sigma_at(model, a) < thr;
        while b - a > 1e-13 {
            let m = 0.5 * (a + b);
            if (sigma_at(model, m) < thr) == below_at_a {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    /// The report of a tracker with SVD stride `every` over the trajectory
    /// at 1 kHz, stamps off the millisecond grid by a third of a sample.
    fn tracked(model: &Model, thr: f64, every: u64) -> SingularityReport {
        let kin = Kinematics::Model(Box::new(model.clone()));
        let mut tr = SingularityTracker::with_svd_every(kin, thr, every);
        for k in 0..=4000u64 {
            let t = (k as f64 + 1.0 / 3.0) * 1e-3;
            let (_, sigma) = tr.push(t, &q_of(t)).unwrap();
            assert_eq!(sigma.is_some(), k % every == 0, "sample {k}");
        }
        tr.finish().unwrap()
    }

    #[test]
    fn time_below_the_threshold_is_counted_to_the_crossing_and_states_its_stride() {
        let model = Model::builtin("puma560_planar").unwrap();
        let thr = 0.01;
        let exact = crossing(&model, thr, (2.0, 4.0)) - crossing(&model, thr, (0.0, 2.0));
        assert!(exact > 0.5 && exact < 1.0, "{exact}");
        // analyze's stride: each SVD sample holding its value until the
        // next was up to 10 ms off; linear between them, to 1e-7 s.
        let r = tracked(&model, thr, SVD_EVERY);
        assert_eq!(r.svd_every_samples, 10);
        let err = r.time_below_threshold_s - exact;
        assert!(
            err.abs() < 1e-7,
            "{} s below, exactly {exact} s",
            r.time_below_threshold_s
        );
        // On every sample, to 1e-9 s.
        let r = tracked(&model, thr, 1);
        assert_eq!(r.svd_every_samples, 1);
        let err = r.time_below_threshold_s - exact;
        assert!(
            err.abs() < 1e-9,
            "{} s below, exactly {exact} s",
            r.time_below_threshold_s
        );
        // The least sigma is on a sample next to the singularity (t = 2 s).
        assert!((r.t_min_sigma - 2.0).abs() <= 1e-3, "{}", r.t_min_sigma);
    }

    #[test]
    fn a_crossing_interval_counts_up_to_the_linear_crossing() {
        assert_eq!(below_fraction(0.0, 0.02, 0.01), 0.5);
        assert_eq!(below_fraction(0.04, 0.0, 0.01), 0.25);
        assert_eq!(below_fraction(0.005, 0.001, 0.01), 1.0);
        assert_eq!(below_fraction(0.5, 0.02, 0.01), 0.0);
    }
}
