//! Export and check: the small scene, random scenes, the SVPGen fixture, options, thread
//! independence, the golden pair and bad input.

mod common;
use common::*;
use foamexport_api::{ExportOptions, Exporter, OutputSet, PeriodicBox, Provenance, ReadOptions, Scene};
use std::path::Path;

fn opts(tol: Option<f64>, extra: &[(&str, &str)]) -> ExportOptions {
    ExportOptions {
        tolerance: tol,
        extra: extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

fn assert_all_passed(o: &[foamexport_api::CheckOutcome]) {
    show(o);
    assert!(o.iter().all(|o| o.passed), "a check failed");
    for name in ["stl-manifold", "stl-volume", "stl-periodic", "stl-interface"] {
        assert!(o.iter().any(|x| x.name == name), "missing outcome {name}");
    }
}

#[test]
fn small_scene_exports_and_checks() {
    let dir = tempfile::tempdir().unwrap();
    let (f, s, o) = export(&small_scene(), &ExportOptions::default(), dir.path(), "small");
    assert_all_passed(&o);
    // The standalone check (`foamexport check A_fluid.stl A_solid.stl`) agrees.
    let c = foamexport_stl::StlExporter
        .check(&[f, s], &ExportOptions::default())
        .unwrap();
    assert_all_passed(&c);
    // Named patches.
    let text = std::fs::read_to_string(dir.path().join("small_fluid.stl")).unwrap();
    for p in [
        "solid interface",
        "solid xmin",
        "solid xmax",
        "solid ymin",
        "solid zmax",
    ] {
        assert!(text.contains(p), "{p}");
    }
}

#[test]
fn options_binary_units_max_edge() {
    let dir = tempfile::tempdir().unwrap();
    let sc = small_scene();
    let (_, _, o) = export(
        &sc,
        &opts(Some(5e-6), &[("stl-binary", "true"), ("units", "mm")]),
        dir.path(),
        "bin",
    );
    assert_all_passed(&o);
    let (_, _, o) = export(
        &sc,
        &opts(Some(5e-6), &[("units", "um"), ("max-edge", "5e-5")]),
        dir.path(),
        "um",
    );
    assert_all_passed(&o);
    let m = foamexport_stl::check::read_stl(&dir.path().join("um_fluid.stl")).unwrap();
    let (lo, hi) = foamexport_stl::check::bbox(&m.verts);
    assert_eq!((lo[0], hi[0]), (0.0, 1000.0));
    let bin = std::fs::read(dir.path().join("bin_solid.stl")).unwrap();
    let n = u32::from_le_bytes([bin[80], bin[81], bin[82], bin[83]]) as usize;
    assert_eq!(bin.len(), 84 + 50 * n);
}

#[test]
fn tolerance_controls_volume_error() {
    let sc = small_scene();
    let dir = tempfile::tempdir().unwrap();
    let mut last = f64::INFINITY;
    for (k, tol) in [2e-5, 5e-6, 1.25e-6].into_iter().enumerate() {
        let (_, _, o) = export(&sc, &opts(Some(tol), &[]), dir.path(), &format!("t{k}"));
        assert_all_passed(&o);
        let v = o
            .iter()
            .find(|x| x.name == "stl-volume" && x.figures.contains_key("error_m3"))
            .unwrap();
        let e = v.figures["error_m3"].abs();
        assert!(e <= v.figures["bound_m3"]);
        assert!(e < last, "error {e} did not fall below {last}");
        last = e;
    }
}

#[test]
fn random_overlapping_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let mut done = 0;
    for seed in 1..=6u64 {
        let sc = random_scene(25, seed, 1e-3, 0.14e-3);
        // 1e-6 m ≈ 0.7 % of the mean radius (coarser: tests/tiny_window.rs).
        let mut out = OutputSet::new();
        match foamexport_stl::StlExporter.export(
            &sc,
            &opts(Some(1e-6), &[]),
            &dir.path().join(format!("r{seed}")),
            &mut out,
        ) {
            Ok(o) => {
                assert_all_passed(&o);
                done += 1;
            }
            // The B-rep refuses near-degenerate random configurations with a named error;
            // that is a clear error, not a bad mesh.
            Err(e) => {
                let m = e.to_string();
                println!("seed {seed}: {m}");
                assert!(m.contains("B-rep"), "unexpected failure: {m}");
            }
        }
    }
    assert!(done >= 4, "only {done} random scenes exported");
}

#[test]
fn svpgen_fixture_passes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/svpgen/0_sphin.txt");
    let sc = foamexport_text::svpgen::read_svpgen(&path, &ReadOptions::default())
        .unwrap()
        .scene;
    let dir = tempfile::tempdir().unwrap();
    let (_, _, o) = export(&sc, &opts(Some(3e-6), &[]), dir.path(), "svp");
    assert_all_passed(&o);
}

