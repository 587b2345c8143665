//! Forward and inverse kinematics, the Jacobian and singularity measures of
//! the planar chain described by a [`Model`]'s DH table.
//!
//! Frames. Everything here is in Table 1's base frame {0} (y along gravity,
//! down) unless a name says `display`. The lab simulator shows the arm in a
//! display frame that mirrors y (y up); operational-space targets (the circle
//! of Section 3) are given there. [`display_from_base`] is the one conversion
//! between the two, used everywhere.
//!
//! Operational coordinates are `(x, y, alpha)`: the tool point in m and the
//! angle of the tool frame's x axis from x0 in rad (Eq. 1.3.1, unwrapped:
//! alpha = q1 + q2 + q3 - pi/2 for Table 1).

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::error::{Error, Result};
use crate::model::{DhRow, JointVector, Model, N_JOINTS};

/// Operational coordinates (x m, y m, alpha rad) or their rates.
pub type OpVector = Vector3<f64>;

/// Converts operational coordinates (or rates, or forces) between Table 1's
/// base frame (y down) and the display frame (y up): (x, y, alpha) ->
/// (x, -y, -alpha). Mirroring y reverses the sense of rotation, so alpha
/// changes sign. The map is its own inverse.
pub fn display_from_base(v: &OpVector) -> OpVector {
    Vector3::new(v.x, -v.y, -v.z)
}

/// The same map as [`display_from_base`], named for the other direction.
pub fn base_from_display(v: &OpVector) -> OpVector {
    display_from_base(v)
}

/// The matrix of [`display_from_base`]: J_display = D J_base.
pub fn display_from_base_matrix() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
}

/// Homogeneous transform of one modified-DH row for joint angle `theta`.
fn dh_transform(row: &DhRow, theta: f64) -> Isometry3<f64> {
    let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), row.alpha);
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
    Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.0), rx)
        * Isometry3::from_parts(
            Translation3::new(row.a, 0.0, 0.0),
            UnitQuaternion::identity(),
        )
        * Isometry3::from_parts(Translation3::new(0.0, 0.0, row.d), rz)
}

/// The transforms of each DH row: 0T1, 1T2, 2T3 and 3TE at `q_rad`.
pub fn link_transforms(model: &Model, q_rad: &JointVector) -> [Isometry3<f64>; N_JOINTS + 1] {
    let mut out = [Isometry3::identity(); N_JOINTS + 1];
    for i in 0..N_JOINTS {
        out[i] = dh_transform(&model.dh[i], q_rad[i] + model.dh[i].theta_offset);
    }
    out[N_JOINTS] = dh_transform(&model.tool, model.tool.theta_offset);
    out
}

/// The link frames 0T1, 0T2, 0T3 and 0TE at joint angles `q_rad`.
pub fn link_frames(model: &Model, q_rad: &JointVector) -> [Isometry3<f64>; N_JOINTS + 1] {
    let mut t = Isometry3::identity();
    let mut out = [Isometry3::identity(); N_JOINTS + 1];
    for i in 0..N_JOINTS {
        t *= dh_transform(&model.dh[i], q_rad[i] + model.dh[i].theta_offset);
        out[i] = t;
    }
    out[N_JOINTS] = t * dh_transform(&model.tool, model.tool.theta_offset);
    out
}

/// Sign of each joint axis and of the tool's z axis along z0 (+1 or -1):
/// the product of cos(alpha) of the rows up to it.
fn axis_signs(model: &Model) -> ([f64; N_JOINTS], f64) {
    let mut s = 1.0;
    let mut out = [0.0; N_JOINTS];
    for i in 0..N_JOINTS {
        s *= model.dh[i].alpha.cos().signum();
        out[i] = s;
    }
    (out, s * model.tool.alpha.cos().signum())
}

