//! `foamexport permeability CASE --forchheimer` (issue 10): export a tiny, coarse REV, run it,
//! then let `permeability --forchheimer` run the sibling cases at 100× and 1000× the body force
//! and fit ρf = (μ/K)U + (c_F ρ/√K)U². Checks: the fit is in the JSON, every run converged,
//! Re_d reaches O(10), c_F > 0, the fitted K is within 10 % of the Darcy K of the case, and a
//! second call only reads the siblings (`--no-run`). With `CI=true` a missing OpenFOAM is a
//! failure; otherwise the test is skipped. 19 s here (2 cores; more under load; N = 20, 8 cells
//! per diameter, 7.3 k cells).

use std::path::Path;
use std::process::Command;

fn openfoam_available() -> bool {
    let bashrc = Path::new("/usr/share/openfoam/etc/bashrc").is_file()
        || std::fs::read_dir("/usr/lib/openfoam")
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .any(|e| e.path().join("etc/bashrc").is_file())
            })
            .unwrap_or(false)
        || std::env::var_os("WM_PROJECT_DIR").is_some()
        || std::env::var_os("FOAM_BASHRC").is_some();
    bashrc
        && Command::new("bash")
            .args([
                "-c",
                "command -v simpleFoam || ls /usr/lib/openfoam/openfoam*/platforms/*/bin/simpleFoam",
            ])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
}

#[test]
fn forchheimer_fit_over_three_forces() {
    if !openfoam_available() {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("OpenFOAM is not installed (scripts/setup.sh installs Debian's openfoam) and CI=true");
        }
        println!("skipped: OpenFOAM not installed (run scripts/setup.sh)");
        return;
    }
    let t0 = std::time::Instant::now();
    let bin = env!("CARGO_BIN_EXE_foamexport");
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("rev");
    let out = Command::new(bin)
        .args([
            "--count",
            "20",
            "--seed",
            "1",
            "--format",
            "openfoam",
            "--cfd-cells-per-diameter",
            "8",
            "--cfd-iterations",
            "1000",
            "-q",
            "-o",
        ])
        .arg(&prefix)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "export: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let case = dir.path().join("rev_openfoam");
    let run = Command::new(case.join("Allrun"))
        .current_dir(&case)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "Allrun: {}\n{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    let json = dir.path().join("f.json");
    let perm = |extra: &[&str]| {
        let o = Command::new(bin)
            .arg("permeability")
            .arg(&case)
            .args(["--forchheimer", "--forchheimer-factors", "1,100,1000", "--json"])
            .arg(&json)
            .args(extra)
            .output()
            .unwrap();
        let s = String::from_utf8_lossy(&o.stdout).to_string();
        println!("{s}");
        assert!(
            o.status.success(),
            "permeability: {s}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let v = perm(&[]);
    let f = &v["forchheimer"];
    let k = v["permeability_m2"].as_f64().unwrap();
    let kf = f["permeability_m2"].as_f64().unwrap();
    let cf = f["c_f"].as_f64().unwrap();
    assert_eq!(f["all_converged"], true, "{f}");
    assert_eq!(f["points"].as_array().unwrap().len(), 3, "{f}");
    assert!(f["max_reynolds"].as_f64().unwrap() > 3.0, "{f}");
    assert!(cf > 0.0 && cf < 10.0, "c_F = {cf}");
    assert!(((kf - k) / k).abs() < 0.1, "K fit {kf} vs Darcy {k}");
    for x in ["100", "1000"] {
        assert!(dir
            .path()
            .join(format!("rev_openfoam_x{x}/log.simpleFoam"))
            .is_file());
    }
    // Second call: reads the finished siblings, runs nothing, same fit.
    let v2 = perm(&["--no-run"]);
    assert_eq!(v2["forchheimer"]["c_f"], f["c_f"]);
    assert!(v2["forchheimer"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .all(|p| p["ran_now"] == false));
    println!("forchheimer test: {:.1} s", t0.elapsed().as_secs_f64());
}
