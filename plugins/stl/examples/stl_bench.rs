//! Timing and accuracy of the STL export for a scene in our text format, both engines in one
//! run: `cargo run --release -p foamexport-stl --example stl_bench -- SCENE.txt [TOL_FACTOR
//! ...] [--segments S,S,...]` (tolerances as multiples of the mean radius; default 1e-3).
//! Prints one table row per tolerance of the default engine (triangles, mesh / write /
//! check times, volume error vs the exact measure), then, with `--segments`, one row per
//! segment count of the manifold engine (and of C++ Manifold in a build with the feature
//! `manifold-ffi`): triangles, whole-export time with its checks, volume error.

use foamexport_api::{ExportOptions, Exporter, OutputSet, ReadOptions};
use std::time::Instant;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let segments: Vec<String> = match args.iter().position(|a| a == "--segments") {
        Some(i) => {
            let list = args.get(i + 1).expect("--segments S,S,...").clone();
            args.drain(i..i + 2);
            list.split(',').map(str::to_string).collect()
        }
        None => Vec::new(),
    };
    let path = std::path::PathBuf::from(
        args.first()
            .expect("usage: stl_bench SCENE.txt [tol/r ...] [--segments S,S,...]"),
    );
    let bytes = std::fs::read(&path).expect("read scene");
    let scene =
        foamexport_text::text_format::parse_text(&path, &bytes, &ReadOptions::default()).expect("parse");
    let factors: Vec<f64> = if args.len() > 1 {
        args[1..].iter().map(|s| s.parse().expect("number")).collect()
    } else {
        vec![1e-3]
    };
    let r = scene.mean_radius();
    let exact = foamexport_measure::measure(&scene).expect("measure");
    println!(
        "N = {}, mean radius {:.4e} m, threads {}",
        scene.spheres.len(),
        r,
        rayon::current_num_threads()
    );
    println!("| tol/r | tol (m) | fluid tris | solid tris | mesh s | write s | check s | total s | fluid vol rel err | err/(tol·A) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let dir = tempfile::tempdir().expect("tmp");
    for f in factors {
        let tol = f * r;
        let opts = ExportOptions {
            tolerance: Some(tol),
            ..Default::default()
        };
        let s = foamexport_stl::settings(&scene, &opts).expect("settings");
        let t0 = Instant::now();
        let p = foamexport_stl::mesh_pair(&scene, &s).expect("mesh");
        let t_mesh = t0.elapsed().as_secs_f64();
        // Full export (mesh + write + check) for the total.
        let (o, out, t_total) = timed_export(&scene, &opts, &dir.path().join("b"));
        if let Some(keep) = std::env::var_os("STL_BENCH_OUT") {
            for f in out.files() {
                let name = f.target().file_name().expect("name").to_owned();
                std::fs::copy(f.temp_path(), std::path::Path::new(&keep).join(name)).expect("copy");
            }
        }
        let t2 = Instant::now();
        let mut sink = std::io::sink();
        foamexport_stl::write::write_ascii(&mut sink, &p.tess.nodes, &p.fluid, 1.0).unwrap();
        foamexport_stl::write::write_ascii(&mut sink, &p.tess.nodes, &p.solid, 1.0).unwrap();
        let t_write = t2.elapsed().as_secs_f64();
        let v = o
            .iter()
            .find(|x| x.name == "stl-volume" && x.figures.contains_key("error_m3"))
            .unwrap();
        let err = v.figures["error_m3"];
        println!(
            "| {f:e} | {tol:.3e} | {} | {} | {t_mesh:.2} | {t_write:.2} | {:.2} | {t_total:.2} | {:+.2e} | {:+.3} |",
            p.fluid.tris.len(),
            p.solid.tris.len(),
            (t_total - t_mesh - t_write).max(0.0),
            err / exact.union_volume,
            err / (tol * exact.interface_area)
        );
    }
    if segments.is_empty() {
        return;
    }
    let mut engines = vec!["manifold"];
    if cfg!(feature = "manifold-ffi") {
        engines.push("manifold-cpp");
    }
    println!();
    println!("| engine | segments | fluid tris | solid tris | export + checks s | fluid vol rel err | bound (rel) |");
    println!("|---|---|---|---|---|---|---|");
    for engine in engines {
        for seg in &segments {
            let mut opts = ExportOptions::default();
            opts.extra.insert("stl-engine".into(), engine.into());
            opts.extra.insert("stl-segments".into(), seg.clone());
            let (o, _, secs) = timed_export(&scene, &opts, &dir.path().join("m"));
            let is_fluid =
                |c: &&foamexport_api::CheckOutcome| c.file.to_string_lossy().ends_with("_fluid.stl");
            let tris = |fluid: bool| {
                o.iter()
                    .find(|c| c.name == "stl-manifold" && is_fluid(c) == fluid)
                    .map_or(0.0, |c| c.figures["triangles"])
            };
            let v = o
                .iter()
                .find(|c| c.name == "stl-volume" && c.figures.contains_key("error_m3") && is_fluid(c))
                .expect("fluid volume check");
            println!(
                "| {engine} | {seg} | {} | {} | {secs:.2} | {:+.2e} | {:.2e} |",
                tris(true),
                tris(false),
                v.figures["error_m3"] / exact.union_volume,
                v.figures["bound_m3"] / exact.union_volume
            );
        }
    }
}

/// The whole STL export of `scene` under `opts` to `prefix`, with its checks: their outcomes,
/// the output files, and the wall time in seconds.
fn timed_export(
    scene: &foamexport_api::Scene,
    opts: &ExportOptions,
    prefix: &std::path::Path,
) -> (Vec<foamexport_api::CheckOutcome>, OutputSet, f64) {
    let t = Instant::now();
    let mut out = OutputSet::new();
    let o = foamexport_stl::StlExporter
        .export(scene, opts, prefix, &mut out)
        .expect("export");
    (o, out, t.elapsed().as_secs_f64())
}
