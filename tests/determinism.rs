//! Same inputs and seed → byte-identical outputs at any thread count (the report's `timings`
//! excepted, which is why the report is compared without them).

use std::path::Path;
use std::process::Command;

fn run(dir: &Path, threads: &str, prefix: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_foamexport"))
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads)
        .args([
            "-n",
            "60",
            "--seed",
            "7",
            "--format",
            "txt,json",
            "--check-brep",
            "-q",
            "-o",
            prefix,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn report_without_timings(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let obj = v.as_object_mut().unwrap();
    obj.remove("timings");
    obj.remove("outputs");
    if let Some(g) = obj.get_mut("generator").and_then(|g| g.as_object_mut()) {
        g.remove("timings");
    }
    v
}

#[test]
fn outputs_identical_at_one_and_two_threads() {
    // Same prefix in two directories, so that file names in the reports agree too.
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    run(one.path(), "1", "rev");
    run(two.path(), "2", "rev");
    for ext in ["txt", "json"] {
        let a = std::fs::read(one.path().join(format!("rev.{ext}"))).unwrap();
        let b = std::fs::read(two.path().join(format!("rev.{ext}"))).unwrap();
        assert!(a == b, "{ext} differs between 1 and 2 threads");
    }
    assert_eq!(
        report_without_timings(&one.path().join("rev.report.json")),
        report_without_timings(&two.path().join("rev.report.json"))
    );
}
