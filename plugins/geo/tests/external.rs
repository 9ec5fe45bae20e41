//! External acceptance with gmsh (`gmsh_geo_check.py`, gmsh wheel). Without python3 and the
//! module the tests fail when `CI=true` and print a skip line otherwise (`scripts/setup.sh`
//! installs them).

use foamexport_api::{ExportOptions, Exporter, OutputSet, Reader, Scene};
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
    let mut o = ExportOptions::default();
    o.extra.insert("geo-mode".into(), mode.into());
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

/// KNOWN FAILURE (ignored; issue 7): the 3D periodic mesh. In step mode the STEP solids share
/// no faces, so every interface face and side curve exists twice and gmsh matches the curves of
/// a periodic pair to the wrong copy ("curve … has 14 vertices, whereas correspondant … has
/// 15"); in occ mode gmsh's fragments give side pairs it cannot mesh periodically. See
/// docs/geo.md. Run with `--ignored`.
#[test]
#[ignore]
fn gmsh_meshes_periodically_with_exact_volumes() {
    if !have_gmsh() {
        return;
    }
    for (rel, mode) in [
        ("svpgen/0_sphin.txt", "step"),
        ("step/rev100.txt", "step"),
        ("step/rev100.txt", "occ"),
    ] {
        let scene = read(&fixture(rel));
        let m = foamexport_measure::measure(&scene).unwrap();
        let d = tempfile::tempdir().unwrap();
        let geo = export(&scene, mode, d.path());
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
}
