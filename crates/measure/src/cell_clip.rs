//! Planar pieces of a ball's power cell: area and solid angle of (disc ∩ convex polygon).
//!
//! A face of the cell of ball i lies on a power plane at signed distance `h` from the centre;
//! within the ball it is a disc of radius ρ = sqrt(r² − h²) around the foot point o. The face
//! region is that disc cut by the half-planes of the other faces. We build the convex polygon Q
//! of those half-planes by Sutherland–Hodgman clipping of a square that encloses the disc
//! (robust: a vertex is classified by one sign test and every new vertex is an interpolation
//! with a parameter in [0, 1], so nearly parallel lines cannot throw a vertex far away), then
//! integrate by the per-edge fan from o: for each edge (a, b) the signed piece
//! disc ∩ triangle(o, a, b) is a sequence of circular sectors (where the edge runs outside the
//! circle) and a triangle (where it runs inside). Both the area and the solid angle seen from
//! the ball centre (at height |h| above o) have closed forms on sectors and triangles, and all
//! of them are continuous in the input, including h = 0, tangencies and vertices on the circle.

use std::f64::consts::PI;

pub(crate) type P2 = [f64; 2];

#[inline]
fn cross(p: P2, q: P2) -> f64 {
    p[0] * q[1] - p[1] * q[0]
}

#[inline]
fn dot(p: P2, q: P2) -> f64 {
    p[0] * q[0] + p[1] * q[1]
}

/// A convex polygon (counter-clockwise) with a scratch buffer, reused across faces.
#[derive(Debug, Default, Clone)]
pub(crate) struct Poly {
    pub pts: Vec<P2>,
    tmp: Vec<P2>,
}

impl Poly {
    /// Reset to the axis-aligned square of half-size `half` centred at the origin.
    pub(crate) fn reset_square(&mut self, half: f64) {
        self.pts.clear();
        self.pts
            .extend_from_slice(&[[-half, -half], [half, -half], [half, half], [-half, half]]);
    }

    /// Keep the part with `a x + b y ≤ e`. Returns false when nothing (of positive extent)
    /// is left.
    pub(crate) fn clip(&mut self, a: f64, b: f64, e: f64) -> bool {
        self.tmp.clear();
        let n = self.pts.len();
        for k in 0..n {
            let p = self.pts[k];
            let q = self.pts[(k + 1) % n];
            let sp = a * p[0] + b * p[1] - e;
            let sq = a * q[0] + b * q[1] - e;
            if sp <= 0.0 {
                self.tmp.push(p);
            }
            if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
                let t = (sp / (sp - sq)).clamp(0.0, 1.0);
                self.tmp
                    .push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
        std::mem::swap(&mut self.pts, &mut self.tmp);
        self.pts.len() >= 3
    }
}

/// Area and solid angle of a full disc of radius `rho` seen from a point at height `height`
/// above its centre on the sphere of radius `r` (so ρ² + height² = r²).
pub(crate) fn full_disc(rho: f64, height: f64, r: f64) -> (f64, f64) {
    (PI * rho * rho, 2.0 * PI * ((r - height) / r))
}

/// Area and solid angle of (disc of radius `rho` centred at the origin) ∩ `poly`, the solid
/// angle seen from the point at `height ≥ 0` above the origin, which is at distance `r` from
/// every point of the disc's circle (`rho² + height² = r²`).
///
/// Both values are signed by the polygon's orientation (positive for counter-clockwise). A
/// polygon that misses the disc gives exactly 0, one that contains it exactly the full disc.
pub(crate) fn disc_polygon(poly: &[P2], rho: f64, height: f64, r: f64) -> (f64, f64) {
    let rho2 = rho * rho;
    let sector_omega = (r - height) / r;
    let h2 = height * height;
    let mut area = 0.0;
    let mut omega = 0.0;
    let sector = |u: P2, v: P2, area: &mut f64, omega: &mut f64| {
        let phi = cross(u, v).atan2(dot(u, v));
        *area += 0.5 * rho2 * phi;
        *omega += phi * sector_omega;
        phi
    };
    let triangle = |p: P2, q: P2, area: &mut f64, omega: &mut f64| {
        let c = cross(p, q);
        *area += 0.5 * c;
        // Van Oosterom–Strackee with the apex above o; the common factor `height` cancels,
        // which keeps it exact in the limit height → 0 (then it is the polar angle).
        let bp = (dot(p, p) + h2).sqrt();
        let bq = (dot(q, q) + h2).sqrt();
        let den = bp * bq + height * (bp + bq) + h2 + dot(p, q);
        *omega += 2.0 * c.atan2(den);
    };
    let n = poly.len();
    let mut winding = 0.0;
    let mut crossings = 0usize;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        let d = [b[0] - a[0], b[1] - a[1]];
        let dd = dot(d, d);
        if dd == 0.0 {
            continue;
        }
        let ad = dot(a, d);
        let cr = cross(a, d);
        let disc = dd * rho2 - cr * cr;
        if disc <= 0.0 {
            winding += sector(a, b, &mut area, &mut omega);
            continue;
        }
        let sq = disc.sqrt();
        let t1 = (-ad - sq) / dd;
        let t2 = (-ad + sq) / dd;
        if t1 >= 1.0 || t2 <= 0.0 {
            winding += sector(a, b, &mut area, &mut omega);
            continue;
        }
        crossings += 1;
        let p = if t1 > 0.0 {
            let p = [a[0] + t1 * d[0], a[1] + t1 * d[1]];
            sector(a, p, &mut area, &mut omega);
            p
        } else {
            a
        };
        let q = if t2 < 1.0 {
            [a[0] + t2 * d[0], a[1] + t2 * d[1]]
        } else {
            b
        };
        triangle(p, q, &mut area, &mut omega);
        if t2 < 1.0 {
            sector(q, b, &mut area, &mut omega);
        }
    }
    if crossings == 0 {
        // No edge enters the disc: the polygon either contains the whole disc (winding 2π) or
        // misses it (winding 0). Return the exact value rather than a sum of sectors that
        // cancels only up to rounding.
        return if winding.abs() > PI {
            let (a, o) = full_disc(rho, height, r);
            (a * winding.signum(), o * winding.signum())
        } else {
            (0.0, 0.0)
        };
    }
    (area, omega)
}

