//! Fuzz target `cartpole_step`: its body is `fuzz_harness::target("cartpole_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("cartpole_step", data));
