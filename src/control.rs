//! The lab simulator's controllers, by their names there. Each maps the
//! measured state and the reference to a commanded joint torque (N m); the
//! simulator saturates it at the model's limits.
//!
//! Joint-space gains are per joint (kp N m/rad, kv N m s/rad); operational
//! gains are per axis of the display frame (x, y: kp N/m, kv N s/m; alpha:
//! N m/rad, N m s/rad).

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{dynamics, gravity_of};
use crate::kinematics::{
    display_from_base, display_from_base_matrix, forward_of, jacobian_dot_qd_of, jacobian_of,
    OpVector, PlanarChain,
};
use crate::model::{JointVector, Model};

/// Controller names of the lab simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// tau = 0 (noControl): a free swing under gravity.
    None,
    /// tau = G(q): floats in place.
    Float,
    /// tau = kp (q_d - q) + G: P + gravity to a set point.
    Njgoto,
    /// tau = kp (q_d - q) - kv qdot + G: PD + gravity to a set point.
    Jgoto,
    /// tau = kp e + kv edot + G on a joint trajectory (proj1).
    Njtrack,
    /// Computed torque: tau = M (qdd_d + kv edot + kp e) + C qdot + G.
    Jtrack,
    /// tau = J^T F + G, F = -kp (x - x_d) - kv (xdot - xdot_d) (proj2, proj3).
    Nxtrack,
    /// Operational-space inverse dynamics: tau = J^T (Lambda F* + mu) + G,
    /// F* = xdd_d + kp e_x + kv edot_x, Lambda = (J M^-1 J^T)^-1.
    Xtrack,
}

impl ControllerKind {
    /// Name as in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::None => "none",
            ControllerKind::Float => "float",
            ControllerKind::Njgoto => "njgoto",
            ControllerKind::Jgoto => "jgoto",
            ControllerKind::Njtrack => "njtrack",
            ControllerKind::Jtrack => "jtrack",
            ControllerKind::Nxtrack => "nxtrack",
            ControllerKind::Xtrack => "xtrack",
        }
    }

    /// Whether the gains act on operational axes (x, y, alpha).
    pub fn is_operational(self) -> bool {
        matches!(self, ControllerKind::Nxtrack | ControllerKind::Xtrack)
    }
}

/// Proportional and derivative gains, per joint or per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gains {
    /// Proportional gains.
    pub kp: JointVector,
    /// Derivative gains.
    pub kv: JointVector,
}

/// The reference at one instant, in joint space and in the display frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// q_d, rad.
    pub q: JointVector,
    /// qdot_d, rad/s.
    pub qd: JointVector,
    /// qddot_d, rad/s^2.
    pub qdd: JointVector,
    /// x_d = (x, y, alpha), display frame, m and rad.
    pub x: OpVector,
    /// xdot_d, display frame.
    pub xd: OpVector,
    /// xddot_d, display frame.
    pub xdd: OpVector,
}

/// The commanded torque of `kind` at state (q, qdot) for `reference`.
pub fn command(
    kind: ControllerKind,
    model: &Model,
    gains: &Gains,
    q: &JointVector,
    qd: &JointVector,
    r: &Reference,
) -> JointVector {
    let e = r.q - q;
    let edot = r.qd - qd;
    let chain = PlanarChain::new(model, q);
    let g = || gravity_of(model, &chain);
    match kind {
        ControllerKind::None => JointVector::zeros(),
        ControllerKind::Float => g(),
        ControllerKind::Njgoto => gains.kp.component_mul(&e) + g(),
        ControllerKind::Jgoto => gains.kp.component_mul(&e) - gains.kv.component_mul(qd) + g(),
        ControllerKind::Njtrack => gains.kp.component_mul(&e) + gains.kv.component_mul(&edot) + g(),
        ControllerKind::Jtrack => {
            let d = dynamics(model, q, qd);
            d.mass * (r.qdd + gains.kv.component_mul(&edot) + gains.kp.component_mul(&e))
                + d.coriolis
                + d.gravity
                + d.friction
        }
        ControllerKind::Nxtrack => {
            let (j, x, xd) = display_state(&chain, qd);
            let f = -gains.kp.component_mul(&(x - r.x)) - gains.kv.component_mul(&(xd - r.xd));
            j.transpose() * f + g()
        }
        ControllerKind::Xtrack => {
            let d = dynamics(model, q, qd);
            let (j, x, xd) = display_state(&chain, qd);
            let jdot_qd = display_from_base(&jacobian_dot_qd_of(model, &chain, qd));
            let f_star =
                r.xdd - gains.kp.component_mul(&(x - r.x)) - gains.kv.component_mul(&(xd - r.xd));
            // M qdd = J^T Lambda (f* - Jdot qd) gives Jqdd = f* - Jdot qd exactly.
            let m_inv = d.mass.try_inverse().unwrap_or_else(Matrix3::zeros);
            let lambda = (j * m_inv * j.transpose())
                .try_inverse()
                .unwrap_or_else(Matrix3::zeros);
            j.transpose() * (lambda * (f_star - jdot_qd)) + d.coriolis + d.gravity + d.friction
        }
    }
}

/// Display-frame Jacobian, pose and rate at (q, qdot).
fn display_state(chain: &PlanarChain, qd: &JointVector) -> (Matrix3<f64>, OpVector, OpVector) {
    let j = display_from_base_matrix() * jacobian_of(chain);
    (j, display_from_base(&forward_of(chain)), j * qd)
}

/// Saturates a torque at the model's limits, N m.
pub fn saturate(model: &Model, tau: &JointVector) -> JointVector {
    let lim = model.tau_max();
    JointVector::from_fn(|i, _| tau[i].clamp(-lim[i], lim[i]))
}
