//! Fuzz target `scenario_config`: its body is `fuzz_harness::target("scenario_config")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("scenario_config", data));
