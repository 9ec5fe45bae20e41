//! Vertices: computed once each from a canonical key, validated (not inside a fourth ball,
//! inside the box) with the tolerance `eps`, and stored in one table that every edge and
//! face refers to by id.

use crate::degeneracy::{BrepError, DegeneracyKind};
use crate::fxhash::FxHashMap;
use crate::geom::{arr, unit, V3};
use crate::instances::Prepared;
use crate::power::{self, Triple};
use crate::{Edge, Face, Side, Vertex, VertexKind};
use rayon::prelude::*;

/// Canonical key of a circle (for split points).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum CKey {
    Pair(usize, usize),
    Plane(usize, Side),
    Seam(usize),
}

/// Canonical key of a vertex: instance ids sorted, plus which of the (up to) two points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum VKey {
    Triple([usize; 3], u8),
    Ssp([usize; 2], Side, u8),
    SEdge(usize, usize, u8),
    Corner(usize),
    Split(CKey, u8),
}

/// The growing B-rep tables (positions relative to the box origin while building).
#[derive(Default)]
pub(crate) struct Tables {
    pub verts: Vec<Vertex>,
    pub keys: Vec<VKey>,
    pub map: FxHashMap<VKey, usize>,
    pub edges: Vec<Edge>,
    pub faces: Vec<Face>,
}

impl Tables {
    /// The id of the vertex with `key`, creating it at `pos` if new.
    pub fn vertex(&mut self, key: VKey, pos: V3, kind: VertexKind) -> usize {
        if let Some(&v) = self.map.get(&key) {
            return v;
        }
        let id = self.verts.len();
        self.verts.push(Vertex {
            position: arr(&pos),
            kind,
        });
        self.keys.push(key);
        self.map.insert(key, id);
        id
    }

    pub fn pos(&self, v: usize) -> V3 {
        crate::geom::v3(self.verts[v].position)
    }
}

/// A valid triple point: sorted instances, which point, position.
pub(crate) type TriplePoint = ([usize; 3], u8, V3);

/// All valid triple points, in the order of (a, b, c, which).
pub(crate) fn triples(p: &Prepared, parallel: bool) -> Result<Vec<TriplePoint>, BrepError> {
    let per = |a: usize| -> Result<Vec<TriplePoint>, BrepError> {
        let mut out = Vec::new();
        let ia = &p.inst[a];
        let eps = p.eps;
        for &b in p.contacts[a].iter().filter(|&&b| b > a) {
            let ib = &p.inst[b];
            for &c in p.contacts[a].iter().filter(|&&c| c > b) {
                if !p.is_contact(b, c) {
                    continue;
                }
                let ic = &p.inst[c];
                match power::triple_points_tol(&ia.c, ia.r, &ib.c, ib.r, &ic.c, ic.r, eps) {
                    Triple::None => {}
                    Triple::Collinear => {
                        if let Some(pc) = power::pair_circle(&ia.c, ia.r, &ib.c, ib.r) {
                            let q = pc.q + pc.u * pc.rho;
                            let g = ((q - ic.c).norm() - ic.r).abs();
                            if g <= eps && p.box_clearance(&q) > -pc.rho {
                                return Err(p.degenerate(DegeneracyKind::CoaxialCircles, &[a, b, c], g));
                            }
                        }
                    }
                    Triple::Tangent { p: x, h } => {
                        if p.ball_clearance(&x, a, &[b, c]).0 > -eps && p.box_clearance(&x) > -eps {
                            return Err(p.degenerate(DegeneracyKind::TripleTangency, &[a, b, c], h));
                        }
                    }
                    Triple::Two(pts) => {
                        for (w, x) in pts.iter().enumerate() {
                            let (bc, d) = p.ball_clearance(x, a, &[b, c]);
                            if bc < -eps {
                                continue;
                            }
                            let boxc = p.box_clearance(x);
                            if boxc < -eps {
                                continue;
                            }
                            if bc <= eps {
                                let d = d.unwrap_or(a);
                                return Err(p.degenerate(
                                    DegeneracyKind::FourSpheresThroughPoint,
                                    &[a, b, c, d],
                                    bc,
                                ));
                            }
                            if boxc <= eps {
                                return Err(p.degenerate(
                                    DegeneracyKind::TriplePointOnBoxSide,
                                    &[a, b, c],
                                    boxc,
                                ));
                            }
                            out.push(([a, b, c], w as u8, *x));
                        }
                    }
                }
            }
        }
        Ok(out)
    };
    let n = p.inst.len();
    let parts: Vec<Result<Vec<TriplePoint>, BrepError>> = if parallel {
        (0..n).into_par_iter().map(per).collect()
    } else {
        (0..n).map(per).collect()
    };
    let mut out = Vec::new();
    for r in parts {
        out.extend(r?);
    }
    Ok(out)
}

