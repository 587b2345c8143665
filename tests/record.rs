//! Integration tests of `puma-record`: the built binary is run on built-in
//! scenarios, each test in its own temporary directory, and the files it
//! writes are read back with the `mcap` crate (and, for the stamps and the
//! first joint state, with a CDR decoder written here by hand, independent
//! of `pumalab::ros2`).
//!
//! What the Python readers make of the same files is `tests/interop.rs`.

// The modules live in tests/record/ (a crate root's `mod` would look in tests/).
#[path = "interop/cargo.rs"]
mod cargo;
#[path = "record/cli.rs"]
mod cli;
#[path = "record/format.rs"]
mod format;
#[path = "record/harness.rs"]
mod harness;
#[path = "record/read.rs"]
mod read;
#[path = "record/signals.rs"]
mod signals;

/// The start time the tests record with, Unix seconds, as given to
/// `--start-time`, and in ns.
const START_S: &str = "1700000000";
const START_NS: u64 = 1_700_000_000_000_000_000;
