//! The exact B-rep of real REVs — paper-default generated ones and the SVPGen sample — passes
//! its own checks and equals the independent exact measures (`--check-brep`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn brep_check(dir: &Path, args: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_foamexport"))
        .current_dir(dir)
        .args(args)
        .args(["--check-brep", "-q", "-o", "rev"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rev.report.json")).unwrap()).unwrap();
    let c = r["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "brep")
        .unwrap()
        .clone();
    assert_eq!(c["passed"], true, "{c}");
    for key in ["fluid_volume_rel_error", "interface_area_rel_error"] {
        assert!(c["figures"][key].as_f64().unwrap() < 1e-9, "{key}: {c}");
    }
    assert!(
        c["figures"]["volume_sum_rel_error"].as_f64().unwrap() < 1e-12,
        "{c}"
    );
    assert!(c["figures"]["fluid_genus"].as_f64().unwrap() > 0.0, "{c}");
    r
}

#[test]
fn paper_default_revs_have_a_valid_exact_brep() {
    for seed in ["1", "2"] {
        let dir = tempfile::tempdir().unwrap();
        brep_check(dir.path(), &["-n", "100", "--seed", seed]);
    }
}

#[test]
fn svpgen_sample_has_a_valid_exact_brep() {
    let dir = tempfile::tempdir().unwrap();
    let input = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/svpgen/0_sphin.txt");
    let r = brep_check(dir.path(), &["-i", input.to_str().unwrap()]);
    assert_eq!(r["brep"]["stats"]["spheres"], 100);
}
