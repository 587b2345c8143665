//! libFuzzer target: see [`pumalab_fuzz::ros2msg_parse`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| pumalab_fuzz::ros2msg_parse(data));
