//! Fuzz target `q_table`: its body is `fuzz_harness::target("q_table")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_harness::run("q_table", data));
