//! Exact geometry of oriented boundary loops made of circle arcs and straight segments, shared
//! by the void nesting (computed from the B-rep before writing) and the volume check
//! (computed from the parsed file), so both use one set of formulas.
//!
//! * Spherical face (centre c, radius r, m loops, face on the left seen from outside the
//!   sphere): Gauss–Bonnet, `A = r²·(2π(2 − m) − Σ(∫k_g ds + exterior angles))`, with
//!   `∫k_g ds = Δ·((q − c)·n)/r` on an arc of centre q, normal n, sweep Δ (unit sphere).
//!   Flux `∫(x − o)·n dA = (c − o)·½∮(x − c) × dx + r·A`.
//! * Planar face (unit normal n through p₀): `A = n·½∮(x − o) × dx` (shoelace with exact arc
//!   terms), flux `= ((p₀ − o)·n)·A`.
//!
//! Volume of a closed shell = ⅓ Σ flux. Lengths metres (or file units: the formulas are
//! homogeneous), areas m², volumes m³.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// 3-vector of f64.
pub type V3 = nalgebra::Vector3<f64>;

/// The `k`-th of `n` unit directions on a Fibonacci spiral over the upper half sphere (z > 0;
/// an axis and its opposite are the same choice), evenly spread: candidate axes for the
/// spheres' frames here and for the `.geo` occ mode's sphere turns.
pub fn half_sphere_spiral(k: usize, n: usize) -> V3 {
    let golden = PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - (k as f64 + 0.5) / n as f64;
    let rho = (1.0 - z * z).sqrt();
    let phi = golden * k as f64;
    V3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// `[x, y, z]` → vector.
pub fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

/// An arc traversed counter-clockwise about `n` (right-hand rule) by `sweep` radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Circle centre.
    pub q: V3,
    /// Unit normal of the circle's plane; the arc runs counter-clockwise about it.
    pub n: V3,
    /// Circle radius.
    pub rho: f64,
    /// Swept angle, radians, in (0, 2π).
    pub sweep: f64,
}

/// A directed boundary piece from `p0` to `p1`: a segment (`arc == None`) or an arc.
///
/// Reversing an arc keeps centre and sweep and negates the normal, so a half-edge carries
/// its orientation entirely in its fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfEdge {
    /// Start point.
    pub p0: V3,
    /// End point.
    pub p1: V3,
    /// The arc, or `None` for a straight segment.
    pub arc: Option<Arc>,
}

impl HalfEdge {
    /// The same piece traversed the other way.
    pub fn reversed(&self) -> HalfEdge {
        HalfEdge {
            p0: self.p1,
            p1: self.p0,
            arc: self.arc.map(|a| Arc { n: -a.n, ..a }),
        }
    }

    /// Unit tangent (direction of travel) at `x`, one of its ends.
    pub fn tangent(&self, x: &V3) -> V3 {
        match &self.arc {
            Some(a) => a.n.cross(&(x - a.q)).normalize(),
            None => (self.p1 - self.p0).normalize(),
        }
    }

    /// `½∫(x − r) × dx` along the piece.
    pub fn vector_area(&self, r: &V3) -> V3 {
        match &self.arc {
            Some(a) => {
                let e0 = (self.p0 - a.q) / a.rho;
                let e1 = (self.p1 - a.q) / a.rho;
                ((a.q - r).cross(&(e1 - e0)) * a.rho + a.n * (a.rho * a.rho * a.sweep)) * 0.5
            }
            None => (self.p0 - r).cross(&(self.p1 - self.p0)) * 0.5,
        }
    }

    /// Split into pieces of sweep ≤ π/2 (arcs) as `(start, end, arc)`; a segment is one piece.
    fn pieces(&self) -> Vec<(V3, V3, Option<Arc>)> {
        match &self.arc {
            None => vec![(self.p0, self.p1, None)],
            Some(a) => {
                let k = ((a.sweep / FRAC_PI_2).ceil() as usize).max(1);
                let step = a.sweep / k as f64;
                let v0 = self.p0 - a.q;
                let w = a.n.cross(&v0);
                let mut out = Vec::with_capacity(k);
                let mut prev = self.p0;
                for i in 1..=k {
                    let next = if i == k {
                        self.p1
                    } else {
                        let t = step * i as f64;
                        a.q + v0 * t.cos() + w * t.sin()
                    };
                    out.push((prev, next, Some(Arc { sweep: step, ..*a })));
                    prev = next;
                }
                out
            }
        }
    }
}

/// `½∮(x − r) × dx` over a loop.
pub fn loop_vector_area(lp: &[HalfEdge], r: &V3) -> V3 {
    lp.iter().map(|h| h.vector_area(r)).sum()
}

