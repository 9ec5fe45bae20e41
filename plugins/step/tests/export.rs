//! Export + self-check of the STEP exporter on fixed and random scenes, the golden file,
//! options, determinism and bad input.

mod common;

use common::*;
use foamexport_api::{CheckOutcome, Exporter, OutputSet, PluginError, Scene};
use std::path::Path;

fn fig(o: &[CheckOutcome], check: &str, name: &str) -> f64 {
    o.iter()
        .find(|c| c.name == check)
        .and_then(|c| c.figures.get(name).copied())
        .unwrap_or_else(|| panic!("{check}.{name} missing in {o:?}"))
}

fn all_pass(o: &[CheckOutcome]) {
    for c in o {
        eprintln!("{}: {}", c.name, c.message);
        assert!(c.passed, "{}: {}", c.name, c.message);
    }
}

fn manifest(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn golden_small_scene() {
    let dir = tempfile::tempdir().unwrap();
    let (path, outcomes) = export_to(&small_scene(), &opts(&[]), dir.path(), "small");
    all_pass(&outcomes);
    assert!(fig(&outcomes, "step-volume", "fluid_rel_error") < 1e-9);
    assert!(fig(&outcomes, "step-volume", "solid_rel_error") < 1e-9);
    let got = std::fs::read(&path).unwrap();
    let golden = manifest("../../fixtures/step/small.step");
    if std::env::var("UPDATE_GOLDEN").as_deref() == Ok("1") {
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, &got).unwrap();
    }
    let want = std::fs::read(&golden).expect("fixtures/step/small.step (UPDATE_GOLDEN=1 writes it)");
    assert!(
        got == want,
        "output differs from fixtures/step/small.step (UPDATE_GOLDEN=1 to update)"
    );
    // The committed golden file passes `check` on its own: fluid + solid = box.
    let c = foamexport_step::StepExporter
        .check(&[golden], &opts(&[]))
        .unwrap();
    all_pass(&c);
    assert!(fig(&c, "step-volume", "fluid+solid_rel_error") < 1e-9);
}

/// The small scene plus a sphere of half the first one's radius whose window with it is
/// ~50 nm (overlap 1e-11 m along x).
fn tiny_window_scene() -> Scene {
    let mut scene = small_scene();
    let (a, r1) = (scene.spheres[0].centre, scene.spheres[0].radius);
    let r2 = 0.5 * r1;
    let d = r1 + r2 - 1e-11;
    scene.spheres.push(foamexport_api::Sphere {
        centre: [a[0] + d, a[1], a[2]],
        radius: r2,
    });
    scene
}

/// By default a window below 1 % of the mean radius is opened by growing the smaller sphere
/// (`step-windows` in the report), and the file's exact volumes are the grown scene's;
/// `step-min-window=0` writes the exact B-rep of the scene as given.
#[test]
fn tiny_windows_are_opened_by_default_and_kept_on_request() {
    let scene = tiny_window_scene();
    let exact = |s: &Scene| foamexport_measure::measure(s).unwrap().union_volume;
    let dir = tempfile::tempdir().unwrap();
    let (_, outcomes) = export_to(&scene, &opts(&[]), dir.path(), "opened");
    all_pass(&outcomes);
    let w = outcomes
        .iter()
        .find(|c| c.name == "step-windows")
        .expect("a step-windows outcome");
    assert_eq!(w.figures["windows_opened"], 1.0, "{}", w.message);
    assert!(w.message.contains("sphere 5 "), "{}", w.message);
    let growth = w.figures["max_growth_m"];
    assert!(growth > 1e-9 && growth < 1e-7, "growth {growth}");
    let mut grown = scene.clone();
    grown.spheres[5].radius += growth;
    let fluid = fig(&outcomes, "step-volume", "exact_fluid_volume");
    assert!(
        (fluid - exact(&grown)).abs() < 1e-12 * fluid,
        "{fluid} vs {}",
        exact(&grown)
    );
    assert!((fluid - exact(&scene)).abs() > 1e-9 * fluid);

    let (_, kept) = export_to(&scene, &opts(&[("step-min-window", "0")]), dir.path(), "kept");
    all_pass(&kept);
    assert!(kept.iter().all(|c| c.name != "step-windows"));
    let fluid = fig(&kept, "step-volume", "exact_fluid_volume");
    assert!((fluid - exact(&scene)).abs() < 1e-12 * fluid);

    let mut o = OutputSet::new();
    let err = foamexport_step::StepExporter
        .export(
            &scene,
            &opts(&[("step-min-window", "-1e-6")]),
            &dir.path().join("bad"),
            &mut o,
        )
        .unwrap_err();
    assert!(err.to_string().contains("step-min-window"), "{err}");
}

