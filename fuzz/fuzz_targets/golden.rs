//! Fuzz target `golden`: its body is `fuzz_harness::target("golden")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("golden", data));
