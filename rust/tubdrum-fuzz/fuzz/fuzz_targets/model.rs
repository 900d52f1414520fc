//! libFuzzer entry of the `model` target (see tubdrum_fuzz::model).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::model(data));