#[test]
fn closed_pores_drop() {
    let mut sc = small_scene();
    // An isolated bubble inside the box: a closed pore.
    sc.spheres.push(foamexport_api::Sphere {
        centre: [0.8e-3, 0.3e-3, 0.3e-3],
        radius: 0.06e-3,
    });
    let dir = tempfile::tempdir().unwrap();
    let (_, _, keep) = export(&sc, &opts(Some(5e-6), &[]), dir.path(), "keep");
    assert_all_passed(&keep);
    let (_, _, drop) = export(
        &sc,
        &opts(Some(5e-6), &[("closed-pores", "drop")]),
        dir.path(),
        "drop",
    );
    assert_all_passed(&drop);
    let sh = |o: &[foamexport_api::CheckOutcome], f: &str| {
        o.iter()
            .find(|x| x.name == "stl-manifold" && x.file.to_string_lossy().ends_with(f))
            .unwrap()
            .figures["shells"]
    };
    assert_eq!(sh(&keep, "_fluid.stl") - 1.0, sh(&drop, "_fluid.stl"));
    assert_eq!(sh(&keep, "_solid.stl") - 1.0, sh(&drop, "_solid.stl"));
    let v = drop
        .iter()
        .find(|x| x.name == "stl-volume" && x.figures.contains_key("dropped_closed_pores"))
        .unwrap();
    assert_eq!(v.figures["dropped_closed_pores"], 1.0);
}

fn bytes_with_threads(n: usize, sc: &Scene) -> (Vec<u8>, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    pool.install(|| {
        let dir = tempfile::tempdir().unwrap();
        let (f, s, o) = export(sc, &opts(Some(2e-6), &[]), dir.path(), "p");
        assert!(o.iter().all(|o| o.passed));
        (std::fs::read(f).unwrap(), std::fs::read(s).unwrap())
    })
}

#[test]
fn byte_identical_at_1_and_2_threads() {
    let sc = small_scene();
    let a = bytes_with_threads(1, &sc);
    let b = bytes_with_threads(2, &sc);
    assert!(a.0 == b.0 && a.1 == b.1, "output depends on the thread count");
}

