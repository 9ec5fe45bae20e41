mod common;
use common::*;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn one_sphere_inside() {
    let s = scene(1.0, &[([0.5, 0.5, 0.5], 0.2)]);
    let b = build_checked(&s);
    let c = b.check();
    assert!(rel(c.fluid_volume, ball(0.2)) < 1e-12, "{}", c.fluid_volume);
    assert!(rel(c.interface_area, 4.0 * std::f64::consts::PI * 0.04) < 1e-12);
    assert_eq!(b.stats.fluid_shells, 1);
    assert_eq!(b.stats.solid_shells, 2, "box boundary + pore");
    assert_eq!(b.stats.fluid_genus, 0);
}

#[test]
fn one_sphere_crossing_face_edge_corner() {
    for c0 in [
        [0.05, 0.5, 0.5],
        [0.97, 0.5, 0.5],
        [0.05, 0.04, 0.5],
        [0.05, 0.96, 0.03],
        [0.99, 0.02, 0.97],
    ] {
        let s = scene(1.0, &[(c0, 0.2)]);
        let b = build_checked(&s);
        let c = b.check();
        assert!(
            rel(c.fluid_volume, ball(0.2)) < 1e-12,
            "{c0:?}: {}",
            c.fluid_volume
        );
        assert!(
            rel(c.interface_area, 4.0 * std::f64::consts::PI * 0.04) < 1e-12,
            "{c0:?}: {}",
            c.interface_area
        );
        assert_eq!(c.fluid.genus, 0, "{c0:?}");
    }
}

#[test]
fn two_overlapping_spheres() {
    let (r1, r2, d) = (0.2, 0.15, 0.3);
    let s = scene(1.0, &[([0.4, 0.5, 0.5], r1), ([0.4 + d, 0.5, 0.5], r2)]);
    let b = build_checked(&s);
    let c = b.check();
    let v = ball(r1) + ball(r2) - lens(d, r1, r2);
    assert!(rel(c.fluid_volume, v) < 1e-12, "{} vs {v}", c.fluid_volume);
}
