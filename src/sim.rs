//! The simulator: a pure, fixed-step servo loop. Each tick samples the state,
//! asks the controller for a torque, saturates it, and integrates the
//! forward dynamics with RK4 over the servo period (in `substeps` steps) with
//! the torque held. No clocks, no files: callers own I/O.

use nalgebra::Matrix3;
use serde::Serialize;

use crate::control::{command, saturate, ControllerKind, Gains, Reference};
use crate::dynamics::forward_dynamics;
use crate::kinematics::{
    self, base_from_display, display_from_base, display_from_base_matrix, Elbow, OpVector,
    PlanarChain,
};
use crate::model::{JointVector, Model};
use crate::trajectory::{CirclePath, ViaSpline};

/// Where the reference comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Trajectory {
    /// A fixed set point, rad.
    Hold(JointVector),
    /// A joint-space spline (rest-to-rest cubic or via points).
    Spline(ViaSpline),
    /// An operational-space circle; joint references by inverse kinematics
    /// on the given elbow branch.
    Circle {
        /// The path.
        path: CirclePath,
        /// Elbow branch for q_d.
        elbow: Elbow,
    },
}

impl Trajectory {
    /// The full reference (joint and display frame) at time t, s.
    pub fn reference(&self, model: &Model, t: f64) -> Reference {
        match self {
            Trajectory::Hold(q) => {
                joint_reference(model, *q, JointVector::zeros(), JointVector::zeros())
            }
            Trajectory::Spline(s) => {
                let (q, qd, qdd) = s.eval(t);
                joint_reference(model, q, qd, qdd)
            }
            Trajectory::Circle { path, elbow } => {
                let (x, xd, xdd) = path.eval(t);
                let xb = base_from_display(&x);
                let q = kinematics::inverse(model, &xb, *elbow).unwrap_or_default();
                let chain = PlanarChain::new(model, &q);
                let j_inv = kinematics::jacobian_of(&chain)
                    .try_inverse()
                    .unwrap_or_else(Matrix3::zeros);
                let qd = j_inv * base_from_display(&xd);
                let qdd = j_inv
                    * (base_from_display(&xdd)
                        - kinematics::jacobian_dot_qd_of(model, &chain, &qd));
                Reference {
                    q,
                    qd,
                    qdd,
                    x,
                    xd,
                    xdd,
                }
            }
        }
    }
}

fn joint_reference(model: &Model, q: JointVector, qd: JointVector, qdd: JointVector) -> Reference {
    let chain = PlanarChain::new(model, &q);
    let j = display_from_base_matrix() * kinematics::jacobian_of(&chain);
    let x = display_from_base(&kinematics::forward_of(&chain));
    let xdd = j * qdd + display_from_base(&kinematics::jacobian_dot_qd_of(model, &chain, &qd));
    Reference {
        q,
        qd,
        qdd,
        x,
        xd: j * qd,
        xdd,
    }
}

/// One servo tick of a run: the state at time t and what was done there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Simulation time, s.
    pub t: f64,
    /// q, rad.
    pub q: JointVector,
    /// qdot, rad/s.
    pub qd: JointVector,
    /// qddot at t under the applied torque, rad/s^2.
    pub qdd: JointVector,
    /// Commanded torque, N m.
    pub tau_cmd: JointVector,
    /// Applied (saturated) torque, N m.
    pub tau: JointVector,
    /// The reference.
    pub reference: Reference,
    /// Actual (x, y, alpha), display frame.
    pub x: OpVector,
    /// Actual rates, display frame.
    pub xd: OpVector,
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimOptions {
    /// Servo rate, Hz (torque held between ticks).
    pub servo_rate_hz: f64,
    /// RK4 steps per servo period.
    pub substeps: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            servo_rate_hz: 1000.0,
            substeps: 1,
        }
    }
}

/// A running simulation: call [`Simulator::step`] once per tick.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Model,
    controller: ControllerKind,
    gains: Gains,
    trajectory: Trajectory,
    options: SimOptions,
    q: JointVector,
    qd: JointVector,
    tick: u64,
}

impl Simulator {
    /// A simulator at rest-or-moving initial state (q0, qdot0).
    pub fn new(
        model: Model,
        controller: ControllerKind,
        gains: Gains,
        trajectory: Trajectory,
        options: SimOptions,
        q0: JointVector,
        qd0: JointVector,
    ) -> Self {
        Simulator {
            model,
            controller,
            gains,
            trajectory,
            options,
            q: q0,
            qd: qd0,
            tick: 0,
        }
    }

    /// The model simulated.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 / self.options.servo_rate_hz
    }

    /// Samples the current tick, then advances the state by one servo period.
    pub fn step(&mut self) -> Sample {
        let t = self.time();
        let m = &self.model;
        let reference = self.trajectory.reference(m, t);
        let tau_cmd = command(
            self.controller,
            m,
            &self.gains,
            &self.q,
            &self.qd,
            &reference,
        );
        let tau = saturate(m, &tau_cmd);
        let qdd = forward_dynamics(m, &self.q, &self.qd, &tau);
        let chain = PlanarChain::new(m, &self.q);
        let jd = display_from_base_matrix() * kinematics::jacobian_of(&chain);
        let sample = Sample {
            t,
            q: self.q,
            qd: self.qd,
            qdd,
            tau_cmd,
            tau,
            reference,
            x: display_from_base(&kinematics::forward_of(&chain)),
            xd: jd * self.qd,
        };
        let h = 1.0 / (self.options.servo_rate_hz * self.options.substeps.max(1) as f64);
        for k in 0..self.options.substeps.max(1) {
            let first = if k == 0 { Some(qdd) } else { None };
            (self.q, self.qd) = rk4(m, &self.q, &self.qd, &tau, h, first);
        }
        self.tick += 1;
        sample
    }
}

/// One RK4 step of (q, qdot) under a constant torque; `k1_qdd` reuses an
/// acceleration already computed at the start point.
pub fn rk4(
    model: &Model,
    q: &JointVector,
    qd: &JointVector,
    tau: &JointVector,
    h: f64,
    k1_qdd: Option<JointVector>,
) -> (JointVector, JointVector) {
    let f = |q: &JointVector, qd: &JointVector| forward_dynamics(model, q, qd, tau);
    let a1 = k1_qdd.unwrap_or_else(|| f(q, qd));
    let (q2, v2) = (q + qd * (h / 2.0), qd + a1 * (h / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (q + v2 * (h / 2.0), qd + a2 * (h / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (q + v3 * h, qd + a3 * h);
    let a4 = f(&q4, &v4);
    (
        q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0),
        qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
    )
}
