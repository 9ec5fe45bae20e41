//! Edge discretisation: every B-rep edge is cut into points ONCE, and both faces that the
//! edge bounds use the same node ids, so the surfaces are watertight by construction.
//!
//! Units: metres throughout (the scene's unit).
//!
//! * Vertices and the points of arcs that lie on a box side get the side's coordinate set
//!   exactly (`origin` or `origin + edge`), so side nodes are exactly in the plane.
//! * Arcs get `n` chords with sagitta `ρ(1 − cos(θ/2n)) ≤ tol` (ρ the circle radius, θ the
//!   sweep), at least 2 (so that two arcs joining the same two vertices never collapse
//!   into one chord), and chord length ≤ `max_edge` if given. Points are computed on the
//!   exact circle.
//! * Max-side vertices and edges are overwritten with the translated min-side ones (through
//!   the B-rep's periodic maps), so the max side is the bitwise copy of the min side with
//!   only the axis coordinate replaced by the max plane value.

use crate::StlError;
use foamexport_brep::{Brep, Curve, VertexKind};

/// Side-membership bit of (axis, max): bit `2·axis + max`.
pub(crate) fn side_bit(axis: usize, max: bool) -> u8 {
    1 << (2 * axis + usize::from(max))
}

/// Discretised boundary: node positions (vertices first, then edge interior points), the
/// node ids of each edge from start to end (inclusive), and the box sides of each node.
#[derive(Debug, Clone)]
pub(crate) struct Discretised {
    /// Node positions, metres.
    pub nodes: Vec<[f64; 3]>,
    /// Per edge: node ids from its start vertex to its end vertex.
    pub edge_nodes: Vec<Vec<u32>>,
    /// Per node: bit set of the box sides it lies on ([`side_bit`]).
    pub sides: Vec<u8>,
}

/// Plane coordinate of side (axis, max).
pub(crate) fn plane_value(brep: &Brep, axis: usize, max: bool) -> f64 {
    let b = &brep.periodic_box;
    if max {
        b.origin[axis] + b.edges[axis]
    } else {
        b.origin[axis]
    }
}

fn snap(brep: &Brep, mut p: [f64; 3], sides: u8) -> [f64; 3] {
    for (axis, c) in p.iter_mut().enumerate() {
        for max in [false, true] {
            if sides & side_bit(axis, max) != 0 {
                *c = plane_value(brep, axis, max);
            }
        }
    }
    p
}

