//! Timing and accuracy of the STL export for a scene in our text format:
//! `cargo run --release -p foamexport-stl --example stl_bench -- SCENE.txt [TOL_FACTOR ...]`
//! (tolerances as multiples of the mean radius; default 1e-3). Prints one table row per
//! tolerance: triangles, mesh / write / check times, volume error vs the exact measure.

use foamexport_api::{ExportOptions, Exporter, OutputSet, ReadOptions};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::PathBuf::from(args.first().expect("usage: stl_bench SCENE.txt [tol/r ...]"));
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
        let t1 = Instant::now();
        let mut out = OutputSet::new();
        let o = foamexport_stl::StlExporter
            .export(&scene, &opts, &dir.path().join("b"), &mut out)
            .expect("export");
        let t_total = t1.elapsed().as_secs_f64();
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
}
