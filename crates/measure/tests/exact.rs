//! Closed-form and degenerate cases of the exact measures.

mod common;

use common::*;
use foamexport_measure::{measure, MeasureError};
use std::f64::consts::PI;

/// Two overlapping balls, every measure against the closed forms, for several geometries:
/// ordinary, a small ball whose centre lies outside its own power cell (h < 0), h exactly 0
/// (3-4-5 triangle), nearly nested, nearly tangent.
#[test]
fn two_balls_closed_form() {
    let cases = [
        (1.0, 0.7, 1.2),
        (1.0, 0.5, 0.7),   // h2 < 0: centre 2 outside its cell
        (3.0, 5.0, 4.0),   // h1 = 0 exactly
        (1.0, 0.3, 0.701), // nearly nested
        (1.0, 1.0, 1.999999),
        (0.8, 0.8, 0.05),
    ];
    let mut worst: f64 = 0.0;
    for &(r1, r2, d) in &cases {
        let l = 4.0 * (r1 + r2 + d);
        let c1 = [0.3 * l, 0.4 * l, 0.5 * l];
        // Along a generic direction.
        let dir = [2.0 / 7.0, 3.0 / 7.0, 6.0 / 7.0];
        let c2 = [c1[0] + d * dir[0], c1[1] + d * dir[1], c1[2] + d * dir[2]];
        let s = cube(l, &[(c1, r1), (c2, r2)]);
        let m = measure(&s).unwrap();
        check_invariants(&s, &m);
        let d = {
            let v = [c2[0] - c1[0], c2[1] - c1[1], c2[2] - c1[2]];
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        };
        let h1 = radical_h(r1, r2, d);
        let h2 = radical_h(r2, r1, d);
        let union = ball_volume(r1) + ball_volume(r2) - lens(r1, r2, d);
        let a1 = sphere_area(r1) - 2.0 * PI * r1 * (r1 - h1);
        let a2 = sphere_area(r2) - 2.0 * PI * r2 * (r2 - h2);
        let rho2 = (r1 - h1) * (r1 + h1);
        let what = format!("r1 {r1} r2 {r2} d {d}");
        worst = worst.max(assert_rel(m.union_volume, union, 1e-12, &what));
        worst = worst.max(assert_rel(m.interface_area, a1 + a2, 1e-12, &what));
        worst = worst.max(assert_rel(m.per_sphere[0].exposed_area, a1, 1e-12, &what));
        worst = worst.max(assert_rel(m.per_sphere[1].exposed_area, a2, 1e-12, &what));
        // Per-ball volumes: the part of the ball on its side of the plane, a cap of height r + h.
        let part = |r: f64, h: f64| PI * (r + h).powi(2) * (2.0 * r - h) / 3.0;
        worst = worst.max(assert_rel(m.per_sphere[0].volume, part(r1, h1), 1e-12, &what));
        worst = worst.max(assert_rel(m.per_sphere[1].volume, part(r2, h2), 1e-12, &what));
        assert_eq!(m.windows.len(), 1, "{what}");
        let w = m.windows[0];
        worst = worst.max(assert_rel(w.area, PI * rho2, 1e-12, &what));
        worst = worst.max(assert_rel(w.disc_radius, rho2.sqrt(), 1e-12, &what));
        assert_rel(w.equivalent_radius, rho2.sqrt(), 1e-12, &what);
        assert_eq!((w.i, w.j, w.shift), (0, 1, [0, 0, 0]));
        assert_eq!(m.contacts.len(), 1);
        assert_rel(m.contacts[0].overlap, r1 + r2 - d, 1e-9, &what);
        assert_eq!(m.clusters.count, 1);
        assert_eq!(m.clusters.isolated, 0);
        assert_eq!(m.clusters.open_components, 0);
        assert_rel(m.clusters.porosity_closed, m.porosity, 1e-15, &what);
    }
    println!("two balls: max relative error vs closed forms {worst:e}");
}

/// h exactly 0: r_j² = d² + r_i² along an axis, so the plane passes through c_i bit-exactly.
#[test]
fn plane_through_the_centre_exactly() {
    let s = cube(40.0, &[([10.0, 10.0, 10.0], 3.0), ([14.0, 10.0, 10.0], 5.0)]);
    let m = measure(&s).unwrap();
    // Ball 0 keeps exactly a hemisphere.
    assert_rel(
        m.per_sphere[0].exposed_area,
        2.0 * PI * 9.0,
        1e-14,
        "hemisphere area",
    );
    assert_rel(m.per_sphere[0].volume, ball_volume(3.0) / 2.0, 1e-14, "half ball");
    assert_rel(m.windows[0].area, PI * 9.0, 1e-14, "window");
    let union = ball_volume(3.0) + ball_volume(5.0) - lens(3.0, 5.0, 4.0);
    assert_rel(m.union_volume, union, 1e-14, "union");
}

