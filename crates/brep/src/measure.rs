//! Divergence-theorem measures computed from the B-rep alone (vertex positions, arc data,
//! loops): face areas, the interface area and region volumes.
//!
//! * Spherical patch (sphere c, r; connected, m loops): Gauss–Bonnet,
//!   `A = r²·(2π(2 − m) − Σ ∮ k_g ds − Σ exterior angles)` where on an arc of a circle with
//!   centre q and normal n swept by Δ, `∮ k_g ds = Δ·((q − c)·n)/r` (unit-sphere measure).
//!   Flux `∫(x − o)·n dA = (c − o)·∫n dA + r·A` with the vector area `∫n dA = ½∮(x − c) × dx`.
//! * Planar face on a box side: area = `½∮(x − o) × dx · n_out` (shoelace with exact arc
//!   terms), flux `= (x − o)·n_out · A`, i.e. `L_k·A` on a max side and 0 on a min side.
//!
//! Volume = ⅓ Σ flux over the region's faces. All lengths metres, areas m², volumes m³.
//! Coordinates are taken relative to the box origin to keep rounding small.

use crate::geom::{v3, V3};
use crate::{Brep, Curve, Edge, Face, FaceKind, Surface, Vertex};
use std::f64::consts::{PI, TAU};

/// Read-only geometry view used by the integrals (positions relative to `origin`).
pub(crate) struct Geo<'a> {
    pub verts: &'a [Vertex],
    pub edges: &'a [Edge],
    pub origin: V3,
    pub l: V3,
}

/// Parameters of an arc relative to the origin: centre, unit normal, radius, sweep.
pub(crate) struct ArcP {
    pub q: V3,
    pub n: V3,
    pub rho: f64,
    pub sweep: f64,
}

