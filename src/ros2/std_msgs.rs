//! `std_msgs` messages: [`Header`], the stamp and frame that stamped
//! messages start with.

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
    pub frame_id: String,
}

impl Header {
    /// A header stamped `stamp_ns` nanoseconds after zero in `frame_id`.
    pub fn new(stamp_ns: u64, frame_id: impl Into<String>) -> Self {
        Self {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: frame_id.into(),
        }
    }
}

impl RosMessage for Header {
    const TYPE_NAME: &'static str = "std_msgs/msg/Header";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.stamp.encode(w);
        w.write_string(&self.frame_id);
    }
}
