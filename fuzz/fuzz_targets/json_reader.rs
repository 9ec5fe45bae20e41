//! Fuzz target: see `fuzz/cases.rs` (`json_reader`) for the property it checks.
#![no_main]
#[path = "../cases.rs"]
#[allow(dead_code)]
mod cases;

libfuzzer_sys::fuzz_target!(|data: &[u8]| cases::json_reader(data));
