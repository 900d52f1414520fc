//! libFuzzer entry of the `modal` target (see tubdrum_fuzz::modal).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::modal(data));
