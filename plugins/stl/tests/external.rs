//! External acceptance: admesh (Debian) and trimesh (pip) read the files we write and must
//! agree that they are closed and consistently oriented, with the volume we report.
//! With `CI=true` a missing tool is a failure; otherwise the test is skipped with a line.

mod common;
use common::*;
use foamexport_api::{ExportOptions, ReadOptions};
use std::path::Path;
use std::process::Command;

fn tool_available(cmd: &str, args: &[&str]) -> bool {
    Command::new(cmd)
        .args(args)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn require(name: &str, ok: bool) -> bool {
    if ok {
        return true;
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{name} is not installed (scripts/setup.sh installs it) and CI=true");
    }
    println!("skipped: {name} not installed (run scripts/setup.sh)");
    false
}

fn opts(tol: f64, extra: &[(&str, &str)]) -> ExportOptions {
    ExportOptions {
        tolerance: Some(tol),
        extra: extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

/// admesh 0.98 reads one `solid` per ASCII file: merge our named patches into one.
fn single_solid(src: &Path, dst: &Path) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut out = String::from("solid all\n");
    for l in text.lines() {
        if !(l.starts_with("solid") || l.starts_with("endsolid")) {
            out.push_str(l);
            out.push('\n');
        }
    }
    out.push_str("endsolid all\n");
    std::fs::write(dst, out).unwrap();
}

fn admesh_field(out: &str, key: &str) -> Option<f64> {
    let line = out.lines().find(|l| l.trim_start().starts_with(key))?;
    let rest = line.split(':').nth(1)?;
    rest.split_whitespace().next()?.parse().ok()
}

fn admesh_accepts(path: &Path) {
    let o = Command::new("admesh").arg(path).output().expect("run admesh");
    let s = String::from_utf8_lossy(&o.stdout);
    for key in [
        "Total disconnected facets",
        "Edges fixed",
        "Facets removed",
        "Facets added",
        "Facets reversed",
        "Backwards edges",
        "Degenerate facets",
    ] {
        let v = admesh_field(&s, key).unwrap_or_else(|| panic!("admesh output lacks {key}:\n{s}"));
        assert_eq!(v, 0.0, "admesh {key} = {v} for {}:\n{s}", path.display());
    }
    println!(
        "admesh ok: {} ({} facets, {} parts)",
        path.display(),
        admesh_field(&s, "Number of facets").unwrap_or(-1.0),
        admesh_field(&s, "Number of parts").unwrap_or(-1.0)
    );
}

const TRIMESH: &str = r#"
import sys, trimesh
m = trimesh.load(sys.argv[1], force='mesh')
m.merge_vertices()
print(int(m.is_watertight), int(m.is_winding_consistent), repr(float(m.volume)), len(m.faces))
"#;

fn trimesh_accepts(path: &Path, volume: f64) {
    let o = Command::new("python3")
        .args(["-c", TRIMESH])
        .arg(path)
        .output()
        .expect("run python3");
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "trimesh failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let f: Vec<&str> = s.split_whitespace().collect();
    assert_eq!(
        (f[0], f[1]),
        ("1", "1"),
        "trimesh: watertight/winding for {}: {s}",
        path.display()
    );
    let v: f64 = f[2].parse().unwrap();
    assert!(
        (v - volume).abs() <= 1e-9 * volume.abs(),
        "trimesh volume {v} vs ours {volume}"
    );
    println!(
        "trimesh ok: {} watertight, winding consistent, volume {v:e} ({} faces)",
        path.display(),
        f[3]
    );
}

fn our_volume(o: &[foamexport_api::CheckOutcome], file: &Path) -> f64 {
    o.iter()
        .find(|x| x.name == "stl-manifold" && x.file == file)
        .unwrap()
        .figures["volume"]
}

fn accept_scene(scene: &foamexport_api::Scene, tol: f64, name: &str) {
    accept_scene_with(scene, tol, name, &[]);
}

/// Both files, ASCII in µm and binary in mm, with the engine options `engine`.
fn accept_scene_with(scene: &foamexport_api::Scene, tol: f64, name: &str, engine: &[(&str, &str)]) {
    let has_admesh = require("admesh", tool_available("admesh", &["--version"]));
    let has_trimesh = require("trimesh", tool_available("python3", &["-c", "import trimesh"]));
    let dir = tempfile::tempdir().unwrap();
    // ASCII in µm (trimesh merges vertices at 1e-8 file units), and binary in mm.
    let with = |more: &[(&'static str, &'static str)]| -> Vec<(&str, &str)> {
        more.iter().chain(engine.iter()).cloned().collect()
    };
    let (f, s, o) = export(scene, &opts(tol, &with(&[("units", "um")])), dir.path(), name);
    assert!(o.iter().all(|x| x.passed));
    let (bf, bs, bo) = export(
        scene,
        &opts(tol, &with(&[("units", "mm"), ("stl-binary", "true")])),
        dir.path(),
        &format!("{name}_bin"),
    );
    assert!(bo.iter().all(|x| x.passed));
    for p in [&f, &s] {
        if has_admesh {
            let one = dir.path().join("one.stl");
            single_solid(p, &one);
            admesh_accepts(&one);
        }
        if has_trimesh {
            trimesh_accepts(p, our_volume(&o, p));
        }
    }
    if has_admesh {
        admesh_accepts(&bf);
        admesh_accepts(&bs);
    }
}

#[test]
fn small_scene_accepted_by_admesh_and_trimesh() {
    accept_scene(&small_scene(), 2.5e-7, "small");
}

#[test]
fn random_scene_accepted() {
    accept_scene(&random_scene(25, 1, 1e-3, 0.14e-3), 1e-6, "rand");
}

#[test]
fn svpgen_fixture_accepted() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt");
    let sc = foamexport_text::svpgen::read_svpgen(&path, &ReadOptions::default())
        .unwrap()
        .scene;
    accept_scene(&sc, 3e-6, "svp");
}

#[test]
fn manifold_engine_small_scene_accepted_by_admesh_and_trimesh() {
    accept_scene_with(&small_scene(), 2.5e-7, "msmall", &[("stl-engine", "manifold")]);
}

#[test]
fn manifold_engine_svpgen_fixture_accepted() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt");
    let sc = foamexport_text::svpgen::read_svpgen(&path, &ReadOptions::default())
        .unwrap()
        .scene;
    accept_scene_with(
        &sc,
        3e-6,
        "msvp",
        &[("stl-engine", "manifold"), ("stl-segments", "48")],
    );
}
