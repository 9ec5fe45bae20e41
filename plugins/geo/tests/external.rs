//! External acceptance with gmsh (`gmsh_geo_check.py`, gmsh wheel). Without python3 and the
//! module the tests fail when `CI=true` and print a skip line otherwise (`scripts/setup.sh`
//! installs them).

use foamexport_api::{ExportOptions, Exporter, OutputSet, Scene};
use foamexport_geo::GeoExporter;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn read(path: &Path) -> Scene {
    let head = std::fs::read(path).unwrap();
    foamexport_text::readers()
        .into_iter()
        .find(|r| r.accepts(path, &head))
        .unwrap()
        .read(path, &Default::default())
        .unwrap()
        .scene
}

fn have_gmsh() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import gmsh, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("CI=true but python3 with the gmsh and numpy modules is missing: run scripts/setup.sh");
        }
        println!("SKIP: python3 with gmsh not available (pip install gmsh numpy)");
    }
    ok
}

/// Export `scene` in `mode` into `dir`; returns the script path.
fn export(scene: &Scene, mode: &str, dir: &Path) -> PathBuf {
    export_with(scene, mode, None, dir)
}

fn export_with(scene: &Scene, mode: &str, mesh_size: Option<f64>, dir: &Path) -> PathBuf {
    let mut o = ExportOptions::default();
    o.extra.insert("geo-mode".into(), mode.into());
    if let Some(h) = mesh_size {
        o.extra.insert("mesh-size".into(), format!("{h:e}"));
    }
    let mut out = OutputSet::new();
    GeoExporter
        .export(scene, &o, &dir.join("foam"), &mut out)
        .unwrap();
    out.commit()
        .unwrap()
        .into_iter()
        .find(|p| p.extension().unwrap() == "geo")
        .unwrap()
}

fn check(geo: &Path, args: &[String]) -> serde_json::Value {
    let out = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gmsh_geo_check.py"))
        .arg(geo)
        .args(args)
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let v: serde_json::Value =
        serde_json::from_str(text.lines().last().unwrap_or("{}")).unwrap_or_else(|e| {
            panic!(
                "gmsh_geo_check.py printed no JSON ({e}): {text} {}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    println!("{}: {v}", geo.display());
    v
}

/// gmsh opens the script: the geometry builds (merged STEP or fragments) with every physical
/// group present and non-empty, and in step mode one volume per solid of the merged file.
#[test]
fn gmsh_builds_the_geometry_and_groups() {
    if !have_gmsh() {
        return;
    }
    let cases = [
        ("text/small.txt", "step"),
        ("text/small.txt", "occ"),
        ("svpgen/0_sphin.txt", "step"),
        ("step/rev100.txt", "step"),
        ("step/rev100.txt", "occ"),
    ];
    for (rel, mode) in cases {
        let scene = read(&fixture(rel));
        let d = tempfile::tempdir().unwrap();
        let geo = export(&scene, mode, d.path());
        let v = check(&geo, &["--dim".into(), "0".into()]);
        assert_eq!(v["ok"], true, "{rel} {mode}: {v}");
        assert!(v["volumes"].as_u64().unwrap() >= 2, "{rel} {mode}: {v}");
    }
}

/// gmsh meshes the script of `rel` in 3D: every volume gets tetrahedra, the meshed fluid and
/// solid volumes are the exact ones within 1 %, and the nodes of every periodic side pair match
/// after translation (in step mode the fluid and solid share their interface faces, so the mesh
/// is conformal by construction).
fn meshes_periodically(rel: &str, mode: &str, mesh_size: Option<f64>) {
    if !have_gmsh() {
        return;
    }
    let scene = read(&fixture(rel));
    let m = foamexport_measure::measure(&scene).unwrap();
    let d = tempfile::tempdir().unwrap();
    let geo = export_with(&scene, mode, mesh_size, d.path());
    let v = check(
        &geo,
        &[
            "--fluid".into(),
            format!("{:e}", m.union_volume),
            "--solid".into(),
            format!("{:e}", m.box_volume - m.union_volume),
        ],
    );
    assert_eq!(v["ok"], true, "{rel} {mode}: {v}");
}

/// The golden small scene (a sphere 1e-7 m from a side, one at a corner, a closed pore).
#[test]
fn gmsh_meshes_the_small_scene_periodically_with_exact_volumes() {
    meshes_periodically("text/small.txt", "step", Some(2e-5));
}

/// KNOWN FAILURE (ignored; issue 7): on the SVPGen fixture and the N = 100 REV gmsh's 2D stage
/// changes the 1D meshes of some periodic curves after copying them ("Periodic meshing of
/// surface 104 with surface 82: curve 623 has 7 vertices, whereas correspondant 532 has 5";
/// both had 7 after the 1D stage), and in occ mode gmsh's own fragments give side pairs it
/// cannot mesh periodically. See docs/geo.md. Run with `--ignored`.
#[test]
#[ignore]
fn gmsh_meshes_real_revs_periodically_with_exact_volumes() {
    meshes_periodically("svpgen/0_sphin.txt", "step", None);
    meshes_periodically("step/rev100.txt", "step", None);
    meshes_periodically("step/rev100.txt", "occ", None);
}