fn box_edge_sides(e: usize) -> u8 {
    let axis = e / 4;
    let b1 = e & 1 != 0;
    let b2 = e & 2 != 0;
    side_bit((axis + 1) % 3, b1) | side_bit((axis + 2) % 3, b2)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Number of chords for an arc of radius `rho` sweeping `sweep` radians.
pub(crate) fn arc_segments(rho: f64, sweep: f64, tol: f64, max_edge: Option<f64>) -> Result<usize, String> {
    let half = if tol >= rho {
        std::f64::consts::FRAC_PI_2
    } else {
        (1.0 - tol / rho).acos()
    };
    let mut n = (sweep / (2.0 * half)).ceil();
    if let Some(me) = max_edge {
        let chord_half = (me / (2.0 * rho)).min(1.0).asin();
        if chord_half > 0.0 {
            n = n.max((sweep / (2.0 * chord_half)).ceil());
        }
    }
    let n = n.max(2.0);
    if !(n.is_finite() && n <= 1e7) {
        return Err(format!(
            "arc of radius {rho} m and sweep {sweep} rad needs {n} segments"
        ));
    }
    Ok(n as usize)
}

/// Discretise every edge of `brep` (see the module docs).
///
/// `extra[e]` (if present) multiplies the chord count of edge `e` by `2^extra[e]`: used to
/// resolve boundary chords that cross each other (nearly tangent arcs, thin walls).
pub(crate) fn discretise(
    brep: &Brep,
    tol: f64,
    max_edge: Option<f64>,
    extra: &[u32],
) -> Result<Discretised, StlError> {
    let nv = brep.vertices.len();
    let mut vsides = vec![0u8; nv];
    for (v, vert) in brep.vertices.iter().enumerate() {
        vsides[v] |= match vert.kind {
            VertexKind::SphereSpherePlane { side, .. } => side_bit(side.axis, side.max),
            VertexKind::SphereBoxEdge { box_edge, .. } => box_edge_sides(box_edge),
            VertexKind::BoxCorner { corner } => (0..3)
                .map(|k| side_bit(k, corner & (1 << k) != 0))
                .fold(0, |a, b| a | b),
            _ => 0,
        };
    }
    for e in &brep.edges {
        let s = match (e.side, e.box_edge) {
            (Some(side), _) => side_bit(side.axis, side.max),
            (None, Some(be)) => box_edge_sides(be),
            _ => 0,
        };
        vsides[e.start] |= s;
        vsides[e.end] |= s;
    }
    let mut vpos: Vec<[f64; 3]> = brep
        .vertices
        .iter()
        .zip(&vsides)
        .map(|(v, &s)| snap(brep, v.position, s))
        .collect();
    // Max-side vertices := translated min-side vertices (3 passes reach corners).
    for _ in 0..3 {
        for map in &brep.periodic {
            let hi = plane_value(brep, map.axis, true);
            for &(a, b) in &map.vertices {
                let mut p = vpos[a];
                p[map.axis] = hi;
                vpos[b] = p;
            }
        }
    }
    // Interior points of every edge.
    let mut interior: Vec<Vec<[f64; 3]>> = Vec::with_capacity(brep.edges.len());
    let mut esides = Vec::with_capacity(brep.edges.len());
    for (id, e) in brep.edges.iter().enumerate() {
        let s = match (e.side, e.box_edge) {
            (Some(side), _) => side_bit(side.axis, side.max),
            (None, Some(be)) => box_edge_sides(be),
            _ => 0,
        };
        esides.push(s);
        let (a, b) = (vpos[e.start], vpos[e.end]);
        let pts = match e.curve {
            Curve::Arc {
                centre,
                normal,
                radius,
                sweep,
            } => {
                let n = arc_segments(radius, sweep, tol, max_edge)
                    .map_err(|m| StlError::Edge { edge: id, message: m })?
                    << extra.get(id).copied().unwrap_or(0);
                let d = sub(a, centre);
                let d = sub(d, scale(normal, dot(d, normal)));
                let len = dot(d, d).sqrt();
                if len.is_nan() || len <= 0.0 {
                    return Err(StlError::Edge {
                        edge: id,
                        message: "start vertex is at the circle centre".into(),
                    });
                }
                let u = scale(d, 1.0 / len);
                let w = cross(normal, u);
                (1..n)
                    .map(|k| {
                        let t = sweep * k as f64 / n as f64;
                        let (sn, cs) = t.sin_cos();
                        let p = [
                            centre[0] + radius * (cs * u[0] + sn * w[0]),
                            centre[1] + radius * (cs * u[1] + sn * w[1]),
                            centre[2] + radius * (cs * u[2] + sn * w[2]),
                        ];
                        snap(brep, p, s)
                    })
                    .collect()
            }
            Curve::Segment => {
                let d = sub(b, a);
                let l = dot(d, d).sqrt();
                let n = match max_edge {
                    Some(me) if me > 0.0 => ((l / me).ceil() as usize).max(1),
                    _ => 1,
                } << extra.get(id).copied().unwrap_or(0);
                (1..n)
                    .map(|k| {
                        let t = k as f64 / n as f64;
                        let p = [a[0] + d[0] * t, a[1] + d[1] * t, a[2] + d[2] * t];
                        snap(brep, p, s)
                    })
                    .collect()
            }
        };
        interior.push(pts);
    }
    // Max-side edges := translated min-side edges, in the max edge's own direction.
    for _ in 0..3 {
        for map in &brep.periodic {
            let hi = plane_value(brep, map.axis, true);
            let vmap: std::collections::HashMap<usize, usize> = map.vertices.iter().copied().collect();
            for &(a, b) in &map.edges {
                let (ea, eb) = (&brep.edges[a], &brep.edges[b]);
                let same = vmap.get(&ea.start) == Some(&eb.start);
                let mut pts: Vec<[f64; 3]> = interior[a]
                    .iter()
                    .map(|p| {
                        let mut q = *p;
                        q[map.axis] = hi;
                        q
                    })
                    .collect();
                if !same {
                    pts.reverse();
                }
                interior[b] = pts;
            }
        }
    }
    let mut nodes = vpos;
    let mut sides = vsides;
    let mut edge_nodes = Vec::with_capacity(brep.edges.len());
    for (id, e) in brep.edges.iter().enumerate() {
        let mut ids = Vec::with_capacity(interior[id].len() + 2);
        ids.push(e.start as u32);
        for p in &interior[id] {
            ids.push(nodes.len() as u32);
            nodes.push(*p);
            sides.push(esides[id]);
        }
        ids.push(e.end as u32);
        edge_nodes.push(ids);
    }
    if nodes.len() > u32::MAX as usize / 2 {
        return Err(StlError::TooLarge(nodes.len()));
    }
    Ok(Discretised {
        nodes,
        edge_nodes,
        sides,
    })
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