/// Σ∫k_g ds + Σ exterior angles of a loop on the sphere (c, r), unit-sphere measure, the face
/// on the left seen from outside.
pub fn sphere_loop_turning(lp: &[HalfEdge], c: &V3, r: f64) -> f64 {
    let mut tot = 0.0;
    for (i, h) in lp.iter().enumerate() {
        if let Some(a) = &h.arc {
            tot += a.sweep * (a.q - c).dot(&a.n) / r;
        }
        let nx = &lp[(i + 1) % lp.len()];
        let x = h.p1;
        let tin = h.tangent(&x);
        let tout = nx.tangent(&x);
        let nu = (x - c) / r;
        tot += nu.dot(&tin.cross(&tout)).atan2(tin.dot(&tout));
    }
    tot
}

/// Area of a connected spherical face (loops with the face on the left seen from outside).
pub fn sphere_face_area(loops: &[Vec<HalfEdge>], c: &V3, r: f64) -> f64 {
    let m = loops.len() as f64;
    let turn: f64 = loops.iter().map(|lp| sphere_loop_turning(lp, c, r)).sum();
    r * r * (TAU * (2.0 - m) - turn)
}

/// Flux `∫(x − o)·n dA` of a spherical face, normal pointing away from the centre.
pub fn sphere_face_flux(loops: &[Vec<HalfEdge>], c: &V3, r: f64, o: &V3) -> f64 {
    let a = sphere_face_area(loops, c, r);
    let va: V3 = loops.iter().map(|lp| loop_vector_area(lp, c)).sum();
    (c - o).dot(&va) + r * a
}

/// Flux `∫(x − o)·n dA` of a planar face with unit normal `n` through `p0`, loops with the
/// face on the left seen from the side `n` points to.
pub fn plane_face_flux(loops: &[Vec<HalfEdge>], n: &V3, p0: &V3, o: &V3) -> f64 {
    let va: V3 = loops.iter().map(|lp| loop_vector_area(lp, o)).sum();
    (p0 - o).dot(n) * va.dot(n)
}

/// Signed area of the geodesic triangle (a, b, c) of unit vectors (positive when
/// counter-clockwise seen from outside).
fn tri_area(a: &V3, b: &V3, c: &V3) -> f64 {
    2.0 * a.dot(&b.cross(c)).atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a))
}

/// Whether the point `y` of the sphere (c, r) lies in the face bounded by `loops` (face on the
/// left seen from outside).
///
/// Why this works: the cone chain from the antipode x of y over the loops has the loops as
/// boundary and multiplicity 0 at y, so it equals face − [y ∈ face]·S²; its area (sum of
/// geodesic triangles plus exact circular segments) therefore differs from the Gauss–Bonnet
/// area by 4π exactly when y is in the face.
pub fn point_in_sphere_face(loops: &[Vec<HalfEdge>], c: &V3, r: f64, y: &V3) -> bool {
    let area = sphere_face_area(loops, c, r) / (r * r);
    let x = -(y - c) / r;
    let mut cone = 0.0;
    for lp in loops {
        for h in lp {
            for (p, q, arc) in h.pieces() {
                let pu = (p - c) / r;
                let qu = (q - c) / r;
                cone += tri_area(&x, &pu, &qu);
                if let Some(a) = arc {
                    let d0 = (a.q - c).dot(&a.n) / r;
                    cone += a.sweep * (1.0 - d0) - tri_area(&a.n, &pu, &qu);
                    // The split into "triangle on the chord + circular segment" is only the
                    // cone over the arc when y is not between the chord and the arc; inside
                    // that segment the chord triangle is off by the whole sphere.
                    if d0 != 0.0 {
                        let sg = d0.signum();
                        let m = a.n * sg;
                        let g = pu.cross(&qu);
                        let yu = -x;
                        if yu.dot(&m) > d0 * sg && (g.dot(&yu) > 0.0) != (g.dot(&m) > 0.0) {
                            cone -= 2.0 * TAU * sg;
                        }
                    }
                }
            }
        }
    }
    area - cone > TAU
}

/// Whether `y` (on the plane of normal `n`) lies in the planar face bounded by `loops`:
/// winding number about `n`, with exact corrections for points between an arc and its chord.
pub fn point_in_plane_face(loops: &[Vec<HalfEdge>], n: &V3, y: &V3) -> bool {
    let mut wind = 0.0;
    for lp in loops {
        for h in lp {
            for (p, q, arc) in h.pieces() {
                let a = p - y;
                let b = q - y;
                wind += n.dot(&a.cross(&b)).atan2(a.dot(&b));
                if let Some(ar) = arc {
                    let d = y - ar.q;
                    if d.norm() < ar.rho {
                        let mid = (p + q) * 0.5 - ar.q;
                        if mid.norm() > 0.0 && d.dot(&mid.normalize()) > ar.rho * (ar.sweep * 0.5).cos() {
                            wind += TAU * ar.n.dot(n).signum();
                        }
                    }
                }
            }
        }
    }
    wind > PI
}