/// The centre on two and three cell faces exactly (a cell edge / vertex at the centre):
/// r = 3 at the origin, r = 5 at distance 4 along x, y (and z). The quarter (eighth) of ball 0
/// that remains is exact.
#[test]
fn centre_on_a_cell_edge_and_vertex() {
    let c = [20.0, 20.0, 20.0];
    for k in [2usize, 3] {
        let mut balls = vec![(c, 3.0)];
        for axis in 0..k {
            let mut p = c;
            p[axis] += 4.0;
            balls.push((p, 5.0));
        }
        let s = cube(60.0, &balls);
        let m = measure(&s).unwrap();
        check_invariants(&s, &m);
        let frac = if k == 2 { 0.25 } else { 0.125 };
        assert_rel(
            m.per_sphere[0].exposed_area,
            frac * sphere_area(3.0),
            1e-13,
            "area",
        );
        assert_rel(m.per_sphere[0].volume, frac * ball_volume(3.0), 1e-13, "volume");
        check_vs_mc(
            &s,
            &format!("centre on {k} faces"),
            2_000_000,
            200_000,
            7 + k as u64,
        );
    }
}

#[test]
fn exactly_tangent_pair() {
    let s = cube(2.0, &[([0.5, 0.5, 0.5], 0.25), ([1.0, 0.5, 0.5], 0.25)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_rel(m.union_volume, 2.0 * ball_volume(0.25), 1e-14, "tangent union");
    assert_rel(m.interface_area, 2.0 * sphere_area(0.25), 1e-14, "tangent area");
    assert!(m.windows.is_empty() && m.contacts.is_empty());
    assert_eq!(m.clusters.count, 2);
    assert_eq!(m.clusters.isolated, 2);
}

/// δ = 1e-15 R (voronota-ltr gives porosity 0 here): the two-ball value.
#[test]
fn barely_overlapping_pair() {
    let r = 1.0;
    let d = 2.0 * r - 1e-15 * r;
    assert!(d < 2.0 * r);
    let s = cube(8.0, &[([2.0, 2.0, 2.0], r), ([2.0 + d, 2.0, 2.0], r)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    let want = (2.0 * ball_volume(r) - lens(r, r, d)) / 512.0;
    assert_rel(m.porosity, want, 1e-13, "barely overlapping porosity");
    assert_rel(m.interface_area, 2.0 * sphere_area(r), 1e-13, "area");
    assert_eq!(m.contacts.len(), 1);
    assert_eq!(m.windows.len(), 1);
    assert!(m.windows[0].area < 1e-13);
    assert_eq!(m.clusters.count, 1);
}

/// Coincident identical spheres: counted once; the lower index owns the union part.
#[test]
fn coincident_identical_spheres() {
    let c = [1.0, 1.2, 0.9];
    let s = cube(3.0, &[(c, 0.5), (c, 0.5), (c, 0.5)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_rel(m.union_volume, ball_volume(0.5), 1e-14, "duplicate volume");
    assert_rel(m.interface_area, sphere_area(0.5), 1e-14, "duplicate area");
    assert_rel(m.per_sphere[0].volume, ball_volume(0.5), 1e-14, "owner");
    assert_eq!(m.per_sphere[1].volume, 0.0);
    assert_eq!(m.per_sphere[2].volume, 0.0);
    assert_eq!(m.per_sphere[1].exposed_area, 0.0);
    assert_eq!(m.contacts.len(), 3);
    assert!(m.windows.is_empty());
    assert_eq!(m.clusters.hidden, 2);
    assert_eq!(m.clusters.count, 1);
    assert_eq!(m.clusters.isolated, 1);

    // Duplicates seen from a third overlapping ball: their two power planes with it coincide.
    let d = 0.7;
    let s = cube(3.0, &[(c, 0.5), ([c[0] + d, c[1], c[2]], 0.4), (c, 0.5)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    let want = ball_volume(0.5) + ball_volume(0.4) - lens(0.5, 0.4, d);
    assert_rel(m.union_volume, want, 1e-13, "duplicate + third volume");
    let h1 = radical_h(0.5, 0.4, d);
    let h2 = radical_h(0.4, 0.5, d);
    let area =
        sphere_area(0.5) - 2.0 * PI * 0.5 * (0.5 - h1) + sphere_area(0.4) - 2.0 * PI * 0.4 * (0.4 - h2);
    assert_rel(m.interface_area, area, 1e-13, "duplicate + third area");
    assert_eq!(m.windows.len(), 1);
    assert_eq!((m.windows[0].i, m.windows[0].j), (0, 1));
    assert_rel(m.windows[0].area, PI * (0.25 - h1 * h1), 1e-13, "window");
}

#[test]
fn nested_spheres() {
    // Concentric, the inner one second or first.
    for order in [false, true] {
        let big = ([1.0, 1.0, 1.0], 0.6);
        let small = ([1.0, 1.0, 1.0], 0.3);
        let balls = if order { [small, big] } else { [big, small] };
        let s = cube(3.0, &balls);
        let m = measure(&s).unwrap();
        check_invariants(&s, &m);
        assert_rel(m.union_volume, ball_volume(0.6), 1e-14, "concentric");
        assert_rel(m.interface_area, sphere_area(0.6), 1e-14, "concentric area");
        let inner = if order { 0 } else { 1 };
        assert_eq!(m.per_sphere[inner].volume, 0.0);
        assert_eq!(m.clusters.hidden, 1);
    }
    // Non-concentric nested, and internally tangent.
    for off in [0.1, 0.3] {
        let s = cube(3.0, &[([1.0, 1.0, 1.0], 0.6), ([1.0 + off, 1.0, 1.0], 0.3)]);
        let m = measure(&s).unwrap();
        check_invariants(&s, &m);
        assert_rel(m.union_volume, ball_volume(0.6), 1e-14, "nested");
        assert_rel(m.interface_area, sphere_area(0.6), 1e-14, "nested area");
        // Internally tangent: rounding may leave a sliver of thickness ~1e-17.
        assert!(m.per_sphere[1].volume < 1e-15, "{}", m.per_sphere[1].volume);
    }
}

/// Three balls in a row with disjoint lenses: pairwise closed form.
#[test]
fn three_in_a_row() {
    let (r, d) = (0.5, 0.8);
    let s = cube(
        5.0,
        &[
            ([1.0, 2.0, 2.0], r),
            ([1.0 + d, 2.0, 2.0], r),
            ([1.0 + 2.0 * d, 2.0, 2.0], r),
        ],
    );
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_rel(
        m.union_volume,
        3.0 * ball_volume(r) - 2.0 * lens(r, r, d),
        1e-13,
        "row",
    );
    let cap = 2.0 * PI * r * (r - d / 2.0);
    assert_rel(
        m.interface_area,
        3.0 * sphere_area(r) - 4.0 * cap,
        1e-13,
        "row area",
    );
    assert_eq!(m.windows.len(), 2);
    assert_eq!(m.contacts.len(), 2);
    assert_eq!(m.clusters.count, 1);
}

/// A single ball across a face, an edge and a corner of the box: full ball, full sphere.
#[test]
fn ball_across_the_boundary() {
    let r = 0.3;
    for c in [
        [0.1, 0.5, 0.5],
        [0.05, 0.95, 0.5],
        [0.0, 0.0, 0.0],
        [0.99, 0.02, 0.89],
    ] {
        let s = scene_in([1.0, 1.1, 0.9], [0.0; 3], &[(c, r)]);
        let m = measure(&s).unwrap();
        check_invariants(&s, &m);
        assert_rel(m.union_volume, ball_volume(r), 1e-14, "boundary ball");
        assert_rel(m.interface_area, sphere_area(r), 1e-14, "boundary sphere");
        assert_eq!(m.clusters.isolated, 1);
    }
    // Same with a non-zero origin.
    let s = scene_in([1.0; 3], [-3.0, 2.0, 0.5], &[([-3.0, 2.95, 1.0], r)]);
    let m = measure(&s).unwrap();
    assert_rel(m.union_volume, ball_volume(r), 1e-14, "origin");
}

/// r = 0.55 L: the ball overlaps its 6 face images only, lenses disjoint; closed form.
#[test]
fn ball_overlapping_its_own_images() {
    let r = 0.55;
    let s = cube(1.0, &[([0.3, 0.6, 0.1], r)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_rel(
        m.union_volume,
        ball_volume(r) - 3.0 * lens(r, r, 1.0),
        1e-13,
        "self lens",
    );
    let cap = 2.0 * PI * r * (r - 0.5);
    assert_rel(m.interface_area, sphere_area(r) - 6.0 * cap, 1e-13, "self area");
    assert_eq!(m.windows.len(), 3);
    for w in &m.windows {
        assert_eq!((w.i, w.j), (0, 0));
        assert!(w.shift > [0, 0, 0]);
        assert_rel(w.area, PI * (r * r - 0.25), 1e-13, "self window");
    }
    assert_eq!(m.contacts.len(), 3);
    assert_eq!(m.clusters.count, 1);
    assert_eq!(m.clusters.open_components, 1);
    assert_rel(m.clusters.porosity_open, m.porosity, 1e-15, "open");
}

/// r = 0.95 L: the union fills the whole space (the deepest hole is at √3/2 L).
#[test]
fn union_filling_space() {
    let s = cube(1.0, &[([0.2, 0.7, 0.4], 0.95)]);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_rel(m.porosity, 1.0, 1e-12, "full");
    assert!(m.interface_area < 1e-12, "{}", m.interface_area);
}

/// FCC and BCC lattices, tangent (packing fractions π/(3√2), π√3/8) and overlapping with
/// disjoint lenses (closed form).
#[test]
fn lattices_closed_form() {
    let fcc = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let bcc = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]];
    let mk = |pts: &[[f64; 3]], r: f64| {
        let balls: Vec<_> = pts.iter().map(|&p| (p, r)).collect();
        cube(1.0, &balls)
    };
    let mut worst: f64 = 0.0;
    // Tangent.
    let r = 2f64.sqrt() / 4.0;
    let m = measure(&mk(&fcc, r)).unwrap();
    worst = worst.max(assert_rel(
        m.porosity,
        PI / (3.0 * 2f64.sqrt()),
        1e-12,
        "fcc tangent",
    ));
    worst = worst.max(assert_rel(
        m.interface_area,
        4.0 * sphere_area(r),
        1e-12,
        "fcc area",
    ));
    let r = 3f64.sqrt() / 4.0;
    let m = measure(&mk(&bcc, r)).unwrap();
    worst = worst.max(assert_rel(
        m.porosity,
        PI * 3f64.sqrt() / 8.0,
        1e-12,
        "bcc tangent",
    ));
    // Overlapping, disjoint lenses (no triple intersections).
    let (r, d) = (0.4, 2f64.sqrt() / 2.0);
    let s = mk(&fcc, r);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    worst = worst.max(assert_rel(
        m.union_volume,
        4.0 * (ball_volume(r) - 6.0 * lens(r, r, d)),
        1e-12,
        "fcc 0.4",
    ));
    let cap = 2.0 * PI * r * (r - d / 2.0);
    worst = worst.max(assert_rel(
        m.interface_area,
        4.0 * (sphere_area(r) - 12.0 * cap),
        1e-12,
        "fcc 0.4 area",
    ));
    assert_eq!(m.windows.len(), 24);
    assert_eq!(m.contacts.len(), 24);
    assert_eq!(m.clusters.count, 1);
    assert_eq!(m.clusters.open_components, 1);
    let (r, d) = (0.45, 3f64.sqrt() / 2.0);
    let s = mk(&bcc, r);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    worst = worst.max(assert_rel(
        m.union_volume,
        2.0 * (ball_volume(r) - 4.0 * lens(r, r, d)),
        1e-12,
        "bcc 0.45",
    ));
    assert_eq!(m.windows.len(), 8);
    println!("lattices: max relative error vs closed forms {worst:e}");
}

/// The result does not depend on the number of threads, bit for bit.
#[test]
fn bit_identical_across_thread_counts() {
    let s = random_scene(300, 1.0, 0.3, 1.6, 99);
    let run = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| measure(&s).unwrap())
    };
    let a = run(1);
    let b = run(2);
    let c = run(3);
    assert_eq!(a, b);
    assert_eq!(a, c);
    check_invariants(&s, &a);
}

/// Clusters: two separate closed pairs and an isolated bubble; a chain that wraps is open.
#[test]
fn clusters_open_and_closed() {
    let s = cube(
        10.0,
        &[
            ([1.0, 1.0, 1.0], 0.6),
            ([2.0, 1.0, 1.0], 0.6),
            ([5.0, 5.0, 5.0], 0.6),
            ([6.0, 5.0, 5.0], 0.6),
            ([8.0, 8.0, 2.0], 0.5),
        ],
    );
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_eq!(m.clusters.count, 3);
    assert_eq!(m.clusters.isolated, 1);
    assert_eq!(m.clusters.open_components, 0);
    assert_eq!(m.clusters.porosity_open, 0.0);
    assert_eq!(m.per_sphere[0].cluster, m.per_sphere[1].cluster);
    assert_ne!(m.per_sphere[0].cluster, m.per_sphere[2].cluster);

    // A chain of 5 balls along x through the periodic boundary, plus a closed pair.
    let mut balls: Vec<_> = (0..5).map(|k| ([k as f64 + 0.5, 2.0, 2.0], 0.6)).collect();
    balls.push(([2.0, 4.0, 4.0], 0.4));
    let s = scene_in([5.0, 6.0, 6.0], [0.0; 3], &balls);
    let m = measure(&s).unwrap();
    check_invariants(&s, &m);
    assert_eq!(m.clusters.count, 2);
    assert_eq!(m.clusters.open_components, 1);
    assert_eq!(m.windows.len(), 5);
    assert_rel(
        m.clusters.porosity_closed,
        ball_volume(0.4) / 180.0,
        1e-13,
        "closed",
    );
}

#[test]
fn empty_and_invalid_scenes() {
    let m = measure(&cube(1.0, &[])).unwrap();
    assert_eq!(m.union_volume, 0.0);
    assert_eq!(m.porosity, 0.0);
    assert_eq!(m.clusters.count, 0);
    let bad = cube(1.0, &[([0.5, 0.5, 0.5], -0.1)]);
    assert!(matches!(measure(&bad), Err(MeasureError::InvalidScene(_))));
    let bad = cube(1.0, &[([1.5, 0.5, 0.5], 0.1)]);
    assert!(matches!(measure(&bad), Err(MeasureError::InvalidScene(_))));
}

/// Length scale invariance: the same scene in micrometres and in kilometres.
#[test]
fn scale_invariance() {
    let s = random_scene(40, 1.0, 0.3, 1.2, 5);
    let base = measure(&s).unwrap();
    for f in [1e-6, 3.7e3] {
        let mut t = s.clone();
        t.periodic_box.edges = t.periodic_box.edges.map(|e| e * f);
        for sp in &mut t.spheres {
            sp.centre = sp.centre.map(|c| c * f);
            sp.radius *= f;
        }
        let m = measure(&t).unwrap();
        assert_rel(m.porosity, base.porosity, 1e-12, "porosity scale");
        assert_rel(m.ssa_per_m * f, base.ssa_per_m, 1e-12, "ssa scale");
        assert_eq!(m.windows.len(), base.windows.len());
    }
}

/// Adding exact duplicates and nested balls to a random scene changes no union measure;
/// translating the scene periodically changes none either.
#[test]
fn duplicates_nested_and_translation_invariance() {
    let s = random_scene(40, 1.0, 0.3, 1.4, 77);
    let base = measure(&s).unwrap();
    let mut t = s.clone();
    for k in [3usize, 7, 7, 20] {
        t.spheres.push(t.spheres[k]);
    }
    let mut inner = t.spheres[11];
    inner.radius *= 0.5;
    t.spheres.push(inner);
    let m = measure(&t).unwrap();
    check_invariants(&t, &m);
    assert_rel(m.union_volume, base.union_volume, 1e-12, "duplicates volume");
    assert_rel(m.interface_area, base.interface_area, 1e-12, "duplicates area");
    assert_eq!(m.clusters.hidden, base.clusters.hidden + 5);
    assert_eq!(m.clusters.count, base.clusters.count);
    assert_eq!(m.windows.len(), base.windows.len());

    let l = s.periodic_box.edges;
    let shift = [0.37 * l[0], 0.81 * l[1], 0.05 * l[2]];
    let mut u = s.clone();
    for sp in &mut u.spheres {
        sp.centre = u.periodic_box.wrap([
            sp.centre[0] + shift[0],
            sp.centre[1] + shift[1],
            sp.centre[2] + shift[2],
        ]);
    }
    let m = measure(&u).unwrap();
    assert_rel(m.union_volume, base.union_volume, 1e-12, "translated volume");
    assert_rel(m.interface_area, base.interface_area, 1e-12, "translated area");
    assert_eq!(m.windows.len(), base.windows.len());
    assert_eq!(m.clusters.count, base.clusters.count);
    assert_eq!(m.clusters.open_components, base.clusters.open_components);
    for (a, b) in m.per_sphere.iter().zip(&base.per_sphere) {
        assert!((a.volume - b.volume).abs() <= 1e-12 * base.union_volume);
    }
}
