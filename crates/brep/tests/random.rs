mod common;
use common::*;
use foamexport_brep::{shifted_scene, Brep, BrepOptions};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn three_spheres_chain_and_triangle() {
    // Chain: pairwise lenses, no triple overlap.
    let (r, d) = (0.15, 0.25);
    let s = scene(
        1.0,
        &[([0.25, 0.5, 0.5], r), ([0.5, 0.5, 0.5], r), ([0.75, 0.5, 0.5], r)],
    );
    let c = build_checked(&s).check();
    let v = 3.0 * ball(r) - 2.0 * lens(d, r, r);
    assert!(rel(c.fluid_volume, v) < 1e-12, "{} {v}", c.fluid_volume);
    // Triangle with a triple overlap: against Monte Carlo.
    let s = scene(
        1.0,
        &[
            ([0.4, 0.4, 0.5], 0.15),
            ([0.6, 0.4, 0.5], 0.15),
            ([0.5, 0.57, 0.5], 0.15),
        ],
    );
    let b = build_checked(&s);
    let c = b.check();
    let (mc, se) = mc_porosity(&s, 400_000, 1);
    assert!(
        (c.fluid_volume - mc).abs() < 4.0 * se,
        "{} vs {mc}±{se}",
        c.fluid_volume
    );
    let (ma, sa) = mc_area(&s, 100_000, 2);
    assert!(
        (c.interface_area - ma).abs() < 4.0 * sa,
        "{} vs {ma}±{sa}",
        c.interface_area
    );
    assert!(
        b.vertices
            .iter()
            .filter(|v| matches!(v.kind, foamexport_brep::VertexKind::Triple { .. }))
            .count()
            == 2
    );
}

#[test]
fn random_scenes_against_monte_carlo_and_shifted_origin() {
    let mut worst_v: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for (seed, n) in [(1u64, 20usize), (2, 40), (3, 60), (4, 100)] {
        let l = 1.0;
        let rm = 0.62 * l / (n as f64).cbrt() / 2.0;
        let s = random_scene(n, l, 0.7 * rm, 1.3 * rm, 0.1, seed);
        let b = build_checked(&s);
        let c = b.check();
        let (mc, se) = mc_porosity(&s, 200_000, seed + 10);
        assert!(
            (c.fluid_volume - mc).abs() < 4.0 * se,
            "seed {seed}: {} vs {mc}±{se}",
            c.fluid_volume
        );
        let (ma, sa) = mc_area(&s, 4_000, seed + 20);
        assert!(
            (c.interface_area - ma).abs() < 4.0 * sa,
            "seed {seed}: {} vs {ma}±{sa}",
            c.interface_area
        );
        // Same material with another origin: a completely different B-rep.
        for shift in [[0.123, 0.456, 0.789], [0.5, 0.01, 0.33]] {
            let s2 = shifted_scene(&s, shift);
            let b2 = Brep::build(&s2, &BrepOptions::default()).expect("shifted build");
            let c2 = b2.check();
            assert!(c2.ok, "{:?}", c2.problems);
            worst_v = worst_v.max(rel(c2.fluid_volume, c.fluid_volume));
            worst_a = worst_a.max(rel(c2.interface_area, c.interface_area));
        }
        eprintln!(
            "seed {seed} n {n}: inst {} V {} E {} F {} genus F {} S {} shells F {} S {} porosity {:.4}",
            b.stats.instances,
            b.stats.vertices,
            b.stats.edges,
            b.stats.faces,
            b.stats.fluid_genus,
            b.stats.solid_genus,
            b.stats.fluid_shells,
            b.stats.solid_shells,
            c.fluid_volume
        );
    }
    eprintln!("max rel diff under origin shift: volume {worst_v:e}, area {worst_a:e}");
    assert!(worst_v < 1e-11 && worst_a < 1e-11);
}

#[test]
fn dense_foam_like_scenes() {
    for (seed, n) in [(11u64, 30usize), (12, 80)] {
        let rm = (0.95 * 3.0 / (4.0 * std::f64::consts::PI * n as f64)).cbrt();
        let s = random_scene(n, 1.0, 0.8 * rm, 1.2 * rm, 0.3, seed);
        let b = build_checked(&s);
        let c = b.check();
        let (mc, se) = mc_porosity(&s, 200_000, seed + 5);
        assert!(
            (c.fluid_volume - mc).abs() < 4.0 * se,
            "seed {seed}: {} vs {mc}±{se}",
            c.fluid_volume
        );
        let (ma, sa) = mc_area(&s, 4_000, seed + 7);
        assert!(
            (c.interface_area - ma).abs() < 4.0 * sa,
            "seed {seed}: {} vs {ma}±{sa}",
            c.interface_area
        );
        eprintln!(
            "dense seed {seed} n {} : inst {} V {} E {} F {} genus F {} S {} shells F {} S {} porosity {:.4} (mc {mc:.4}±{se:.4}) area {:.4} (mc {ma:.4}±{sa:.4})",
            s.spheres.len(), b.stats.instances, b.stats.vertices, b.stats.edges, b.stats.faces,
            b.stats.fluid_genus, b.stats.solid_genus, b.stats.fluid_shells, b.stats.solid_shells,
            c.fluid_volume, c.interface_area
        );
    }
}

#[test]
fn many_seeds_build_and_check() {
    // Generic scenes must build without errors; origin invariance bounds the error.
    let mut worst_v: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for seed in 100..130u64 {
        let n = 20 + (seed as usize % 5) * 10;
        let rm = (0.9 * 3.0 / (4.0 * std::f64::consts::PI * n as f64)).cbrt();
        let s = random_scene(n, 1.0, 0.7 * rm, 1.3 * rm, 0.35, seed);
        let c = build_checked(&s).check();
        let s2 = shifted_scene(&s, [0.31, 0.77, 0.05]);
        let c2 = build_checked(&s2).check();
        worst_v = worst_v.max(rel(c2.fluid_volume, c.fluid_volume));
        worst_a = worst_a.max(rel(c2.interface_area, c.interface_area));
    }
    eprintln!("30 seeds: max rel diff under origin shift: volume {worst_v:e}, area {worst_a:e}");
    assert!(worst_v < 1e-11 && worst_a < 1e-11);
}
