//! Fuzz target: see `fuzz/cases.rs` (`step_check`) for the property it checks.
#![no_main]
#[path = "../cases.rs"]
#[allow(dead_code)]
mod cases;

libfuzzer_sys::fuzz_target!(|data: &[u8]| cases::step_check(data));
