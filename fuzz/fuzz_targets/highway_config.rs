//! Fuzz target `highway_config`: its body is `fuzz_harness::target("highway_config")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("highway_config", data));
