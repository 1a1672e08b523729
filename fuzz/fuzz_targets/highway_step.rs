//! Fuzz target `highway_step`: its body is `fuzz_harness::target("highway_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("highway_step", data));
