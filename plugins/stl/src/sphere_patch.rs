//! Spherical patches: constrained Delaunay triangulation in a stereographic chart.
//!
//! Why stereographic: it maps circles on the sphere to circles in the plane and is
//! conformal, so the planar Delaunay criterion is the spherical one and the (circle-arc)
//! boundary stays well shaped. The pole must lie outside the patch: candidates are the
//! centres of the caps cut off by each boundary circle (the cap's deepest point is inside
//! the other ball, or outside the box) and the six axis directions; a candidate is valid
//! when the loops, projected from it, enclose the patch as a bounded region (total signed
//! chart area < 0: the chart reverses orientation w.r.t. the outside view), and among the
//! valid ones the pole farthest from every boundary node is taken (least distortion).
//!
//! Refinement: a triangle is split (chart centroid inserted, lifted exactly onto the
//! sphere) while its exact deviation `r − dist(centre, triangle)` exceeds `tol`, its
//! longest edge exceeds `max_edge`, or its three nodes lie on one box side (a flat
//! triangle there would coincide with the planar side face).

use crate::cdt::FaceCdt;
use crate::discretise::Discretised;
use crate::face_mesh::{face_loops, fail, FaceFail, FaceMesh};
use crate::geom::{cross, dot, longest_edge, norm, scale, sphere_deviation, sub, P};
use foamexport_brep::{Brep, Curve, Face};

/// Stereographic chart of a sphere from pole `s` (unit): `z = (u·e1, u·e2) / (1 − u·s)`.
struct Chart {
    c: P,
    r: f64,
    s: P,
    e1: P,
    e2: P,
}

impl Chart {
    fn new(c: P, r: f64, s: P) -> Self {
        let a = if s[0].abs() < 0.6 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let e1 = cross(a, s);
        let e1 = scale(e1, 1.0 / norm(e1));
        let e2 = cross(s, e1);
        Self { c, r, s, e1, e2 }
    }
    fn project(&self, p: P) -> [f64; 2] {
        let u = scale(sub(p, self.c), 1.0 / self.r);
        let den = 1.0 - dot(u, self.s);
        [dot(u, self.e1) / den, dot(u, self.e2) / den]
    }
    fn lift(&self, z: [f64; 2]) -> P {
        let q = z[0] * z[0] + z[1] * z[1];
        let k = 1.0 / (q + 1.0);
        let mut out = [0.0; 3];
        #[allow(clippy::needless_range_loop)]
        for i in 0..3 {
            let u = (2.0 * z[0] * self.e1[i] + 2.0 * z[1] * self.e2[i] + (q - 1.0) * self.s[i]) * k;
            out[i] = self.c[i] + self.r * u;
        }
        out
    }
}

fn signed_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

/// Choose the pole (see module docs).
fn choose_pole(brep: &Brep, face: &Face, c: P, r: f64, pos: &[P], loops: &[Vec<usize>]) -> Option<P> {
    let mut cands: Vec<P> = Vec::new();
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        cands.push(e);
        e[k] = -1.0;
        cands.push(e);
    }
    for lp in &face.loops {
        for &(e, _) in lp {
            if let Curve::Arc { centre, normal, .. } = brep.edges[e].curve {
                let d = sub(centre, c);
                let l = norm(d);
                let d = if l > 1e-9 * r { scale(d, 1.0 / l) } else { normal };
                cands.push(d);
                cands.push(scale(d, -1.0));
            }
        }
    }
    let dirs: Vec<P> = pos.iter().map(|p| scale(sub(*p, c), 1.0 / r)).collect();
    let mut mean = [0.0; 3];
    for d in &dirs {
        mean = [mean[0] + d[0], mean[1] + d[1], mean[2] + d[2]];
    }
    if norm(mean) > 1e-6 * dirs.len() as f64 {
        cands.push(scale(mean, -1.0 / norm(mean)));
    }
    cands.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    cands.dedup();
    let mut best: Option<(f64, P)> = None;
    for s in cands {
        let clearance = dirs
            .iter()
            .map(|d| norm(sub(*d, s)))
            .fold(f64::INFINITY, f64::min);
        if clearance.is_nan() || clearance <= 1e-6 || best.is_some_and(|(b, _)| clearance <= b) {
            continue;
        }
        let ch = Chart::new(c, r, s);
        let total: f64 = loops
            .iter()
            .map(|lp| signed_area(&lp.iter().map(|&i| ch.project(pos[i])).collect::<Vec<_>>()))
            .sum();
        if total < 0.0 {
            best = Some((clearance, s));
        }
    }
    best.map(|b| b.1)
}

/// Mesh one spherical face.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_sphere(
    brep: &Brep,
    face_id: usize,
    centre: P,
    r: f64,
    d: &Discretised,
    tol: f64,
    max_edge: Option<f64>,
    max_points: usize,
) -> Result<FaceMesh, FaceFail> {
    let face = &brep.faces[face_id];
    let (boundary, loops, chord_edge) = face_loops(face, d);
    let pos: Vec<P> = boundary.iter().map(|&g| d.nodes[g as usize]).collect();
    let sides: Vec<u8> = boundary.iter().map(|&g| d.sides[g as usize]).collect();
    let pole = choose_pole(brep, face, centre, r, &pos, &loops)
        .ok_or_else(|| "no stereographic pole outside the patch".to_string())?;
    let ch = Chart::new(centre, r, pole);
    let chart: Vec<[f64; 2]> = pos.iter().map(|p| ch.project(*p)).collect();
    let mut cdt = FaceCdt::new(&chart, pos, sides, &loops).map_err(|f| fail(f, &chord_edge))?;
    let slack = tol * (1.0 + 1e-9);
    let left = cdt.refine(
        |t, s| {
            (s[0] & s[1] & s[2]) != 0
                || sphere_deviation(centre, r, t) > slack
                || max_edge.is_some_and(|m| longest_edge(t) > m)
        },
        |z| ch.lift(z),
        60,
        max_points,
    )?;
    if left > 0 {
        return Err(format!(
            "refinement stopped with {left} triangles still deviating more than the tolerance {tol} m"
        )
        .into());
    }
    let tris: Vec<[u32; 3]> = cdt
        .inner()
        .into_iter()
        // Chart CCW = inward normal; stored orientation is outward: swap two vertices.
        .map(|(v, _)| [v[0] as u32, v[2] as u32, v[1] as u32])
        .collect();
    if tris.is_empty() {
        return Err(String::from("no triangle inside the patch").into());
    }
    let nb = cdt.n_boundary;
    Ok(FaceMesh {
        boundary,
        interior: cdt.pos[nb..].to_vec(),
        tris,
    })
}
