//! Fuzz target `vec_env_step`: its body is `fuzz_harness::target("vec_env_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("vec_env_step", data));
