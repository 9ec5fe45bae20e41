//! External acceptance with gmsh (`gmsh_geo_check.py`, gmsh wheel). Without python3 and the
//! module the tests fail when `CI=true` and print a skip line otherwise (`scripts/setup.sh`
//! installs them).

use foamexport_api::{ExportOptions, Exporter, OutputSet, Scene};
use foamexport_geo::GeoExporter;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn read(path: &Path) -> Scene {
    let head = std::fs::read(path).unwrap();
    foamexport_text::readers()
        .into_iter()
        .find(|r| r.accepts(path, &head))
        .unwrap()
        .read(path, &Default::default())
        .unwrap()
        .scene
}

fn have_gmsh() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import gmsh, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("CI=true but python3 with the gmsh and numpy modules is missing: run scripts/setup.sh");
        }
        println!("SKIP: python3 with gmsh not available (pip install gmsh numpy)");
    }
    ok
}

/// Export `scene` in `mode` into `dir`; returns the script path.
fn export(scene: &Scene, mode: &str, dir: &Path) -> PathBuf {
    export_with(scene, mode, None, None, dir)
}

/// Export with an optional mesh size (m) and element order (`None`: the exporter's default).
fn export_with(scene: &Scene, mode: &str, mesh_size: Option<f64>, order: Option<u8>, dir: &Path) -> PathBuf {
    let mut o = ExportOptions::default();
    o.extra.insert("geo-mode".into(), mode.into());
    if let Some(order) = order {
        o.extra.insert("mesh-order".into(), order.to_string());
    }
    if let Some(h) = mesh_size {
        o.extra.insert("mesh-size".into(), format!("{h:e}"));
    }
    let mut out = OutputSet::new();
    GeoExporter
        .export(scene, &o, &dir.join("foam"), &mut out)
        .unwrap();
    out.commit()
        .unwrap()
        .into_iter()
        .find(|p| p.extension().unwrap() == "geo")
        .unwrap()
}

