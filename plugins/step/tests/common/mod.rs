//! Scenes shared by the STEP tests.
#![allow(dead_code)]

use foamexport_api::{ExportOptions, Exporter, OutputSet, PeriodicBox, Provenance, Scene, Sphere};
use std::path::{Path, PathBuf};

/// The golden scene: a 1 mm cube, 5 spheres crossing sides and corners, one closed pore.
pub fn small_scene() -> Scene {
    let mm = 1e-3;
    let s = |x: f64, y: f64, z: f64, r: f64| Sphere {
        centre: [x * mm, y * mm, z * mm],
        radius: r * mm,
    };
    Scene {
        periodic_box: PeriodicBox::cube(mm),
        spheres: vec![
            s(0.5, 0.5, 0.5, 0.3),
            s(0.05, 0.5, 0.45, 0.25),
            s(0.93, 0.08, 0.9, 0.2),
            s(0.3, 0.85, 0.15, 0.22),
            s(0.8, 0.75, 0.25, 0.12),
        ],
        provenance: Provenance {
            tool: "test".into(),
            ..Provenance::default()
        },
    }
}

/// A deterministic pseudo-random scene of `n` overlapping spheres in a cube of edge `l`.
pub fn random_scene(n: usize, seed: u64, l: f64, r_mean: f64) -> Scene {
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let spheres = (0..n)
        .map(|_| Sphere {
            centre: [next() * l, next() * l, next() * l],
            radius: r_mean * (0.7 + 0.6 * next()),
        })
        .collect();
    Scene {
        periodic_box: PeriodicBox::cube(l),
        spheres,
        provenance: Provenance::default(),
    }
}

/// Options with `extra` key/value pairs.
pub fn opts(kv: &[(&str, &str)]) -> ExportOptions {
    let mut o = ExportOptions::default();
    for (k, v) in kv {
        o.extra.insert(k.to_string(), v.to_string());
    }
    o
}

/// Export and commit `scene` to `dir/name.step`; returns the path and outcomes.
pub fn export_to(
    scene: &Scene,
    o: &ExportOptions,
    dir: &Path,
    name: &str,
) -> (PathBuf, Vec<foamexport_api::CheckOutcome>) {
    let ex = foamexport_step::StepExporter;
    let mut out = OutputSet::new();
    let prefix = dir.join(name);
    let outcomes = ex.export(scene, o, &prefix, &mut out).expect("export");
    let files = out.commit().expect("commit");
    (files[0].clone(), outcomes)
}
