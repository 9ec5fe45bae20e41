//! Timings (ignored by default). Run with
//! `cargo test --release -p foamexport-measure --test bench -- --ignored --nocapture`.

mod common;

use common::random_scene;
use foamexport_measure::measure;
use std::time::Instant;

#[test]
#[ignore]
fn timings() {
    for &(n, frac) in &[(400usize, 1.6f64), (4_000, 1.6), (100_000, 1.6), (100_000, 0.85)] {
        // Radii ~ Normal(200 µm, 60 µm), truncated.
        let s = random_scene(n, 200e-6, 60e-6, frac, 2024);
        let _ = measure(&s).unwrap(); // warm-up
        let reps = if n <= 4_000 { 20 } else { 3 };
        let mut best = f64::INFINITY;
        let mut m = None;
        for _ in 0..reps {
            let t = Instant::now();
            let r = measure(&s).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            m = Some(r);
        }
        let m = m.unwrap();
        let faces: usize = m.contacts.len();
        println!(
            "N = {n:>6}, sum-volume fraction {frac}: porosity {:.4}, {} contacts ({:.1}/ball), {} windows, {} clusters ({} open): best of {reps}: {:.2} ms ({} threads)",
            m.porosity,
            faces,
            2.0 * faces as f64 / n as f64,
            m.windows.len(),
            m.clusters.count,
            m.clusters.open_components,
            best * 1e3,
            rayon::current_num_threads()
        );
    }
    // Single-thread cost per ball (less sensitive to a shared machine's load).
    let s = random_scene(100_000, 200e-6, 60e-6, 1.6, 2024);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let t = Instant::now();
    pool.install(|| measure(&s).unwrap());
    let dt = t.elapsed().as_secs_f64();
    println!(
        "N = 100000, 1 thread: {:.0} ms ({:.1} µs per ball)",
        dt * 1e3,
        dt * 1e6 / 1e5
    );
}

/// Diagnostic: the smallest window areas relative to their discs (rounding slivers would show
/// up as ~1e-18; genuine thin windows form a continuous tail).
#[test]
#[ignore]
fn window_ratios() {
    let s = random_scene(4_000, 200e-6, 60e-6, 1.6, 2024);
    let m = measure(&s).unwrap();
    let mut r: Vec<f64> = m
        .windows
        .iter()
        .map(|w| w.area / (std::f64::consts::PI * w.disc_radius * w.disc_radius))
        .collect();
    r.sort_by(f64::total_cmp);
    println!("{:?}", &r[..30]);
}
