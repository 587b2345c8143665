//! Trajectories: cubic segments and via-point splines in joint space
//! ([`spline`]), minimum execution times under velocity and acceleration
//! limits ([`timing`]), and the operational-space circle with its timing law
//! ([`circle`]). Pure functions of time; no simulation here.

pub mod circle;
pub mod spline;
pub mod timing;

pub use circle::{blend_min_time, blend_time, CirclePath, Direction, TimingLaw};
pub use spline::{heuristic_via_velocity, Cubic, ViaSpline};
pub use timing::{
    cubic_min_time, quintic_min_time, trapezoid_min_time, Bound, JointMinTime, MinTime,
};
