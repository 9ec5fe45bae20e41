//! Replays every file of the fuzz corpora (`fuzz/corpus/<target>/`, seeds and the inputs
//! fuzzing found) through the property of its target, on stable in `cargo test`. A crash
//! found by `cargo fuzz run` is added to the corpus directory, and so becomes a regression
//! test here.

#[path = "../fuzz/cases.rs"]
#[allow(dead_code)]
mod cases;

use std::path::Path;

fn replay(target: &str, case: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no seed corpus in {}", dir.display());
    for f in files {
        let data = std::fs::read(&f).unwrap();
        let result = std::panic::catch_unwind(|| case(&data));
        assert!(result.is_ok(), "{target}: {} fails its property", f.display());
    }
}

#[test]
fn text_reader_corpus() {
    replay("text_reader", cases::text_reader);
}

#[test]
fn json_reader_corpus() {
    replay("json_reader", cases::json_reader);
}

#[test]
fn svpgen_reader_corpus() {
    replay("svpgen_reader", cases::svpgen_reader);
}

#[test]
fn plain_reader_corpus() {
    replay("plain_reader", cases::plain_reader);
}

#[test]
fn step_check_corpus() {
    replay("step_check", cases::step_check);
}
