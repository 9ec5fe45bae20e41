//! One ball clipped by its power cell: its share of the union volume, its exposed area and
//! the areas of its cell's faces (the windows).
//!
//! Why power cells: the sets Bᵢ ∩ Cᵢ partition the union (a point of the union belongs to the
//! ball of least power, and it lies in that ball), and the exposed part of sphere Sᵢ is exactly
//! Sᵢ ∩ Cᵢ. So the exact measures need no topology (no arcs, no triple points): only the
//! divergence theorem on the convex region Bᵢ ∩ Cᵢ with the reference point at the centre cᵢ,
//!
//! * V = ⅓ (r·A + Σ_f h_f·A_f)  (the flux of (p − c)/3: r on the sphere, h_f on face f),
//! * A = r² (4π·[c ∈ C] − Σ_f sign(h_f)·Ω_f)  (the solid angles of the boundary pieces sum to
//!   4π if c is inside, 0 if outside; a face is seen from its inner side when h_f > 0).
//!
//! Only neighbours with d < rᵢ + rⱼ cut the ball, and their planes are the only ones that
//! matter. Degeneracies are resolved explicitly:
//!
//! * d = 0 with equal radii (duplicate sphere): the lower (index, shift) key owns the union part;
//!   the other ball's cell is empty. d = 0 with different radii: the smaller ball is empty.
//! * h ≤ −r: the ball is nested in a neighbour's cell: V = A = 0.
//! * Two faces on the same plane with the same orientation (three or more balls with a common
//!   radical plane, e.g. duplicates seen from a third ball): only the lower key keeps the face.
//! * The centre on a face plane (h = 0): with one such face the formula above is continuous
//!   (sign(0) = +1 and Ω at height 0 is the polar angle, 2π or 0). With two or more (the centre
//!   on a cell edge or vertex) the limits depend on the direction of approach, so the term
//!   4π·[c ∈ C] is replaced by the solid angle of the cell's tangent cone at c and those faces,
//!   seen edge-on, contribute 0.

use crate::cell_clip::{cone_solid_angle, disc_polygon, full_disc, Poly};
use crate::neighbours::Neighbour;
use std::cmp::Ordering;
use std::f64::consts::PI;

/// Two face planes are the same when the sine of their angle and their offset (relative to r)
/// are both below this.
const COPLANAR_TOL: f64 = 1e-12;
/// |h| ≤ this · r counts as "the centre lies on the face plane" when two or more faces do.
/// Chosen near sqrt(ε): the error of the cone treatment grows like |h|/r, the rounding error of
/// the generic formula near a cell edge like ε·r/|h|.
const CENTRE_ON_FACE_TOL: f64 = 1e-8;
/// Half-size of the clipping square relative to the disc radius (keeps the square's sides off
/// the circle).
const SQUARE: f64 = 1.5;

type V3 = [f64; 3];

#[inline]
fn dot3(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn cross3(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// An orthonormal basis (u, v) of the plane orthogonal to the unit vector `n`.
fn plane_basis(n: V3) -> (V3, V3) {
    let k = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
        0
    } else if n[1].abs() <= n[2].abs() {
        1
    } else {
        2
    };
    let mut e = [0.0; 3];
    e[k] = 1.0;
    let u = cross3(n, e);
    let l = dot3(u, u).sqrt();
    let u = [u[0] / l, u[1] / l, u[2] / l];
    (u, cross3(n, u))
}

/// Total order used to break exact ties between coincident spheres or planes.
#[inline]
fn key_cmp(a: (usize, [i32; 3]), b: (usize, [i32; 3])) -> Ordering {
    a.cmp(&b)
}

#[derive(Debug, Clone, Copy)]
struct Face {
    j: usize,
    shift: [i32; 3],
    n: V3,
    h: f64,
    rho: f64,
}

/// A face of the ball's cell that has positive area inside the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FaceMeasure {
    pub j: usize,
    pub shift: [i32; 3],
    /// Area of the face region (the window), in the scaled units squared.
    pub area: f64,
    /// Radius of the full radical disc.
    pub rho: f64,
}

/// The result for one ball (scaled units).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct BallCell {
    pub volume: f64,
    pub area: f64,
    /// Faces with area > 0, in neighbour order.
    pub faces: Vec<FaceMeasure>,
}

/// Buffers reused across balls (one per worker).
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    faces: Vec<Face>,
    areas: Vec<f64>,
    omegas: Vec<f64>,
    poly: Poly,
}

