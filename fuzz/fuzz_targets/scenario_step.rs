//! Fuzz target `scenario_step`: its body is `fuzz_harness::target("scenario_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("scenario_step", data));