/// The chain at one configuration, in the plane of the base frame: the
/// orientation of each frame's x axis and each frame's origin. Index i < 3 is
/// joint frame i+1, index 3 the tool frame E. Computed from the DH rows with
/// 2-D rotations (alpha is 0 or pi, d is out of plane), which is what the hot
/// loop uses; [`link_frames`] gives the same frames as 3-D transforms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarChain {
    /// Angle of each frame's x axis from x0, rad (unwrapped).
    pub phi: [f64; N_JOINTS + 1],
    /// Unit x axis of each frame, (cos phi, sin phi).
    pub x_axis: [Vector2<f64>; N_JOINTS + 1],
    /// Origin of each frame, m.
    pub origin: [Vector2<f64>; N_JOINTS + 1],
    /// Sign of each joint axis along z0.
    pub sign: [f64; N_JOINTS],
}

impl PlanarChain {
    /// The chain of `model` at joint angles `q_rad`.
    pub fn new(model: &Model, q_rad: &JointVector) -> Self {
        let (sign, s_tool) = axis_signs(model);
        let mut phi = [0.0; N_JOINTS + 1];
        let mut x_axis = [Vector2::zeros(); N_JOINTS + 1];
        let mut origin = [Vector2::zeros(); N_JOINTS + 1];
        let (mut p, mut ph, mut u) = (Vector2::zeros(), 0.0, Vector2::new(1.0, 0.0));
        for i in 0..N_JOINTS {
            p += u * model.dh[i].a;
            ph += sign[i] * (q_rad[i] + model.dh[i].theta_offset);
            let (sn, cs) = ph.sin_cos();
            u = Vector2::new(cs, sn);
            (phi[i], x_axis[i], origin[i]) = (ph, u, p);
        }
        let ph_e = ph + s_tool * model.tool.theta_offset;
        phi[N_JOINTS] = ph_e;
        x_axis[N_JOINTS] = Vector2::new(ph_e.cos(), ph_e.sin());
        origin[N_JOINTS] = p + u * model.tool.a;
        PlanarChain {
            phi,
            x_axis,
            origin,
            sign,
        }
    }

    /// Translational Jacobian (2x3) of point `p` attached to link `link`
    /// (0-based): column k <= link is s_k z0 x (p - o_k).
    pub fn point_jacobian(&self, link: usize, p: &Vector2<f64>) -> nalgebra::Matrix2x3<f64> {
        let mut j = nalgebra::Matrix2x3::zeros();
        for k in 0..=link.min(N_JOINTS - 1) {
            let r = p - self.origin[k];
            j[(0, k)] = -r.y * self.sign[k];
            j[(1, k)] = r.x * self.sign[k];
        }
        j
    }

    /// Angular rates of the link frames, rad/s: phidot_i = sum_{k<=i} s_k qdot_k.
    pub fn rates(&self, qd: &JointVector) -> [f64; N_JOINTS] {
        let mut w = [0.0; N_JOINTS];
        let mut acc = 0.0;
        for i in 0..N_JOINTS {
            acc += self.sign[i] * qd[i];
            w[i] = acc;
        }
        w
    }

    /// Velocity-product accelerations (Jdot qdot: the acceleration at zero
    /// joint acceleration) of the frame origins 1..3 and E, recursively:
    /// a_{i+1} = a_i - a_i_len phidot_i^2 x_i.
    pub fn origin_velocity_products(
        &self,
        model: &Model,
        qd: &JointVector,
    ) -> [Vector2<f64>; N_JOINTS + 1] {
        let w = self.rates(qd);
        let mut out = [Vector2::zeros(); N_JOINTS + 1];
        for i in 1..=N_JOINTS {
            let len = if i < N_JOINTS {
                model.dh[i].a
            } else {
                model.tool.a
            };
            out[i] = out[i - 1] - self.x_axis[i - 1] * (len * w[i - 1] * w[i - 1]);
        }
        out
    }
}

/// Forward kinematics F(q) = (x, y, alpha) of the tool point, base frame
/// (Eq. 1.3.1). alpha is unwrapped: the signed sum of the DH angles.
pub fn forward(model: &Model, q_rad: &JointVector) -> OpVector {
    forward_of(&PlanarChain::new(model, q_rad))
}

