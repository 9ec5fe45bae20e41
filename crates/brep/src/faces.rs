//! The builder: vertices → arcs and segments → loops → faces → regions.
//!
//! Order of work (each step only reads what the previous ones made, so ids are stable):
//! 1. instances and contacts (policy applied);
//! 2. box corners (all eight are one periodic point) and the three representative box
//!    edges, split at sphere–edge points and copied to the four parallel edges each;
//! 3. triple points;
//! 4. the three min sides: sphere circles, their arcs, the F and S planar faces; each max
//!    side is the translated copy (see `periodic`);
//! 5. radical-circle arcs of every contact pair;
//! 6. spherical patches of every instance (loops walked at shared vertex ids);
//! 7. regions and shells; coordinates made absolute.

use crate::arcs::{exposed_arcs, ArcFailure, ArcSpan, OnCircle};
use crate::degeneracy::{shift_vec, BrepError, DegeneracyKind};
use crate::fxhash::FxHashMap;
use crate::geom::{angle_on, arr, unit, v3, V3};
use crate::instances::{prepare, Prepared};
use crate::loops::{group_plane_loops, group_sphere_loops, walk, Loop};
use crate::measure::Geo;
use crate::periodic;
use crate::power;
use crate::vertices::{corners_in_fluid, edge_points, triples, CKey, Tables, VKey};
use crate::{
    Brep, BrepOptions, BrepStats, Curve, Edge, Face, FaceKind, Instance, Region, Side, Surface, VertexKind,
};
use rayon::prelude::*;
use std::f64::consts::PI;

/// What a box side produced.
#[derive(Default)]
pub(crate) struct SideOut {
    /// `(instance, arc edge id)` for every arc on this side.
    pub arcs: Vec<(usize, usize)>,
    /// `(sorted instance pair, vertex id)` for every valid sphere–sphere–side vertex.
    pub ssp: Vec<([usize; 2], usize)>,
    /// Faces made on this side (F then S).
    pub faces: Vec<usize>,
    /// Vertices and edges on this side.
    pub vertices: Vec<usize>,
    pub edges: Vec<usize>,
}

pub(crate) struct Ctx<'a> {
    pub p: &'a Prepared,
    pub t: Tables,
    /// Per box edge: `(instance, which, vertex id)` of its sphere–edge points.
    pub edge_pts: Vec<Vec<(usize, u8, usize)>>,
    /// Per box edge: segment edge ids in order.
    pub edge_segs: Vec<Vec<usize>>,
    pub seg_by_ends: FxHashMap<(usize, usize), usize>,
}

fn topo(msg: String) -> BrepError {
    BrepError::Topology(msg)
}

fn arc_err(p: &Prepared, e: ArcFailure, who: &[usize], what: &str) -> BrepError {
    match e {
        ArcFailure::Coincident(g) => p.degenerate(DegeneracyKind::CoincidentVertices, who, g),
        ArcFailure::NotAlternating => topo(format!(
            "exposure does not alternate on the {what} of instances {who:?}"
        )),
    }
}

/// Box edge id of the edge along `dir` with the coordinate along `fixed` at max (`mb`) and
/// the third coordinate at min.
fn edge_id(dir: usize, fixed: usize, mb: usize) -> usize {
    let b1 = if (dir + 1) % 3 == fixed { mb } else { 0 };
    let b2 = if (dir + 2) % 3 == fixed { mb } else { 0 };
    4 * dir + b1 + 2 * b2
}

fn corner_pos(bits: usize, l: &V3) -> V3 {
    let mut x = V3::zeros();
    for k in 0..3 {
        if bits >> k & 1 == 1 {
            x[k] = l[k];
        }
    }
    x
}

fn push_edge(t: &mut Tables, e: Edge) -> usize {
    t.edges.push(e);
    t.edges.len() - 1
}

