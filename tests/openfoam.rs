//! OpenFOAM acceptance (issue 10): export a tiny REV with `--format openfoam`, run its
//! `Allrun` (serial) with the installed OpenFOAM, read it with `foamexport permeability` and
//! check: checkMesh's coupled (cyclic) points match, K > 0 and converged, meshed porosity
//! within 2 % of exact. With `CI=true` a missing OpenFOAM is a failure; otherwise the test is
//! skipped with a printed reason. Takes about 150 s on 2 shared cores (16 cells per
//! diameter, 55 k cells, 256 SIMPLE iterations).

use std::path::Path;
use std::process::Command;

fn openfoam_available() -> bool {
    let bashrc = ["/usr/share/openfoam/etc/bashrc"]
        .iter()
        .any(|p| Path::new(p).is_file())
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
fn tiny_rev_runs_to_a_converged_permeability() {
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
            "16",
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
        "export failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let case = dir.path().join("rev_openfoam");
    for f in [
        "Allrun",
        "Allclean",
        "foamexport.json",
        "constant/triSurface/fluid.stl",
        "system/blockMeshDict",
    ] {
        assert!(case.join(f).is_file(), "{f} missing");
    }
    let run = Command::new(case.join("Allrun"))
        .current_dir(&case)
        .output()
        .unwrap();
    let tail = |name: &str| {
        let t = std::fs::read_to_string(case.join(name)).unwrap_or_default();
        t.lines()
            .rev()
            .take(30)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        run.status.success(),
        "Allrun failed: {}\n{}\nlog.snappyHexMesh:\n{}\nlog.simpleFoam:\n{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
        tail("log.snappyHexMesh"),
        tail("log.simpleFoam")
    );
    let check = std::fs::read_to_string(case.join("log.checkMesh")).unwrap();
    assert!(
        check.contains("Coupled point location match"),
        "checkMesh:\n{check}"
    );
    assert!(!check.contains("Error in coupled point"), "checkMesh:\n{check}");
    let json = dir.path().join("k.json");
    let perm = Command::new(bin)
        .arg("permeability")
        .arg(&case)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let summary = String::from_utf8_lossy(&perm.stdout).to_string();
    println!("{summary}");
    assert!(
        perm.status.success(),
        "permeability: {summary}\n{}",
        String::from_utf8_lossy(&perm.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let k = v["permeability_m2"].as_f64().unwrap();
    let pm = v["porosity_mesh"].as_f64().unwrap();
    let pe = v["porosity_exact"].as_f64().unwrap();
    assert!(k > 0.0 && k.is_finite(), "{v}");
    assert_eq!(v["converged"], true, "{v}");
    assert_eq!(v["coupled_points_match"], true, "{v}");
    assert!(
        ((pm - pe) / pe).abs() < 0.02,
        "meshed porosity {pm} vs exact {pe}"
    );
    assert!(v["reynolds"].as_f64().unwrap() < 1.0, "{v}");
    // The two estimates of the Darcy velocity (volume integral, x = 0 flux) agree.
    let kf = v["permeability_flux_m2"].as_f64().unwrap();
    assert!(((kf - k) / k).abs() < 0.05, "{k} vs {kf}");
    println!("openfoam acceptance: {:.1} s", t0.elapsed().as_secs_f64());
}
