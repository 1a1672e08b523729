//! Fuzz target `saved_agent`: its body is `fuzz_harness::target("saved_agent")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("saved_agent", data));
