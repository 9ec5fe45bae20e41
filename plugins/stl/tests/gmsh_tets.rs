//! External acceptance by a mesher: gmsh (pip wheel) fills each STL we write with tetrahedra
//! (the STL triangles kept as the boundary mesh) and the tetrahedra's volume must equal the
//! volume our check reports. A surface that is not closed, self-intersects or is inside out
//! fails here even if it passes edge-pairing checks. With `CI=true` a missing gmsh, trimesh
//! or numpy is a failure; otherwise the test is skipped with a line.

mod common;
use common::*;
use foamexport_api::ExportOptions;
use std::path::Path;
use std::process::Command;

fn python_has(modules: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok && std::env::var("CI").as_deref() == Ok("true") {
        panic!("python3 modules {modules} missing (scripts/setup.sh installs them) and CI=true");
    }
    if !ok {
        println!("skipped: python3 modules {modules} not installed (run scripts/setup.sh)");
    }
    ok
}

/// (signed tet volume in file units³, tetrahedra, shells) from `gmsh_stl_check.py`.
fn gmsh_tets(stl: &Path) -> (f64, usize, usize) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gmsh_stl_check.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(stl)
        .output()
        .expect("run python3");
    assert!(
        o.status.success(),
        "gmsh could not tet-mesh {}: {}{}",
        stl.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let s = String::from_utf8_lossy(&o.stdout);
    let f: Vec<&str> = s.split_whitespace().collect();
    (
        f[0].parse().unwrap(),
        f[1].parse().unwrap(),
        f[2].parse().unwrap(),
    )
}

fn check_scene(scene: &foamexport_api::Scene, tol: f64, name: &str) {
    if !python_has("gmsh, trimesh, numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let opts = ExportOptions {
        tolerance: Some(tol),
        extra: [("units".to_string(), "um".to_string())].into_iter().collect(),
    };
    let (fluid, solid, outcomes) = export(scene, &opts, dir.path(), name);
    assert!(outcomes.iter().all(|x| x.passed));
    for file in [&fluid, &solid] {
        let ours = outcomes
            .iter()
            .find(|x| x.name == "stl-manifold" && &x.file == file)
            .unwrap()
            .figures["volume"];
        let (tets_volume, tets, shells) = gmsh_tets(file);
        assert!(tets > 0);
        // gmsh reads the ASCII coordinates to the last bit; the sums differ by rounding only.
        assert!(
            (tets_volume - ours).abs() <= 1e-7 * ours.abs(),
            "{}: gmsh tetrahedra {tets_volume:e} vs our volume {ours:e}",
            file.display()
        );
        println!(
            "gmsh ok: {} filled by {tets} tetrahedra in {shells} shell(s), volume {tets_volume:e} (ours {ours:e})",
            file.display()
        );
    }
}

#[test]
fn gmsh_tet_meshes_the_small_pair_with_its_volume() {
    check_scene(&small_scene(), 2e-6, "small");
}

#[test]
fn gmsh_tet_meshes_a_random_pair_with_its_volume() {
    check_scene(&random_scene(25, 1, 1e-3, 0.14e-3), 1e-6, "rand");
}

/// The SVPGen REV (100 spheres): 3–4 minutes of gmsh on 2 cores; run with `--ignored`.
#[test]
#[ignore]
fn gmsh_tet_meshes_the_svpgen_pair_with_its_volume() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt");
    let sc = foamexport_text::svpgen::read_svpgen(&path, &Default::default())
        .unwrap()
        .scene;
    check_scene(&sc, 3e-6, "svp");
}
