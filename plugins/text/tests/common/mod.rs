//! Helpers shared by the integration tests.
#![allow(dead_code)]

use foamexport_api::{
    CheckOutcome, ExportOptions, OutputSet, PeriodicBox, PluginError, Provenance, ReadOptions, ReadOutcome,
    Scene, Sphere,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `fixtures/<sub>` at the workspace root.
pub fn fixtures(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(sub)
}

/// A small fixed scene: 5 spheres, provenance with a seed and two parameters.
pub fn small_scene() -> Scene {
    let s = |x: f64, y: f64, z: f64, r: f64| Sphere {
        centre: [x, y, z],
        radius: r,
    };
    Scene {
        periodic_box: PeriodicBox::cube(1e-3),
        spheres: vec![
            s(1.25e-4, 2.5e-4, 3.75e-4, 1e-4),
            s(0.0, 0.0, 0.0, 2.37392e-4),
            s(9.999e-4, 5e-4, 1e-5, 1.5e-4),
            s(0.1 * 3e-3, 1.0 / 3.0 * 1e-3, 7e-4, 5e-5),
            s(6.02214076e-4, 8.1e-4, 2.2e-4, 1.2345678901234567e-4),
        ],
        provenance: Provenance {
            tool: "foamexport".to_string(),
            tool_version: "0.1.0".to_string(),
            seed: Some(42),
            parameters: BTreeMap::from([
                ("d_mean".to_string(), "3e-4".to_string()),
                ("note".to_string(), "golden test scene, two  spaces".to_string()),
            ]),
        },
    }
}

/// Read `path` with the first reader (in dispatch order) that accepts it.
pub fn read_any(path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
    let bytes = std::fs::read(path).unwrap_or_default();
    let head = &bytes[..bytes.len().min(512)];
    let reader = foamexport_text::readers()
        .into_iter()
        .find(|r| r.accepts(path, head))
        .expect("some reader accepts every text file");
    reader.read(path, options)
}

/// Name of the reader that would take `path`.
pub fn reader_name(path: &Path) -> &'static str {
    let bytes = std::fs::read(path).unwrap_or_default();
    let head = &bytes[..bytes.len().min(512)];
    foamexport_text::readers()
        .into_iter()
        .find(|r| r.accepts(path, head))
        .map_or("none", |r| r.name())
}

/// Export `scene` with exporter `name` under `prefix` and commit; returns the file and the
/// check outcomes.
pub fn export(name: &str, scene: &Scene, prefix: &Path) -> Result<(PathBuf, Vec<CheckOutcome>), PluginError> {
    let exporter = foamexport_text::exporters()
        .into_iter()
        .find(|e| e.name() == name)
        .expect("exporter exists");
    let mut out = OutputSet::new();
    let outcomes = exporter.export(scene, &ExportOptions::default(), prefix, &mut out)?;
    let mut files = out.commit()?;
    assert_eq!(files.len(), 1);
    Ok((files.remove(0), outcomes))
}

/// Write `content` to `dir/name` and read it with the dispatching readers; the error text.
pub fn read_error(dir: &Path, name: &str, content: &str, options: &ReadOptions) -> String {
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    match read_any(&path, options) {
        Ok(o) => panic!(
            "{name}: expected an error, read {} spheres",
            o.scene.spheres.len()
        ),
        Err(e) => e.to_string(),
    }
}