/// Box corners and edges (step 2).
fn box_edges(c: &mut Ctx, corner_in: bool) -> Result<(), BrepError> {
    let p = c.p;
    for bits in 0..8 {
        c.t.vertex(
            VKey::Corner(bits),
            corner_pos(bits, &p.l),
            VertexKind::BoxCorner { corner: bits },
        );
    }
    for axis in 0..3 {
        let pts = edge_points(p, axis)?;
        let mut status = corner_in;
        for &(a, w, _) in &pts {
            if (w == 0) == status {
                return Err(topo(format!(
                    "box edge along axis {axis}: instance {a} crossing out of order"
                )));
            }
            status = !status;
        }
        if status != corner_in {
            return Err(topo(format!("box edge along axis {axis} does not close")));
        }
        for b2 in 0..2usize {
            for b1 in 0..2usize {
                let e = 4 * axis + b1 + 2 * b2;
                let mut ds = [0i32; 3];
                ds[(axis + 1) % 3] = b1 as i32;
                ds[(axis + 2) % 3] = b2 as i32;
                let off = shift_vec(ds, &p.l);
                let cb = (b1 << ((axis + 1) % 3)) | (b2 << ((axis + 2) % 3));
                let mut chain = vec![c.t.map[&VKey::Corner(cb)]];
                for &(a, w, tp) in &pts {
                    let a2 = p
                        .shifted(a, ds)
                        .ok_or_else(|| topo(format!("image of instance {a} on box edge {e} is missing")))?;
                    let vid = c.t.vertex(
                        VKey::SEdge(a2, e, w),
                        unit(axis) * tp + off,
                        VertexKind::SphereBoxEdge {
                            instance: a2,
                            box_edge: e,
                        },
                    );
                    c.edge_pts[e].push((a2, w, vid));
                    chain.push(vid);
                }
                chain.push(c.t.map[&VKey::Corner(cb | 1 << axis)]);
                let mut st = corner_in;
                for (i, w) in chain.windows(2).enumerate() {
                    if i > 0 {
                        st = !st;
                    }
                    let id = push_edge(
                        &mut c.t,
                        Edge {
                            curve: Curve::Segment,
                            start: w[0],
                            end: w[1],
                            instances: vec![],
                            side: None,
                            box_edge: Some(e),
                            fluid: st,
                        },
                    );
                    c.edge_segs[e].push(id);
                    c.seg_by_ends.insert((w[0], w[1]), id);
                }
            }
        }
    }
    Ok(())
}

/// First test angle (radians) on a circle at which `clear` is ≥ `eps` away from 0 in both
/// components; `None` if no clear angle among 16 tries.
fn clear_test<F: Fn(f64) -> (f64, f64)>(clear: F, eps: f64) -> Option<bool> {
    for k in 0..16 {
        let th = 0.3 + k as f64 * 0.41;
        let (a, b) = clear(th);
        if a.abs() > eps && b.abs() > eps {
            return Some(a > 0.0 && b > 0.0);
        }
    }
    None
}

