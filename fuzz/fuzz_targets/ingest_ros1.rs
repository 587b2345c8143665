//! libFuzzer target: see [`pumalab_fuzz::ingest_ros1`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| pumalab_fuzz::ingest_ros1(data));
