//! Fuzz target `checkpoint`: its body is `fuzz_harness::target("checkpoint")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("checkpoint", data));
