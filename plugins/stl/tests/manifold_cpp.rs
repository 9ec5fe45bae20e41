//! The `manifold-cpp` engine (C++ Manifold through FFI, cargo feature `manifold-ffi`): the
//! 5-sphere and random 25-sphere scenes export and pass every check, and the fluid volume
//! agrees with the pure-Rust manifold engine's within the sum of their bounds. Without the
//! feature, `stl-engine = manifold-cpp` is a clear bad-option error.
//!
//! `cargo test --release -p foamexport-stl --features manifold-ffi --test manifold_cpp`

mod common;
use common::*;
use foamexport_api::{ExportOptions, Exporter, OutputSet};

fn opts(extra: &[(&str, &str)]) -> ExportOptions {
    ExportOptions {
        tolerance: None,
        extra: extra
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

#[cfg(feature = "manifold-ffi")]
mod with_cpp {
    use super::*;
    use foamexport_api::Scene;

    /// Export `sc` with both manifold engines; every check passes for both, the C++ pair is a
    /// closed 2-manifold pair summing to the box, and the fluid volumes agree within the sum
    /// of the two bounds. Returns whether the C++ pair was welded.
    fn both_engines(sc: &Scene, name: &str, extra: &[(&str, &str)]) -> bool {
        let dir = tempfile::tempdir().unwrap();
        let with = |engine: &'static str| {
            let mut e = extra.to_vec();
            e.push(("stl-engine", engine));
            export(sc, &opts(&e), dir.path(), &format!("{name}-{engine}"))
        };
        let (f, s, oc) = with("manifold-cpp");
        assert!(oc.iter().all(|o| o.passed), "{name}: a manifold-cpp check failed");
        let (_, _, or) = with("manifold");
        assert!(or.iter().all(|o| o.passed), "{name}: a manifold check failed");
        for o in oc.iter().filter(|x| x.name == "stl-manifold") {
            assert_eq!(o.figures["self_intersections"], 0.0, "{}", o.message);
            assert_eq!(o.figures["bad_edges"], 0.0, "{}", o.message);
        }
        let pair = oc
            .iter()
            .find(|x| x.name == "stl-volume" && x.figures.contains_key("sum_rel_error"))
            .unwrap();
        assert!(pair.figures["sum_rel_error"] <= 1e-9, "{}", pair.message);
        let (vc, bc, x) = fluid_volume(&oc);
        let (vr, br, _) = fluid_volume(&or);
        println!(
            "{name}: manifold-cpp {vc:e} (bound {bc:e}), manifold {vr:e} (bound {br:e}), exact {x:e}; rel. errors {:+.3e} / {:+.3e}",
            vc / x - 1.0,
            vr / x - 1.0
        );
        assert!((vc - x).abs() <= bc);
        assert!(
            (vc - vr).abs() <= bc + br,
            "{name}: engines disagree: {vc:e} vs {vr:e}"
        );
        assert!(oc.iter().any(|x| x.message.contains("manifold-cpp engine")));
        // The standalone reader agrees on the closed manifolds (and, if welded, on the periodic
        // sides and the shared interface).
        let c = foamexport_stl::StlExporter
            .check(&[f, s], &ExportOptions::default())
            .unwrap();
        assert!(c.iter().filter(|x| x.name == "stl-manifold").all(|x| x.passed));
        let welded = !oc.iter().any(|x| x.message.contains("not applicable"));
        let welded_rust = !or.iter().any(|x| x.message.contains("not applicable"));
        println!("{name}: welded: manifold-cpp {welded}, manifold {welded_rust}");
        if let Some(x) = oc.iter().find(|x| x.message.contains("not applicable")) {
            println!("{name}: manifold-cpp {}: {}", x.name, x.message);
        }
        if welded {
            for n in ["stl-periodic", "stl-interface"] {
                assert!(c.iter().filter(|x| x.name == n).all(|x| x.passed), "{name}: {n}");
            }
        }
        welded
    }

    #[test]
    fn small_scene_cpp() {
        assert!(
            both_engines(&small_scene(), "small", &[]),
            "the 5-sphere pair was not welded"
        );
    }

    #[test]
    fn small_scene_cpp_binary_mm() {
        both_engines(
            &small_scene(),
            "small-bin",
            &[("stl-binary", "true"), ("units", "mm"), ("stl-segments", "16")],
        );
    }

    #[test]
    fn random_scenes_cpp() {
        let mut welded = 0;
        for seed in 1..=3 {
            let sc = random_scene(25, seed, 1e-3, 0.14e-3);
            welded += both_engines(&sc, &format!("random-{seed}"), &[]) as usize;
        }
        println!("welded {welded} of 3");
        assert_eq!(welded, 3, "a C++ manifold-engine pair was not welded");
    }

    /// Two of the REVs on which the weld once failed (`fixtures/stl/weld/README.md`) are
    /// welded with the C++ library too.
    #[test]
    fn former_weld_failures_cpp() {
        for name in [
            "fixtures/geo/rev100_seed2.txt",
            "fixtures/stl/weld/rev100_seed6.txt",
        ] {
            let sc = fixture_scene(name);
            assert!(
                both_engines(&sc, "rev", &[]),
                "{name}: the C++ pair was not welded"
            );
        }
    }

    #[test]
    fn clip_none_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut out = OutputSet::new();
        let e = foamexport_stl::StlExporter
            .export(
                &small_scene(),
                &opts(&[("stl-engine", "manifold-cpp"), ("stl-clip", "none")]),
                &dir.path().join("x"),
                &mut out,
            )
            .unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        assert!(e.to_string().contains("stl-clip none"), "{e}");
        assert!(out.files().is_empty());
    }
}

/// Without the feature, `manifold-cpp` is a bad option (exit code 2) that says how to get it,
/// and nothing is written.
#[cfg(not(feature = "manifold-ffi"))]
#[test]
fn manifold_cpp_needs_the_feature() {
    let dir = tempfile::tempdir().unwrap();
    let mut out = OutputSet::new();
    let e = foamexport_stl::StlExporter
        .export(
            &small_scene(),
            &opts(&[("stl-engine", "manifold-cpp")]),
            &dir.path().join("x"),
            &mut out,
        )
        .unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    let m = e.to_string();
    assert!(m.contains(foamexport_stl::NO_CPP_MANIFOLD), "{m}");
    assert!(m.contains("stl-engine"), "{m}");
    assert!(out.files().is_empty());
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}