/// Golden pair: fixed scene, tolerance 1e-5 m. `UPDATE_GOLDEN=1` rewrites it.
#[test]
fn golden_small_pair() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/stl");
    let dir = tempfile::tempdir().unwrap();
    let (f, s, o) = export(&small_scene(), &opts(Some(1e-5), &[]), dir.path(), "small");
    assert!(o.iter().all(|o| o.passed));
    for (got, name) in [(f, "small_fluid.stl"), (s, "small_solid.stl")] {
        let bytes = std::fs::read(got).unwrap();
        let gold = fixtures.join(name);
        if std::env::var("UPDATE_GOLDEN").as_deref() == Ok("1") {
            std::fs::create_dir_all(&fixtures).unwrap();
            std::fs::write(&gold, &bytes).unwrap();
            continue;
        }
        let want = std::fs::read(&gold)
            .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_GOLDEN=1)", gold.display()));
        assert!(
            want == bytes,
            "{name} differs from the golden file (UPDATE_GOLDEN=1 to accept)"
        );
    }
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let ex = foamexport_stl::StlExporter;
    let empty = Scene {
        periodic_box: PeriodicBox::cube(1e-3),
        spheres: vec![],
        provenance: Provenance::default(),
    };
    let mut out = OutputSet::new();
    let e = ex
        .export(&empty, &ExportOptions::default(), &dir.path().join("e"), &mut out)
        .unwrap_err();
    assert!(e.to_string().contains("no spheres"), "{e}");
    for t in [0.0, -1e-6, f64::NAN] {
        let mut out = OutputSet::new();
        let e = ex
            .export(
                &small_scene(),
                &opts(Some(t), &[]),
                &dir.path().join("t"),
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("tolerance"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
    for (k, v) in [
        ("units", "furlong"),
        ("closed-pores", "maybe"),
        ("max-edge", "-1"),
        ("stl-engine", "blender"),
        ("stl-segments", "2"),
    ] {
        let mut out = OutputSet::new();
        let e = ex
            .export(
                &small_scene(),
                &opts(None, &[(k, v)]),
                &dir.path().join("o"),
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains(k), "{e}");
    }
    let mut out = OutputSet::new();
    let e = ex
        .export(
            &small_scene(),
            &opts(Some(1e-5), &[]),
            Path::new("/nonexistent-dir-foamexport/x"),
            &mut out,
        )
        .unwrap_err();
    assert!(
        e.to_string().contains("/nonexistent-dir-foamexport/x_fluid.stl"),
        "{e}"
    );
    drop(out);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "partial files left"
    );
    // A damaged file fails the standalone check.
    let (f, s, _) = export(&small_scene(), &opts(Some(1e-5), &[]), dir.path(), "d");
    let text = std::fs::read_to_string(&f).unwrap();
    let cut: String = text.lines().skip(8).collect::<Vec<_>>().join("\n");
    std::fs::write(&f, format!("solid interface\n{cut}\n")).unwrap();
    let c = ex.check(&[f, s], &ExportOptions::default()).unwrap();
    assert!(c.iter().any(|o| o.name == "stl-manifold" && !o.passed));
}

#[test]
fn in_memory_mesh_is_the_decoded_file() {
    use foamexport_stl::check::{memory, parse_stl, self_intersections};
    let sc = small_scene();
    let cases: [&[(&str, &str)]; 3] = [
        &[],
        &[("stl-binary", "true"), ("units", "mm")],
        &[("units", "um")],
    ];
    for extra in cases {
        let o = opts(Some(5e-6), extra);
        let s = foamexport_stl::settings(&sc, &o).unwrap();
        let p = foamexport_stl::mesh_pair(&sc, &s).unwrap();
        let coords = memory::file_coords(&p.tess.nodes, s.units.factor(), s.binary);
        let (class, pos) = memory::merge_nodes(&coords);
        let mut per_file = Vec::new();
        for region in [&p.fluid, &p.solid] {
            let m = memory::region_stl(&class, &pos, region, s.binary);
            let mut bytes = Vec::new();
            if s.binary {
                foamexport_stl::write::write_binary(&mut bytes, &p.tess.nodes, region, s.units.factor())
                    .unwrap();
            } else {
                foamexport_stl::write::write_ascii(&mut bytes, &p.tess.nodes, region, s.units.factor())
                    .unwrap();
            }
            let r = parse_stl(&bytes).unwrap();
            assert_eq!(r.binary, m.binary);
            assert_eq!(r.patch_names, m.patch_names);
            assert_eq!(r.patch, m.patch);
            assert_eq!(r.tris, m.tris);
            let bits = |v: &[[f64; 3]]| -> Vec<[u64; 3]> { v.iter().map(|p| p.map(f64::to_bits)).collect() };
            assert_eq!(bits(&r.verts), bits(&m.verts));
            memory::verify_bytes(&bytes, &m).unwrap();
            let streamed = |b: &[u8], piece: usize| {
                let mut st = memory::AsciiStream::new(&m);
                for c in b.chunks(piece.max(1)) {
                    st.feed(c);
                }
                st.finish()
            };
            if !s.binary {
                // The linear check fed in pieces (lines split anywhere) passes as in one piece;
                // the writer's tee sees exactly the bytes written; a truncated file fails.
                for piece in [1, 7, 4093, bytes.len()] {
                    assert!(streamed(&bytes, piece), "piece {piece}");
                }
                let mut sink = Vec::new();
                let mut tee = foamexport_stl::write::Verified::new(&mut sink, &m);
                foamexport_stl::write::write_ascii(&mut tee, &p.tess.nodes, region, s.units.factor())
                    .unwrap();
                assert!(tee.finish());
                assert_eq!(sink, bytes);
                let cut = bytes[..bytes.len() - 1]
                    .iter()
                    .rposition(|&c| c == b'\n')
                    .unwrap()
                    + 1;
                assert!(!streamed(&bytes[..cut], 4093));
                assert!(!streamed(&bytes[..bytes.len() - 1], 4093));
            }
            // One changed coordinate is caught.
            let mut bad = bytes.clone();
            if s.binary {
                bad[84 + 50 * (m.tris.len() - 1) + 40] ^= 1;
            } else {
                let at = bad.windows(7).rposition(|w| w == b"vertex ").unwrap() + 7;
                let d = bad[at..]
                    .iter()
                    .position(|c| c.is_ascii_digit() && *c != b'0')
                    .unwrap()
                    + at;
                bad[d] = if bad[d] == b'9' { b'8' } else { bad[d] + 1 };
            }
            assert!(memory::verify_bytes(&bad, &m).is_err());
            assert!(s.binary || !streamed(&bad, 4093));
            // Another layout that decodes to the same mesh goes through the reader and passes.
            if !s.binary {
                let text = String::from_utf8(bytes.clone()).unwrap();
                let other = text.replacen("outer loop\n", "outer  loop\n", 1);
                memory::verify_bytes(other.as_bytes(), &m).unwrap();
                assert!(!streamed(other.as_bytes(), 4093));
                let other = text.replacen("vertex ", "vertex  ", 1);
                memory::verify_bytes(other.as_bytes(), &m).unwrap();
            }
            per_file.push(self_intersections(&m));
        }
        let regions = [&p.brep.fluid.faces[..], &p.brep.solid.faces[..]];
        let both = memory::union_crossings(&p.tess, regions, &p.dropped_faces, &class, &pos).unwrap();
        assert_eq!(both.to_vec(), per_file);
    }
}
