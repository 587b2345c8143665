//! `rosgraph_msgs` messages: [`Clock`], the simulated time published on
//! `/clock` for `use_sim_time` readers.

use super::builtin_interfaces::Time;

/// `rosgraph_msgs/msg/Clock`: the current simulated time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Clock {
    /// Simulated time.
    pub clock: Time,
}

ros_message!(Clock = "rosgraph_msgs/msg/Clock" { clock });