impl Geo<'_> {
    pub fn p(&self, v: usize) -> V3 {
        v3(self.verts[v].position) - self.origin
    }

    pub fn start(&self, h: (usize, bool)) -> usize {
        let e = &self.edges[h.0];
        if h.1 {
            e.start
        } else {
            e.end
        }
    }

    pub fn end(&self, h: (usize, bool)) -> usize {
        let e = &self.edges[h.0];
        if h.1 {
            e.end
        } else {
            e.start
        }
    }

    pub fn arc(&self, e: usize) -> Option<ArcP> {
        match self.edges[e].curve {
            Curve::Arc {
                centre,
                normal,
                radius,
                sweep,
            } => Some(ArcP {
                q: v3(centre) - self.origin,
                n: v3(normal),
                rho: radius,
                sweep,
            }),
            Curve::Segment => None,
        }
    }

    /// Unit tangent of half-edge `h` at vertex position `x` (one of its ends).
    pub fn tangent(&self, h: (usize, bool), x: &V3) -> V3 {
        let t = match self.arc(h.0) {
            Some(a) => a.n.cross(&(x - a.q)).normalize(),
            None => {
                let e = &self.edges[h.0];
                (self.p(e.end) - self.p(e.start)).normalize()
            }
        };
        if h.1 {
            t
        } else {
            -t
        }
    }

    /// Point at fraction `f` ∈ [0, 1] along half-edge `h`.
    pub fn point_at(&self, h: (usize, bool), f: f64) -> V3 {
        let e = &self.edges[h.0];
        let f = if h.1 { f } else { 1.0 - f };
        match self.arc(h.0) {
            Some(a) => {
                let x0 = self.p(e.start) - a.q;
                a.q + crate::geom::rotate(&x0, &a.n, f * a.sweep)
            }
            None => self.p(e.start) * (1.0 - f) + self.p(e.end) * f,
        }
    }

    /// `½∫(x − r) × dx` along half-edge `h`.
    pub fn half_vector_area(&self, h: (usize, bool), r: &V3) -> V3 {
        let e = &self.edges[h.0];
        let (a, b) = (self.p(e.start), self.p(e.end));
        let v = match self.arc(h.0) {
            Some(ap) => {
                let e0 = (a - ap.q) / ap.rho;
                let e1 = (b - ap.q) / ap.rho;
                ((ap.q - r).cross(&(e1 - e0)) * ap.rho + ap.n * (ap.rho * ap.rho * ap.sweep)) * 0.5
            }
            None => (a - r).cross(&(b - a)) * 0.5,
        };
        if h.1 {
            v
        } else {
            -v
        }
    }

    /// `½∮(x − r) × dx` of a loop.
    pub fn loop_vector_area(&self, lp: &[(usize, bool)], r: &V3) -> V3 {
        lp.iter().map(|&h| self.half_vector_area(h, r)).sum()
    }

    /// Σ∫k_g ds + Σ exterior angles of a loop on the sphere (c, r) (unit-sphere measure),
    /// the face on the left seen from outside the sphere.
    pub fn sphere_loop_turning(&self, lp: &[(usize, bool)], c: &V3, r: f64) -> f64 {
        let mut tot = 0.0;
        for (i, &h) in lp.iter().enumerate() {
            if let Some(a) = self.arc(h.0) {
                let k = a.sweep * (a.q - c).dot(&a.n) / r;
                tot += if h.1 { k } else { -k };
            }
            let nx = lp[(i + 1) % lp.len()];
            let x = self.p(self.end(h));
            let tin = self.tangent(h, &x);
            let tout = self.tangent(nx, &x);
            let nu = (x - c) / r;
            tot += nu.dot(&tin.cross(&tout)).atan2(tin.dot(&tout));
        }
        tot
    }

    /// Area (unit sphere) of the region left of one loop on sphere (c, r).
    pub fn sphere_loop_left_area(&self, lp: &[(usize, bool)], c: &V3, r: f64) -> f64 {
        TAU - self.sphere_loop_turning(lp, c, r)
    }

    /// Area (m²) and flux `∫(x − o)·n dA` (m³) of a face, with the stored orientation.
    pub fn face_area_flux(&self, f: &Face) -> (f64, f64) {
        match f.surface {
            Surface::Sphere { centre, radius, .. } => {
                let c = v3(centre) - self.origin;
                let m = f.loops.len() as f64;
                let turn: f64 = f
                    .loops
                    .iter()
                    .map(|lp| self.sphere_loop_turning(lp, &c, radius))
                    .sum();
                let a = radius * radius * (2.0 * PI * (2.0 - m) - turn);
                let va: V3 = f.loops.iter().map(|lp| self.loop_vector_area(lp, &c)).sum();
                (a, c.dot(&va) + radius * a)
            }
            Surface::Plane { axis, max } => {
                let va: V3 = f
                    .loops
                    .iter()
                    .map(|lp| self.loop_vector_area(lp, &V3::zeros()))
                    .sum();
                let a = if max { va[axis] } else { -va[axis] };
                (a, if max { self.l[axis] * a } else { 0.0 })
            }
        }
    }
}

pub(crate) fn geo(b: &Brep) -> Geo<'_> {
    Geo {
        verts: &b.vertices,
        edges: &b.edges,
        origin: v3(b.periodic_box.origin),
        l: v3(b.periodic_box.edges),
    }
}

/// Area of face `f` of `b`, m².
pub fn face_area(b: &Brep, f: usize) -> f64 {
    geo(b).face_area_flux(&b.faces[f]).0
}

/// Interface area (sum of spherical patch areas), m².
pub fn interface_area(b: &Brep) -> f64 {
    let g = geo(b);
    b.faces
        .iter()
        .filter(|f| f.kind == FaceKind::Interface)
        .map(|f| g.face_area_flux(f).0)
        .sum()
}

/// Volume of a region (`b.fluid` or `b.solid`) by the divergence theorem, m³.
pub fn region_volume(b: &Brep, region: &crate::Region) -> f64 {
    let g = geo(b);
    let mut flux = 0.0;
    for &(f, fwd) in &region.faces {
        let x = g.face_area_flux(&b.faces[f]).1;
        flux += if fwd { x } else { -x };
    }
    flux / 3.0
}