/// Solid angle (sr) of the polyhedral cone `{x : n_k · x ≤ 0 for all k}`.
///
/// Used when the ball centre lies on two or more cell faces (h = 0): there the divergence
/// formula needs the solid angle of the cell's tangent cone at the centre. The cone is cut by
/// the cube [−1, 1]³; its solid angle is the sum over the six cube faces of the solid angles of
/// (face square ∩ cone) seen from the origin, the cone's own faces being seen edge-on.
pub(crate) fn cone_solid_angle(normals: &[[f64; 3]]) -> f64 {
    let mut poly = Poly::default();
    let mut total = 0.0;
    for axis in 0..3 {
        let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
        for sign in [-1.0f64, 1.0] {
            // Points x = sign e_axis + u e_ua + v e_va, |u|, |v| ≤ 1.
            poly.reset_square(1.0);
            let mut alive = true;
            for n in normals {
                if !poly.clip(n[ua], n[va], -sign * n[axis]) {
                    alive = false;
                    break;
                }
            }
            if !alive {
                continue;
            }
            let pts = &poly.pts;
            let mut omega = 0.0;
            for k in 0..pts.len() {
                let p = pts[k];
                let q = pts[(k + 1) % pts.len()];
                let c = cross(p, q);
                let bp = (dot(p, p) + 1.0).sqrt();
                let bq = (dot(q, q) + 1.0).sqrt();
                omega += 2.0 * c.atan2(bp * bq + bp + bq + 1.0 + dot(p, q));
            }
            total += omega.abs();
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn square_around_disc_gives_disc() {
        let mut p = Poly::default();
        let (r, h) = (2.0f64, 1.2f64);
        let rho = ((r - h) * (r + h)).sqrt();
        p.reset_square(1.5 * rho);
        let (a, o) = disc_polygon(&p.pts, rho, h, r);
        let (a0, o0) = full_disc(rho, h, r);
        assert!(close(a, a0, 1e-14) && close(o, o0, 1e-14), "{a} {a0} {o} {o0}");
    }

    #[test]
    fn half_disc_and_small_polygon() {
        let mut p = Poly::default();
        p.reset_square(1.5);
        assert!(p.clip(1.0, 0.0, 0.0));
        let (r, h) = (1.0f64, 0.0f64);
        let (a, o) = disc_polygon(&p.pts, 1.0, h, r);
        assert!(close(a, PI / 2.0, 1e-14) && close(o, PI, 1e-14), "{a} {o}");
        // A square well inside the disc, seen from height 0: area 0.04, polar angle 0 (outside).
        p.reset_square(0.1);
        assert!(p.clip(-1.0, 0.0, -0.05)); // x ≥ 0.05 : the origin is outside
        let (a, o) = disc_polygon(&p.pts, 1.0, 0.0, 1.0);
        assert!(close(a, 0.05 * 0.2, 1e-14) && o.abs() < 1e-14, "{a} {o}");
        // Solid angle of a square of side 2 seen from height 1 above its centre: 2π/3.
        p.reset_square(1.0);
        let (a, o) = disc_polygon(&p.pts, 10.0, 1.0, (101.0f64).sqrt());
        assert!(close(a, 4.0, 1e-14) && close(o, 2.0 * PI / 3.0, 1e-14), "{a} {o}");
    }

    #[test]
    fn cone_angles() {
        assert!(close(cone_solid_angle(&[]), 4.0 * PI, 1e-14));
        assert!(close(cone_solid_angle(&[[0.3, -0.2, 0.9]]), 2.0 * PI, 1e-14));
        let q = cone_solid_angle(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert!(close(q, PI, 1e-14), "{q}");
        let o = cone_solid_angle(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(close(o, PI / 2.0, 1e-14), "{o}");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let w = cone_solid_angle(&[[1.0, 0.0, 0.0], [-s, s, 0.0]]);
        assert!(close(w, PI / 2.0, 1e-14), "{w}"); // dihedral angle π/4 → 2 · π/4
        assert!(cone_solid_angle(&[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]).abs() < 1e-14);
    }
}
