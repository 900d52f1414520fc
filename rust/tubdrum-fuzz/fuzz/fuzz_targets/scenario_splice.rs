//! libFuzzer entry of the `scenario_splice` target (see tubdrum_fuzz::scenario_splice).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::scenario_splice(data));
