//! Rigid-body dynamics of the planar chain: M(q), C(q, qdot) qdot, G(q) and
//! forward dynamics, by the Lagrange / Kane projection of each link's
//! centre-of-mass motion onto the joints:
//!
//! M = sum_i (m_i Jv_i^T Jv_i + I_i Jw_i^T Jw_i) + diag(rotor inertias),
//! C qdot = sum_i m_i Jv_i^T (Jvdot_i qdot)   (planar links: no gyroscopic term),
//! G = -sum_i m_i Jv_i^T g                    (= dV/dq, the torque that holds the arm).
//!
//! Jv_i is the Jacobian of link i's centre of mass, built from the DH frames
//! of [`crate::kinematics`], so no per-joint formula is typed in. Base frame
//! {0}; torques N m.

use nalgebra::{Matrix2x3, Matrix3, Vector2};

use crate::kinematics::PlanarChain;
use crate::model::{JointVector, Model, N_JOINTS};

/// The dynamic terms at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Joint-space inertia matrix M(q), kg m^2 (symmetric positive definite).
    pub mass: Matrix3<f64>,
    /// Coriolis and centrifugal torques C(q, qdot) qdot, N m.
    pub coriolis: JointVector,
    /// Gravity torques G(q), N m.
    pub gravity: JointVector,
    /// Viscous friction torques B qdot, N m.
    pub friction: JointVector,
}

/// Centre-of-mass positions (base frame, m) and their Jacobians.
fn com_jacobians(
    model: &Model,
    c: &PlanarChain,
) -> ([Vector2<f64>; N_JOINTS], [Matrix2x3<f64>; N_JOINTS]) {
    let pc: [Vector2<f64>; N_JOINTS] =
        std::array::from_fn(|i| c.origin[i] + c.x_axis[i] * model.links[i].com);
    let jv = std::array::from_fn(|i| c.point_jacobian(i, &pc[i]));
    (pc, jv)
}

/// M(q), C(q, qdot) qdot, G(q) and friction at state (q, qdot).
pub fn dynamics(model: &Model, q_rad: &JointVector, qd_radps: &JointVector) -> Dynamics {
    let c = PlanarChain::new(model, q_rad);
    let (_, jv) = com_jacobians(model, &c);
    let w = c.rates(qd_radps);
    let origin_acc = c.origin_velocity_products(model, qd_radps);
    let g = model.gravity();
    let mut mass = Matrix3::zeros();
    let mut coriolis = JointVector::zeros();
    let mut gravity = JointVector::zeros();
    for i in 0..N_JOINTS {
        let link = &model.links[i];
        // Angular-velocity Jacobian of link i: s_k for k <= i.
        let jw = nalgebra::RowVector3::from_fn(|_, k| if k <= i { c.sign[k] } else { 0.0 });
        mass += jv[i].transpose() * jv[i] * link.mass + jw.transpose() * jw * link.inertia;
        // Jdot qdot of the centre of mass: centripetal about joint i on top
        // of its joint origin's.
        let a = origin_acc[i] - c.x_axis[i] * (link.com * w[i] * w[i]);
        coriolis += jv[i].transpose() * (a * link.mass);
        gravity -= jv[i].transpose() * (g * link.mass);
    }
    for i in 0..N_JOINTS {
        mass[(i, i)] += model.links[i].rotor_inertia;
    }
    let friction = JointVector::from_fn(|i, _| model.links[i].viscous_friction * qd_radps[i]);
    Dynamics {
        mass,
        coriolis,
        gravity,
        friction,
    }
}

/// Gravity torques G(q) alone, N m.
pub fn gravity(model: &Model, q_rad: &JointVector) -> JointVector {
    gravity_of(model, &PlanarChain::new(model, q_rad))
}

/// G of an already computed chain, N m.
pub fn gravity_of(model: &Model, c: &PlanarChain) -> JointVector {
    let (_, jv) = com_jacobians(model, c);
    let g = model.gravity();
    (0..N_JOINTS).fold(JointVector::zeros(), |acc, i| {
        acc - jv[i].transpose() * (g * model.links[i].mass)
    })
}

/// Forward dynamics qddot = M^-1 (tau - C qdot - G - B qdot), rad/s^2.
/// M is symmetric positive definite for any physical model; a model with
/// zero inertia somewhere falls back to LU and then to zeros.
pub fn forward_dynamics(
    model: &Model,
    q_rad: &JointVector,
    qd_radps: &JointVector,
    tau_nm: &JointVector,
) -> JointVector {
    let d = dynamics(model, q_rad, qd_radps);
    let rhs = tau_nm - d.coriolis - d.gravity - d.friction;
    match d.mass.cholesky() {
        Some(ch) => ch.solve(&rhs),
        None => d.mass.lu().solve(&rhs).unwrap_or_else(JointVector::zeros),
    }
}

/// Kinetic energy 1/2 qdot^T M qdot, J.
pub fn kinetic_energy(model: &Model, q_rad: &JointVector, qd_radps: &JointVector) -> f64 {
    0.5 * (qd_radps.transpose() * dynamics(model, q_rad, qd_radps).mass * qd_radps)[(0, 0)]
}

/// Potential energy -sum m_i g . p_ci, J (zero at the base frame's origin).
pub fn potential_energy(model: &Model, q_rad: &JointVector) -> f64 {
    let (pc, _) = com_jacobians(model, &PlanarChain::new(model, q_rad));
    let g = model.gravity();
    (0..N_JOINTS)
        .map(|i| -model.links[i].mass * g.dot(&pc[i]))
        .sum()
}