/// The min side of `axis` (step 4).
fn side_min(c: &mut Ctx, axis: usize) -> Result<SideOut, BrepError> {
    let p = c.p;
    let eps = p.eps;
    let side = Side { axis, max: false };
    let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
    let (lu, lv) = (p.l[ua], p.l[va]);
    let n = p.inst.len();
    let rect_clear = |x: &V3| x[ua].min(lu - x[ua]).min(x[va]).min(lv - x[va]);
    let mut disc: Vec<Option<(V3, f64)>> = vec![None; n];
    for (a, i) in p.inst.iter().enumerate() {
        let h = i.c[axis];
        let mut centre = i.c;
        centre[axis] = 0.0;
        if (h.abs() - i.r).abs() <= eps {
            if rect_clear(&centre) > -eps && p.ball_clearance(&centre, a, &[]).0 > -eps {
                return Err(p.degenerate(DegeneracyKind::SphereTangentToBox, &[a], h.abs() - i.r));
            }
            continue;
        }
        if h.abs() >= i.r {
            continue;
        }
        let rho = (i.r * i.r - h * h).sqrt();
        let du = (-centre[ua]).max(centre[ua] - lu).max(0.0);
        let dv = (-centre[va]).max(centre[va] - lv).max(0.0);
        if du * du + dv * dv < rho * rho {
            disc[a] = Some((centre, rho));
        }
    }
    let mut on: Vec<Vec<OnCircle>> = vec![Vec::new(); n];
    let mut out = SideOut::default();
    let ax = unit(axis);
    let tangent = |cen: &V3, rho: f64, x: &V3| ax.cross(&(x - cen)) / rho;
    for a in 0..n {
        let Some((ca, ra)) = disc[a] else { continue };
        for &b in p.contacts[a].iter().filter(|&&b| b > a) {
            let Some((cb, rb)) = disc[b] else { continue };
            let dvec = cb - ca;
            let d = dvec.norm();
            let tang = [(d - (ra + rb)).abs(), (d - (ra - rb).abs()).abs()];
            if d >= ra + rb || d <= (ra - rb).abs() || tang[0] <= eps || tang[1] <= eps {
                if tang[0] <= eps || tang[1] <= eps {
                    let x = if d > 0.0 { ca + dvec * (ra / d) } else { ca };
                    if rect_clear(&x) > -eps && p.ball_clearance(&x, a, &[b]).0 > -eps {
                        return Err(p.degenerate(
                            DegeneracyKind::PairCircleTangentToBoxSide,
                            &[a, b],
                            tang[0].min(tang[1]),
                        ));
                    }
                }
                continue;
            }
            let e = dvec / d;
            let perp = ax.cross(&e);
            let x = (d * d + ra * ra - rb * rb) / (2.0 * d);
            let h = (ra * ra - x * x).max(0.0).sqrt();
            let m = ca + e * x;
            for (w, pos) in [(0u8, m + perp * h), (1u8, m - perp * h)] {
                let rc = rect_clear(&pos);
                if rc < -eps {
                    continue;
                }
                let (bc, d4) = p.ball_clearance(&pos, a, &[b]);
                if bc < -eps {
                    continue;
                }
                if bc <= eps {
                    return Err(p.degenerate(
                        DegeneracyKind::ThreeSpheresOnBoxSide,
                        &[a, b, d4.unwrap_or(a)],
                        bc,
                    ));
                }
                if rc <= eps {
                    return Err(p.degenerate(DegeneracyKind::PairCircleThroughBoxEdge, &[a, b], rc));
                }
                let vid = c.t.vertex(
                    VKey::Ssp([a, b], side, w),
                    pos,
                    VertexKind::SphereSpherePlane {
                        instances: [a, b],
                        side,
                    },
                );
                out.ssp.push(([a, b], vid));
                let ta = tangent(&ca, ra, &pos);
                let tb = tangent(&cb, rb, &pos);
                on[a].push(OnCircle {
                    vid,
                    theta: angle_on(&pos, &ca, &unit(ua), &unit(va)),
                    plus: ta.dot(&(pos - cb)) > 0.0,
                });
                on[b].push(OnCircle {
                    vid,
                    theta: angle_on(&pos, &cb, &unit(ua), &unit(va)),
                    plus: tb.dot(&(pos - ca)) > 0.0,
                });
            }
        }
    }
    // Sphere–edge points on the four edges of this side.
    let mut side_edges = Vec::new();
    for (dir, fixed) in [(ua, va), (va, ua)] {
        for mb in 0..2 {
            let e = edge_id(dir, fixed, mb);
            side_edges.push((e, dir, fixed, mb));
            let inward = if mb == 0 { unit(fixed) } else { -unit(fixed) };
            for &(a, _, vid) in &c.edge_pts[e] {
                let Some((ca, ra)) = disc[a] else {
                    return Err(topo(format!(
                        "instance {a} meets box edge {e} but has no circle on side {side:?}"
                    )));
                };
                let pos = c.t.pos(vid);
                on[a].push(OnCircle {
                    vid,
                    theta: angle_on(&pos, &ca, &unit(ua), &unit(va)),
                    plus: tangent(&ca, ra, &pos).dot(&inward) > 0.0,
                });
            }
        }
    }
    // Arcs.
    for a in 0..n {
        let Some((ca, ra)) = disc[a] else { continue };
        let pts = std::mem::take(&mut on[a]);
        let spans: Vec<ArcSpan> = if pts.is_empty() {
            let at = |th: f64| ca + (unit(ua) * th.cos() + unit(va) * th.sin()) * ra;
            let exposed = clear_test(
                |th| {
                    let x = at(th);
                    (rect_clear(&x), p.ball_clearance(&x, a, &[]).0)
                },
                eps,
            )
            .ok_or_else(|| topo(format!("no clear test point on circle of {a} on {side:?}")))?;
            if !exposed {
                continue;
            }
            let ck = CKey::Plane(a, side);
            let kind = VertexKind::CircleSplit { instances: [a, a] };
            let v0 = c.t.vertex(VKey::Split(ck, 0), at(0.0), kind);
            let v1 = c.t.vertex(VKey::Split(ck, 1), at(PI), kind);
            vec![(v0, v1, 0.0, PI), (v1, v0, PI, PI)]
        } else {
            exposed_arcs(pts, ra, eps).map_err(|e| arc_err(p, e, &[a], "side circle"))?
        };
        for (s, e, _, sw) in spans {
            let id = push_edge(
                &mut c.t,
                Edge {
                    curve: Curve::Arc {
                        centre: arr(&ca),
                        normal: arr(&ax),
                        radius: ra,
                        sweep: sw,
                    },
                    start: s,
                    end: e,
                    instances: vec![a],
                    side: Some(side),
                    box_edge: None,
                    fluid: true,
                },
            );
            out.arcs.push((a, id));
        }
    }
    // Loops of the F and S faces (outward normal −axis).
    let wout = -ax;
    let mut fh = Vec::new();
    let mut sh = Vec::new();
    for &(_, id) in &out.arcs {
        fh.push((id, false));
        sh.push((id, true));
    }
    for &(e, dir, fixed, mb) in &side_edges {
        let inward = if mb == 0 { unit(fixed) } else { -unit(fixed) };
        let fwd = wout.cross(&unit(dir)).dot(&inward) > 0.0;
        for &id in &c.edge_segs[e] {
            if c.t.edges[id].fluid {
                fh.push((id, fwd));
            } else {
                sh.push((id, fwd));
            }
            out.edges.push(id);
        }
    }
    out.edges.extend(out.arcs.iter().map(|x| x.1));
    for (halfs, kind) in [(fh, FaceKind::FluidSide), (sh, FaceKind::SolidSide)] {
        let g = Geo {
            verts: &c.t.verts,
            edges: &c.t.edges,
            origin: V3::zeros(),
            l: p.l,
        };
        let loops = walk(&g, &halfs).map_err(|m| topo(format!("side {side:?} {kind:?}: {m}")))?;
        let groups =
            group_plane_loops(&g, &loops, &wout).map_err(|m| topo(format!("side {side:?} {kind:?}: {m}")))?;
        for gr in groups {
            c.t.faces.push(Face {
                surface: Surface::Plane { axis, max: false },
                kind,
                loops: gr.iter().map(|&i| loops[i].clone()).collect(),
            });
            out.faces.push(c.t.faces.len() - 1);
        }
    }
    let mut vs: Vec<usize> = out
        .edges
        .iter()
        .flat_map(|&e| [c.t.edges[e].start, c.t.edges[e].end])
        .collect();
    vs.sort_unstable();
    vs.dedup();
    out.vertices = vs;
    Ok(out)
}

