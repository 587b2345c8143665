//! The geometric Jacobian of a [`Chain`] in the root frame and the
//! singularity measures of a Jacobian.
//!
//! Column k (the analyzed joint k) of the 6 x n Jacobian is
//! (a_k x (p - o_k), a_k) for a revolute or continuous joint and (a_k, 0)
//! for a prismatic one, with o_k, a_k the joint's origin and unit axis and p
//! the tip's origin, all in the root frame: rows vx, vy, vz (m/s per unit
//! rate), wx, wy, wz (rad/s). A planar chain ([`Chain::plane`]) uses the
//! 3 x n form (v . e1, v . e2, w . normal), whose measures for pumalab's arm
//! are those of `pumalab::kinematics::jacobian` (rows x, y, alpha).

use nalgebra::{DMatrix, Matrix6xX, Point3, Vector3};

use super::urdf::JointKind;
use super::Chain;

/// Singularity measures of one Jacobian (J mixes m and rad: compare
/// configurations of one arm, not arms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// Yoshikawa's manipulability: |det J| for a square J, sqrt(det(J J^T))
    /// for a wide one (m < n), sqrt(det(J^T J)) for a tall one (the volume
    /// of its columns; 0 when J loses rank).
    pub manipulability: f64,
    /// Smallest singular value (of min(m, n)).
    pub sigma_min: f64,
    /// Largest singular value.
    pub sigma_max: f64,
    /// sigma_max / sigma_min (infinite when sigma_min <= 1e-9 sigma_max).
    pub condition: f64,
}

/// The manipulability of `j` (see [`Measures::manipulability`]).
pub fn manipulability(j: &DMatrix<f64>) -> f64 {
    let (m, n) = j.shape();
    if m == 0 || n == 0 {
        return 0.0;
    }
    if m == n {
        return j.determinant().abs();
    }
    let g = if m < n {
        j * j.transpose()
    } else {
        j.transpose() * j
    };
    g.determinant().max(0.0).sqrt()
}

/// All measures of `j` (an SVD).
pub fn measures(j: &DMatrix<f64>) -> Measures {
    let manip = manipulability(j);
    if j.is_empty() || !j.iter().all(|v| v.is_finite()) {
        return Measures {
            manipulability: manip,
            sigma_min: f64::NAN,
            sigma_max: f64::NAN,
            condition: f64::NAN,
        };
    }
    let sv = j.singular_values();
    let (sigma_min, sigma_max) = (sv.min(), sv.max());
    let condition = if sigma_min <= pumalab::kinematics::RANK_TOLERANCE * sigma_max {
        f64::INFINITY
    } else {
        sigma_max / sigma_min
    };
    Measures {
        manipulability: manip,
        sigma_min,
        sigma_max,
        condition,
    }
}

impl Chain {
    /// The geometric Jacobian 6 x n at `q` in the root frame.
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut frames = Vec::new();
        let tip = self.frames(q, &mut frames);
        let p = Point3::from(tip.translation.vector);
        let mut j = Matrix6xX::zeros(self.n_q);
        for (cj, (o, a)) in self.joints.iter().zip(&frames) {
            let Some(k) = cj.q_index else { continue };
            let (v, w) = column(cj.kind, o, a, &p);
            j.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, k).copy_from(&w);
        }
        j
    }

    /// The Jacobian used for the singularity measures at `q`, into `out`:
    /// the planar 3 x n form for a planar chain, else the 6 x n one.
    /// `frames` is scratch space.
    pub fn task_jacobian(
        &self,
        q: &[f64],
        frames: &mut Vec<(Point3<f64>, Vector3<f64>)>,
        out: &mut DMatrix<f64>,
    ) {
        let tip = self.frames(q, frames);
        let p = Point3::from(tip.translation.vector);
        let rows = if self.plane.is_some() { 3 } else { 6 };
        if out.shape() != (rows, self.n_q) {
            *out = DMatrix::zeros(rows, self.n_q);
        }
        out.fill(0.0);
        for (cj, (o, a)) in self.joints.iter().zip(frames.iter()) {
            let Some(k) = cj.q_index else { continue };
            let (v, w) = column(cj.kind, o, a, &p);
            match &self.plane {
                Some(pl) => {
                    out[(0, k)] = v.dot(&pl.e1);
                    out[(1, k)] = v.dot(&pl.e2);
                    out[(2, k)] = w.dot(&pl.normal);
                }
                None => {
                    for r in 0..3 {
                        out[(r, k)] = v[r];
                        out[(r + 3, k)] = w[r];
                    }
                }
            }
        }
    }

    /// The singularity measures at `q` (of [`Chain::task_jacobian`]).
    pub fn measures(&self, q: &[f64]) -> Measures {
        let mut j = DMatrix::zeros(0, 0);
        self.task_jacobian(q, &mut Vec::new(), &mut j);
        measures(&j)
    }
}

/// (linear, angular) column of one joint.
fn column(
    kind: JointKind,
    o: &Point3<f64>,
    a: &Vector3<f64>,
    p: &Point3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match kind {
        JointKind::Prismatic => (*a, Vector3::zeros()),
        _ => (a.cross(&(p - o)), *a),
    }
}