#[test]
fn reruns_are_byte_identical_and_every_real_has_a_point() {
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let s = random_scene(25, 7, 1e-3, 0.15e-3);
    let (p1, _) = export_to(&s, &opts(&[]), d1.path(), "r");
    let (p2, _) = export_to(&s, &opts(&[]), d2.path(), "r");
    let (a, b) = (std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
    assert_eq!(a, b);
    let text = String::from_utf8(a).unwrap();
    // Every number token containing an exponent also contains a point.
    for tok in text.split(|c: char| "(),;=".contains(c)) {
        if tok.contains('E') && tok.chars().next().is_some_and(|c| c.is_ascii_digit() || c == '-') {
            assert!(tok.contains('.'), "{tok}");
        }
    }
    assert!(text.contains("FILE_NAME('r.step','2000-01-01T00:00:00',('foamexport'),('foamexport')"));
    assert!(text.contains("FILE_SCHEMA(('AUTOMOTIVE_DESIGN"));
}

#[test]
fn svpgen_fixture_passes() {
    let sv = foamexport_text::svpgen::read_svpgen(
        &manifest("../../fixtures/svpgen/0_sphin.txt"),
        &Default::default(),
    )
    .unwrap()
    .scene;
    let dir = tempfile::tempdir().unwrap();
    let (_, outcomes) = export_to(&sv, &opts(&[]), dir.path(), "sv");
    all_pass(&outcomes);
    eprintln!("{:?}", outcomes[0].figures);
}

#[test]
fn random_scenes_pass_in_both_units_and_bodies() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 1..=6 {
        let s = random_scene(20 + 5 * seed as usize, seed, 1e-3, 0.13e-3);
        for kv in [
            vec![],
            vec![("units", "mm")],
            vec![("step-body", "fluid")],
            vec![("step-body", "solid"), ("units", "mm")],
        ] {
            let (path, outcomes) = export_to(&s, &opts(&kv), dir.path(), &format!("r{seed}"));
            all_pass(&outcomes);
            let c = foamexport_step::StepExporter.check(&[path], &opts(&[])).unwrap();
            all_pass(&c);
        }
    }
}

#[test]
fn millimetre_file_declares_milli_and_reports_si_volumes() {
    let dir = tempfile::tempdir().unwrap();
    let (path, outcomes) = export_to(&small_scene(), &opts(&[("units", "mm")]), dir.path(), "mm");
    all_pass(&outcomes);
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("SI_UNIT(.MILLI.,.METRE.)"));
    assert!(text.contains("UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-7)"));
    assert!((fig(&outcomes, "step-structure", "length_unit_m") - 1e-3).abs() < 1e-18);
    assert!((fig(&outcomes, "step-volume", "fluid_volume") - 2.600958599418341e-10).abs() < 1e-18);
}