/// Per contact pair: the circle and its exposed spans (step 5, pure so it can run in
/// parallel).
enum PairArcs {
    None,
    Spans(power::PairCircle, Vec<ArcSpan>),
    Full(power::PairCircle),
}

fn pair_arcs(
    p: &Prepared,
    t: &Tables,
    a: usize,
    b: usize,
    tri: &[(usize, usize)],
    ssp: &[(usize, Side)],
) -> Result<PairArcs, BrepError> {
    let (ia, ib) = (&p.inst[a], &p.inst[b]);
    let Some(pc) = power::pair_circle(&ia.c, ia.r, &ib.c, ib.r) else {
        return Ok(PairArcs::None);
    };
    let mut pts = Vec::with_capacity(tri.len() + ssp.len());
    for &(vid, o) in tri {
        let x = t.pos(vid);
        let tg = pc.n.cross(&(x - pc.q));
        pts.push(OnCircle {
            vid,
            theta: angle_on(&x, &pc.q, &pc.u, &pc.v),
            plus: tg.dot(&(x - p.inst[o].c)) > 0.0,
        });
    }
    for &(vid, s) in ssp {
        let x = t.pos(vid);
        let tg = pc.n.cross(&(x - pc.q));
        let into = if s.max { -tg[s.axis] } else { tg[s.axis] };
        pts.push(OnCircle {
            vid,
            theta: angle_on(&x, &pc.q, &pc.u, &pc.v),
            plus: into > 0.0,
        });
    }
    if pts.is_empty() {
        let at = |th: f64| pc.q + (pc.u * th.cos() + pc.v * th.sin()) * pc.rho;
        let exposed = clear_test(
            |th| {
                let x = at(th);
                (p.box_clearance(&x), p.ball_clearance(&x, a, &[b]).0)
            },
            p.eps,
        )
        .ok_or_else(|| topo(format!("no clear test point on circle of {a}, {b}")))?;
        return Ok(if exposed {
            PairArcs::Full(pc)
        } else {
            PairArcs::None
        });
    }
    let spans = exposed_arcs(pts, pc.rho, p.eps).map_err(|e| arc_err(p, e, &[a, b], "circle"))?;
    Ok(PairArcs::Spans(pc, spans))
}

