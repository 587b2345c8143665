//! puma-analyze: inspect, decode, analyze, export and plot robot logs: MCAP
//! files, rosbag2 bags (mcap or sqlite3 storage), bare .db3 files, ROS 1 bags.
#![deny(missing_docs)]

pub use bag_reader::{atomic, cdr, convert, ingest, msgdefs, ros2msg};
pub mod chain;
pub mod cli;
pub mod commands;
pub mod export;
pub mod feed;
pub mod figures;
pub mod metrics;
pub mod names;
pub mod report;
pub mod runlog;
pub mod series;
pub mod sweep;
