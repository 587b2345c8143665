//! Forward kinematics of a [`Chain`]: the tip frame in the root frame at a
//! joint vector q (rad for revolute and continuous joints, m for prismatic;
//! in the analyzed joints' order), and the joint frames' origins and axes
//! that the Jacobian needs. A q shorter than the chain's joints reads the
//! missing values as NaN (and so gives a NaN pose).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::urdf::JointKind;
use super::Chain;

impl Chain {
    /// The joint's motion at value `v`.
    fn motion(kind: JointKind, axis: &nalgebra::Unit<Vector3<f64>>, v: f64) -> Isometry3<f64> {
        match kind {
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(axis.into_inner() * v),
                UnitQuaternion::identity(),
            ),
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(axis, v),
            ),
        }
    }

    fn value(&self, q: &[f64], index: Option<usize>) -> f64 {
        match index {
            Some(i) => q.get(i).copied().unwrap_or(f64::NAN),
            None => 0.0,
        }
    }

    /// The tip frame in the root frame at `q`.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for j in &self.joints {
            t = t * j.origin * Self::motion(j.kind, &j.axis, self.value(q, j.q_index));
        }
        t * self.tail
    }

    /// The tip frame at `q`, and into `out` (cleared first) each moving
    /// joint's origin and unit axis in the root frame, root to tip.
    pub fn frames(&self, q: &[f64], out: &mut Vec<(Point3<f64>, Vector3<f64>)>) -> Isometry3<f64> {
        out.clear();
        let mut t = Isometry3::identity();
        for j in &self.joints {
            t *= j.origin;
            out.push((
                Point3::from(t.translation.vector),
                t.rotation * j.axis.into_inner(),
            ));
            t *= Self::motion(j.kind, &j.axis, self.value(q, j.q_index));
        }
        t * self.tail
    }
}

/// The angle of the rotation from `a` to `b` (|log(a^-1 b)|), rad in
/// [0, pi]: 2 atan2(|v|, |w|) of the quaternion a^-1 b, accurate for small
/// angles too (acos of w is not).
pub fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.inverse() * b;
    2.0 * d.imag().norm().atan2(d.scalar().abs())
}
