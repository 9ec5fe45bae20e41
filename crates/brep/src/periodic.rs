//! Periodic correspondence: the max side of each axis is made as the translated copy of the
//! min side, with every instance a replaced by its image a + e_axis (found by (sphere,
//! shift) lookup). Vertices on shared box edges and corners already exist (they were made
//! as copies of one representative edge), so they are found by key; all other side
//! vertices and arcs are new copies. The map min → max is therefore exact by construction;
//! `check` verifies it geometrically.

use crate::degeneracy::BrepError;
use crate::faces::{Ctx, SideOut};
use crate::fxhash::FxHashMap;
use crate::geom::{arr, unit, v3};
use crate::vertices::{CKey, VKey};
use crate::{Curve, Edge, Face, PeriodicMap, Side, Surface, VertexKind};

fn missing(what: String) -> BrepError {
    BrepError::Topology(format!("periodic copy: {what}"))
}

/// Translate the min side of `axis` to the max side.
pub(crate) fn translate_side(
    c: &mut Ctx,
    axis: usize,
    lo: &SideOut,
) -> Result<(SideOut, PeriodicMap), BrepError> {
    let p = c.p;
    let mut ds = [0i32; 3];
    ds[axis] = 1;
    let off = unit(axis) * p.l[axis];
    let hi_side = Side { axis, max: true };
    let sh = |a: usize| {
        p.shifted(a, ds)
            .ok_or_else(|| missing(format!("instance {a} has no image across axis {axis}")))
    };
    let edge_bit = |e: usize| -> usize {
        let dir = e / 4;
        if (dir + 1) % 3 == axis {
            e | 1
        } else {
            e | 2
        }
    };
    let mut vmap: FxHashMap<usize, usize> = FxHashMap::default();
    for &v in &lo.vertices {
        let key = c.t.keys[v];
        let (nk, kind) = match key {
            VKey::Ssp([a, b], _, w) => {
                let (a2, b2) = (sh(a)?, sh(b)?);
                (
                    VKey::Ssp([a2, b2], hi_side, w),
                    VertexKind::SphereSpherePlane {
                        instances: [a2, b2],
                        side: hi_side,
                    },
                )
            }
            VKey::SEdge(a, e, w) => {
                let (a2, e2) = (sh(a)?, edge_bit(e));
                (
                    VKey::SEdge(a2, e2, w),
                    VertexKind::SphereBoxEdge {
                        instance: a2,
                        box_edge: e2,
                    },
                )
            }
            VKey::Corner(b) => (
                VKey::Corner(b | 1 << axis),
                VertexKind::BoxCorner {
                    corner: b | 1 << axis,
                },
            ),
            VKey::Split(CKey::Plane(a, _), w) => {
                let a2 = sh(a)?;
                (
                    VKey::Split(CKey::Plane(a2, hi_side), w),
                    VertexKind::CircleSplit { instances: [a2, a2] },
                )
            }
            k => return Err(missing(format!("unexpected vertex {k:?} on a side"))),
        };
        let must_exist = matches!(nk, VKey::SEdge(..) | VKey::Corner(_));
        if must_exist && !c.t.map.contains_key(&nk) {
            return Err(missing(format!("no copy of vertex {v} ({key:?})")));
        }
        let pos = c.t.pos(v) + off;
        let nv = c.t.vertex(nk, pos, kind);
        vmap.insert(v, nv);
    }
    let mut emap: FxHashMap<usize, usize> = FxHashMap::default();
    let mut hi = SideOut::default();
    for &e in &lo.edges {
        let ed = c.t.edges[e].clone();
        let (s2, e2) = (vmap[&ed.start], vmap[&ed.end]);
        let ne = match ed.curve {
            Curve::Segment => *c
                .seg_by_ends
                .get(&(s2, e2))
                .ok_or_else(|| missing(format!("segment {e} has no copy")))?,
            Curve::Arc {
                centre,
                normal,
                radius,
                sweep,
            } => {
                let a2 = sh(ed.instances[0])?;
                c.t.edges.push(Edge {
                    curve: Curve::Arc {
                        centre: arr(&(v3(centre) + off)),
                        normal,
                        radius,
                        sweep,
                    },
                    start: s2,
                    end: e2,
                    instances: vec![a2],
                    side: Some(hi_side),
                    box_edge: None,
                    fluid: true,
                });
                let id = c.t.edges.len() - 1;
                hi.arcs.push((a2, id));
                id
            }
        };
        emap.insert(e, ne);
        hi.edges.push(ne);
    }
    for &([a, b], v) in &lo.ssp {
        hi.ssp.push(([sh(a)?, sh(b)?], vmap[&v]));
    }
    let mut fmap = Vec::new();
    for &f in &lo.faces {
        let face = &c.t.faces[f];
        let loops = face
            .loops
            .iter()
            .map(|lp| lp.iter().rev().map(|&(e, fw)| (emap[&e], !fw)).collect())
            .collect();
        let nf = Face {
            surface: Surface::Plane { axis, max: true },
            kind: face.kind,
            loops,
        };
        c.t.faces.push(nf);
        let id = c.t.faces.len() - 1;
        hi.faces.push(id);
        fmap.push((f, id));
    }
    let mut vpairs: Vec<(usize, usize)> = vmap.into_iter().collect();
    vpairs.sort_unstable();
    hi.vertices = vpairs.iter().map(|x| x.1).collect();
    let mut epairs: Vec<(usize, usize)> = emap.into_iter().collect();
    epairs.sort_unstable();
    Ok((
        hi,
        PeriodicMap {
            axis,
            vertices: vpairs,
            edges: epairs,
            faces: fmap,
        },
    ))
}
