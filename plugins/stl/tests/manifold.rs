//! The manifold engine (`stl-engine = manifold`): the 5-sphere scene exports and passes its
//! checks, both files closed, fluid + solid = box, the fluid volume within the polyhedral
//! bound of the exact one, agreement with the exact engine, and bad `stl-segments` values.

mod common;
use common::*;
use foamexport_api::{CheckOutcome, ExportOptions, Exporter, OutputSet};

fn opts(extra: &[(&str, &str)]) -> ExportOptions {
    ExportOptions {
        tolerance: None,
        extra: extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

fn find<'a>(o: &'a [CheckOutcome], name: &str, file_suffix: &str) -> &'a CheckOutcome {
    o.iter()
        .find(|x| x.name == name && x.file.to_string_lossy().ends_with(file_suffix))
        .unwrap_or_else(|| panic!("missing {name} for {file_suffix}"))
}

#[test]
fn small_scene_manifold_engine() {
    let dir = tempfile::tempdir().unwrap();
    let sc = small_scene();
    let (f, s, o) = export(&sc, &opts(&[("stl-engine", "manifold")]), dir.path(), "mf");
    show(&o);
    assert!(o.iter().all(|o| o.passed), "a check failed");
    // Both files closed, oriented, no self-intersections.
    for suffix in ["_fluid.stl", "_solid.stl"] {
        let m = find(&o, "stl-manifold", suffix);
        assert!(m.message.contains("closed, oriented 2-manifold"), "{}", m.message);
        assert_eq!(m.figures["self_intersections"], 0.0);
        assert_eq!(m.figures["bad_edges"], 0.0);
    }
    // fluid + solid = box.
    let pair = o
        .iter()
        .find(|x| x.name == "stl-volume" && x.figures.contains_key("sum_rel_error"))
        .unwrap();
    assert!(pair.figures["sum_rel_error"] <= 1e-9, "{}", pair.message);
    // Fluid volume within the stated bound of the exact.
    let vf = find(&o, "stl-volume", "_fluid.stl");
    let vf = o
        .iter()
        .find(|x| x.name == "stl-volume" && x.file == vf.file && x.figures.contains_key("bound_m3"))
        .unwrap();
    assert!(
        vf.figures["error_m3"].abs() <= vf.figures["bound_m3"],
        "{}",
        vf.message
    );
    assert!(vf.message.contains("volume-corrected"));
    // Named patches, as the default engine writes them.
    let text = std::fs::read_to_string(&f).unwrap();
    for p in ["solid interface", "solid xmin", "solid xmax", "solid zmax"] {
        assert!(text.contains(p), "{p}");
    }
    // The standalone reader sees closed manifolds too.
    let c = foamexport_stl::StlExporter
        .check(&[f, s], &ExportOptions::default())
        .unwrap();
    show(&c);
    assert!(c.iter().filter(|x| x.name == "stl-manifold").all(|x| x.passed));
    assert!(c.iter().filter(|x| x.name == "stl-volume").all(|x| x.passed));
    // Welded: the standalone check (which does not know the engine) finds opposite sides
    // congruent and the interface shared, as for the exact engine.
    for name in ["stl-periodic", "stl-interface"] {
        assert!(
            c.iter().filter(|x| x.name == name).all(|x| x.passed),
            "{name} fails on the welded pair"
        );
        assert!(o
            .iter()
            .filter(|x| x.name == name)
            .all(|x| !x.message.contains("not applicable")));
    }
}

/// Export `sc` with the manifold engine and require the welded pair: every check passed,
/// none marked not applicable, and the standalone check (which does not know the engine)
/// finds opposite sides congruent and the interface shared.
fn assert_welded(sc: &foamexport_api::Scene, what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (f, s, o) = export(sc, &opts(&[("stl-engine", "manifold")]), dir.path(), "w");
    assert!(o.iter().all(|x| x.passed), "{what}: a check failed");
    if let Some(x) = o.iter().find(|x| x.message.contains("not applicable")) {
        panic!("{what}: not welded: {}", x.message);
    }
    let c = foamexport_stl::StlExporter
        .check(&[f, s], &ExportOptions::default())
        .unwrap();
    for x in &c {
        assert!(x.passed, "{what}: standalone {} fails: {}", x.name, x.message);
    }
    for name in ["stl-periodic", "stl-interface"] {
        assert!(c.iter().any(|x| x.name == name), "{what}: no standalone {name}");
    }
}

/// On random scenes the manifold engine's pair is always welded.
#[test]
fn random_scenes_are_welded() {
    for seed in 1..=6 {
        assert_welded(&random_scene(25, seed, 1e-3, 0.14e-3), &format!("seed {seed}"));
    }
}

/// Paper-default REVs on which the weld once failed, one per cause: N = 100 seed 2 (an image
/// whose polyhedral cap alone cut the box was left out), seed 6 (the second Boolean's
/// interface had a node the first one lacks) and N = 400 seed 1 (Manifold dropped a node of a
/// straight side boundary on one side only).
#[test]
fn former_weld_failures_are_welded() {
    for name in [
        "fixtures/geo/rev100_seed2.txt",
        "fixtures/stl/weld/rev100_seed6.txt",
        "fixtures/stl/weld/rev400_seed1.txt",
    ] {
        assert_welded(&fixture_scene(name), name);
    }
}

#[test]
fn manifold_binary_and_segments() {
    let dir = tempfile::tempdir().unwrap();
    let sc = small_scene();
    let (_, s, o) = export(
        &sc,
        &opts(&[
            ("stl-engine", "manifold"),
            ("stl-binary", "true"),
            ("units", "mm"),
            ("stl-segments", "16"),
        ]),
        dir.path(),
        "mfb",
    );
    show(&o);
    assert!(o.iter().all(|o| o.passed), "a check failed");
    let bin = std::fs::read(s).unwrap();
    let n = u32::from_le_bytes([bin[80], bin[81], bin[82], bin[83]]) as usize;
    assert_eq!(bin.len(), 84 + 50 * n);
}

#[test]
fn engines_agree_on_fluid_volume() {
    let dir = tempfile::tempdir().unwrap();
    let sc = small_scene();
    let (_, _, oe) = export(&sc, &ExportOptions::default(), dir.path(), "ex");
    let (_, _, om) = export(&sc, &opts(&[("stl-engine", "manifold")]), dir.path(), "mf");
    let (ve, be, x) = fluid_volume(&oe);
    let (vm, bm, _) = fluid_volume(&om);
    println!("exact engine {ve:e} (bound {be:e}), manifold {vm:e} (bound {bm:e}), exact {x:e}");
    assert!((ve - vm).abs() <= bm + be, "engines disagree: {ve:e} vs {vm:e}");
}

#[test]
fn bad_segments_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let sc = small_scene();
    for v in ["0", "2", "abc", "30"] {
        let mut out = OutputSet::new();
        let e = foamexport_stl::StlExporter
            .export(
                &sc,
                &opts(&[("stl-engine", "manifold"), ("stl-segments", v)]),
                &dir.path().join(format!("bad{v}")),
                &mut out,
            )
            .err()
            .unwrap_or_else(|| panic!("stl-segments = {v} accepted"))
            .to_string();
        assert!(e.contains("stl-segments") && e.contains(v), "{v}: {e}");
        assert!(out.files().is_empty());
    }
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "something was written"
    );
}
