//! Fuzz target `highway_config`: its body is `fuzz_harness::target("highway_config")`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    (fuzz_harness::target("highway_config").expect("a target of the harness").run)(data)
});
