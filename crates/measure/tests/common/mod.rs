//! Helpers shared by the integration tests.
#![allow(dead_code)]

use foamexport_api::{PeriodicBox, Provenance, Scene, Sphere};
use foamexport_measure::{measure, monte_carlo_interface_area, monte_carlo_porosity, UnionMeasures};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

pub fn scene_in(edges: [f64; 3], origin: [f64; 3], balls: &[([f64; 3], f64)]) -> Scene {
    Scene {
        periodic_box: PeriodicBox { origin, edges },
        spheres: balls
            .iter()
            .map(|&(centre, radius)| Sphere { centre, radius })
            .collect(),
        provenance: Provenance::default(),
    }
}

pub fn cube(l: f64, balls: &[([f64; 3], f64)]) -> Scene {
    scene_in([l; 3], [0.0; 3], balls)
}

pub fn ball_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

pub fn sphere_area(r: f64) -> f64 {
    4.0 * PI * r * r
}

/// Volume of the lens B1 ∩ B2 (0 < d < r1 + r2, no nesting).
pub fn lens(r1: f64, r2: f64, d: f64) -> f64 {
    PI * (r1 + r2 - d).powi(2)
        * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1)
        / (12.0 * d)
}

/// Signed distance from centre 1 to the radical plane of two balls at distance d.
pub fn radical_h(r1: f64, r2: f64, d: f64) -> f64 {
    (d * d + r1 * r1 - r2 * r2) / (2.0 * d)
}

pub fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }
}

/// Assert a relative agreement and return the relative error.
#[track_caller]
pub fn assert_rel(got: f64, want: f64, tol: f64, what: &str) -> f64 {
    let e = rel(got, want);
    assert!(e <= tol, "{what}: got {got:e}, want {want:e}, rel err {e:e}");
    e
}

/// Invariants that hold for every scene.
#[track_caller]
pub fn check_invariants(s: &Scene, m: &UnionMeasures) {
    let sum_v: f64 = m.per_sphere.iter().map(|p| p.volume).sum();
    let sum_a: f64 = m.per_sphere.iter().map(|p| p.exposed_area).sum();
    assert!(rel(sum_v, m.union_volume) <= 1e-12 || m.union_volume == 0.0);
    assert!(rel(sum_a, m.interface_area) <= 1e-12 || m.interface_area == 0.0);
    assert!(m.union_volume <= m.box_volume * (1.0 + 1e-12));
    assert!(m.union_volume <= s.sum_sphere_volume() * (1.0 + 1e-12));
    assert!(m.porosity.is_finite() && m.ssa_per_m.is_finite());
    for (i, p) in m.per_sphere.iter().enumerate() {
        let r = s.spheres[i].radius;
        assert!(p.volume >= 0.0 && p.volume <= ball_volume(r) * (1.0 + 1e-12));
        assert!(p.exposed_area >= 0.0 && p.exposed_area <= sphere_area(r) * (1.0 + 1e-12));
    }
    for w in &m.windows {
        assert!(w.area > 0.0 && w.area <= PI * w.disc_radius * w.disc_radius * (1.0 + 1e-12));
        assert!(w.i <= w.j);
    }
    for c in &m.contacts {
        assert!(c.overlap > 0.0 && c.i <= c.j);
    }
    let c = &m.clusters;
    assert!(rel(c.porosity_open + c.porosity_closed, m.porosity) <= 1e-12 || m.porosity == 0.0);
    assert_eq!(c.count, c.open.len());
}

/// Exact vs Monte Carlo: returns (z porosity, z area) and asserts both < 4.
#[track_caller]
pub fn check_vs_mc(s: &Scene, name: &str, points: u64, per_sphere: u64, seed: u64) -> (f64, f64) {
    let m = measure(s).unwrap();
    check_invariants(s, &m);
    let p = monte_carlo_porosity(s, points, seed).unwrap();
    let a = monte_carlo_interface_area(s, per_sphere, seed ^ 0x5eed).unwrap();
    let zp = z(m.porosity, p.value, p.std_error, 1.0);
    let sum_area: f64 = s.spheres.iter().map(|b| sphere_area(b.radius)).sum();
    let za = z(m.interface_area, a.value, a.std_error, sum_area);
    println!(
        "{name}: porosity exact {:.6} mc {:.6} ± {:.1e} (z {zp:.2}); area exact {:.6e} mc {:.6e} ± {:.1e} (z {za:.2})",
        m.porosity, p.value, p.std_error, m.interface_area, a.value, a.std_error
    );
    assert!(zp < 4.0, "{name}: porosity z = {zp}");
    assert!(za < 4.0, "{name}: area z = {za}");
    (zp, za)
}

/// z-score; differences below 1e-12 of `scale` count as 0 (an exact 0 or 1 fraction has no
/// standard error).
fn z(exact: f64, est: f64, se: f64, scale: f64) -> f64 {
    let d = (exact - est).abs();
    if d <= 1e-12 * scale {
        0.0
    } else {
        d / se
    }
}

/// A random polydisperse overlapping scene: radii Normal(mean, sd) truncated to
/// [0.2 mean, 2.5 mean], box sized for a given sum-volume fraction.
pub fn random_scene(n: usize, mean: f64, sd: f64, sum_fraction: f64, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut radii = Vec::with_capacity(n);
    while radii.len() < n {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        let g = (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos();
        let r = mean + sd * g;
        if r > 0.2 * mean && r < 2.5 * mean {
            radii.push(r);
        }
    }
    let vsum: f64 = radii.iter().map(|&r| ball_volume(r)).sum();
    let l = (vsum / sum_fraction).cbrt();
    let balls: Vec<([f64; 3], f64)> = radii
        .iter()
        .map(|&r| {
            (
                [
                    rng.random::<f64>() * l,
                    rng.random::<f64>() * l,
                    rng.random::<f64>() * l,
                ],
                r,
            )
        })
        .collect();
    cube(l, &balls)
}
