//! Fuzz target `q_table`: its body is `fuzz_harness::target("q_table")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    (fuzz_harness::target("q_table").expect("a target of the harness").run)(data)
});
