mod common;
use common::*;
use foamexport_brep::{choose_origin_shift, shifted_scene, Brep, BrepError, BrepOptions, DegeneracyKind};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn kind_of(r: Result<Brep, BrepError>) -> DegeneracyKind {
    match r {
        Err(BrepError::Degenerate(d)) => {
            assert!(!d.spheres.is_empty(), "{d}");
            d.kind
        }
        Err(e) => panic!("expected a degeneracy, got {e}"),
        Ok(_) => panic!("expected a degeneracy, got a B-rep"),
    }
}

#[test]
fn exactly_tangent_pair_is_separated() {
    let s = scene(1.0, &[([0.25, 0.5, 0.5], 0.125), ([0.5, 0.5, 0.5], 0.125)]);
    let b = build_checked(&s);
    assert_eq!(b.stats.near_tangent_separated, 1);
    assert_eq!(b.stats.contacts_ignored, 0);
    let c = b.check();
    assert!(rel(c.fluid_volume, 2.0 * ball(0.125)) < 1e-12);
    assert_eq!(b.stats.fluid_shells, 2, "two bubbles touching at a point");
}

#[test]
fn barely_overlapping_pair_follows_min_window_rule() {
    let r = 0.125;
    for delta in [1e-15, 1e-12, 1e-10] {
        let s = scene(1.0, &[([0.25, 0.5, 0.5], r), ([0.5 - delta * r, 0.5, 0.5], r)]);
        let b = build_checked(&s);
        let c = b.check();
        let exact = 2.0 * ball(r) - lens(0.25 - delta * r, r, r);
        assert_eq!(b.stats.contacts_ignored, 1, "delta {delta}");
        assert!((c.fluid_volume - exact).abs() <= b.stats.volume_change_bound * 1.0001 + 1e-15);
        assert!(rel(c.fluid_volume, exact) < 1e-9);
    }
    // A clear overlap keeps its window and matches the lens formula.
    let delta = 1e-3;
    let s = scene(1.0, &[([0.25, 0.5, 0.5], r), ([0.5 - delta * r, 0.5, 0.5], r)]);
    let b = build_checked(&s);
    assert_eq!(b.stats.contacts_ignored, 0);
    let exact = 2.0 * ball(r) - lens(0.25 - delta * r, r, r);
    assert!(rel(b.check().fluid_volume, exact) < 1e-12);
    assert_eq!(b.stats.fluid_shells, 1);
}

#[test]
fn coincident_and_nested_spheres() {
    let s = scene(1.0, &[([0.5, 0.5, 0.5], 0.2), ([0.5, 0.5, 0.5], 0.2)]);
    let b = build_checked(&s);
    assert_eq!(b.stats.duplicates_merged, 1);
    assert!(rel(b.check().fluid_volume, ball(0.2)) < 1e-12);
    let s = scene(1.0, &[([0.5, 0.5, 0.5], 0.2), ([0.55, 0.5, 0.5], 0.1)]);
    let b = build_checked(&s);
    assert_eq!(b.stats.nested_dropped, 1);
    assert!(rel(b.check().fluid_volume, ball(0.2)) < 1e-12);
    // Internally tangent: nested by the tangency rule.
    let s = scene(1.0, &[([0.5, 0.5, 0.5], 0.2), ([0.6, 0.5, 0.5], 0.1)]);
    let b = build_checked(&s);
    assert_eq!(b.stats.nested_dropped + b.stats.buried_by_tangency, 1);
    assert!(rel(b.check().fluid_volume, ball(0.2)) < 1e-12);
}

#[test]
fn four_spheres_through_one_point_is_reported() {
    // Regular tetrahedron of centres around p: all four spheres pass through p.
    let p = [0.5, 0.5, 0.5];
    let r = 0.15;
    let k = r / 3f64.sqrt();
    let dirs = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let sp: Vec<([f64; 3], f64)> = dirs
        .iter()
        .map(|d| ([p[0] + k * d[0], p[1] + k * d[1], p[2] + k * d[2]], r))
        .collect();
    let s = scene(1.0, &sp);
    let r = Brep::build(&s, &BrepOptions::default());
    let k = kind_of(r);
    assert!(
        matches!(
            k,
            DegeneracyKind::FourSpheresThroughPoint | DegeneracyKind::CoincidentVertices
        ),
        "{k:?}"
    );
}

#[test]
fn box_coincidences_are_reported_and_fixed_by_origin_shift() {
    let r = 0.2;
    let h = (r * r - 0.3f64 * 0.3 / 3.0).sqrt();
    let tri = |z: f64| -> Vec<([f64; 3], f64)> {
        let rc = 0.3 / 3f64.sqrt();
        (0..3)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 3.0;
                ([0.5 + rc * a.cos(), 0.5 + rc * a.sin(), z], r)
            })
            .collect()
    };
    type Case = (Vec<([f64; 3], f64)>, DegeneracyKind);
    let cases: Vec<Case> = vec![
        // Sphere tangent to the side x = 0 (circle of radius 0).
        (vec![([0.2, 0.5, 0.5], 0.2)], DegeneracyKind::SphereTangentToBox),
        // Sphere through the corner (0, 0, 0).
        (
            vec![([0.1, 0.1, 0.1], 0.03f64.sqrt())],
            DegeneracyKind::SphereThroughBoxCorner,
        ),
        // Triple point of three spheres on the side z = 0.
        (tri(h), DegeneracyKind::TriplePointOnBoxSide),
    ];
    for (sp, want) in cases {
        let s = scene(1.0, &sp);
        let got = kind_of(Brep::build(&s, &BrepOptions::default()));
        assert_eq!(got, want, "{sp:?}");
        let eps = 1e-9 * s.mean_radius();
        let sh = choose_origin_shift(&s, eps);
        assert!(sh != [0.0; 3]);
        let s2 = shifted_scene(&s, sh);
        let b = build_checked(&s2);
        let c = b.check();
        let (mc, se) = mc_porosity(&s, 200_000, 3);
        assert!(
            (c.fluid_volume - mc).abs() < 4.0 * se,
            "{} {mc}±{se}",
            c.fluid_volume
        );
        if sp.len() == 1 {
            assert!(rel(c.fluid_volume, ball(sp[0].1)) < 1e-12);
        }
    }
}

#[test]
fn sphere_overlapping_its_own_images() {
    // 2r > L: the sphere meets its own images across every side.
    let s = scene(1.0, &[([0.3, 0.4, 0.45], 0.56)]);
    let b = build_checked(&s);
    let c = b.check();
    let (mc, se) = mc_porosity(&s, 400_000, 9);
    assert!(
        (c.fluid_volume - mc).abs() < 4.0 * se,
        "{} {mc}±{se}",
        c.fluid_volume
    );
}

#[test]
fn deterministic_ids_and_parallel_equals_serial() {
    let rm = (0.9 * 3.0 / (4.0 * std::f64::consts::PI * 60.0)).cbrt();
    let s = random_scene(60, 1.0, 0.8 * rm, 1.2 * rm, 0.3, 77);
    let a = Brep::build(&s, &BrepOptions::default()).unwrap();
    let b = Brep::build(&s, &BrepOptions::default()).unwrap();
    let ser = Brep::build(
        &s,
        &BrepOptions {
            parallel: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a, b);
    assert_eq!(a, ser);
}
