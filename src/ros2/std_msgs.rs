//! `std_msgs` messages: [`Header`], the stamp and frame that stamped
//! messages start with, and [`String`], one string (the URDF on
//! `/robot_description`).
//!
//! [`String`] is named as the ROS type is; inside this module the standard
//! library's string is spelled `std::string::String`.

use std::sync::OnceLock;

use super::builtin_interfaces::Time;
use super::cdr::CdrWriter;
use super::schema::bundled_schema_text;
use super::RosMessage;

/// `std_msgs/msg/Header`: when data was taken and in which frame.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Header {
    /// Time the data refers to.
    pub stamp: Time,
    /// Frame the data is expressed in (e.g. `"base_link"`).
    pub frame_id: std::string::String,
}

impl Header {
    /// A header stamped `stamp_ns` nanoseconds after zero in `frame_id`.
    pub fn new(stamp_ns: u64, frame_id: impl Into<std::string::String>) -> Self {
        Self {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: frame_id.into(),
        }
    }
}

impl RosMessage for Header {
    const TYPE_NAME: &'static str = "std_msgs/msg/Header";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<std::string::String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.stamp.encode(w);
        w.write_string(&self.frame_id);
    }
}

/// `std_msgs/msg/String`: one string, e.g. the robot description (URDF)
/// that `robot_state_publisher` offers on `/robot_description`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct String {
    /// The text.
    pub data: std::string::String,
}

impl RosMessage for String {
    const TYPE_NAME: &'static str = "std_msgs/msg/String";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<std::string::String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    fn encode(&self, w: &mut CdrWriter) {
        w.write_string(&self.data);
    }
}
