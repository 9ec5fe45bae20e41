//! External acceptance by OpenFOAM's own surface checker: `surfaceCheck
//! -checkSelfIntersection` (Debian's openfoam 1912, installed by scripts/setup.sh) reads the
//! fluid and solid files of both engines and must find no illegal triangle, every edge used by
//! two faces, no self-intersection, and one consistent orientation per connected part. That is
//! what snappyHexMesh needs of a surface. With `CI=true` a missing OpenFOAM is a failure;
//! otherwise the test is skipped with a line.

mod common;
use common::*;
use foamexport_api::{ExportOptions, ReadOptions};
use std::path::Path;
use std::process::Command;

/// Sources OpenFOAM's etc/bashrc from a function with no positional arguments (it evaluates
/// them), from the places the OpenFOAM exporter's Allrun also tries, then runs the command.
const WITH_OPENFOAM: &str = r#"source_openfoam() {
    set --
    for f in "${FOAM_BASHRC:-}" /usr/share/openfoam/etc/bashrc /usr/lib/openfoam/openfoam*/etc/bashrc /opt/openfoam*/etc/bashrc; do
        if [ -n "$f" ] && [ -f "$f" ]; then . "$f" > /dev/null 2>&1; return 0; fi
    done
    return 1
}
source_openfoam || exit 90
command -v surfaceCheck > /dev/null || exit 91
"#;

fn surface_check_available() -> bool {
    let ok = Command::new("bash")
        .args(["-c", WITH_OPENFOAM])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if ok {
        return true;
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("OpenFOAM's surfaceCheck is not installed (scripts/setup.sh installs Debian's openfoam) and CI=true");
    }
    println!("skipped: OpenFOAM's surfaceCheck not installed (run scripts/setup.sh)");
    false
}

/// The integer after `key` on its line of surfaceCheck's output.
fn count_after(out: &str, key: &str) -> Option<usize> {
    let line = out.lines().find(|l| l.contains(key))?;
    line.rsplit(':').next()?.trim().parse().ok()
}

fn surface_check_accepts(path: &Path) {
    let dir = path.parent().unwrap();
    let script = format!(
        "{WITH_OPENFOAM}surfaceCheck -checkSelfIntersection '{}'",
        path.file_name().unwrap().to_str().unwrap()
    );
    // surfaceCheck writes its parts (.obj, .vtp) into the working directory: a temporary one.
    let o = Command::new("bash")
        .args(["-c", &script])
        .current_dir(dir)
        .output()
        .expect("run surfaceCheck");
    let out = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "surfaceCheck failed on {}:\n{out}",
        path.display()
    );
    for verdict in [
        "Surface has no illegal triangles.",
        "Surface is closed. All edges connected to two faces.",
        "Surface is not self-intersecting",
    ] {
        assert!(
            out.contains(verdict),
            "surfaceCheck on {}: no '{verdict}':\n{out}",
            path.display()
        );
    }
    let parts = count_after(&out, "Number of unconnected parts").expect("parts line");
    let zones = count_after(&out, "Number of zones").expect("zones line");
    assert_eq!(
        zones,
        parts,
        "{}: {zones} orientation zones for {parts} parts:\n{out}",
        path.display()
    );
    println!("surfaceCheck ok: {} ({parts} parts)", path.display());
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

fn accept(scene: &foamexport_api::Scene, tol: f64, name: &str, engine: &[(&str, &str)]) {
    if !surface_check_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (f, s, o) = export(scene, &opts(tol, engine), dir.path(), name);
    assert!(o.iter().all(|x| x.passed), "{o:?}");
    surface_check_accepts(&f);
    surface_check_accepts(&s);
}

fn svpgen() -> foamexport_api::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt");
    foamexport_text::svpgen::read_svpgen(&path, &ReadOptions::default())
        .unwrap()
        .scene
}

#[test]
fn default_engine_accepted_by_surface_check() {
    accept(&small_scene(), 2.5e-7, "small", &[]);
    accept(&random_scene(25, 1, 1e-3, 0.14e-3), 1e-6, "rand", &[]);
    accept(&svpgen(), 3e-6, "svp", &[]);
}

#[test]
fn manifold_engine_accepted_by_surface_check() {
    accept(&small_scene(), 2.5e-7, "msmall", &[("stl-engine", "manifold")]);
    accept(
        &svpgen(),
        3e-6,
        "msvp",
        &[("stl-engine", "manifold"), ("stl-segments", "48")],
    );
}

/// `stl-clip none`: the one unclipped fluid surface (what the OpenFOAM cases hand to
/// snappyHexMesh) passes surfaceCheck too. SVPGen at 48 segments, as for the clipped pair: at
/// 32, surfaceCheck reports one self-intersection location on it where an exact (rational)
/// segment–triangle test of the 25 triangles around the reported point finds none (its
/// tolerance-based test; docs/stl.md).
#[test]
fn unclipped_surface_accepted_by_surface_check() {
    if !surface_check_available() {
        return;
    }
    for (scene, name, segments) in [
        (small_scene(), "usmall", "32"),
        (random_scene(25, 1, 1e-3, 0.14e-3), "urand", "32"),
        (svpgen(), "usvp", "48"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let prefix = dir.path().join(name);
        let mut out = foamexport_api::OutputSet::new();
        let o = foamexport_api::Exporter::export(
            &foamexport_stl::StlExporter,
            &scene,
            &opts(1e-6, &[("stl-clip", "none"), ("stl-segments", segments)]),
            &prefix,
            &mut out,
        )
        .unwrap_or_else(|e| panic!("export {name}: {e}"));
        assert!(o.iter().all(|x| x.passed), "{o:?}");
        let files = out.commit().expect("commit");
        assert_eq!(files.len(), 1, "{files:?}");
        surface_check_accepts(&files[0]);
    }
}
