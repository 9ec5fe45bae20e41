//! Acceptance of the `.geo` exporter on freshly generated REVs, not fixtures (ignored: about
//! 1.5 min of gmsh per REV and mode; run with
//! `cargo test --release --test geo_fresh_revs -- --ignored --nocapture`).
//!
//! For each seed of `GEO_SEEDS` (default `1,2,3,4,5`) and each mode of `GEO_MODES` (default
//! `step,occ`): `foamexport -n GEO_N --seed S --format geo --geo-mode M` (GEO_N default 100,
//! the paper's defaults otherwise), then `gmsh_geo_check.py` meshes the script in 3D at the
//! default size and order and checks what issue 7 asks: every volume gets tetrahedra, fluid and
//! solid volumes within 1 % of the exact ones, periodic node pairs match after translation.
//! Prints one line per run (the check's JSON: geometry and meshing time, tetrahedra, volume
//! errors, periodic mismatch) and fails
//! if any run fails.

mod common;

use std::path::Path;
use std::process::Command;

fn list(var: &str, default: &str) -> Vec<String> {
    std::env::var(var)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Exact fluid and solid volumes (m³) from a report.
fn exact_volumes(report: &Path) -> (f64, f64) {
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(report).unwrap()).unwrap();
    let edges = r["box"]["edges"].as_array().unwrap();
    let box_volume: f64 = edges.iter().map(|e| e.as_f64().unwrap()).product();
    let fluid = r["union_volume_m3"].as_f64().unwrap();
    (fluid, box_volume - fluid)
}

#[test]
#[ignore]
fn gmsh_meshes_fresh_revs_in_both_modes() {
    let n = std::env::var("GEO_N").unwrap_or_else(|_| "100".into());
    let script = common::root().join("plugins/geo/tests/gmsh_geo_check.py");
    let mut failures = Vec::new();
    for seed in list("GEO_SEEDS", "1,2,3,4,5") {
        for mode in list("GEO_MODES", "step,occ") {
            let d = tempfile::tempdir().unwrap();
            let prefix = d.path().join("foam");
            let out = common::bin()
                .args([
                    "-n",
                    &n,
                    "--seed",
                    &seed,
                    "--format",
                    "geo",
                    "--geo-mode",
                    &mode,
                    "-q",
                    "-o",
                ])
                .arg(&prefix)
                .output()
                .unwrap();
            let label = format!("N = {n} seed {seed} {mode}");
            if !out.status.success() {
                failures.push(format!("{label}: export failed: {}", common::stderr(&out)));
                continue;
            }
            let (fluid, solid) = exact_volumes(&d.path().join("foam.report.json"));
            let check = Command::new("python3")
                .arg(&script)
                .arg(d.path().join("foam.geo"))
                .args(["--fluid", &format!("{fluid:e}"), "--solid", &format!("{solid:e}")])
                .args(["--rel-tol", "0.01"])
                .output()
                .expect("python3 runs");
            let text = String::from_utf8_lossy(&check.stdout).to_string();
            let v: serde_json::Value =
                serde_json::from_str(text.lines().last().unwrap_or("{}")).unwrap_or_default();
            // gmsh_geo_check.py's figures: geometry_s, mesh_s, fluid_tets, solid_tets,
            // fluid_rel_error, solid_rel_error, periodic_max_mismatch (m), ok, problems.
            println!("{label}: {v}");
            if v["ok"] != true {
                failures.push(format!("{label}: {v}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
