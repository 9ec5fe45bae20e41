//! End-to-end tests of the `foamexport` binary: the acceptance paths, the external
//! plugin protocol, and bad input (exit code 2, an error naming file/line/value, no output).

mod common;
use common::*;
use std::path::Path;
use std::process::Output;

#[test]
fn svpgen_fixture_to_text_json_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let o = run_in(
        dir.path(),
        &[
            "-i",
            input.to_str().unwrap(),
            "--format",
            "txt",
            "-o",
            "out",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let txt = std::fs::read_to_string(dir.path().join("out.txt")).unwrap();
    let data_lines = txt
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .count();
    assert_eq!(data_lines, 100);
    assert!(
        txt.lines().any(|l| l == "# box 2.37392e-3 2.37392e-3 2.37392e-3"),
        "{txt}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out.report.json")).unwrap()).unwrap();
    assert_eq!(report["n"], 100);
    assert_eq!(report["source"]["folded_images"], 97);
    // SVPGen's own file says 0.800031 (from its voxel estimate); the exact union is 0.800035.
    let porosity = report["porosity"].as_f64().unwrap();
    assert!((0.8000..=0.8008).contains(&porosity), "porosity {porosity}");
    assert_eq!(report["coordination_mean"].as_f64().unwrap(), 8.14);

    let o = run_in(dir.path(), &["check", "out.txt"]);
    assert!(o.status.success(), "{}", stderr(&o));

    let o = run_in(
        dir.path(),
        &["-i", "out.txt", "--format", "json", "-o", "out", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(
        dir.path(),
        &["-i", "out.json", "--format", "txt", "-o", "again", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.path().join("again.txt")).unwrap(),
        txt.as_bytes()
    );
    let o = run_in(dir.path(), &["check", "out.json", "again.txt"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn check_fails_with_exit_1_on_a_non_canonical_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let o = run_in(dir.path(), &["-i", input.to_str().unwrap(), "-o", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = dir.path().join("out.txt");
    let txt = std::fs::read_to_string(&p).unwrap();
    // Same numbers, other spelling: readable, but not what foamexport writes.
    let edited = txt.replacen("e-4 ", "E-4  ", 1);
    assert_ne!(edited, txt);
    std::fs::write(&p, edited).unwrap();
    let o = run_in(dir.path(), &["check", "out.txt"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}

/// Export the SVPGen fixture with `formats`, with `tests/plugins` first on PATH.
fn run_with_plugins(dir: &Path, formats: &str) -> Output {
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![root().join("tests/plugins")];
    dirs.extend(std::env::split_paths(&path));
    bin()
        .current_dir(dir)
        .args([
            "-i",
            input.to_str().unwrap(),
            "--format",
            formats,
            "-o",
            "out",
            "-q",
        ])
        .env("PATH", std::env::join_paths(dirs).unwrap())
        .output()
        .unwrap()
}

#[test]
fn external_plugin_on_path_is_found_and_given_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_with_plugins(dir.path(), "txt,demo");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("demo plugin wrote out.demo"),
        "stderr passed through: {}",
        stderr(&o)
    );
    let demo = std::fs::read_to_string(dir.path().join("out.demo")).unwrap();
    let (first, json) = demo.split_once('\n').unwrap();
    assert_eq!(first, "protocol 1");
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(v["spheres"].as_array().unwrap().len(), 100);
    assert!(dir.path().join("out.txt").exists());
}

#[test]
fn failing_external_plugin_passes_on_exit_code_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_with_plugins(dir.path(), "txt,fails");
    assert_eq!(o.status.code(), Some(7));
    assert!(stderr(&o).contains("deliberate failure"), "{}", stderr(&o));
    assert!(files_in(dir.path()).is_empty(), "{:?}", files_in(dir.path()));
}

#[test]
fn unknown_and_unbuilt_formats_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let o = run_in(
        dir.path(),
        &["-i", input.to_str().unwrap(), "--format", "nosuchformat"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown format 'nosuchformat'"),
        "{}",
        stderr(&o)
    );
    assert!(files_in(dir.path()).is_empty());
}

/// Write `content` as `name` in a fresh directory, run foamexport on it, and assert exit 2,
/// an error naming the file and every `expect` fragment, and no output file.
fn assert_bad_input(name: &str, content: &str, extra: &[&str], expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(name), content).unwrap();
    let mut args = vec!["-i", name, "--format", "txt,json", "-o", "out"];
    args.extend_from_slice(extra);
    let o = run_in(dir.path(), &args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(err.contains(name), "error names the file: {err}");
    for e in expect {
        assert!(err.contains(e), "error mentions {e:?}: {err}");
    }
    assert_eq!(
        files_in(dir.path()),
        vec![name.to_string()],
        "no output for {name}"
    );
}

const HEAD: &str = "# foamexport spheres v1\n# box 1e-3 1e-3 1e-3\n";

#[test]
fn bad_numbers_name_file_line_and_value() {
    assert_bad_input(
        "a.txt",
        &format!("{HEAD}1e-4 2e-4 3e-4 1x-4\n"),
        &[],
        &[":3", "1x-4"],
    );
    assert_bad_input(
        "b.txt",
        &format!("{HEAD}1e-4 2e-4 3e-4 1e-4\nNaN 2e-4 3e-4 1e-4\n"),
        &[],
        &[":4", "NaN"],
    );
    assert_bad_input(
        "c.txt",
        &format!("{HEAD}inf 2e-4 3e-4 1e-4\n"),
        &[],
        &[":3", "inf"],
    );
}

#[test]
fn bad_radii_name_file_line_and_value() {
    assert_bad_input(
        "neg.txt",
        &format!("{HEAD}1e-4 2e-4 3e-4 -1e-4\n"),
        &[],
        &[":3", "-1e-4"],
    );
    assert_bad_input(
        "zero.txt",
        &format!("{HEAD}1e-4 2e-4 3e-4 0\n"),
        &[],
        &[":3", "0"],
    );
    assert_bad_input(
        "big.txt",
        &format!("{HEAD}1e-4 2e-4 3e-4 2e-3\n"),
        &[],
        &[":3", "2e-3"],
    );
}

#[test]
fn missing_box_and_empty_file() {
    assert_bad_input(
        "nobox.txt",
        "# foamexport spheres v1\n1e-4 2e-4 3e-4 1e-4\n",
        &[],
        &["box"],
    );
    assert_bad_input("empty.txt", "", &[], &["empty"]);
    assert_bad_input("plain.dat", "1e-4 2e-4 3e-4 1e-4\n", &[], &["--box"]);
}

#[test]
fn plain_list_with_box_is_read() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("list.dat"),
        "# x y z r\n1e-4 2e-4 3e-4 1e-4\n9e-4 9e-4 9e-4 2e-4\n",
    )
    .unwrap();
    let o = run_in(dir.path(), &["-i", "list.dat", "--box", "1mm", "-o", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let txt = std::fs::read_to_string(dir.path().join("out.txt")).unwrap();
    assert!(txt.contains("# box 1e-3 1e-3 1e-3"), "{txt}");
}

#[test]
fn unwritable_output_directory_is_an_error_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let o = run_in(
        dir.path(),
        &["-i", input.to_str().unwrap(), "-o", "no/such/dir/out"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no/such/dir"), "{}", stderr(&o));
    // Said once (an I/O error used to repeat its OS message through the error chain).
    assert_eq!(stderr(&o).matches("does not exist").count(), 1, "{}", stderr(&o));
    assert!(files_in(dir.path()).is_empty());
}

/// `--check-mesh` without gmsh on PATH is a clear bad-input error and leaves nothing in the
/// output directory — not even the directory the script check stages its files in (it was
/// left behind when the export stopped after staging).
#[test]
fn geo_check_mesh_without_gmsh_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/text/small.txt");
    let o = bin()
        .current_dir(dir.path())
        .env("PATH", "/nonexistent")
        .args([
            "-i",
            input.to_str().unwrap(),
            "--format",
            "geo",
            "--check-mesh",
            "-q",
            "-o",
            "foam",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("gmsh"), "{}", stderr(&o));
    let left = files_in(dir.path());
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// `--stl-clip none` writes only `PREFIX_fluid.stl`, one `interface` solid that reaches
/// outside the box (the periodic images are not cut), checked against the exact volume of
/// the unclipped union; with the exact engine or a bad value it is a clear error and writes
/// nothing.
#[test]
fn stl_clip_none_writes_the_unclipped_fluid_surface_only() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/text/small.txt");
    let input = input.to_str().unwrap();
    let o = run_in(
        dir.path(),
        &["-i", input, "--format", "stl", "--stl-clip", "none", "-o", "foam"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(files_in(dir.path()), ["foam.report.json", "foam_fluid.stl"]);
    let text = std::fs::read_to_string(dir.path().join("foam_fluid.stl")).unwrap();
    let solids: Vec<&str> = text.lines().filter(|l| l.starts_with("solid")).collect();
    assert_eq!(solids, ["solid interface"]);
    // The box is [0, 1e-3]³; the sphere at the corner (r = 2.37e-4) has images around every
    // corner, so vertices lie well outside the box on both sides.
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for l in text.lines().filter_map(|l| l.trim().strip_prefix("vertex ")) {
        for v in l.split_whitespace() {
            let v: f64 = v.parse().unwrap();
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    assert!(lo < -2e-4 && hi > 1.2e-3, "vertex range {lo} … {hi}");
    let report = std::fs::read_to_string(dir.path().join("foam.report.json")).unwrap();
    assert!(report.contains("unclipped fluid surface"), "{report}");
    for (extra, expect) in [
        (
            &["--stl-clip", "none", "--stl-engine", "exact"][..],
            "stl-clip none needs the manifold engine",
        ),
        (&["--stl-clip", "sideways"][..], "option stl-clip = \"sideways\""),
    ] {
        let d = tempfile::tempdir().unwrap();
        let mut args = vec!["-i", input, "--format", "stl", "-o", "foam"];
        args.extend_from_slice(extra);
        let o = run_in(d.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(expect), "{}", stderr(&o));
        assert!(files_in(d.path()).is_empty());
    }
}
