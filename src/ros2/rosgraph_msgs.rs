//! `rosgraph_msgs` messages: [`Clock`], the simulated time published on
//! `/clock` for `use_sim_time` readers.

use std::sync::OnceLock;

use super::builtin_interfaces::Time;
use super::cdr::CdrWriter;
use super::schema::bundled_schema_text;
use super::RosMessage;

/// `rosgraph_msgs/msg/Clock`: the current simulated time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Clock {
    /// Simulated time.
    pub clock: Time,
}

impl RosMessage for Clock {
    const TYPE_NAME: &'static str = "rosgraph_msgs/msg/Clock";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.clock.encode(w);
    }
}
