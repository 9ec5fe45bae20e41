//! Export a scene in our text format with the manifold engine and print the check outcomes:
//! `cargo run --release -p foamexport-stl --example stl_manifold -- SCENE.txt OUT_PREFIX [SEGMENTS]`.

use foamexport_api::{ExportOptions, Exporter, OutputSet, ReadOptions};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: stl_manifold SCENE.txt OUT_PREFIX [SEGMENTS]";
    let path = std::path::PathBuf::from(args.first().expect(usage));
    let prefix = std::path::PathBuf::from(args.get(1).expect(usage));
    let bytes = std::fs::read(&path).expect("read scene");
    let scene =
        foamexport_text::text_format::parse_text(&path, &bytes, &ReadOptions::default()).expect("parse");
    let mut opts = ExportOptions::default();
    opts.extra.insert("stl-engine".into(), "manifold".into());
    if let Some(s) = args.get(2) {
        opts.extra.insert("stl-segments".into(), s.clone());
    }
    let t0 = Instant::now();
    let mut out = OutputSet::new();
    let o = foamexport_stl::StlExporter
        .export(&scene, &opts, &prefix, &mut out)
        .unwrap_or_else(|e| panic!("export: {e}"));
    out.commit().expect("commit");
    for x in &o {
        println!(
            "{} {}: {}",
            if x.passed { "ok  " } else { "FAIL" },
            x.name,
            x.message
        );
    }
    let b = o
        .iter()
        .find_map(|x| x.figures.get("boolean_seconds"))
        .copied()
        .unwrap_or(f64::NAN);
    println!(
        "N = {}: booleans {b:.3} s, export + checks {:.3} s",
        scene.spheres.len(),
        t0.elapsed().as_secs_f64()
    );
}
