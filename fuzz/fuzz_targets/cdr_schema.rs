//! libFuzzer target: see [`pumalab_fuzz::cdr_schema`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| pumalab_fuzz::cdr_schema(data));
