//! `sensor_msgs` messages: [`JointState`], the arm's measured joint state.

use super::std_msgs::Header;

/// `sensor_msgs/msg/JointState`: the state of named joints at one time.
///
/// The arrays are parallel to `name`; any of them may be empty when not
/// measured. For pumalab's revolute joints the units are rad, rad/s and
/// N·m.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct JointState {
    /// Time of the measurement; `frame_id` is usually empty.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Joint positions (rad for revolute, m for prismatic joints).
    pub position: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub velocity: Vec<f64>,
    /// Joint efforts (N·m or N).
    pub effort: Vec<f64>,
}

ros_message!(JointState = "sensor_msgs/msg/JointState" {
    header, name, position, velocity, effort
});
