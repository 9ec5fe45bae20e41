//! External acceptance: OpenCASCADE (`occ_check.py`, cadquery-ocp wheel) and gmsh
//! (`gmsh_check.py`, gmsh wheel) read our files. Without python3 or the modules the tests
//! fail when `CI=true` and print a skip line otherwise (`scripts/setup.sh` installs them).

mod common;

use common::*;
use foamexport_api::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join(name)
}

/// Whether python3 with OCP and gmsh is available; panics under CI=true if not.
fn have_python() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import OCP, gmsh"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("CI=true but python3 with the OCP (cadquery-ocp) and gmsh modules is missing: run scripts/setup.sh");
        }
        println!("SKIP: python3 with OCP and gmsh not available (pip install cadquery-ocp gmsh)");
    }
    ok
}

fn run(script_name: &str, args: &[String]) -> String {
    let out = Command::new("python3")
        .arg(script(script_name))
        .args(args)
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{script_name} failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{script_name}: {}", stdout.trim());
    stdout
}

/// Export `scene` with `kv`, then OCC must accept it with the exact volumes and gmsh must
/// mesh it in `dim` dimensions (3: tetrahedra in every volume; 2: triangles on every face).
fn accept(scene: &Scene, kv: &[(&str, &str)], name: &str) {
    accept_dim(scene, kv, name, 3)
}

fn accept_dim(scene: &Scene, kv: &[(&str, &str)], name: &str, dim: u8) {
    let dir = tempfile::tempdir().unwrap();
    let (path, outcomes) = export_to(scene, &opts(kv), dir.path(), name);
    let vol = outcomes.iter().find(|c| c.name == "step-volume").unwrap();
    let mut args = vec![path.display().to_string()];
    for (k, key) in [("fluid", "exact_fluid_volume"), ("solid", "exact_solid_volume")] {
        if let Some(v) = vol.figures.get(key) {
            args.push(format!("--{k}"));
            args.push(format!("{v:e}"));
        }
    }
    if let Some(v) = vol.figures.get("spheres_volume") {
        args.push("--spheres".into());
        args.push(format!("{v:e}"));
        args.push("--box".into());
        args.push(format!("{:e}", scene.periodic_box.volume()));
    }
    run("occ_check.py", &args);
    run(
        "gmsh_check.py",
        &[path.display().to_string(), "--dim".into(), dim.to_string()],
    );
}

#[test]
fn occ_and_gmsh_accept_the_small_scene() {
    if have_python() {
        accept(&small_scene(), &[], "small");
    }
}

#[test]
fn occ_and_gmsh_accept_millimetres_and_single_bodies() {
    if have_python() {
        accept(&small_scene(), &[("units", "mm")], "small_mm");
        accept(&small_scene(), &[("step-body", "solid")], "small_solid");
    }
}

#[test]
fn occ_and_gmsh_accept_primitives() {
    if have_python() {
        accept(&small_scene(), &[("step-mode", "primitives")], "prims");
    }
}

#[test]
fn occ_and_gmsh_accept_svpgen() {
    if !have_python() {
        return;
    }
    let sv = foamexport_text::svpgen::read_svpgen(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt"),
        &Default::default(),
    )
    .unwrap()
    .scene;
    // gmsh: surface mesh only. Its 3D mesher fails on these at coarse sizes ("PLC Error: a
    // segment and a facet intersect": coarse triangles of neighbouring curved faces cross)
    // and takes minutes at fine sizes; see docs/step.md.
    accept_dim(&sv, &[], "svpgen", 2);
}

/// Random 30-sphere scenes: OCC's volumes within 1e-6 of the box. This failed (3.7e-6 /
/// 5.3e-6 of the box for seed 1) until every sphere got one frame shared by its images and
/// every arc was split where it crosses a seam (`writer::seam_splits`): OCC's reader had been
/// splitting loops itself and integrating some faces wrongly.
#[test]
fn occ_random_scenes_volume() {
    if !have_python() {
        return;
    }
    for seed in [1, 2] {
        accept_dim(
            &random_scene(30, seed, 1e-3, 0.14e-3),
            &[],
            &format!("rand{seed}"),
            2,
        );
    }
}

#[test]
fn occ_and_gmsh_accept_rev100() {
    if !have_python() {
        return;
    }
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/step/rev100.txt");
    if !p.exists() {
        println!("SKIP: fixtures/step/rev100.txt missing");
        return;
    }
    let bytes = std::fs::read(&p).unwrap();
    let scene = foamexport_text::text_format::parse_text(&p, &bytes, &Default::default()).unwrap();
    accept_dim(&scene, &[], "rev100", 2);
}
