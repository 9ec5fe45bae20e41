//! Export timing (ignored by default; run in release):
//! `STEP_SPEED_SCENES=/tmp/rev400.txt,/tmp/rev4000.txt cargo test --release -p foamexport-step --test speed -- --ignored --nocapture`

mod common;

use std::path::Path;
use std::time::Instant;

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
        if let Ok(d) = std::env::var("STEP_DUMP") {
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            std::fs::copy(&path, Path::new(&d).join(format!("{name}.step"))).unwrap();
        }
    }
}
