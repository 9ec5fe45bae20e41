//! Shared test helpers.
#![allow(dead_code)]

use foamexport_api::{
    CheckOutcome, ExportOptions, Exporter, OutputSet, PeriodicBox, Provenance, Scene, Sphere,
};
use std::path::{Path, PathBuf};

/// A scene in our text format from the repository's `fixtures/` (`name` relative to the
/// repository root).
pub fn fixture_scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    foamexport_text::text_format::parse_text(&path, &bytes, &foamexport_api::ReadOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The fixed 5-sphere scene in a 1 mm box: spheres crossing sides, edges and a corner.
pub fn small_scene() -> Scene {
    let mm = 1e-3;
    let s = |x: f64, y: f64, z: f64, r: f64| Sphere {
        centre: [x * mm, y * mm, z * mm],
        radius: r * mm,
    };
    Scene {
        periodic_box: PeriodicBox::cube(mm),
        spheres: vec![
            s(0.05, 0.5, 0.5, 0.3),
            s(0.95, 0.93, 0.96, 0.25),
            s(0.5, 0.47, 0.52, 0.28),
            s(0.52, 0.1, 0.85, 0.21),
            s(0.31, 0.76, 0.2, 0.22),
        ],
        provenance: Provenance::default(),
    }
}

/// Random overlapping scene (deterministic LCG).
pub fn random_scene(n: usize, seed: u64, l: f64, rmean: f64) -> Scene {
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let spheres = (0..n)
        .map(|_| Sphere {
            centre: [next() * l, next() * l, next() * l],
            radius: rmean * (0.7 + 0.6 * next()),
        })
        .collect();
    Scene {
        periodic_box: PeriodicBox::cube(l),
        spheres,
        provenance: Provenance::default(),
    }
}

/// Export `scene` under `dir/name` and commit; returns (fluid, solid, outcomes).
pub fn export(
    scene: &Scene,
    opts: &ExportOptions,
    dir: &Path,
    name: &str,
) -> (PathBuf, PathBuf, Vec<CheckOutcome>) {
    let prefix = dir.join(name);
    let ex = foamexport_stl::StlExporter;
    let mut out = OutputSet::new();
    let outcomes = ex
        .export(scene, opts, &prefix, &mut out)
        .unwrap_or_else(|e| panic!("export {name}: {e}"));
    let files = out.commit().expect("commit");
    (files[0].clone(), files[1].clone(), outcomes)
}

/// Print the outcomes compactly.
pub fn show(outcomes: &[CheckOutcome]) {
    for o in outcomes {
        println!(
            "{} {} {}: {}",
            if o.passed { "ok  " } else { "FAIL" },
            o.name,
            o.file.display(),
            o.message
        );
    }
}

/// The fluid file's `stl-volume` outcome of an export: (mesh volume, bound, exact volume), m³.
pub fn fluid_volume(o: &[CheckOutcome]) -> (f64, f64, f64) {
    o.iter()
        .find(|x| {
            x.name == "stl-volume"
                && x.file.to_string_lossy().ends_with("_fluid.stl")
                && x.figures.contains_key("bound_m3")
        })
        .map(|x| {
            (
                x.figures["mesh_volume_m3"],
                x.figures["bound_m3"],
                x.figures["exact_volume_m3"],
            )
        })
        .expect("fluid stl-volume outcome")
}
