//! `sensor_msgs` messages: [`JointState`], the arm's measured joint state.

use std::sync::OnceLock;

use super::cdr::CdrWriter;
use super::schema::bundled_schema_text;
use super::std_msgs::Header;
use super::RosMessage;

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

impl RosMessage for JointState {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/JointState";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.header.encode(w);
        w.write_string_seq(&self.name);
        w.write_f64_seq(&self.position);
        w.write_f64_seq(&self.velocity);
        w.write_f64_seq(&self.effort);
    }
}