/// Positions (base frame, m) of joint 1, 2, 3 and the tool point: the arm as
/// a polyline, for drawing and for the singularity figures.
pub fn joint_positions(model: &Model, q_rad: &JointVector) -> [Vector2<f64>; N_JOINTS + 1] {
    PlanarChain::new(model, q_rad).origin
}

/// The analytic Jacobian dF/dq (Eq. 1.4.2), base frame: rows x, y, alpha.
pub fn jacobian(model: &Model, q_rad: &JointVector) -> Matrix3<f64> {
    jacobian_of(&PlanarChain::new(model, q_rad))
}

/// The Jacobian of an already computed chain.
pub fn jacobian_of(c: &PlanarChain) -> Matrix3<f64> {
    let jv = c.point_jacobian(N_JOINTS - 1, &c.origin[N_JOINTS]);
    let mut j = Matrix3::zeros();
    for k in 0..N_JOINTS {
        j[(0, k)] = jv[(0, k)];
        j[(1, k)] = jv[(1, k)];
        j[(2, k)] = c.sign[k];
    }
    j
}

/// Jdot(q, qdot) qdot: the tool's operational acceleration at zero joint
/// acceleration, base frame.
pub fn jacobian_dot_qd(model: &Model, q_rad: &JointVector, qd_radps: &JointVector) -> OpVector {
    jacobian_dot_qd_of(model, &PlanarChain::new(model, q_rad), qd_radps)
}

/// Jdot qdot of an already computed chain.
pub fn jacobian_dot_qd_of(model: &Model, c: &PlanarChain, qd_radps: &JointVector) -> OpVector {
    let a = c.origin_velocity_products(model, qd_radps)[N_JOINTS];
    Vector3::new(a.x, a.y, 0.0)
}

/// F(q) of an already computed chain.
pub fn forward_of(c: &PlanarChain) -> OpVector {
    let p = c.origin[N_JOINTS];
    Vector3::new(p.x, p.y, c.phi[N_JOINTS])
}

/// The elbow branch of an inverse-kinematics solution, named in the display
/// frame (y up): `Up` puts the elbow (joint 2) on the anticlockwise side of
/// the line from the shoulder (joint 1) to the wrist (joint 3), as the PUMA
/// usually stands when it reaches forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    /// Elbow above the shoulder-wrist line (display frame).
    Up,
    /// Elbow below it.
    Down,
}

