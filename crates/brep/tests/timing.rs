//! Timing of REV-like scenes (run in release: `cargo test --release -p foamexport-brep
//! --test timing -- --ignored --nocapture`). Targets: N = 400 ≤ 50 ms, N = 4 000 ≤ 0.5 s.
mod common;
use common::*;
use foamexport_brep::{Brep, BrepOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Jittered cubic lattice of m³ sites, `n` of them kept, polydisperse overlapping radii.
fn rev(n: usize, m: usize, seed: u64) -> foamexport_api::Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = 1.0 / m as f64;
    let mut sites: Vec<[f64; 3]> = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let mut c = [0.0; 3];
                for (q, ix) in c.iter_mut().zip([i, j, k]) {
                    *q = ((ix as f64 + 0.5 + 0.3 * (rng.random::<f64>() - 0.5)) * a).rem_euclid(1.0);
                }
                sites.push(c);
            }
        }
    }
    for i in (1..sites.len()).rev() {
        let j = rng.random_range(0..=i);
        sites.swap(i, j);
    }
    let sp: Vec<([f64; 3], f64)> = sites
        .into_iter()
        .take(n)
        .map(|c| (c, a * (0.55 + 0.12 * rng.random::<f64>())))
        .collect();
    scene(1.0, &sp)
}

#[test]
#[ignore]
fn timing_rev_400_and_4000() {
    for (n, m) in [(400usize, 8usize), (4000, 16)] {
        let s = rev(n, m, 5);
        let _ = Brep::build(&s, &BrepOptions::default());
        let reps = if n < 1000 { 10 } else { 3 };
        let t0 = Instant::now();
        let mut b = None;
        for _ in 0..reps {
            b = Some(Brep::build(&s, &BrepOptions::default()).expect("build"));
        }
        let dt = t0.elapsed().as_secs_f64() / reps as f64;
        let b = b.unwrap();
        let t1 = Instant::now();
        let c = b.check();
        let dc = t1.elapsed().as_secs_f64();
        assert!(c.ok, "{:?}", c.problems);
        let (mc, se) = mc_porosity(&s, 200_000, 1);
        eprintln!(
            "N {n}: build {:.1} ms, check {:.1} ms; instances {} V {} E {} F {} genus F {} S {}; porosity {:.4} (mc {mc:.4}±{se:.4})",
            dt * 1e3, dc * 1e3, b.stats.instances, b.stats.vertices, b.stats.edges, b.stats.faces,
            b.stats.fluid_genus, b.stats.solid_genus, c.fluid_volume
        );
        assert!((c.fluid_volume - mc).abs() < 4.0 * se);
    }
}
