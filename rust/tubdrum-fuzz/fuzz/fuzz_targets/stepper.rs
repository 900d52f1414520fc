//! libFuzzer entry of the `stepper` target (see tubdrum_fuzz::stepper).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::stepper(data));