/// Closed-form inverse kinematics of the tool pose `target` = (x, y, alpha)
/// in the base frame, for one elbow branch. Joint angles are wrapped by 2 pi
/// into the joint range where that is possible (and otherwise into (-pi, pi]);
/// they are not checked against the range: see [`within_range`].
pub fn inverse(model: &Model, target: &OpVector, elbow: Elbow) -> Result<JointVector> {
    if !target.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite(format!(
            "inverse-kinematics target {target:?}"
        )));
    }
    let (s, s_tool) = axis_signs(model);
    let u = |phi: f64| Vector2::new(phi.cos(), phi.sin());
    // Orientation of frame 3's x axis, then the wrist point (frame 3's origin).
    let phi3 = target.z - s_tool * model.tool.theta_offset;
    let p3 = target.xy() - u(phi3) * model.tool.a;
    let p1 = Vector2::new(model.dh[0].a, 0.0);
    let (l1, l2) = (model.dh[1].a, model.dh[2].a);
    let d = p3 - p1;
    let r = d.norm();
    let (r_min, r_max) = ((l1 - l2).abs(), l1 + l2);
    if r > r_max || r < r_min {
        let (short, by) = if r > r_max {
            ("beyond", r - r_max)
        } else {
            ("inside", r_min - r)
        };
        let disp = display_from_base(target);
        return Err(Error::Unreachable(format!(
            "target (x, y, alpha) = ({:.4} m, {:.4} m, {:.4} rad) in the display frame is unreachable: its wrist point is {:.4} m from the shoulder, {short} the reachable annulus [{r_min:.4}, {r_max:.4}] m by {by:.4} m",
            disp.x, disp.y, disp.z, r
        )));
    }
    let cos_g = ((r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let g_abs = cos_g.acos();
    // In the display frame (y mirrored) the sense of rotation reverses: the
    // elbow is "up" when gamma (base frame) is positive.
    let gamma = match elbow {
        Elbow::Up => g_abs,
        Elbow::Down => -g_abs,
    };
    let phi1 = d.y.atan2(d.x) - (l2 * gamma.sin()).atan2(l1 + l2 * gamma.cos());
    let phi2 = phi1 + gamma;
    let thetas = [s[0] * phi1, s[1] * (phi2 - phi1), s[2] * (phi3 - phi2)];
    let mut q = JointVector::zeros();
    for i in 0..N_JOINTS {
        q[i] = wrap_into_range(thetas[i] - model.dh[i].theta_offset, model.links[i].range);
    }
    Ok(q)
}

/// Both elbow branches that exist for `target` (base frame), up first.
pub fn inverse_all(model: &Model, target: &OpVector) -> Result<Vec<(Elbow, JointVector)>> {
    Ok(vec![
        (Elbow::Up, inverse(model, target, Elbow::Up)?),
        (Elbow::Down, inverse(model, target, Elbow::Down)?),
    ])
}

fn wrap_into_range(q: f64, range: [f64; 2]) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut v = (q + PI).rem_euclid(TAU) - PI;
    for k in [-2.0, -1.0, 0.0, 1.0, 2.0] {
        let c = v + k * TAU;
        if c >= range[0] && c <= range[1] {
            v = c;
            return v;
        }
    }
    v
}

/// The first joint outside its range at `q_rad`, as (joint index, value).
pub fn within_range(model: &Model, q_rad: &JointVector) -> Option<(usize, f64)> {
    (0..N_JOINTS)
        .find(|&i| q_rad[i] < model.links[i].range[0] || q_rad[i] > model.links[i].range[1])
        .map(|i| (i, q_rad[i]))
}

/// How close a configuration is to a singularity, from the SVD of J.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Singularity {
    /// det J (m^2).
    pub det: f64,
    /// Numerical rank: singular values above `1e-9 * sigma_max`.
    pub rank: usize,
    /// Yoshikawa's manipulability sqrt(det(J J^T)), which is |det J| for the square J.
    pub manipulability: f64,
    /// Condition number sigma_max / sigma_min (infinite at a singularity).
    pub condition: f64,
    /// Smallest singular value.
    pub sigma_min: f64,
    /// Largest singular value.
    pub sigma_max: f64,
}

/// Relative tolerance on singular values for the numerical rank.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Singularity measures of J(q) (J mixes m and rad; use them to compare
/// configurations of one arm, not across arms).
pub fn singularity(model: &Model, q_rad: &JointVector) -> Singularity {
    singularity_of(&jacobian(model, q_rad))
}

/// Singularity measures of a given Jacobian.
pub fn singularity_of(j: &Matrix3<f64>) -> Singularity {
    let sv = j.singular_values();
    let sigma_max = sv.max();
    let sigma_min = sv.min();
    let tol = RANK_TOLERANCE * sigma_max.max(f64::MIN_POSITIVE);
    let rank = sv.iter().filter(|&&s| s > tol).count();
    let condition = if rank < N_JOINTS {
        f64::INFINITY
    } else {
        sigma_max / sigma_min
    };
    let det = j.determinant();
    Singularity {
        det,
        rank,
        manipulability: det.abs(),
        condition,
        sigma_min,
        sigma_max,
    }
}

/// The operational velocity (base frame) that each joint produces alone at
/// unit rate: the columns of J (the data of the report's Figures 2-4).
pub fn unit_rate_velocities(model: &Model, q_rad: &JointVector) -> [OpVector; N_JOINTS] {
    let j = jacobian(model, q_rad);
    [j.column(0).into(), j.column(1).into(), j.column(2).into()]
}
