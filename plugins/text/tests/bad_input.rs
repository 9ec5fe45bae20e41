//! One test per bad-input case: the message names the file, the line and the bad value.

mod common;

use common::read_error;
use foamexport_api::ReadOptions;

const HEAD: &str = "# foamexport spheres v1\n# box 1e-3 1e-3 1e-3\n";

/// Read `body` (after the standard header) from `name`, expect an error at `line` naming
/// `value`.
fn txt_error(name: &str, body: &str, line: usize, value: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        name,
        &format!("{HEAD}{body}"),
        &ReadOptions::default(),
    );
    assert_located(&e, name, line, value);
    e
}

fn assert_located(e: &str, name: &str, line: usize, value: &str) {
    assert!(e.contains(&format!("{name}:{line}:")), "no {name}:{line} in: {e}");
    assert!(e.contains(&format!("{value:?}")), "no value {value:?} in: {e}");
}

#[test]
fn malformed_number() {
    let e = txt_error("num.txt", "1e-4 2e-4 3e-4 1e-4\n1e-4 2x-4 3e-4 1e-4\n", 4, "2x-4");
    assert!(e.contains("not a number"), "{e}");
}

#[test]
fn nan() {
    let e = txt_error("nan.txt", "1e-4 NaN 3e-4 1e-4\n", 3, "NaN");
    assert!(e.contains("not a finite number"), "{e}");
}

#[test]
fn infinity() {
    let e = txt_error("inf.txt", "1e-4 2e-4 inf 1e-4\n", 3, "inf");
    assert!(e.contains("not a finite number"), "{e}");
    // An overflowing literal parses to infinity and is rejected the same way.
    txt_error("inf2.txt", "1e-4 2e-4 3e-4 1e400\n", 3, "1e400");
}

#[test]
fn negative_radius() {
    let e = txt_error("neg.txt", "1e-4 2e-4 3e-4 -1e-4\n", 3, "-1e-4");
    assert!(e.contains("radius"), "{e}");
}

#[test]
fn zero_radius() {
    let e = txt_error("zero.txt", "1e-4 2e-4 3e-4 0e0\n", 3, "0e0");
    assert!(e.contains("radius"), "{e}");
}

#[test]
fn radius_not_smaller_than_box() {
    let e = txt_error("big.txt", "1e-4 2e-4 3e-4 1e-3\n", 3, "1e-3");
    assert!(e.contains("not smaller than the smallest box edge"), "{e}");
}

#[test]
fn missing_box() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "nobox.txt",
        "# foamexport spheres v1\n# seed 3\n1e-4 2e-4 3e-4 1e-4\n",
        &ReadOptions::default(),
    );
    assert_located(&e, "nobox.txt", 3, "1e-4 2e-4 3e-4 1e-4");
    assert!(e.contains("missing box"), "{e}");
    // Headers only: no line to point at, the file is named.
    let e = read_error(
        dir.path(),
        "nobox2.txt",
        "# foamexport spheres v1\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("nobox2.txt") && e.contains("missing box"), "{e}");
}

#[test]
fn empty_file() {
    let dir = tempfile::tempdir().unwrap();
    // An empty .txt has no magic, so it would go to the plain reader; ask txt directly.
    let path = dir.path().join("empty.txt");
    std::fs::write(&path, "").unwrap();
    let txt = &foamexport_text::readers()[1];
    assert_eq!(txt.name(), "txt");
    let e = txt.read(&path, &ReadOptions::default()).unwrap_err().to_string();
    assert_located(&e, "empty.txt", 1, "");
    assert!(e.contains("empty file"), "{e}");
}

#[test]
fn no_spheres() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(dir.path(), "none.txt", HEAD, &ReadOptions::default());
    assert!(e.contains("none.txt") && e.contains("no spheres"), "{e}");
}

#[test]
fn wrong_first_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("magic.txt");
    std::fs::write(&path, "# foamexport spheres v0\n").unwrap();
    let txt = &foamexport_text::readers()[1];
    let e = txt.read(&path, &ReadOptions::default()).unwrap_err().to_string();
    assert_located(&e, "magic.txt", 1, "# foamexport spheres v0");
}

#[test]
fn wrong_field_count() {
    let e = txt_error("fields.txt", "1e-4 2e-4 3e-4\n", 3, "1e-4 2e-4 3e-4");
    assert!(e.contains("expected 4 fields"), "{e}");
}

