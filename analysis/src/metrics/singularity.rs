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
//! Time below the threshold is counted on the SVD samples: each holds its
//! sigma_min until the next SVD sample (so to within SVD_EVERY samples).

use nalgebra::{DMatrix, Point3, Vector3};
use pumalab::kinematics::{self, PlanarChain};
use pumalab::model::{JointVector, Model};
use serde::Serialize;

use crate::chain::{jacobian, Chain};

/// Singular values of J are computed on every this-many-th sample (the
/// manipulability on every sample, and the SVD again at its minimum).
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
    /// Time with sigma_min below the threshold, s.
    pub time_below_threshold_s: f64,
}

/// The streaming tracker.
#[derive(Debug, Clone)]
pub struct SingularityTracker {
    kin: Kinematics,
    threshold: f64,
    n: u64,
    min_manip: (f64, f64, Vec<f64>),
    min_sigma: (f64, f64),
    max_condition: f64,
    below_s: f64,
    /// Time and whether sigma_min was below the threshold at the last SVD sample.
    last_svd: Option<(f64, bool)>,
    frames: Vec<(Point3<f64>, Vector3<f64>)>,
    j: DMatrix<f64>,
}

impl SingularityTracker {
    /// A tracker of J from `kin`, counting time with sigma_min < `threshold`.
    pub fn new(kin: Kinematics, threshold: f64) -> Self {
        SingularityTracker {
            kin,
            threshold,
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
        let svd = self.n % SVD_EVERY == 0;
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
            if let Some((t0, below)) = self.last_svd {
                if below && t > t0 {
                    self.below_s += t - t0;
                }
            }
            self.last_svd = Some((t, lo < self.threshold));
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
        })
    }
}