#[test]
fn primitives_mode_writes_images_and_box() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_scene();
    let (path, outcomes) = export_to(&s, &opts(&[("step-mode", "primitives")]), dir.path(), "p");
    all_pass(&outcomes);
    let n_images = foamexport_step::primitives::images(&s).len();
    assert_eq!(fig(&outcomes, "step-structure", "solids") as usize, n_images + 1);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("MANIFOLD_SOLID_BREP('box'"));
    assert!(
        text.contains("MANIFOLD_SOLID_BREP('sphere.2.image(-1,1,-1)'"),
        "corner sphere images"
    );
    let c = foamexport_step::StepExporter.check(&[path], &opts(&[])).unwrap();
    all_pass(&c);
}

#[test]
fn bad_input_is_an_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let ex = foamexport_step::StepExporter;
    let mut empty = small_scene();
    empty.spheres.clear();
    let mut out = OutputSet::new();
    let e = ex
        .export(&empty, &opts(&[]), &dir.path().join("e"), &mut out)
        .unwrap_err();
    assert!(
        matches!(e, PluginError::BadInput(_)) && e.to_string().contains("no spheres"),
        "{e}"
    );
    assert!(out.files().is_empty());
    let e = ex
        .export(
            &small_scene(),
            &opts(&[("units", "inch")]),
            &dir.path().join("u"),
            &mut out,
        )
        .unwrap_err();
    assert!(e.to_string().contains("units"), "{e}");
    let e = ex
        .export(
            &small_scene(),
            &opts(&[("step-body", "air")]),
            &dir.path().join("u"),
            &mut out,
        )
        .unwrap_err();
    assert!(e.to_string().contains("step-body"), "{e}");
    let e = ex
        .export(
            &small_scene(),
            &opts(&[]),
            Path::new("/nonexistent-dir-foamexport/x"),
            &mut out,
        )
        .unwrap_err();
    assert!(matches!(e, PluginError::Io { .. }), "{e}");
    let mut bad: Scene = small_scene();
    bad.spheres[0].radius = -1.0;
    assert!(ex
        .export(&bad, &opts(&[]), &dir.path().join("b"), &mut out)
        .is_err());
    drop(out);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file left behind"
    );
}

#[test]
fn check_reports_broken_files() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = export_to(&small_scene(), &opts(&[]), dir.path(), "s");
    let text = std::fs::read_to_string(&path).unwrap();
    let ex = foamexport_step::StepExporter;
    // Drop one face from a shell: the shell is no longer closed.
    let broken = regex_free_drop_first_face(&text);
    let p2 = dir.path().join("broken.step");
    std::fs::write(&p2, broken).unwrap();
    let c = ex.check(&[p2], &opts(&[])).unwrap();
    assert!(
        !c[0].passed && c[0].message.contains("not closed"),
        "{:?}",
        c[0].message
    );
    // Truncated file: a parse error with a line number.
    let p3 = dir.path().join("cut.step");
    std::fs::write(&p3, &text[..text.len() / 2]).unwrap();
    let c = ex.check(&[p3], &opts(&[])).unwrap();
    assert!(
        !c[0].passed && c[0].message.contains("line"),
        "{:?}",
        c[0].message
    );
    // Missing file: an I/O error.
    assert!(ex.check(&[dir.path().join("none.step")], &opts(&[])).is_err());
}

/// Remove the first face reference from the first CLOSED_SHELL.
fn regex_free_drop_first_face(text: &str) -> String {
    let i = text.find("CLOSED_SHELL('',(#").unwrap() + "CLOSED_SHELL('',(".len();
    let j = i + text[i..].find(',').unwrap() + 1;
    format!("{}{}", &text[..i], &text[j..])
}

#[test]
fn dump_for_inspection() {
    // Writes the SVPGen export to $STEP_DUMP (a debugging aid; does nothing by default).
    if let Ok(d) = std::env::var("STEP_DUMP") {
        let sv = foamexport_text::svpgen::read_svpgen(
            &manifest("../../fixtures/svpgen/0_sphin.txt"),
            &Default::default(),
        )
        .unwrap()
        .scene;
        export_to(&sv, &opts(&[]), Path::new(&d), "svpgen");
    }
}