/// Whether a sphere with no arcs at all is exposed (an isolated bubble inside the box).
fn sphere_exposed(p: &Prepared, a: usize) -> Result<bool, BrepError> {
    let i = &p.inst[a];
    let dirs = [
        V3::new(0.0, 0.0, 1.0),
        V3::new(1.0, 0.0, 0.0),
        V3::new(0.0, 1.0, 0.0),
        V3::new(0.0, 0.0, -1.0),
        V3::new(0.6, 0.48, 0.64),
        V3::new(-0.48, 0.64, -0.6),
    ];
    for d in dirs {
        let x = i.c + d * i.r;
        let (b, o) = (p.box_clearance(&x), p.ball_clearance(&x, a, &[]).0);
        if b.abs() > p.eps && o.abs() > p.eps {
            return Ok(b > 0.0 && o > 0.0);
        }
    }
    Err(topo(format!("no clear test point on sphere of instance {a}")))
}

/// Build the B-rep (see the module docs for the steps).
pub(crate) fn build(scene: &foamexport_api::Scene, opts: &BrepOptions) -> Result<Brep, BrepError> {
    scene.validate().map_err(BrepError::InvalidScene)?;
    let pb = scene.periodic_box;
    let mean_r = if scene.spheres.is_empty() {
        pb.min_edge()
    } else {
        scene.mean_radius()
    };
    let eps = opts.eps.unwrap_or(1e-9 * mean_r);
    if !(eps.is_finite() && eps > 0.0) {
        return Err(BrepError::InvalidScene(format!("eps {eps} is not positive")));
    }
    let rmin = scene
        .spheres
        .iter()
        .map(|s| s.radius)
        .fold(f64::INFINITY, f64::min)
        .min(mean_r);
    let min_window = opts.min_window.unwrap_or((2.0 * eps * rmin).sqrt());
    if !(min_window.is_finite() && min_window >= 0.0) {
        return Err(BrepError::InvalidScene(format!(
            "min_window {min_window} is not a finite length"
        )));
    }
    let p = prepare(&scene.spheres, pb.origin, pb.edges, eps, min_window)?;
    let n = p.inst.len();
    let par = opts.parallel;
    let mut c = Ctx {
        p: &p,
        t: Tables::default(),
        edge_pts: vec![Vec::new(); 12],
        edge_segs: vec![Vec::new(); 12],
        seg_by_ends: FxHashMap::default(),
    };
    let corner_in = corners_in_fluid(&p)?;
    box_edges(&mut c, corner_in)?;

    // Triple points, indexed by pair.
    let mut tri_on: FxHashMap<(usize, usize), Vec<(usize, usize)>> = FxHashMap::default();
    for (ids, w, pos) in triples(&p, par)? {
        let [a, b, cc] = ids;
        let vid =
            c.t.vertex(VKey::Triple(ids, w), pos, VertexKind::Triple { instances: ids });
        tri_on.entry((a, b)).or_default().push((vid, cc));
        tri_on.entry((a, cc)).or_default().push((vid, b));
        tri_on.entry((b, cc)).or_default().push((vid, a));
    }

    // Sides.
    let mut plane_arcs: Vec<Vec<(usize, bool)>> = vec![Vec::new(); n];
    let mut ssp_on: FxHashMap<(usize, usize), Vec<(usize, Side)>> = FxHashMap::default();
    let mut maps = Vec::new();
    for axis in 0..3 {
        let lo = side_min(&mut c, axis)?;
        let (hi, map) = periodic::translate_side(&mut c, axis, &lo)?;
        for (s, out, fwd) in [(false, &lo, true), (true, &hi, false)] {
            for &(a, id) in &out.arcs {
                plane_arcs[a].push((id, fwd));
            }
            for &([a, b], vid) in &out.ssp {
                ssp_on
                    .entry((a, b))
                    .or_default()
                    .push((vid, Side { axis, max: s }));
            }
        }
        maps.push(map);
    }

    // Radical-circle arcs.
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|a| {
            p.contacts[a]
                .iter()
                .filter(move |&&b| b > a)
                .map(move |&b| (a, b))
        })
        .collect();
    let empty_t: Vec<(usize, usize)> = Vec::new();
    let empty_s: Vec<(usize, Side)> = Vec::new();
    let job = |&(a, b): &(usize, usize)| {
        pair_arcs(
            &p,
            &c.t,
            a,
            b,
            tri_on.get(&(a, b)).unwrap_or(&empty_t),
            ssp_on.get(&(a, b)).unwrap_or(&empty_s),
        )
    };
    let results: Vec<Result<PairArcs, BrepError>> = if par {
        pairs.par_iter().map(job).collect()
    } else {
        pairs.iter().map(job).collect()
    };
    let mut sphere_halfs = plane_arcs;
    for (&(a, b), r) in pairs.iter().zip(results) {
        let (pc, spans) = match r? {
            PairArcs::None => continue,
            PairArcs::Spans(pc, s) => (pc, s),
            PairArcs::Full(pc) => {
                let ck = CKey::Pair(a, b);
                let kind = VertexKind::CircleSplit { instances: [a, b] };
                let v0 = c.t.vertex(VKey::Split(ck, 0), pc.q + pc.u * pc.rho, kind);
                let v1 = c.t.vertex(VKey::Split(ck, 1), pc.q - pc.u * pc.rho, kind);
                (pc, vec![(v0, v1, 0.0, PI), (v1, v0, PI, PI)])
            }
        };
        for (s, e, _, sw) in spans {
            let id = push_edge(
                &mut c.t,
                Edge {
                    curve: Curve::Arc {
                        centre: arr(&pc.q),
                        normal: arr(&pc.n),
                        radius: pc.rho,
                        sweep: sw,
                    },
                    start: s,
                    end: e,
                    instances: vec![a, b],
                    side: None,
                    box_edge: None,
                    fluid: true,
                },
            );
            sphere_halfs[a].push((id, false));
            sphere_halfs[b].push((id, true));
        }
    }
    // Isolated exposed spheres get a seam (equator ⟂ z split in two arcs).
    for (a, halfs) in sphere_halfs.iter_mut().enumerate() {
        if !halfs.is_empty() || !sphere_exposed(&p, a)? {
            continue;
        }
        let i = p.inst[a];
        let ck = CKey::Seam(a);
        let kind = VertexKind::CircleSplit { instances: [a, a] };
        let ex = V3::new(i.r, 0.0, 0.0);
        let v0 = c.t.vertex(VKey::Split(ck, 0), i.c + ex, kind);
        let v1 = c.t.vertex(VKey::Split(ck, 1), i.c - ex, kind);
        for (s, e) in [(v0, v1), (v1, v0)] {
            let id = push_edge(
                &mut c.t,
                Edge {
                    curve: Curve::Arc {
                        centre: arr(&i.c),
                        normal: [0.0, 0.0, 1.0],
                        radius: i.r,
                        sweep: PI,
                    },
                    start: s,
                    end: e,
                    instances: vec![a],
                    side: None,
                    box_edge: None,
                    fluid: true,
                },
            );
            halfs.push((id, true));
        }
    }

    // Spherical patches.
    let g = Geo {
        verts: &c.t.verts,
        edges: &c.t.edges,
        origin: V3::zeros(),
        l: p.l,
    };
    let patch = |a: usize| -> Result<Vec<Vec<Loop>>, BrepError> {
        let h = &sphere_halfs[a];
        if h.is_empty() {
            return Ok(Vec::new());
        }
        let i = &p.inst[a];
        let loops = walk(&g, h).map_err(|m| topo(format!("sphere of instance {a}: {m}")))?;
        if loops.len() == 1 && matches!(c.t.keys[g.start(loops[0][0])], VKey::Split(CKey::Seam(_), _)) {
            // Seam: the two hemispheres are two faces.
            let rev: Loop = loops[0].iter().rev().map(|&(e, f)| (e, !f)).collect();
            return Ok(vec![loops.clone(), vec![rev]]);
        }
        let groups = group_sphere_loops(&g, &loops, &i.c, i.r)
            .map_err(|m| topo(format!("sphere of instance {a}: {m}")))?;
        Ok(groups
            .into_iter()
            .map(|gr| gr.into_iter().map(|k| loops[k].clone()).collect())
            .collect())
    };
    let patches: Vec<Result<Vec<Vec<Loop>>, BrepError>> = if par {
        (0..n).into_par_iter().map(patch).collect()
    } else {
        (0..n).map(patch).collect()
    };
    let mut interface = Vec::new();
    for (a, r) in patches.into_iter().enumerate() {
        for loops in r? {
            c.t.faces.push(Face {
                surface: Surface::Sphere {
                    centre: arr(&p.inst[a].c),
                    radius: p.inst[a].r,
                    instance: a,
                },
                kind: FaceKind::Interface,
                loops,
            });
            interface.push(c.t.faces.len() - 1);
        }
    }

    // Regions.
    let mut fluid_faces: Vec<(usize, bool)> = interface.iter().map(|&f| (f, true)).collect();
    let mut solid_faces: Vec<(usize, bool)> = interface.iter().map(|&f| (f, false)).collect();
    for (f, face) in c.t.faces.iter().enumerate() {
        match face.kind {
            FaceKind::FluidSide => fluid_faces.push((f, true)),
            FaceKind::SolidSide => solid_faces.push((f, true)),
            FaceKind::Interface => {}
        }
    }
    let Tables {
        mut verts,
        mut edges,
        mut faces,
        ..
    } = c.t;
    let fluid_shells = crate::shells::shells(&faces, &edges, &fluid_faces);
    let solid_shells = crate::shells::shells(&faces, &edges, &solid_faces);

    // Absolute coordinates.
    let o = v3(pb.origin);
    let abs = |x: [f64; 3]| arr(&(v3(x) + o));
    for v in verts.iter_mut() {
        v.position = abs(v.position);
    }
    for e in edges.iter_mut() {
        if let Curve::Arc { centre, .. } = &mut e.curve {
            *centre = abs(*centre);
        }
    }
    for f in faces.iter_mut() {
        if let Surface::Sphere { centre, .. } = &mut f.surface {
            *centre = abs(*centre);
        }
    }
    let instances: Vec<Instance> = p
        .inst
        .iter()
        .map(|i| Instance {
            sphere: i.sphere,
            shift: i.shift,
            centre: abs(arr(&i.c)),
            radius: i.r,
        })
        .collect();
    let r = &p.report;
    let stats = BrepStats {
        spheres: scene.spheres.len(),
        instances: instances.len(),
        vertices: verts.len(),
        edges: edges.len(),
        faces: faces.len(),
        interface_faces: interface.len(),
        fluid_shells: fluid_shells.len(),
        solid_shells: solid_shells.len(),
        fluid_genus: fluid_shells.iter().map(|s| s.genus).sum(),
        solid_genus: solid_shells.iter().map(|s| s.genus).sum(),
        eps,
        min_window,
        duplicates_merged: r.duplicates_merged,
        nested_dropped: r.nested_dropped,
        contacts_ignored: r.contacts_ignored,
        buried_by_tangency: r.buried_by_tangency,
        near_tangent_separated: r.near_tangent_separated,
        volume_change_bound: r.volume_change_bound,
    };
    Ok(Brep {
        periodic_box: pb,
        instances,
        vertices: verts,
        edges,
        faces,
        fluid: Region {
            faces: fluid_faces,
            shells: fluid_shells,
        },
        solid: Region {
            faces: solid_faces,
            shells: solid_shells,
        },
        periodic: maps,
        stats,
    })
}
