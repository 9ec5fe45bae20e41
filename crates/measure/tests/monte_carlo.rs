//! Exact measures against the Monte-Carlo estimates (within 4 standard errors).

mod common;

use common::*;
use foamexport_measure::{measure, monte_carlo_porosity};

/// Random overlapping polydisperse scenes (~30 balls, many crossing box faces and corners).
#[test]
fn random_scenes_vs_monte_carlo() {
    for (k, seed) in [11u64, 22, 33, 44].into_iter().enumerate() {
        let frac = [0.8, 1.2, 1.6, 2.4][k];
        let s = random_scene(30, 1.0, 0.35, frac, seed);
        check_vs_mc(
            &s,
            &format!("random seed {seed} sum fraction {frac}"),
            2_000_000,
            100_000,
            seed,
        );
    }
    // Non-cubic box with a non-zero origin.
    let mut s = random_scene(25, 1.0, 0.3, 1.4, 55);
    let l = s.periodic_box.edges[0];
    s.periodic_box.edges = [l * 1.3, l * 0.8, l];
    s.periodic_box.origin = [-2.0, 1.0, 0.25];
    for sp in &mut s.spheres {
        sp.centre = [
            -2.0 + sp.centre[0] * 1.3,
            1.0 + sp.centre[1] * 0.8,
            0.25 + sp.centre[2],
        ];
    }
    check_vs_mc(&s, "random non-cubic box", 2_000_000, 100_000, 55);
}

/// Four spheres through one point: centres at a regular tetrahedron's vertices, radius equal to
/// its circumradius (voronota-ltr: 0.086, truth ≈ 0.216).
#[test]
fn four_spheres_through_one_point() {
    let l = 4.0;
    let c = [2.0, 2.0, 2.0];
    let r = 1.0;
    let k = 1.0 / 3f64.sqrt();
    let verts = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let balls: Vec<_> = verts
        .iter()
        .map(|v| ([c[0] + k * v[0], c[1] + k * v[1], c[2] + k * v[2]], r))
        .collect();
    let s = cube(l, &balls);
    let m = measure(&s).unwrap();
    println!("tetrahedron: porosity {}", m.porosity);
    check_vs_mc(&s, "four spheres through one point", 2_000_000, 200_000, 4);
    // The same four in a box where each also touches its images (denser).
    let s = cube(
        2.2,
        &balls
            .iter()
            .map(|&(p, r)| ([p[0] - 0.9, p[1] - 0.9, p[2] - 0.9], r))
            .collect::<Vec<_>>(),
    );
    check_vs_mc(&s, "four through one point, small box", 2_000_000, 200_000, 5);
}

/// Three mutually overlapping balls (a triple intersection), vs Monte Carlo.
#[test]
fn three_mutually_overlapping() {
    let s = cube(
        4.0,
        &[
            ([1.0, 1.0, 1.0], 0.7),
            ([1.8, 1.1, 1.0], 0.6),
            ([1.4, 1.7, 1.2], 0.5),
        ],
    );
    check_vs_mc(&s, "three mutually overlapping", 2_000_000, 200_000, 3);
}

/// Balls overlapping their own images (r close to and above L/2), in cubic and thin boxes.
#[test]
fn small_boxes_vs_monte_carlo() {
    check_vs_mc(
        &cube(1.0, &[([0.3, 0.6, 0.1], 0.75)]),
        "N=1 r=0.75 L",
        2_000_000,
        400_000,
        1,
    );
    check_vs_mc(
        &cube(1.0, &[([0.5, 0.5, 0.5], 0.49)]),
        "N=1 r=0.49 L",
        2_000_000,
        400_000,
        2,
    );
    let s = scene_in(
        [1.0, 1.3, 0.8],
        [0.0; 3],
        &[([0.1, 0.2, 0.3], 0.5), ([0.7, 0.9, 0.6], 0.35)],
    );
    check_vs_mc(&s, "N=2 thin box", 2_000_000, 400_000, 3);
    let s = scene_in(
        [1.0, 0.6, 0.7],
        [0.0; 3],
        &[
            ([0.1, 0.2, 0.3], 0.3),
            ([0.7, 0.5, 0.6], 0.2),
            ([0.4, 0.1, 0.05], 0.35),
        ],
    );
    check_vs_mc(&s, "N=3 thin box", 2_000_000, 400_000, 4);
}

/// Lattices with triple overlaps (no closed form): FCC r = 0.405, BCC r = 0.5 and the simple
/// cubic lattice with r = 0.6.
#[test]
fn overlapping_lattices_vs_monte_carlo() {
    let fcc = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let bcc = [[0.25, 0.25, 0.25], [0.75, 0.75, 0.75]];
    let mk = |pts: &[[f64; 3]], r: f64| cube(1.0, &pts.iter().map(|&p| (p, r)).collect::<Vec<_>>());
    check_vs_mc(&mk(&fcc, 0.405), "fcc r=0.405", 2_000_000, 200_000, 6);
    check_vs_mc(&mk(&fcc, 0.45), "fcc r=0.45", 2_000_000, 200_000, 7);
    check_vs_mc(&mk(&bcc, 0.5), "bcc r=0.5", 2_000_000, 200_000, 8);
    check_vs_mc(&mk(&[[0.5, 0.5, 0.5]], 0.6), "sc r=0.6", 2_000_000, 200_000, 9);
}

/// The Monte-Carlo estimate itself is deterministic and thread-count independent.
#[test]
fn monte_carlo_is_deterministic() {
    let s = random_scene(30, 1.0, 0.3, 1.0, 1);
    let a = monte_carlo_porosity(&s, 300_000, 9).unwrap();
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| monte_carlo_porosity(&s, 300_000, 9).unwrap());
    assert_eq!(a, b);
}
