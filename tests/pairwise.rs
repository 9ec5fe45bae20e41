//! The pairwise-lens estimator of `docs/accuracy.md` (`foamexport::pairwise`) against the
//! exact power-cell measures, on scenes where inclusion–exclusion stops at pairs (so the
//! estimate must be exact) and on one where it does not (a lower bound); and the Monte-Carlo
//! estimators within their error bars of the exact values.

use foamexport::pairwise::pairwise_lens;
use foamexport_api::{PeriodicBox, Scene, Sphere};

fn scene(l: f64, spheres: &[([f64; 3], f64)]) -> Scene {
    Scene {
        periodic_box: PeriodicBox::cube(l),
        spheres: spheres
            .iter()
            .map(|&(centre, radius)| Sphere { centre, radius })
            .collect(),
        provenance: Default::default(),
    }
}

fn assert_exact(s: &Scene, what: &str) {
    let exact = foamexport_measure::measure(s).unwrap();
    let p = pairwise_lens(s).unwrap();
    let dv = (p.union_volume - exact.union_volume).abs() / exact.union_volume;
    let da = (p.interface_area - exact.interface_area).abs() / exact.interface_area;
    assert!(
        dv < 1e-12,
        "{what}: volume {} vs exact {} ({dv:e})",
        p.union_volume,
        exact.union_volume
    );
    assert!(
        da < 1e-12,
        "{what}: area {} vs exact {} ({da:e})",
        p.interface_area,
        exact.interface_area
    );
    assert!((p.porosity - exact.porosity).abs() < 1e-12);
    assert!((p.ssa_per_m - exact.ssa_per_m).abs() < 1e-12 * exact.ssa_per_m);
}

#[test]
fn two_overlapping_spheres_are_exact() {
    // Metres: a 1 mm box, two bubbles of 200 and 150 µm overlapping by 50 µm inside it.
    let s = scene(
        1e-3,
        &[
            ([0.4e-3, 0.5e-3, 0.5e-3], 0.2e-3),
            ([0.7e-3, 0.5e-3, 0.5e-3], 0.15e-3),
        ],
    );
    assert_eq!(pairwise_lens(&s).unwrap().pairs, 1);
    assert_exact(&s, "two spheres");
    // The same pair across the periodic side x = L (the lens is between a sphere and an image).
    let s = scene(
        1e-3,
        &[
            ([0.05e-3, 0.5e-3, 0.5e-3], 0.2e-3),
            ([0.75e-3, 0.45e-3, 0.52e-3], 0.15e-3),
        ],
    );
    assert_eq!(pairwise_lens(&s).unwrap().pairs, 1);
    assert_exact(&s, "two spheres across a side");
    // Nested: the small one removes its whole volume and area.
    let s = scene(
        1e-3,
        &[([0.5e-3; 3], 0.3e-3), ([0.55e-3, 0.5e-3, 0.5e-3], 0.1e-3)],
    );
    assert_exact(&s, "nested");
}

#[test]
fn a_ball_overlapping_its_own_images_is_exact() {
    // r = 0.55 L: each of the 3 axes gives one self-lens; r < L/√2, so no point is in three.
    let s = scene(1e-3, &[([0.3e-3, 0.6e-3, 0.2e-3], 0.55e-3)]);
    assert_eq!(pairwise_lens(&s).unwrap().pairs, 3);
    assert_exact(&s, "self images");
}

#[test]
fn triple_overlap_makes_a_lower_bound() {
    // Three equal balls whose centre triangle has circumradius < r: a common triple region,
    // which the pair terms remove twice.
    let r = 0.2e-3;
    let d = 0.25e-3; // circumradius d/√3 = 0.144 mm < r
    let c = [0.5e-3, 0.5e-3, 0.5e-3];
    let h = d * 3f64.sqrt() / 2.0;
    let s = scene(
        1e-3,
        &[
            ([c[0], c[1], c[2]], r),
            ([c[0] + d, c[1], c[2]], r),
            ([c[0] + d / 2.0, c[1] + h, c[2]], r),
        ],
    );
    let exact = foamexport_measure::measure(&s).unwrap();
    let p = pairwise_lens(&s).unwrap();
    assert_eq!(p.pairs, 3);
    assert!(
        p.union_volume < exact.union_volume * (1.0 - 1e-6),
        "{} vs {}",
        p.union_volume,
        exact.union_volume
    );
    assert!(p.interface_area < exact.interface_area * (1.0 - 1e-6));
}

#[test]
fn monte_carlo_is_within_its_error_bars() {
    let s = scene(
        1e-3,
        &[
            ([0.4e-3, 0.5e-3, 0.5e-3], 0.2e-3),
            ([0.7e-3, 0.5e-3, 0.5e-3], 0.15e-3),
        ],
    );
    let exact = foamexport_measure::measure(&s).unwrap();
    let p = pairwise_lens(&s).unwrap();
    for seed in [1, 2, 3] {
        let mc = foamexport_measure::monte_carlo_porosity(&s, 200_000, seed).unwrap();
        // Deterministic seeds: 4 standard errors is a bound these fixed draws meet, and a
        // systematic bias of 4σ ≈ 2.6e-3 in porosity would fail it.
        assert!(
            mc.z_score(exact.porosity) < 4.0,
            "seed {seed}: {mc:?} vs {}",
            exact.porosity
        );
        assert!(mc.z_score(p.porosity) < 4.0);
        assert!(mc.std_error > 0.0 && mc.std_error < 1e-3);
        let a = foamexport_measure::monte_carlo_interface_area(&s, 50_000, seed).unwrap();
        assert!(
            a.z_score(exact.interface_area) < 4.0,
            "seed {seed}: {a:?} vs {}",
            exact.interface_area
        );
    }
}