/// Measure ball `i` (radius `r`) clipped by its power cell, given all images overlapping it.
pub(crate) fn ball_cell(
    i: usize,
    r: f64,
    radii: &[f64],
    nbs: &[Neighbour],
    scratch: &mut Scratch,
) -> BallCell {
    let me = (i, [0i32; 3]);
    let Scratch {
        faces,
        areas,
        omegas,
        poly,
    } = scratch;
    faces.clear();
    for nb in nbs {
        let rj = radii[nb.j];
        if nb.d == 0.0 {
            if rj > r || (rj == r && key_cmp((nb.j, nb.shift), me) == Ordering::Less) {
                return BallCell::default();
            }
            continue;
        }
        // h = (d² + r² − rj²) / (2d), written to avoid cancellation in r² − rj².
        let h = 0.5 * nb.d + (r - rj) * (r + rj) / (2.0 * nb.d);
        if h <= -r {
            return BallCell::default();
        }
        if h >= r || h.is_nan() {
            continue;
        }
        let n = [nb.diff[0] / nb.d, nb.diff[1] / nb.d, nb.diff[2] / nb.d];
        let rho = ((r - h) * (r + h)).max(0.0).sqrt();
        faces.push(Face {
            j: nb.j,
            shift: nb.shift,
            n,
            h,
            rho,
        });
    }

    areas.clear();
    areas.resize(faces.len(), 0.0);
    omegas.clear();
    omegas.resize(faces.len(), 0.0);
    let faces: &[Face] = faces;
    for (fi, f) in faces.iter().enumerate() {
        if f.rho <= 0.0 {
            continue;
        }
        let (u, v) = plane_basis(f.n);
        let rho2 = f.rho * f.rho;
        poly.reset_square(SQUARE * f.rho);
        let mut clipped = false;
        let mut empty = false;
        for (gi, g) in faces.iter().enumerate() {
            if gi == fi {
                continue;
            }
            // Face g restricted to plane f (coordinates x u + y v from the foot point).
            let a = dot3(g.n, u);
            let b = dot3(g.n, v);
            let ng = dot3(g.n, f.n);
            let e = g.h - f.h * ng;
            let s2 = a * a + b * b;
            if s2 <= COPLANAR_TOL * COPLANAR_TOL && e.abs() <= COPLANAR_TOL * r {
                // Same plane. Same orientation: one face, owned by the lower key. Opposite
                // orientation: a zero-thickness cell; both faces are kept and cancel.
                if ng > 0.0 && key_cmp((g.j, g.shift), (f.j, f.shift)) == Ordering::Less {
                    empty = true;
                    break;
                }
                continue;
            }
            if e >= 0.0 && e * e >= rho2 * s2 {
                continue; // the whole disc is on the inner side of g (the common case)
            }
            let s = s2.sqrt();
            if e >= f.rho * s {
                continue; // the whole disc is on the inner side of g
            }
            if e <= -f.rho * s {
                empty = true; // the whole disc is outside g
                break;
            }
            clipped = true;
            if !poly.clip(a / s, b / s, e / s) {
                empty = true;
                break;
            }
        }
        if empty {
            continue;
        }
        let height = f.h.abs();
        let (area, omega) = if clipped {
            disc_polygon(&poly.pts, f.rho, height, r)
        } else {
            full_disc(f.rho, height, r)
        };
        areas[fi] = area.max(0.0);
        omegas[fi] = omega.max(0.0);
    }

    // Solid angle of the exposed spherical patch seen from the centre.
    let tol = CENTRE_ON_FACE_TOL * r;
    let on_centre = faces.iter().filter(|f| f.h.abs() <= tol).count();
    let mut omega_sphere;
    if on_centre >= 2 {
        let outside = faces.iter().any(|f| f.h < -tol);
        omega_sphere = if outside {
            0.0
        } else {
            let normals: Vec<V3> = faces.iter().filter(|f| f.h.abs() <= tol).map(|f| f.n).collect();
            cone_solid_angle(&normals)
        };
        for (f, om) in faces.iter().zip(omegas.iter()) {
            if f.h.abs() > tol {
                omega_sphere -= f.h.signum() * om;
            }
        }
    } else {
        let inside = faces.iter().all(|f| f.h >= 0.0);
        omega_sphere = if inside { 4.0 * PI } else { 0.0 };
        for (f, om) in faces.iter().zip(omegas.iter()) {
            omega_sphere -= if f.h >= 0.0 { *om } else { -*om };
        }
    }
    let area = r * r * omega_sphere.clamp(0.0, 4.0 * PI);
    let mut flux = r * area;
    for (f, a) in faces.iter().zip(areas.iter()) {
        flux += f.h * a;
    }
    let volume = (flux / 3.0).max(0.0);

    let out = faces
        .iter()
        .zip(areas.iter())
        .filter(|(_, &a)| a > 0.0)
        .map(|(f, &a)| FaceMeasure {
            j: f.j,
            shift: f.shift,
            area: a,
            rho: f.rho,
        })
        .collect();
    BallCell {
        volume,
        area,
        faces: out,
    }
}