/// Whether the (periodic) box corners lie inside the union. All eight corners are one
/// point of the periodic material, so one answer holds for all.
pub(crate) fn corners_in_fluid(p: &Prepared) -> Result<bool, BrepError> {
    let mut best = (f64::INFINITY, 0);
    for (a, i) in p.inst.iter().enumerate() {
        for bits in 0..8 {
            let mut x = V3::zeros();
            for k in 0..3 {
                if bits >> k & 1 == 1 {
                    x[k] = p.l[k];
                }
            }
            let c = (x - i.c).norm() - i.r;
            if c < best.0 {
                best = (c, a);
            }
        }
    }
    if best.0.abs() <= p.eps {
        return Err(p.degenerate(DegeneracyKind::SphereThroughBoxCorner, &[best.1], best.0));
    }
    Ok(best.0 < 0.0)
}

/// A point where a sphere crosses the representative box edge of one axis (through the
/// origin): instance, which (0 = entering at the smaller coordinate), coordinate along the
/// edge (metres).
pub(crate) type EdgePoint = (usize, u8, f64);

/// The valid sphere–edge points on the representative edge along `axis`, sorted along it.
pub(crate) fn edge_points(p: &Prepared, axis: usize) -> Result<Vec<EdgePoint>, BrepError> {
    let (j, m) = ((axis + 1) % 3, (axis + 2) % 3);
    let eps = p.eps;
    let len = p.l[axis];
    let mut out = Vec::new();
    for (a, i) in p.inst.iter().enumerate() {
        let dp2 = i.c[j] * i.c[j] + i.c[m] * i.c[m];
        if dp2 >= (i.r + eps) * (i.r + eps) {
            continue;
        }
        let dp = dp2.sqrt();
        if (dp - i.r).abs() <= eps {
            let x = unit(axis) * i.c[axis];
            if i.c[axis] > -eps && i.c[axis] < len + eps && p.ball_clearance(&x, a, &[]).0 > -eps {
                return Err(p.degenerate(DegeneracyKind::CircleTangentToBoxEdge, &[a], dp - i.r));
            }
            continue;
        }
        let h = (i.r * i.r - dp2).sqrt();
        for (w, t) in [(0u8, i.c[axis] - h), (1u8, i.c[axis] + h)] {
            if t < -eps || t > len + eps {
                continue;
            }
            let x = unit(axis) * t;
            let (bc, d) = p.ball_clearance(&x, a, &[]);
            if bc < -eps {
                continue;
            }
            if t.abs() <= eps || (t - len).abs() <= eps {
                return Err(p.degenerate(
                    DegeneracyKind::SphereThroughBoxCorner,
                    &[a],
                    t.abs().min((t - len).abs()),
                ));
            }
            if bc <= eps {
                return Err(p.degenerate(DegeneracyKind::PairCircleThroughBoxEdge, &[a, d.unwrap_or(a)], bc));
            }
            out.push((a, w, t));
        }
    }
    out.sort_by(|x, y| x.2.total_cmp(&y.2).then((x.0, x.1).cmp(&(y.0, y.1))));
    for w in out.windows(2) {
        if w[1].2 - w[0].2 <= eps {
            return Err(p.degenerate(
                DegeneracyKind::EdgePointsCoincide,
                &[w[0].0, w[1].0],
                w[1].2 - w[0].2,
            ));
        }
    }
    Ok(out)
}
