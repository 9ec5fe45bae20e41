//! Which closed shells of a region bound which solid.
//!
//! A region (F or S) is a set of connected components; each has one outer shell (positive
//! signed volume with the region's orientation) and possibly voids (negative): a closed pore
//! inside the solid, or a solid island enclosed by fluid. STEP wants one
//! `MANIFOLD_SOLID_BREP` / `BREP_WITH_VOIDS` per component, so every void has to be assigned
//! to the outer shell that encloses it. With one outer shell that is trivial; otherwise a ray
//! from a point on the void is intersected with every candidate outer shell (exact spheres and
//! planes, membership tested on the exact trimmed faces, see [`crate::geom`]) and an odd number
//! of crossings means "inside"; of several enclosing shells the smallest is the component's.

use crate::geom::{point_in_plane_face, point_in_sphere_face, v3, Arc, HalfEdge, V3};
use foamexport_brep::{Brep, Curve, Region, Surface};

/// Loops of face `f` as stored (face on the left seen from its stored normal).
pub fn stored_loops(b: &Brep, f: usize) -> Vec<Vec<HalfEdge>> {
    b.faces[f]
        .loops
        .iter()
        .map(|lp| lp.iter().map(|&(e, fwd)| half_edge(b, e, fwd)).collect())
        .collect()
}

/// Edge `e` of `b` as a half-edge, forward or reversed.
pub fn half_edge(b: &Brep, e: usize, forward: bool) -> HalfEdge {
    let ed = &b.edges[e];
    let h = HalfEdge {
        p0: v3(b.vertices[ed.start].position),
        p1: v3(b.vertices[ed.end].position),
        arc: match ed.curve {
            Curve::Arc {
                centre,
                normal,
                radius,
                sweep,
            } => Some(Arc {
                q: v3(centre),
                n: v3(normal),
                rho: radius,
                sweep,
            }),
            Curve::Segment => None,
        },
    };
    if forward {
        h
    } else {
        h.reversed()
    }
}

/// A fixed, generic ray direction (no symmetry of the box or of typical scenes).
fn ray_direction() -> V3 {
    V3::new(
        0.314_159_265_358_979_3,
        0.577_215_664_901_532_9,
        0.754_877_666_246_692_7,
    )
    .normalize()
}

/// Number of crossings of the ray `p + t·d` (t > tmin) with the faces `faces` of `b`.
fn crossings(b: &Brep, faces: &[usize], p: &V3, d: &V3, tmin: f64) -> usize {
    let bx = &b.periodic_box;
    let mut n = 0;
    for &f in faces {
        match b.faces[f].surface {
            Surface::Sphere { centre, radius, .. } => {
                let c = v3(centre);
                let w = p - c;
                let bq = d.dot(&w);
                let cq = w.dot(&w) - radius * radius;
                let disc = bq * bq - cq;
                if disc <= 0.0 {
                    continue;
                }
                let s = disc.sqrt();
                let loops = stored_loops(b, f);
                for t in [-bq - s, -bq + s] {
                    if t > tmin {
                        let y = p + d * t;
                        let y = c + (y - c).normalize() * radius;
                        if point_in_sphere_face(&loops, &c, radius, &y) {
                            n += 1;
                        }
                    }
                }
            }
            Surface::Plane { axis, max } => {
                if d[axis].abs() < 1e-300 {
                    continue;
                }
                let x = bx.origin[axis] + if max { bx.edges[axis] } else { 0.0 };
                let t = (x - p[axis]) / d[axis];
                if t > tmin {
                    let mut y = p + d * t;
                    y[axis] = x;
                    let mut nrm = V3::zeros();
                    nrm[axis] = if max { 1.0 } else { -1.0 };
                    if point_in_plane_face(&stored_loops(b, f), &nrm, &y) {
                        n += 1;
                    }
                }
            }
        }
    }
    n
}

/// A point on shell `faces` (the midpoint of its first arc, or of its first edge).
fn point_on(b: &Brep, faces: &[usize]) -> Option<V3> {
    let f = *faces.first()?;
    let &(e, _) = b.faces[f].loops.first()?.first()?;
    let h = half_edge(b, e, true);
    Some(match h.arc {
        Some(a) => {
            let v0 = h.p0 - a.q;
            let t = a.sweep * 0.5;
            a.q + v0 * t.cos() + a.n.cross(&v0) * t.sin()
        }
        None => (h.p0 + h.p1) * 0.5,
    })
}

/// For each outer shell (indices into `region.shells`), the voids it encloses.
///
/// `volumes[k]` is the signed volume of shell k with the region's orientation.
pub fn assign_voids(
    b: &Brep,
    region: &Region,
    outer: &[usize],
    voids: &[usize],
    volumes: &[f64],
) -> Result<Vec<Vec<usize>>, String> {
    let mut out = vec![Vec::new(); outer.len()];
    if voids.is_empty() {
        return Ok(out);
    }
    if outer.len() == 1 {
        out[0] = voids.to_vec();
        return Ok(out);
    }
    let face_ids = |k: usize| -> Vec<usize> {
        region.shells[k]
            .faces
            .iter()
            .map(|&i| region.faces[i].0)
            .collect()
    };
    let outer_faces: Vec<Vec<usize>> = outer.iter().map(|&k| face_ids(k)).collect();
    let d = ray_direction();
    let tmin = 1e-12 * b.periodic_box.min_edge();
    for &v in voids {
        let p = point_on(b, &face_ids(v)).ok_or_else(|| format!("void shell {v} has no edge"))?;
        let mut best: Option<(usize, f64)> = None;
        for (i, &o) in outer.iter().enumerate() {
            if crossings(b, &outer_faces[i], &p, &d, tmin) % 2 == 1 {
                let vol = volumes[o].abs();
                let smaller = match best {
                    None => true,
                    Some((_, bv)) => vol < bv,
                };
                if smaller {
                    best = Some((i, vol));
                }
            }
        }
        match best {
            Some((i, _)) => out[i].push(v),
            None => return Err(format!("void shell {v} lies in no outer shell of its region")),
        }
    }
    Ok(out)
}
