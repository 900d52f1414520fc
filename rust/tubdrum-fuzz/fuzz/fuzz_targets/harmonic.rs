//! libFuzzer entry of the `harmonic` target (see tubdrum_fuzz::harmonic).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tubdrum_fuzz::harmonic(data));
