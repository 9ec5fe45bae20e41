//! Export tests that need no gmsh: the script passes its own structural check in both modes,
//! reruns are byte-identical, bad options are bad input, and nothing is written on failure.

use foamexport_api::{ExportOptions, Exporter, OutputSet, PluginError};
use foamexport_geo::GeoExporter;
use std::path::Path;

fn small_scene() -> foamexport_api::Scene {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/text/small.txt");
    foamexport_text::readers()
        .into_iter()
        .find(|r| r.accepts(&root, &std::fs::read(&root).unwrap()))
        .unwrap()
        .read(&root, &Default::default())
        .unwrap()
        .scene
}

fn export(mode: &str, dir: &Path) -> Result<Vec<std::path::PathBuf>, PluginError> {
    let mut o = ExportOptions::default();
    o.extra.insert("geo-mode".into(), mode.into());
    let mut out = OutputSet::new();
    GeoExporter.export(&small_scene(), &o, &dir.join("foam"), &mut out)?;
    out.commit()
}

#[test]
fn both_modes_pass_the_script_check_and_are_deterministic() {
    for mode in ["step", "occ"] {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let fa = export(mode, a.path()).unwrap();
        let fb = export(mode, b.path()).unwrap();
        assert_eq!(fa.len(), if mode == "step" { 2 } else { 1 }, "{mode}: {fa:?}");
        for (x, y) in fa.iter().zip(&fb) {
            assert_eq!(
                std::fs::read(x).unwrap(),
                std::fs::read(y).unwrap(),
                "{mode}: {x:?}"
            );
        }
        let geo = fa.iter().find(|p| p.extension().unwrap() == "geo").unwrap();
        let checks = GeoExporter
            .check(std::slice::from_ref(geo), &ExportOptions::default())
            .unwrap();
        assert!(checks.iter().all(|c| c.passed), "{mode}: {checks:?}");
        let text = std::fs::read_to_string(geo).unwrap();
        for g in [
            "fluid",
            "solid",
            "interface",
            "xmin",
            "xmax",
            "ymin",
            "ymax",
            "zmin",
            "zmax",
        ] {
            assert!(text.contains(&format!("\"{g}\"")), "{mode}: group {g}");
        }
        assert!(text.contains("Periodic Surface"), "{mode}");
    }
}

#[test]
fn the_check_rejects_a_script_whose_merged_file_is_missing() {
    let d = tempfile::tempdir().unwrap();
    let files = export("step", d.path()).unwrap();
    let step = files
        .iter()
        .find(|p| p.to_string_lossy().ends_with(".geo.step"))
        .unwrap();
    std::fs::remove_file(step).unwrap();
    let geo = files.iter().find(|p| p.extension().unwrap() == "geo").unwrap();
    let checks = GeoExporter
        .check(std::slice::from_ref(geo), &ExportOptions::default())
        .unwrap();
    let sc = checks.iter().find(|c| c.name == "geo-script").unwrap();
    assert!(!sc.passed && sc.message.contains("does not exist"), "{sc:?}");
}

/// The element order is always written (a user's gmsh defaults cannot change it): curved
/// 10-node tetrahedra by default, straight ones with `mesh-order=1`.
#[test]
fn the_script_states_its_element_order() {
    for (order, line) in [
        (None, "Mesh.ElementOrder = 2;"),
        (Some("2"), "Mesh.ElementOrder = 2;"),
        (Some("1"), "Mesh.ElementOrder = 1;"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let mut o = ExportOptions::default();
        if let Some(k) = order {
            o.extra.insert("mesh-order".into(), k.into());
        }
        let mut out = OutputSet::new();
        GeoExporter
            .export(&small_scene(), &o, &d.path().join("foam"), &mut out)
            .unwrap();
        let geo = out
            .commit()
            .unwrap()
            .into_iter()
            .find(|p| p.extension().unwrap() == "geo")
            .unwrap();
        let text = std::fs::read_to_string(geo).unwrap();
        let orders: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("Mesh.ElementOrder"))
            .collect();
        assert_eq!(orders, [line], "{order:?}");
    }
}

