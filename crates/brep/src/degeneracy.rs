//! Degenerate configurations: the typed error the builder returns for them, and the origin
//! shift helper that moves the cell origin away from them.
//!
//! See `docs/geometry.md` for the policy. In short: tiny contacts are decided by
//! the `min_window` rule in [`crate::instances`]; every other coincidence closer than the
//! B-rep tolerance `eps` (metres) is reported as a [`Degeneracy`] naming the instances and
//! primitive spheres involved, never papered over, so that an exporter can retry with a
//! shifted origin ([`choose_origin_shift`]).

use crate::geom::{v3, V3};
use crate::power;
use foamexport_api::{PeriodicBox, Scene, Sphere};
use rayon::prelude::*;
use serde::Serialize;

/// What coincidence was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DegeneracyKind {
    /// A sphere (or an image) touches a box side, edge or corner within `eps`: its circle on
    /// that side would have a radius ≈ 0.
    SphereTangentToBox,
    /// A sphere's circle on a box side is tangent to a box edge (touches the edge line).
    CircleTangentToBoxEdge,
    /// A sphere passes through a box corner.
    SphereThroughBoxCorner,
    /// A triple point (three spheres) lies on a box side.
    TriplePointOnBoxSide,
    /// Four spheres pass through one point (a triple point on a fourth sphere).
    FourSpheresThroughPoint,
    /// Two triple points of the same three spheres coincide (the circle of two spheres is
    /// tangent to the third sphere).
    TripleTangency,
    /// The circle of two spheres is tangent to a box side.
    PairCircleTangentToBoxSide,
    /// The circle of two spheres passes through a box edge.
    PairCircleThroughBoxEdge,
    /// Three spheres meet a box side in one point.
    ThreeSpheresOnBoxSide,
    /// Two sphere–box-edge points coincide on an edge, or a sphere circle passes through
    /// a point where another sphere meets the edge.
    EdgePointsCoincide,
    /// A contact dropped by the `min_window` rule lies where a third sphere meets both: the
    /// rule cannot be applied consistently.
    AmbiguousTangency,
    /// Two vertices on one circle closer than `eps`.
    CoincidentVertices,
    /// Three centres collinear with a common circle.
    CoaxialCircles,
}

/// A degenerate configuration found while building, with the ids involved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Degeneracy {
    /// What was found.
    pub kind: DegeneracyKind,
    /// Instance ids (see [`crate::Instance`]) involved.
    pub instances: Vec<usize>,
    /// Primitive sphere indices (into `Scene::spheres`) involved.
    pub spheres: Vec<usize>,
    /// The offending clearance, metres (how close to exact coincidence).
    pub clearance: f64,
}

impl std::fmt::Display for Degeneracy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:?}: instances {:?} (spheres {:?}), clearance {:.3e} m; try shifting the origin",
            self.kind, self.instances, self.spheres, self.clearance
        )
    }
}

/// Errors of [`crate::Brep::build`].
#[derive(Debug, thiserror::Error)]
pub enum BrepError {
    /// The scene violates `Scene::validate` or the options are not finite/positive.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// A degenerate configuration closer than `eps`.
    #[error("degenerate configuration: {0}")]
    Degenerate(Degeneracy),
    /// The topology came out inconsistent (a bug or an undetected degeneracy); the message
    /// names the instance or side.
    #[error("inconsistent topology: {0}")]
    Topology(String),
}

/// Critical coordinates of the scene along each axis (relative to the box origin, wrapped
/// into `[0, L)`): where a box side would be tangent to a sphere, contain a triple point or
/// be tangent to the circle of two spheres.
fn critical_coordinates(scene: &Scene) -> [Vec<f64>; 3] {
    let b = &scene.periodic_box;
    let l = v3(b.edges);
    let o = v3(b.origin);
    let prims: Vec<(V3, f64)> = scene
        .spheres
        .iter()
        .map(|s| (v3(s.centre) - o, s.radius))
        .collect();
    let mut out: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let wrap = |x: f64, k: usize| x.rem_euclid(l[k]);
    for (c, r) in &prims {
        for k in 0..3 {
            out[k].push(wrap(c[k] - r, k));
            out[k].push(wrap(c[k] + r, k));
        }
    }
    let pairs = crate::instances::periodic_pairs(&prims, &l);
    let mut adj: Vec<Vec<(usize, [i32; 3])>> = vec![Vec::new(); prims.len()];
    for &(i, j, t) in &pairs {
        adj[i].push((j, t));
        adj[j].push((i, [-t[0], -t[1], -t[2]]));
        let cj = prims[j].0 + shift_vec(t, &l);
        if let Some(pc) = power::pair_circle(&prims[i].0, prims[i].1, &cj, prims[j].1) {
            for (k, o) in out.iter_mut().enumerate() {
                let ext = pc.rho * (1.0 - pc.n[k] * pc.n[k]).max(0.0).sqrt();
                o.push(wrap(pc.q[k] - ext, k));
                o.push(wrap(pc.q[k] + ext, k));
            }
        }
    }
    // Triple points of every sphere with two of its neighbours (per sphere in parallel; the
    // lists are sorted below, so the order of collection does not matter).
    let per = |i: usize| -> Vec<V3> {
        let mut pts = Vec::new();
        for x in 0..adj[i].len() {
            for y in x + 1..adj[i].len() {
                let (j, t) = adj[i][x];
                let (m, u) = adj[i][y];
                let cj = prims[j].0 + shift_vec(t, &l);
                let cm = prims[m].0 + shift_vec(u, &l);
                if (cj - cm).norm() >= prims[j].1 + prims[m].1 {
                    continue;
                }
                if let power::Triple::Two(p) =
                    power::triple_points(&prims[i].0, prims[i].1, &cj, prims[j].1, &cm, prims[m].1)
                {
                    pts.extend(p);
                }
            }
        }
        pts
    };
    let tri: Vec<Vec<V3>> = (0..prims.len()).into_par_iter().map(per).collect();
    for q in tri.iter().flatten() {
        for k in 0..3 {
            out[k].push(wrap(q[k], k));
        }
    }
    for v in out.iter_mut() {
        v.sort_by(f64::total_cmp);
    }
    out
}

