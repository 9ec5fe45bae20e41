//! The property each fuzz target checks, shared by the cargo-fuzz targets
//! (`fuzz/fuzz_targets/*.rs`) and the corpus replay in the main test suite
//! (`tests/fuzz_corpus.rs`), so every corpus file and every regression found by fuzzing runs
//! in `cargo test` on stable. Each function panics only if the property fails.

use foamexport_api::ReadOptions;
use std::path::Path;

/// The foamexport `.txt` reader: an error or a valid scene; an accepted scene survives a
/// write/re-read bit for bit.
pub fn text_reader(data: &[u8]) {
    use foamexport_text::text_format::{parse_text, to_text_bytes};
    let path = Path::new("fuzz.txt");
    if let Ok(scene) = parse_text(path, data, &ReadOptions::default()) {
        scene.validate().expect("the reader accepted an invalid scene");
        let again = parse_text(path, &to_text_bytes(&scene), &ReadOptions::default())
            .expect("a scene the reader accepted does not re-read after writing");
        assert_eq!(scene.spheres, again.spheres);
    }
}

/// The JSON reader: an error or a valid scene; an accepted scene survives a write/re-read.
pub fn json_reader(data: &[u8]) {
    use foamexport_text::json_format::{parse_json, to_json_bytes};
    let path = Path::new("fuzz.json");
    if let Ok(scene) = parse_json(path, data, &ReadOptions::default()) {
        scene.validate().expect("the reader accepted an invalid scene");
        let again = parse_json(path, &to_json_bytes(&scene), &ReadOptions::default())
            .expect("a scene the reader accepted does not re-read after writing");
        assert_eq!(scene.spheres, again.spheres);
    }
}

/// The SVPGen pair reader; the input is split at its first NUL byte into `X_sphin.txt` and
/// `X_comin.txt` (no NUL: no companion file). An error or a valid scene.
pub fn svpgen_reader(data: &[u8]) {
    let (sphin, comin) = match data.iter().position(|&b| b == 0) {
        Some(k) => (&data[..k], Some(&data[k + 1..])),
        None => (data, None),
    };
    let dir = tempfile::tempdir().expect("temporary directory");
    let sphin_path = dir.path().join("0_sphin.txt");
    std::fs::write(&sphin_path, sphin).expect("write sphin");
    if let Some(c) = comin {
        std::fs::write(dir.path().join("0_comin.txt"), c).expect("write comin");
    }
    if let Ok(out) = foamexport_text::svpgen::read_svpgen(&sphin_path, &ReadOptions::default()) {
        out.scene
            .validate()
            .expect("the reader accepted an invalid scene");
    }
}

/// The plain `x y z r` list reader with a 1 mm box from the options: an error or a valid scene.
pub fn plain_reader(data: &[u8]) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("list.dat");
    std::fs::write(&path, data).expect("write list");
    let options = ReadOptions {
        box_edges: Some([1e-3, 1e-3, 1e-3]),
        ..ReadOptions::default()
    };
    if let Ok(out) = foamexport_text::plain::read_plain(&path, &options) {
        out.scene
            .validate()
            .expect("the reader accepted an invalid scene");
    }
}

/// The STEP Part 21 parser and the STEP check (structure + divergence-theorem volume):
/// errors and failed checks are fine, a panic is not.
pub fn step_check(data: &[u8]) {
    let _ = foamexport_step::parser::parse(data);
    let _ = foamexport_step::check_bytes(Path::new("fuzz.step"), data, None);
}