/// Counter-clockwise angle about `n` from `a` to `b` (both ⟂ `n`), in [0, 2π).
pub fn ccw_angle(a: &V3, b: &V3, n: &V3) -> f64 {
    let t = n.dot(&a.cross(b)).atan2(a.dot(b));
    if t < 0.0 {
        t + TAU
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Upper hemisphere of the unit sphere: equator split in two arcs.
    fn hemisphere() -> Vec<Vec<HalfEdge>> {
        let n = V3::z();
        let a = V3::x();
        let b = -V3::x();
        let arc = Arc {
            q: V3::zeros(),
            n,
            rho: 1.0,
            sweep: PI,
        };
        vec![vec![
            HalfEdge {
                p0: a,
                p1: b,
                arc: Some(arc),
            },
            HalfEdge {
                p0: b,
                p1: a,
                arc: Some(arc),
            },
        ]]
    }

    #[test]
    fn hemisphere_area_flux_and_membership() {
        let l = hemisphere();
        let c = V3::zeros();
        assert!((sphere_face_area(&l, &c, 1.0) - TAU).abs() < 1e-14);
        assert!((sphere_face_flux(&l, &c, 1.0, &c) - TAU).abs() < 1e-14);
        assert!(point_in_sphere_face(
            &l,
            &c,
            1.0,
            &V3::new(0.1, 0.2, 0.97).normalize()
        ));
        assert!(!point_in_sphere_face(
            &l,
            &c,
            1.0,
            &V3::new(0.1, 0.2, -0.97).normalize()
        ));
    }

    #[test]
    fn small_cap_membership_between_chord_and_arc() {
        // Cap z > 0.5 of the unit sphere, its circle split in two arcs.
        let n = V3::z();
        let q = V3::new(0.0, 0.0, 0.5);
        let rho = 0.75f64.sqrt();
        let a = V3::new(rho, 0.0, 0.5);
        let b = V3::new(-rho, 0.0, 0.5);
        let arc = Arc { q, n, rho, sweep: PI };
        let l = vec![vec![
            HalfEdge {
                p0: a,
                p1: b,
                arc: Some(arc),
            },
            HalfEdge {
                p0: b,
                p1: a,
                arc: Some(arc),
            },
        ]];
        let c = V3::zeros();
        assert!((sphere_face_area(&l, &c, 1.0) - PI).abs() < 1e-14);
        let at = |z: f64, az: f64| {
            let h = (1.0 - z * z).sqrt();
            V3::new(h * az.cos(), h * az.sin(), z)
        };
        for k in 0..16 {
            let az = 0.1 + k as f64 * TAU / 16.0;
            assert!(point_in_sphere_face(&l, &c, 1.0, &at(0.52, az)), "{az}");
            assert!(point_in_sphere_face(&l, &c, 1.0, &at(0.9, az)), "{az}");
            assert!(!point_in_sphere_face(&l, &c, 1.0, &at(0.48, az)), "{az}");
            assert!(!point_in_sphere_face(&l, &c, 1.0, &at(-0.9, az)), "{az}");
        }
        // The complement (a cap larger than a hemisphere): the same loop reversed.
        let r: Vec<Vec<HalfEdge>> = l
            .iter()
            .map(|lp| lp.iter().rev().map(HalfEdge::reversed).collect())
            .collect();
        for k in 0..16 {
            let az = 0.1 + k as f64 * TAU / 16.0;
            assert!(!point_in_sphere_face(&r, &c, 1.0, &at(0.52, az)), "{az}");
            assert!(point_in_sphere_face(&r, &c, 1.0, &at(0.48, az)), "{az}");
            assert!(point_in_sphere_face(&r, &c, 1.0, &at(-0.9, az)), "{az}");
        }
    }

    #[test]
    fn disc_membership_with_arcs() {
        let l = hemisphere();
        let n = V3::z();
        assert!(point_in_plane_face(&l, &n, &V3::new(0.0, 0.99, 0.0)));
        assert!(point_in_plane_face(&l, &n, &V3::new(0.7, 0.7, 0.0)));
        assert!(!point_in_plane_face(&l, &n, &V3::new(0.72, 0.72, 0.0)));
        let va = loop_vector_area(&l[0], &V3::zeros());
        assert!((va.z - PI).abs() < 1e-14);
    }
}