#[test]
fn centre_outside_box() {
    let e = txt_error("outside.txt", "1e-4 1.5e-3 3e-4 1e-4\n", 3, "1.5e-3");
    assert!(e.contains("y coordinate outside the box"), "{e}");
}

#[test]
fn bad_header_values() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "hdr.txt",
        "# foamexport spheres v1\n# box 1e-3 -1e-3 1e-3\n",
        &ReadOptions::default(),
    );
    assert_located(&e, "hdr.txt", 2, "-1e-3");
    let e = read_error(
        dir.path(),
        "seed.txt",
        &format!("{HEAD}# seed -4\n"),
        &ReadOptions::default(),
    );
    assert_located(&e, "seed.txt", 3, "-4");
    let e = read_error(
        dir.path(),
        "dup.txt",
        &format!("{HEAD}# box 1 1 1\n"),
        &ReadOptions::default(),
    );
    assert_located(&e, "dup.txt", 3, "box");
}

#[test]
fn missing_comin_file() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "7_sphin.txt",
        "\t1e-4\t2e-4\t3e-4\t1e-4\n",
        &ReadOptions::default(),
    );
    let comin = dir.path().join("7_comin.txt");
    assert!(e.contains(&comin.display().to_string()), "{e}");
    assert!(e.contains("missing SVPGen companion file"), "{e}");
}

#[test]
fn svpgen_count_mismatch_names_both_numbers() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("8_comin.txt"),
        "\t1e-3\n\t1e-3\n\t1e-3\n\t0.5\n\t1e-4\n\t2\n\t1\n",
    )
    .unwrap();
    let e = read_error(
        dir.path(),
        "8_sphin.txt",
        "\t1e-4\t2e-4\t3e-4\t1e-4\n",
        &ReadOptions::default(),
    );
    assert_located(&e, "8_comin.txt", 6, "2");
    assert!(e.contains("folds to 1 primitives"), "{e}");
}

#[test]
fn svpgen_bad_number_in_sphin() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("9_comin.txt"),
        "\t1e-3\n\t1e-3\n\t1e-3\n\t0.5\n\t1e-4\n\t1\n\t1\n",
    )
    .unwrap();
    let e = read_error(
        dir.path(),
        "9_sphin.txt",
        "\t1e-4\t2e-4\t3e-4\t1e-4\n\t1e-4\t2e-4\tnan\t1e-4\n",
        &ReadOptions::default(),
    );
    assert_located(&e, "9_sphin.txt", 2, "nan");
}

#[test]
fn plain_list_without_box() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(dir.path(), "list.csv", "1,2,3,0.5\n", &ReadOptions::default());
    assert!(e.contains("list.csv"), "{e}");
    assert!(
        e.contains("a plain x y z r list carries no box: give --box L or Lx,Ly,Lz"),
        "{e}"
    );
}

#[test]
fn plain_list_bad_number() {
    let dir = tempfile::tempdir().unwrap();
    let opts = ReadOptions {
        box_edges: Some([1.0; 3]),
        ..ReadOptions::default()
    };
    let e = read_error(
        dir.path(),
        "list.dat",
        "# x y z r\n0.1 0.2 0.3 0.1\n0.1, 0.2, 0.3, -0.1 # bad\n",
        &opts,
    );
    assert_located(&e, "list.dat", 3, "-0.1");
}

#[test]
fn json_syntax_error_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "bad.json",
        "{\n  \"format\": \"foamexport-scene\",\n  \"version\": 1,\n  \"box\": {\"edges\": [1, 1, oops]}\n}\n",
        &ReadOptions::default(),
    );
    assert!(e.contains("bad.json:4:"), "{e}");
    assert!(e.contains("oops"), "{e}");
}

#[test]
fn json_negative_radius() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "neg.json",
        r#"{"format": "foamexport-scene", "version": 1, "box": {"edges": [1, 1, 1]},
            "spheres": [{"centre": [0.5, 0.5, 0.5], "radius": -0.25}]}"#,
        &ReadOptions::default(),
    );
    assert!(e.contains("neg.json") && e.contains("spheres[0].radius"), "{e}");
    assert!(e.contains("-2.5e-1"), "{e}");
}

#[test]
fn json_wrong_tag() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_error(
        dir.path(),
        "tag.json",
        "{\"format\": \"other\",\n \"version\": 1, \"box\": {\"edges\": [1, 1, 1]}, \"spheres\": []}",
        &ReadOptions::default(),
    );
    assert_located(&e, "tag.json", 1, "other");
}
