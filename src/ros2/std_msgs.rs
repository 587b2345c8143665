//! `std_msgs` messages: [`Header`], the stamp and frame that stamped
//! messages start with, and [`String`], one string (the URDF on
//! `/robot_description`).
//!
//! [`String`] is named as the ROS type is; inside this module the standard
//! library's string is spelled `std::string::String`.

use super::builtin_interfaces::Time;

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

ros_message!(Header = "std_msgs/msg/Header" { stamp, frame_id });

/// `std_msgs/msg/String`: one string, e.g. the robot description (URDF)
/// that `robot_state_publisher` offers on `/robot_description`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct String {
    /// The text.
    pub data: std::string::String,
}

ros_message!(String = "std_msgs/msg/String" { data });
