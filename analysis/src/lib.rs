//! puma-analyze: inspect, decode, analyze, export and plot robot logs: MCAP
//! files, rosbag2 bags (mcap or sqlite3 storage), bare .db3 files, ROS 1 bags.
#![deny(missing_docs)]

pub use pumalab::atomic;
pub mod cdr;
pub mod chain;
pub mod cli;
pub mod commands;
pub mod convert;
pub mod export;
pub mod feed;
pub mod figures;
pub mod ingest;
pub mod metrics;
pub mod msgdefs;
pub mod names;
pub mod report;
pub use pumalab::ros2::msg as ros2msg;
pub mod runlog;
pub mod series;
pub mod sweep;