#[test]
fn bad_options_are_bad_input_and_write_nothing() {
    for (k, v) in [
        ("geo-mode", "brep"),
        ("mesh-size", "-1"),
        ("check-mesh", "maybe"),
        ("units", "km"),
        ("mesh-order", "3"),
        ("geo-min-window", "-1e-6"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let mut o = ExportOptions::default();
        o.extra.insert(k.into(), v.into());
        let mut out = OutputSet::new();
        let e = GeoExporter
            .export(&small_scene(), &o, &d.path().join("foam"), &mut out)
            .unwrap_err();
        assert!(
            matches!(e, PluginError::BadInput(ref m) if m.contains(k)),
            "{k}: {e}"
        );
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0, "{k}");
    }
}

/// A pair meeting in a 40 nm window (the fresh N = 100 seed 5 case): the export opens it to
/// `geo-min-window` by growing the smaller sphere, says so in a `geo-windows` outcome, and the
/// merged model's exact volumes (the `step-volume` check) are those of the grown scene.
#[test]
fn a_tiny_window_is_opened_and_reported() {
    let mut scene = small_scene();
    let (a, r1) = (scene.spheres[0].centre, scene.spheres[0].radius);
    let r2 = 0.5 * r1;
    // Overlap 1e-11 m along x: window radius ≈ sqrt(2 · r_eff · 1e-11) ≈ 40 nm … 60 nm.
    let d = r1 + r2 - 1e-11;
    let l = scene.periodic_box.edges[0];
    let x = (a[0] + d - scene.periodic_box.origin[0]).rem_euclid(l) + scene.periodic_box.origin[0];
    scene.spheres.push(foamexport_api::Sphere {
        centre: [x, a[1], a[2]],
        radius: r2,
    });
    for mode in ["step", "occ"] {
        let dir = tempfile::tempdir().unwrap();
        let mut o = ExportOptions::default();
        o.extra.insert("geo-mode".into(), mode.into());
        o.extra.insert("geo-min-window".into(), "2e-6".into());
        let mut out = OutputSet::new();
        let outcomes = GeoExporter
            .export(&scene, &o, &dir.path().join("foam"), &mut out)
            .unwrap_or_else(|e| panic!("{mode}: {e}"));
        let w = outcomes
            .iter()
            .find(|c| c.name == "geo-windows")
            .unwrap_or_else(|| panic!("{mode}: no geo-windows outcome"));
        assert_eq!(w.figures["windows_opened"], 1.0, "{mode}: {}", w.message);
        let growth = w.figures["max_growth_m"];
        assert!(growth > 1e-9 && growth < 1e-7, "{mode}: growth {growth}");
        assert!(
            w.message.contains(&format!("sphere {}", scene.spheres.len() - 1)),
            "{}",
            w.message
        );
        if mode == "step" {
            assert!(outcomes.iter().any(|c| c.name == "step-volume" && c.passed));
        }
    }
}

/// Golden scripts of the small scene in both modes (`fixtures/geo/small_{step,occ}.geo`,
/// refreshed only with `UPDATE_GOLDEN=1`). The step mode's merged surface model is not kept as
/// a golden file: its geometry is the STEP writer's, whose golden file covers it.
#[test]
fn golden_small_scripts() {
    for mode in ["step", "occ"] {
        let d = tempfile::tempdir().unwrap();
        let files = export(mode, d.path()).unwrap();
        let geo = files.iter().find(|p| p.extension().unwrap() == "geo").unwrap();
        let got = std::fs::read(geo).unwrap();
        let golden =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/geo/small_{mode}.geo"));
        if std::env::var("UPDATE_GOLDEN").as_deref() == Ok("1") {
            std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
            std::fs::write(&golden, &got).unwrap();
        }
        let want = std::fs::read(&golden).expect("fixtures/geo/small_*.geo (UPDATE_GOLDEN=1 writes them)");
        assert!(
            got == want,
            "{mode}: output differs from {} (UPDATE_GOLDEN=1 to update)",
            golden.display()
        );
    }
}
