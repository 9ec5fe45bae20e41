//! Stability where methods fail: each case must end in a correct, checked result or a clear
//! error (exit 2 with a message) — never a panic (exit 101), a NaN in the report, a hang, or
//! a partial file.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Bound on any single run: a hang is a failure, not a slow test.
const RUN_LIMIT: Duration = Duration::from_secs(120);

struct Outcome {
    code: i32,
    stderr: String,
}

fn run(dir: &Path, args: &[&str]) -> Outcome {
    let mut child = Command::new(env!("CARGO_BIN_EXE_foamexport"))
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
            return Outcome {
                code: status.code().unwrap_or(-1),
                stderr,
            };
        }
        if t0.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            panic!("foamexport {args:?} did not finish within {RUN_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A run that must succeed with every check passing and finite figures in its report.
fn assert_checked(dir: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = args.to_vec();
    all.extend_from_slice(&["--check-brep", "-q", "-o", "out"]);
    let o = run(dir, &all);
    assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
    let text = std::fs::read_to_string(dir.join("out.report.json")).unwrap();
    assert!(!text.contains("NaN"), "{text}");
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["porosity", "ssa_per_m", "coordination_mean", "unbalanced_force"] {
        assert!(
            r[key].as_f64().is_some_and(f64::is_finite),
            "{args:?}: {key} = {}",
            r[key]
        );
    }
    assert!(
        r["checks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["passed"] == true),
        "{args:?}"
    );
    r
}

/// A run that must fail cleanly: exit 2, a message, no output file besides the inputs.
fn assert_clear_error(dir: &Path, args: &[&str], fragment: &str) {
    let before: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    let mut all = args.to_vec();
    all.extend_from_slice(&["-o", "out"]);
    let o = run(dir, &all);
    assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
    assert!(
        o.stderr.contains(fragment),
        "{args:?}: expected {fragment:?} in {}",
        o.stderr
    );
    let after: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(before.len(), after.len(), "{args:?} left files: {after:?}");
}

#[test]
fn unreachable_porosity_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    assert_clear_error(dir.path(), &["-n", "40", "--porosity", "0.99"], "cap");
    assert_clear_error(dir.path(), &["-n", "40", "--porosity", "1.5"], "porosity");
}

#[test]
fn low_porosity_target_is_reached_without_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let r = assert_checked(dir.path(), &["-n", "40", "--porosity", "0.2"]);
    assert!((r["porosity"].as_f64().unwrap() - 0.2).abs() <= 1e-4);
}

#[test]
fn tiny_counts() {
    for n in ["1", "2", "3"] {
        let dir = tempfile::tempdir().unwrap();
        let r = assert_checked(dir.path(), &["-n", n, "--max-force-ratio", "1.0", "--seed", "2"]);
        assert!((r["porosity"].as_f64().unwrap() - 0.8).abs() <= 1e-4, "N = {n}");
    }
}

#[test]
fn equal_bubbles_and_extreme_polydispersity() {
    let dir = tempfile::tempdir().unwrap();
    assert_checked(dir.path(), &["-n", "50", "--std-diameter", "0"]);
    for law in ["normal", "lognormal"] {
        let dir = tempfile::tempdir().unwrap();
        let o = run(
            dir.path(),
            &[
                "-n",
                "50",
                "--distribution",
                law,
                "--std-diameter",
                "400um",
                "--check-brep",
                "-q",
                "-o",
                "out",
            ],
        );
        assert!(
            o.code == 0 || (o.code == 2 && !o.stderr.is_empty()),
            "{law}: exit {} {}",
            o.code,
            o.stderr
        );
    }
}

fn scene_file(dir: &Path, name: &str, edge: f64, spheres: &[[f64; 4]]) -> String {
    let mut s = format!("# foamexport spheres v1\n# box {edge:e} {edge:e} {edge:e}\n");
    for [x, y, z, r] in spheres {
        s.push_str(&format!("{x:e} {y:e} {z:e} {r:e}\n"));
    }
    std::fs::write(dir.join(name), s).unwrap();
    name.to_string()
}

#[test]
fn constructed_degenerate_scenes_give_checked_results_or_clear_errors() {
    let l = 1e-3;
    let r = 1e-4;
    let cases: Vec<(&str, Vec<[f64; 4]>)> = vec![
        ("tangent", vec![[3e-4, 5e-4, 5e-4, r], [5e-4, 5e-4, 5e-4, r]]),
        ("coincident", vec![[5e-4, 5e-4, 5e-4, r], [5e-4, 5e-4, 5e-4, r]]),
        (
            "nested",
            vec![[5e-4, 5e-4, 5e-4, 2.0 * r], [5.2e-4, 5e-4, 5e-4, 0.5 * r]],
        ),
        ("grazing_side", vec![[r, 5e-4, 5e-4, r]]),
        (
            "through_corner",
            vec![[r / 3f64.sqrt(), r / 3f64.sqrt(), r / 3f64.sqrt(), r]],
        ),
        ("wider_than_box", vec![[5e-4, 5e-4, 5e-4, 0.9 * l]]),
    ];
    for (name, spheres) in cases {
        let dir = tempfile::tempdir().unwrap();
        let file = scene_file(dir.path(), &format!("{name}.txt"), l, &spheres);
        let o = run(dir.path(), &["-i", &file, "--check-brep", "-q", "-o", "out"]);
        assert!(
            o.code == 0 || (o.code == 2 && o.stderr.contains("sphere")),
            "{name}: exit {} {}",
            o.code,
            o.stderr
        );
        if o.code == 0 {
            let r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.path().join("out.report.json")).unwrap())
                    .unwrap();
            assert!(r["porosity"].as_f64().is_some_and(f64::is_finite), "{name}");
        }
    }
}

#[test]
fn hostile_numbers_in_lists_are_rejected_or_handled() {
    let head = "# foamexport spheres v1\n# box 1e-3 1e-3 1e-3\n";
    for (name, line) in [
        ("nan", "NaN 5e-4 5e-4 1e-4"),
        ("huge", "5e-4 5e-4 5e-4 1e300"),
        ("huge_centre", "1e300 5e-4 5e-4 1e-4"),
        ("denormal", "5e-4 5e-4 5e-4 1e-310"),
        ("negative_zero", "5e-4 5e-4 5e-4 -0"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let file = format!("{name}.txt");
        std::fs::write(dir.path().join(&file), format!("{head}{line}\n")).unwrap();
        let o = run(dir.path(), &["-i", &file, "--check-brep", "-q", "-o", "out"]);
        assert!(
            o.code == 0 || (o.code == 2 && o.stderr.contains(&file)),
            "{name}: exit {} {}",
            o.code,
            o.stderr
        );
    }
}
