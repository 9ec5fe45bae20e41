//! Power-diagram primitives: the radical circle of two spheres and the triple points of three.
//!
//! On sphere a the part beaten by ball b is exactly the part on b's side of their power
//! (radical) plane, so every edge of the arrangement lies on a radical circle or on a box
//! plane, and every vertex is where the power line of three balls pierces them. All lengths
//! in metres.

use crate::geom::{basis, V3};

/// The circle where two spheres meet: centre `q`, unit normal `n` (from the first centre
/// towards the second), radius `rho`, and a deterministic in-plane basis `(u, v)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairCircle {
    pub q: V3,
    pub n: V3,
    pub rho: f64,
    pub u: V3,
    pub v: V3,
}

/// Radical circle of spheres (ca, ra) and (cb, rb), or `None` when they do not cross.
pub(crate) fn pair_circle(ca: &V3, ra: f64, cb: &V3, rb: f64) -> Option<PairCircle> {
    let dv = cb - ca;
    let d = dv.norm();
    if d <= 0.0 || d >= ra + rb || d <= (ra - rb).abs() {
        return None;
    }
    let n = dv / d;
    let x = (d * d + ra * ra - rb * rb) / (2.0 * d);
    let rho2 = ra * ra - x * x;
    if rho2 <= 0.0 {
        return None;
    }
    let (u, v) = basis(&n);
    Some(PairCircle {
        q: ca + n * x,
        n,
        rho: rho2.sqrt(),
        u,
        v,
    })
}

/// Radius of the window (radical circle) of two balls at distance `d`, metres; 0 when they
/// do not cross.
pub(crate) fn window_radius(d: f64, ra: f64, rb: f64) -> f64 {
    if d <= 0.0 || d >= ra + rb || d <= (ra - rb).abs() {
        return 0.0;
    }
    let x = (d * d + ra * ra - rb * rb) / (2.0 * d);
    (ra * ra - x * x).max(0.0).sqrt()
}

/// Volume of the lens of two balls at distance `d`, m³ (0 if disjoint; the smaller ball if
/// nested).
pub(crate) fn lens_volume(d: f64, r1: f64, r2: f64) -> f64 {
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    }
    std::f64::consts::PI
        * (r1 + r2 - d).powi(2)
        * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1)
        / (12.0 * d)
}

/// The common points of three spheres.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Triple {
    /// No common point.
    None,
    /// Centres (nearly) collinear: the three radical planes are parallel.
    Collinear,
    /// The power line just touches the spheres: `h` (half the distance between the two
    /// points, metres) is tiny or the discriminant slightly negative; `p` is the foot point.
    Tangent { p: V3, h: f64 },
    /// Two points, in the canonical order `x0 + h n̂`, `x0 − h n̂` with
    /// `n̂ = (cb − ca) × (cc − ca)` normalised.
    Two([V3; 2]),
}

/// Triple points of spheres a, b, c (call with the instance ids sorted so that the order of
/// the two points is canonical). Computed relative to `ca` for accuracy.
pub(crate) fn triple_points(ca: &V3, ra: f64, cb: &V3, rb: f64, cc: &V3, rc: f64) -> Triple {
    triple_points_tol(ca, ra, cb, rb, cc, rc, 0.0)
}

/// As [`triple_points`], reporting `Tangent` when the half-distance `h` is below `tol`.
pub(crate) fn triple_points_tol(ca: &V3, ra: f64, cb: &V3, rb: f64, cc: &V3, rc: f64, tol: f64) -> Triple {
    let d1 = cb - ca;
    let d2 = cc - ca;
    let g11 = d1.dot(&d1);
    let g22 = d2.dot(&d2);
    let g12 = d1.dot(&d2);
    let nv = d1.cross(&d2);
    let det = nv.norm_squared();
    if det <= 1e-24 * g11 * g22 {
        return Triple::Collinear;
    }
    let s1 = 0.5 * (ra * ra - rb * rb + g11);
    let s2 = 0.5 * (ra * ra - rc * rc + g22);
    let al = (s1 * g22 - s2 * g12) / det;
    let be = (s2 * g11 - s1 * g12) / det;
    let x0 = d1 * al + d2 * be;
    let h2 = ra * ra - x0.norm_squared();
    let nn = nv / det.sqrt();
    let h = h2.abs().sqrt();
    if h <= tol {
        return Triple::Tangent { p: ca + x0, h };
    }
    if h2 < 0.0 {
        return Triple::None;
    }
    Triple::Two([ca + x0 + nn * h, ca + x0 - nn * h])
}
