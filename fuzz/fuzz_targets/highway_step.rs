//! Fuzz target `highway_step`: its body is `fuzz_harness::target("highway_step")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    (fuzz_harness::target("highway_step").expect("a target of the harness").run)(data)
});
