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

/// On random scenes every manifold-engine export succeeds; its periodic and interface checks
/// either hold for real (the weld succeeded; the standalone check agrees) or are marked not
/// applicable with the weld's failure named (the unwelded pair was written).
#[test]
fn welded_or_honestly_unwelded() {
    let mut welded = 0;
    for seed in 1..=6 {
        let dir = tempfile::tempdir().unwrap();
        let sc = random_scene(25, seed, 1e-3, 0.14e-3);
        let (f, s, o) = export(&sc, &opts(&[("stl-engine", "manifold")]), dir.path(), "w");
        assert!(o.iter().all(|x| x.passed), "seed {seed}: a check failed");
        let marked = o.iter().any(|x| x.message.contains("not applicable"));
        let c = foamexport_stl::StlExporter
            .check(&[f, s], &ExportOptions::default())
            .unwrap();
        let standalone = ["stl-periodic", "stl-interface"]
            .iter()
            .all(|n| c.iter().filter(|x| x.name == *n).all(|x| x.passed));
        if marked {
            assert!(o
                .iter()
                .any(|x| x.message.contains("the weld of the two Booleans failed")));
        } else {
            assert!(standalone, "seed {seed}: welded pair fails the standalone check");
            welded += 1;
        }
    }
    println!("welded {welded} of 6");
    assert!(welded > 0, "the weld never succeeded");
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
