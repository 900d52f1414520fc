//! libFuzzer entry of the `scenario_text` target (see tubdrum_fuzz::scenario_text).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::scenario_text(data));