pub(crate) fn shift_vec(s: [i32; 3], l: &V3) -> V3 {
    V3::new(s[0] as f64 * l[0], s[1] as f64 * l[1], s[2] as f64 * l[2])
}

/// Periodic distance of `x` from the nearest critical coordinate in `crit` (sorted, in
/// `[0, period)`), metres.
fn clearance_1d(crit: &[f64], x: f64, period: f64) -> f64 {
    if crit.is_empty() {
        return period;
    }
    let x = x.rem_euclid(period);
    let i = crit.partition_point(|&c| c < x);
    let hi = if i < crit.len() {
        crit[i] - x
    } else {
        crit[0] + period - x
    };
    let lo = if i > 0 {
        x - crit[i - 1]
    } else {
        x + period - crit[crit.len() - 1]
    };
    hi.min(lo)
}

/// Smallest distance (metres) from the sides of the box whose origin is moved by `shift`
/// (metres) to the critical coordinates along each axis, from its 12 edge lines to the
/// spheres (edge tangency) and from its corner to the spheres. Larger is better; an origin with clearance ≫ `eps` builds
/// without degeneracy errors from sides, except for coincidences of sphere circles with box
/// edges or corners that need two coordinates at once (checked by the builder).
pub fn origin_clearance(scene: &Scene, shift: [f64; 3]) -> f64 {
    let crit = critical_coordinates(scene);
    clearance_with(scene, &crit, shift)
}

fn clearance_with(scene: &Scene, crit: &[Vec<f64>; 3], shift: [f64; 3]) -> f64 {
    let b = &scene.periodic_box;
    let mut best = f64::INFINITY;
    for k in 0..3 {
        best = best.min(clearance_1d(&crit[k], shift[k], b.edges[k]));
    }
    // Edge lines: distance in the plane ⟂ the edge from the (periodic) corner to the centre.
    for s in &scene.spheres {
        let d: Vec<f64> = (0..3)
            .map(|k| per_dist(s.centre[k] - b.origin[k] - shift[k], b.edges[k]))
            .collect();
        best = best.min(((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - s.radius).abs());
        for k in 0..3 {
            let (j, m) = ((k + 1) % 3, (k + 2) % 3);
            let dj = per_dist(s.centre[j] - b.origin[j] - shift[j], b.edges[j]);
            let dm = per_dist(s.centre[m] - b.origin[m] - shift[m], b.edges[m]);
            best = best.min(((dj * dj + dm * dm).sqrt() - s.radius).abs());
        }
    }
    best
}

fn per_dist(x: f64, l: f64) -> f64 {
    let y = x.rem_euclid(l);
    y.min(l - y)
}

/// Choose a shift (metres, each component in `[0, L_k)`) of the cell origin that keeps every
/// box side clear of sphere tangencies, triple points and circle tangencies.
///
/// Deterministic: candidates per axis are the midpoints of the widest gaps between critical
/// coordinates (largest first, 4 per axis) plus 0; all 5³ combinations are scored by
/// [`origin_clearance`] and the best wins (ties: first in order, so a zero shift wins when it
/// is as good as any). If the zero shift already has clearance ≥ `1e3 · eps` it is returned
/// unchanged, so well-conditioned scenes keep their origin.
pub fn choose_origin_shift(scene: &Scene, eps: f64) -> [f64; 3] {
    let crit = critical_coordinates(scene);
    if clearance_with(scene, &crit, [0.0; 3]) >= 1e3 * eps {
        return [0.0; 3];
    }
    let b = &scene.periodic_box;
    let mut cands: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
    for k in 0..3 {
        let c = &crit[k];
        if c.is_empty() {
            continue;
        }
        let mut gaps: Vec<(f64, f64)> = (0..c.len())
            .map(|i| {
                let a = c[i];
                let nb = if i + 1 < c.len() {
                    c[i + 1]
                } else {
                    c[0] + b.edges[k]
                };
                (nb - a, ((a + nb) / 2.0).rem_euclid(b.edges[k]))
            })
            .collect();
        gaps.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.total_cmp(&y.1)));
        cands[k].extend(gaps.iter().take(4).map(|g| g.1));
    }
    let mut best = ([0.0; 3], f64::NEG_INFINITY);
    for &x in &cands[0] {
        for &y in &cands[1] {
            for &z in &cands[2] {
                let s = [x, y, z];
                let c = clearance_with(scene, &crit, s);
                if c > best.1 {
                    best = (s, c);
                }
            }
        }
    }
    best.0
}

/// The same scene with the cell origin moved by `shift` metres and every centre wrapped back
/// into the new box: the same periodic material.
pub fn shifted_scene(scene: &Scene, shift: [f64; 3]) -> Scene {
    let mut out = scene.clone();
    let b = &scene.periodic_box;
    let nb = PeriodicBox {
        origin: [
            b.origin[0] + shift[0],
            b.origin[1] + shift[1],
            b.origin[2] + shift[2],
        ],
        edges: b.edges,
    };
    out.periodic_box = nb;
    out.spheres = scene
        .spheres
        .iter()
        .map(|s| Sphere {
            centre: nb.wrap(s.centre),
            radius: s.radius,
        })
        .collect();
    out
}
