//! Export timing (ignored by default; run in release):
//! `STEP_SPEED_SCENES=/tmp/rev400.txt,/tmp/rev4000.txt cargo test --release -p foamexport-step --test speed -- --ignored --nocapture`
//!
//! Where python3 has the OCP wheel, each scene of at most [`OCC_BOOLEAN_MAX`] spheres is also
//! given to OpenCASCADE's own Boolean (`occ_boolean.py`: the primitives-mode file's spheres
//! fused, then intersected with the box), and its time and fluid-volume error are printed on
//! the next line: what a CAD user who does the Boolean himself waits for and gets.

mod common;

use std::path::Path;
use std::time::Instant;

/// Largest scene handed to OCC's Boolean (its time grows fast with the count).
const OCC_BOOLEAN_MAX: usize = 500;

fn have_ocp() -> bool {
    std::process::Command::new("python3")
        .args(["-c", "import OCP"])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
#[ignore]
fn export_timings() {
    let list = std::env::var("STEP_SPEED_SCENES").unwrap_or_default();
    let dir = tempfile::tempdir().unwrap();
    for f in list.split(',').filter(|s| !s.is_empty()) {
        let p = Path::new(f);
        let bytes = std::fs::read(p).unwrap();
        let scene = foamexport_text::text_format::parse_text(p, &bytes, &Default::default()).unwrap();
        let t = Instant::now();
        let (path, outcomes) = common::export_to(&scene, &common::opts(&[]), dir.path(), "speed");
        let dt = t.elapsed().as_secs_f64();
        let size = std::fs::metadata(&path).unwrap().len();
        println!(
            "{f}: N = {}, export + check {dt:.2} s, {:.1} MB, {}",
            scene.spheres.len(),
            size as f64 / 1e6,
            outcomes
                .iter()
                .map(|c| format!("{} {}", c.name, c.message))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let fluid = outcomes
            .iter()
            .find(|c| c.name == "step-volume")
            .and_then(|c| c.figures.get("exact_fluid_volume").copied());
        if let (Some(fluid), true) = (fluid, scene.spheres.len() <= OCC_BOOLEAN_MAX && have_ocp()) {
            let (prims, _) = common::export_to(
                &scene,
                &common::opts(&[("step-mode", "primitives")]),
                dir.path(),
                "prims",
            );
            let out = std::process::Command::new("python3")
                .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/occ_boolean.py"))
                .arg(&prims)
                .args(["--fluid", &format!("{fluid:e}")])
                .output()
                .unwrap();
            println!(
                "{f}: OpenCASCADE Boolean of the same spheres: {}{}",
                String::from_utf8_lossy(&out.stdout).trim(),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        if let Ok(d) = std::env::var("STEP_DUMP") {
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            std::fs::copy(&path, Path::new(&d).join(format!("{name}.step"))).unwrap();
        }
    }
}
