//! Shared test helpers: scenes, an independent Monte Carlo of the union fraction.
#![allow(clippy::needless_range_loop)]
#![allow(dead_code)]

use foamexport_api::{PeriodicBox, Provenance, Scene, Sphere};
use foamexport_brep::{Brep, BrepOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

pub fn scene(l: f64, spheres: &[([f64; 3], f64)]) -> Scene {
    Scene {
        periodic_box: PeriodicBox::cube(l),
        spheres: spheres
            .iter()
            .map(|&(c, r)| Sphere { centre: c, radius: r })
            .collect(),
        provenance: Provenance::default(),
    }
}

pub fn ball(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

pub fn lens(d: f64, r1: f64, r2: f64) -> f64 {
    PI * (r1 + r2 - d).powi(2)
        * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1)
        / (12.0 * d)
}

/// Build and check; panics with the problems if the check fails.
pub fn build_checked(s: &Scene) -> Brep {
    let b = Brep::build(s, &BrepOptions::default()).expect("build");
    let c = b.check();
    assert!(c.ok, "check failed: {:#?}", c.problems);
    b
}

/// Independent Monte Carlo of the periodic union fraction: (estimate, std error).
pub fn mc_porosity(s: &Scene, n: usize, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let b = &s.periodic_box;
    let mut hit = 0usize;
    for _ in 0..n {
        let p = [
            b.origin[0] + rng.random::<f64>() * b.edges[0],
            b.origin[1] + rng.random::<f64>() * b.edges[1],
            b.origin[2] + rng.random::<f64>() * b.edges[2],
        ];
        let inside = s.spheres.iter().any(|sp| {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = (p[k] - sp.centre[k]).rem_euclid(b.edges[k]);
                if d > 0.5 * b.edges[k] {
                    d -= b.edges[k];
                }
                d2 += d * d;
            }
            d2 < sp.radius * sp.radius
        });
        if inside {
            hit += 1;
        }
    }
    let f = hit as f64 / n as f64;
    (f, (f * (1.0 - f) / n as f64).sqrt())
}

/// Random polydisperse scene: `n` spheres in a cube of edge `l`, radii in `[r0, r1]`,
/// placed sequentially so that each overlaps existing ones by at most `max_overlap` × r
/// (centre distance ≥ (r_i + r_j)(1 − max_overlap)).
pub fn random_scene(n: usize, l: f64, r0: f64, r1: f64, max_overlap: f64, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sp: Vec<([f64; 3], f64)> = Vec::new();
    let mut tries = 0;
    while sp.len() < n && tries < 200_000 {
        tries += 1;
        let c = [
            rng.random::<f64>() * l,
            rng.random::<f64>() * l,
            rng.random::<f64>() * l,
        ];
        let r = r0 + (r1 - r0) * rng.random::<f64>();
        let ok = sp.iter().all(|&(q, rq)| {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = (c[k] - q[k]).rem_euclid(l);
                if d > 0.5 * l {
                    d -= l;
                }
                d2 += d * d;
            }
            d2.sqrt() >= (r + rq) * (1.0 - max_overlap)
        });
        if ok {
            sp.push((c, r));
        }
    }
    scene(l, &sp)
}

/// Independent Monte Carlo of the interface area: uniform points on each primitive sphere,
/// the exposed fraction (not inside any other ball, periodic), × 4πr². (estimate, std error)
pub fn mc_area(s: &Scene, per_sphere: usize, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let b = &s.periodic_box;
    let mut tot = 0.0;
    let mut var = 0.0;
    for (i, sp) in s.spheres.iter().enumerate() {
        let mut hit = 0usize;
        for _ in 0..per_sphere {
            let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
            let ph: f64 = 2.0 * PI * rng.random::<f64>();
            let q = (1.0 - z * z).sqrt();
            let p = [
                sp.centre[0] + sp.radius * q * ph.cos(),
                sp.centre[1] + sp.radius * q * ph.sin(),
                sp.centre[2] + sp.radius * z,
            ];
            let covered = s.spheres.iter().enumerate().any(|(j, o)| {
                let mut d2 = 0.0;
                for k in 0..3 {
                    let mut d = (p[k] - o.centre[k]).rem_euclid(b.edges[k]);
                    if d > 0.5 * b.edges[k] {
                        d -= b.edges[k];
                    }
                    d2 += d * d;
                }
                j != i && d2 < o.radius * o.radius
            });
            if !covered {
                hit += 1;
            }
        }
        let a = 4.0 * PI * sp.radius * sp.radius;
        let f = hit as f64 / per_sphere as f64;
        tot += a * f;
        var += a * a * f * (1.0 - f) / per_sphere as f64;
    }
    (tot, var.sqrt())
}
