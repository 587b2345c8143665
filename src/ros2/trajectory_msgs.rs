//! `trajectory_msgs` messages: [`JointTrajectory`] and its
//! [`JointTrajectoryPoint`]s, the planned joint-space motion.

use std::sync::OnceLock;

use super::builtin_interfaces::Duration;
use super::cdr::CdrWriter;
use super::schema::bundled_schema_text;
use super::std_msgs::Header;
use super::RosMessage;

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

impl RosMessage for JointTrajectoryPoint {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/JointTrajectoryPoint";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        w.write_f64_seq(&self.positions);
        w.write_f64_seq(&self.velocities);
        w.write_f64_seq(&self.accelerations);
        w.write_f64_seq(&self.effort);
        self.time_from_start.encode(w);
    }
}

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

impl RosMessage for JointTrajectory {
    const TYPE_NAME: &'static str = "trajectory_msgs/msg/JointTrajectory";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    fn encode(&self, w: &mut CdrWriter) {
        self.header.encode(w);
        w.write_string_seq(&self.joint_names);
        w.write_sequence_len(self.points.len());
        for p in &self.points {
            p.encode(w);
        }
    }
}
