//! pumalab: the lab's planar 3-DOF RRR Puma as a library.
//!
//! - [`model`]: the robot file (DH table, inertias, limits);
//! - [`kinematics`]: frames, F(q), the Jacobian, inverse kinematics,
//!   singularity measures, and the base/display frame conversion;
//! - [`dynamics`]: M(q), C(q, qdot) qdot, G(q), forward dynamics;
//! - [`trajectory`]: cubic splines, minimum times, the circle;
//! - [`control`]: the lab simulator's controllers;
//! - [`sim`]: the fixed-step servo loop;
//! - [`scenario`]: scenario files, built-ins and `--set` overrides;
//! - [`ros2`] and [`record`]: ROS 2 messages and the MCAP recorder;
//! - [`atomic`] and [`cancel`]: every output file, and how long work is
//!   stopped cleanly (both from the `bag-reader` crate, re-exported).
//!
//! The analysis of logs lives in the `puma-analyze` crate.
#![deny(missing_docs)]

pub use bag_reader::{atomic, cancel};
pub mod control;
pub mod dynamics;
pub mod error;
pub mod kinematics;
pub mod model;
pub mod record;
pub mod ros2;
pub mod scenario;
pub mod sim;
pub mod trajectory;
pub mod urdf;

pub use error::{Error, Result};