fn check(geo: &Path, args: &[String]) -> serde_json::Value {
    let out = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gmsh_geo_check.py"))
        .arg(geo)
        .args(args)
        .output()
        .expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let v: serde_json::Value =
        serde_json::from_str(text.lines().last().unwrap_or("{}")).unwrap_or_else(|e| {
            panic!(
                "gmsh_geo_check.py printed no JSON ({e}): {text} {}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    println!("{}: {v}", geo.display());
    v
}

/// gmsh opens the script: the geometry builds (merged STEP or fragments) with every physical
/// group present and non-empty, and in step mode one volume per solid of the merged file.
#[test]
fn gmsh_builds_the_geometry_and_groups() {
    if !have_gmsh() {
        return;
    }
    // The real REVs are meshed below in both modes.
    let cases = [("text/small.txt", "step"), ("text/small.txt", "occ")];
    for (rel, mode) in cases {
        let scene = read(&fixture(rel));
        let d = tempfile::tempdir().unwrap();
        let geo = export(&scene, mode, d.path());
        let v = check(&geo, &["--dim".into(), "0".into()]);
        assert_eq!(v["ok"], true, "{rel} {mode}: {v}");
        assert!(v["volumes"].as_u64().unwrap() >= 2, "{rel} {mode}: {v}");
    }
}

/// `gmsh_geo_check.py` arguments: the exact fluid and solid volumes of `scene` (m³) and the
/// relative tolerance of the meshed ones.
fn exact_volume_args(scene: &Scene, rel_tol: f64) -> Vec<String> {
    let m = foamexport_measure::measure(scene).unwrap();
    vec![
        "--fluid".into(),
        format!("{:e}", m.union_volume),
        "--solid".into(),
        format!("{:e}", m.box_volume - m.union_volume),
        "--rel-tol".into(),
        format!("{rel_tol:e}"),
    ]
}

/// gmsh meshes the script of `rel` in 3D with elements of `order`: every volume gets
/// tetrahedra, the meshed fluid and solid volumes are the exact ones within `rel_tol`, and the
/// nodes of every periodic side pair match after translation (in step mode the fluid and solid
/// share their interface faces, so the mesh is conformal by construction).
fn meshes_periodically(rel: &str, mode: &str, mesh_size: Option<f64>, order: Option<u8>, rel_tol: f64) {
    if !have_gmsh() {
        return;
    }
    let scene = read(&fixture(rel));
    let d = tempfile::tempdir().unwrap();
    let geo = export_with(&scene, mode, mesh_size, order, d.path());
    let v = check(&geo, &exact_volume_args(&scene, rel_tol));
    assert_eq!(v["ok"], true, "{rel} {mode}: {v}");
}

/// The golden small scene (a sphere 1e-7 m from a side, one at a corner, a closed pore).
#[test]
fn gmsh_meshes_the_small_scene_periodically_with_exact_volumes() {
    meshes_periodically("text/small.txt", "step", Some(2e-5), Some(1), 0.01);
}

/// The SVPGen fixture at the default mesh size and order (curved 10-node tetrahedra): a window
/// 0.66 µm from a box side on a sphere centred at a box corner (a neck of its face, refined on
/// both sides, see `refine.rs`), a pair 1.5e-4 R̄ apart. Volumes within 1 % (measured
/// +5.1e-6 and −1.7e-5). With straight tetrahedra the same mesh is 0.66 % / 2.65 % off: they inscribe
/// the spheres (docs/geo.md; `gmsh_meshing_figures` prints it).
#[test]
fn gmsh_meshes_the_svpgen_fixture_periodically_with_exact_volumes() {
    meshes_periodically("svpgen/0_sphin.txt", "step", None, None, 0.01);
}

/// The paper-default N = 100 REV of the README's main command (`foamexport -n 100 --seed 1`,
/// saved as `fixtures/geo/rev100_seed1.txt`) at the default mesh size and order. It has a
/// digon face (a sliver of sphere between a box side and a window, chord 0.32 of the mesh
/// size): until crossing points closer than the mesh size got a refinement
/// (`refine::CROSSING_FRACTION`) both its arcs were one segment, the sliver folded and gmsh
/// left the fluid without tetrahedra ("Found void region"). Measured: fluid +1.1e-6, solid
/// +5.1e-6. (The older `step/rev100.txt` REV is meshed in occ mode below, and in step mode by
/// `tests/geo_fresh_revs.rs`' sweep of fresh seeds.)
#[test]
fn gmsh_meshes_the_seed1_rev_periodically_with_exact_volumes() {
    meshes_periodically("geo/rev100_seed1.txt", "step", None, None, 0.01);
}

/// Seed 2 of the same recipe (`fixtures/geo/rev100_seed2.txt`): OpenCASCADE's reader split one
/// face of the surface model in two (337 surfaces of 336 faces; the script's guard stopped)
/// until the seam of every sphere's frame was chosen so that it cuts no face that needs a seam
/// edge in two, and the `.geo` model's poles were kept 0.1 rad from every boundary arc
/// (`foamexport_step::frames`). gmsh opening the script runs that guard; the sweep in
/// `tests/geo_fresh_revs.rs` meshes it (fluid +1.2e-6, solid +6.2e-6).
#[test]
fn occ_reads_every_face_of_the_seed2_rev_once() {
    if !have_gmsh() {
        return;
    }
    let scene = read(&fixture("geo/rev100_seed2.txt"));
    let d = tempfile::tempdir().unwrap();
    let geo = export(&scene, "step", d.path());
    let v = check(&geo, &["--dim".into(), "0".into()]);
    assert_eq!(v["ok"], true, "{v}");
}

/// The N = 100 REV in occ mode (gmsh's own fragments, classified by triangulated bounding
/// boxes) at the default order: measured fluid +2.7e-6, solid +6.6e-5.
#[test]
fn gmsh_meshes_the_n100_rev_periodically_with_exact_volumes_in_occ_mode() {
    meshes_periodically("step/rev100.txt", "occ", None, None, 0.01);
}

/// The SVPGen fixture in occ mode at the default order (measured fluid −2.5e-5, solid
/// +1.5e-4). It has a sphere centred exactly at a box corner: with gmsh's sphere primitives
/// unturned, their poles lay on the box edges, OpenCASCADE's fragments failed to orient and
/// gmsh found no periodic counterpart for some side triangles.
#[test]
fn gmsh_meshes_the_svpgen_fixture_periodically_with_exact_volumes_in_occ_mode() {
    meshes_periodically("svpgen/0_sphin.txt", "occ", None, None, 0.01);
}

/// The exporter's own `check-mesh` (the `gmsh` binary, msh 2.2, our reader) on curved
/// tetrahedra: the small scene at order 2 is within 1e-4 of both exact volumes (measured
/// −9.4e-5 / +8.5e-6; straight tetrahedra at this size: fluid −2.3 %), which holds only if the
/// 10-node reader's node order and quadrature are right.
#[test]
fn the_exporters_mesh_check_integrates_curved_tetrahedra() {
    let on_path = Command::new("gmsh")
        .arg("--version")
        .output()
        .map(|o| o.status.success());
    if on_path.map(|ok| !ok).unwrap_or(true) {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("CI=true but the gmsh binary is not on PATH: run scripts/setup.sh");
        }
        println!("SKIP: gmsh not on PATH");
        return;
    }
    let scene = read(&fixture("text/small.txt"));
    let mut o = ExportOptions::default();
    for (k, v) in [("mesh-order", "2"), ("mesh-size", "5e-5"), ("check-mesh", "true")] {
        o.extra.insert(k.into(), v.into());
    }
    let d = tempfile::tempdir().unwrap();
    let mut out = OutputSet::new();
    let outcomes = GeoExporter
        .export(&scene, &o, &d.path().join("foam"), &mut out)
        .unwrap();
    let mesh = outcomes
        .iter()
        .find(|c| c.name == "geo-mesh")
        .expect("geo-mesh ran");
    assert!(mesh.passed, "{}", mesh.message);
    for k in ["fluid_rel_error", "solid_rel_error"] {
        assert!(mesh.figures[k].abs() < 1e-4, "{k}: {}", mesh.message);
    }
}

/// Benchmark output, not a timed test (ignored; run in release with `--ignored --nocapture`):
/// gmsh's geometry and meshing times and the tetrahedra of both modes at the default order
/// (curved tetrahedra) and of step mode with straight ones, for the paper-default
/// N = 100 REV and the SVPGen fixture at the default mesh size, with the meshed volumes'
/// errors. Prints one line per run; fails only if gmsh fails to mesh.
#[test]
#[ignore]
fn gmsh_meshing_figures() {
    if !have_gmsh() {
        return;
    }
    for rel in ["step/rev100.txt", "svpgen/0_sphin.txt"] {
        let scene = read(&fixture(rel));
        for (mode, order) in [("step", Some(1)), ("step", None), ("occ", None)] {
            let d = tempfile::tempdir().unwrap();
            let geo = export_with(&scene, mode, None, order, d.path());
            let v = check(&geo, &exact_volume_args(&scene, 1.0));
            println!(
                "{rel} {mode} order {}: N = {}, geometry {} s, mesh {} s, tetrahedra fluid {} solid {}, \
                 volume errors fluid {} solid {}, periodic mismatch {} m, ok {}",
                order.map_or("2 (default)".to_string(), |k| k.to_string()),
                scene.spheres.len(),
                v["geometry_s"],
                v["mesh_s"],
                v["fluid_tets"],
                v["solid_tets"],
                v["fluid_rel_error"],
                v["solid_rel_error"],
                v["periodic_max_mismatch"],
                v["ok"]
            );
        }
    }
}
