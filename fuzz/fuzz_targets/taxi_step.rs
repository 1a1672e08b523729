//! Fuzz target `taxi_step`: its body is `fuzz_harness::target("taxi_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("taxi_step", data));
