//! `trajectory_msgs` messages: [`JointTrajectory`] and its
//! [`JointTrajectoryPoint`]s, the planned joint-space motion.

use super::builtin_interfaces::Duration;
use super::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one waypoint. The arrays are
/// parallel to [`JointTrajectory::joint_names`]; any may be empty.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct JointTrajectoryPoint {
    /// Joint positions (rad or m).
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s² or m/s²).
    pub accelerations: Vec<f64>,
    /// Joint efforts (N·m or N).
    pub effort: Vec<f64>,
    /// Time of this point after the trajectory's `header.stamp`.
    pub time_from_start: Duration,
}

ros_message!(JointTrajectoryPoint = "trajectory_msgs/msg/JointTrajectoryPoint" {
    positions, velocities, accelerations, effort, time_from_start
});

/// `trajectory_msgs/msg/JointTrajectory`: waypoints for named joints.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct JointTrajectory {
    /// Start time of the trajectory (zero stamp: start on receipt).
    pub header: Header,
    /// Names of the joints the points' arrays refer to.
    pub joint_names: Vec<String>,
    /// Waypoints, in increasing `time_from_start`.
    pub points: Vec<JointTrajectoryPoint>,
}

ros_message!(JointTrajectory = "trajectory_msgs/msg/JointTrajectory" {
    header, joint_names, points
});
