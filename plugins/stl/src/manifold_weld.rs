//! Welding the manifold engine's fluid to the periodic form the default engine has by
//! construction, and the solid made from it.
//!
//! Manifold computes F = union ∩ box on rounded coordinates: the cut of an image sphere at
//! x = L is the cut of the same polyhedral sphere at x = 0, translated, but each copy carries
//! its own rounding (measured: N = 20, every side node has a partner, the transverse
//! coordinates differ in the last bits). Welding moves every such node onto its partner:
//! 1. on each axis in turn, a node on the max plane takes the two transverse coordinates of
//!    the node on the min plane within `WELD_REL × edge` (in the order x, y, z, so the nodes
//!    on the box edges end up equal on all four parallel edges);
//! 2. each max side's triangles are replaced by the min side's, translated: the Boolean
//!    triangulates the two congruent polygons independently (N = 20: same node sets after 1,
//!    different triangles);
//! 3. S is built from F ([`crate::manifold_solid`]): F's interface reversed and the rest of
//!    each box side. (Welding Manifold's own S = box − union to F failed on 2 of 8
//!    paper-default N = 100 REVs: its interface had a node F's lacks.)
//!
//! Every side node has a partner because the polyhedral spheres' instances are chosen by
//! their polyhedral reach ([`crate::manifold_engine::instance_balls`]). A node moves by at
//! most `WELD_REL × edge` (1e-9 of the box edge, the engine's plane-snapping distance): far
//! below the polyhedral spheres' own deviation from the exact ones. A node without a partner
//! is left where it is and a patch that needs it is not copied; the periodic check then
//! reports the pair.

use crate::geom::P;
use crate::manifold_engine::RegionNodes;
use std::collections::HashMap;

/// Largest move of a welded node, relative to the smallest box edge.
pub const WELD_REL: f64 = 1e-9;

/// Nodes in a hash grid of cell `eps` (on chosen coordinates) for neighbour queries.
struct Grid {
    eps: f64,
    cells: HashMap<Vec<i64>, Vec<usize>>,
}

impl Grid {
    fn key(eps: f64, coords: &[f64]) -> Vec<i64> {
        coords.iter().map(|c| (c / eps).floor() as i64).collect()
    }

    fn new(eps: f64, items: impl Iterator<Item = (usize, Vec<f64>)>) -> Grid {
        let mut cells: HashMap<Vec<i64>, Vec<usize>> = HashMap::new();
        for (i, c) in items {
            cells.entry(Grid::key(eps, &c)).or_default().push(i);
        }
        Grid { eps, cells }
    }

    /// The item nearest to `coords` (max-norm) among those within `eps`, by `coords_of`.
    fn nearest(&self, coords: &[f64], coords_of: impl Fn(usize) -> Vec<f64>) -> Option<usize> {
        let base = Grid::key(self.eps, coords);
        let dims = coords.len();
        let mut best: Option<(f64, usize)> = None;
        for code in 0..3usize.pow(dims as u32) {
            let mut k = base.clone();
            let mut c = code;
            for v in k.iter_mut() {
                *v += (c % 3) as i64 - 1;
                c /= 3;
            }
            for &i in self.cells.get(&k).map(|v| v.as_slice()).unwrap_or(&[]) {
                let d = coords_of(i)
                    .iter()
                    .zip(coords)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if d <= self.eps && best.is_none_or(|(bd, bi)| d < bd || (d == bd && i < bi)) {
                    best = Some((d, i));
                }
            }
        }
        best.map(|(_, i)| i)
    }
}

/// Nodes on plane `from` of `axis` with no partner within `eps` on plane `to` get one there.
/// Why: where the side's boundary is straight, Manifold drops the node on one side only
/// (measured, N = 400 seed 1: three nodes, each exactly on a boundary segment of the other
/// side). The partner is inserted into that segment (within `on_segment` of it, farther
/// than `eps` from its ends), splitting every triangle on the segment; a node with no such
/// segment is left alone, and the periodic check then reports it.
fn insert_partners(r: &mut RegionNodes, axis: usize, from: f64, to: f64, eps: f64, on_segment: f64) {
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let t2 = |p: &P| [p[i], p[j]];
    let grid = Grid::new(
        eps,
        r.nodes
            .iter()
            .enumerate()
            .filter(|(_, p)| p[axis] == to)
            .map(|(k, p)| (k, t2(p).to_vec())),
    );
    let lonely: Vec<usize> = (0..r.nodes.len())
        .filter(|&k| r.nodes[k][axis] == from)
        .filter(|&k| {
            grid.nearest(&t2(&r.nodes[k]), |m| t2(&r.nodes[m]).to_vec())
                .is_none()
        })
        .collect();
    if lonely.is_empty() {
        return;
    }
    // The interface's boundary segments on plane `to`.
    let mut segs: Vec<[u32; 2]> = r
        .mesh
        .tris
        .iter()
        .filter(|(patch, _)| *patch == 0)
        .flat_map(|(_, t)| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .filter(|e| e.iter().all(|&v| r.nodes[v as usize][axis] == to))
        .map(|e| [e[0].min(e[1]), e[0].max(e[1])])
        .collect();
    segs.sort_unstable();
    segs.dedup();
    for k in lonely {
        let q = t2(&r.nodes[k]);
        let near = |s: &[u32; 2]| -> Option<f64> {
            let (a, b) = (t2(&r.nodes[s[0] as usize]), t2(&r.nodes[s[1] as usize]));
            let u = [b[0] - a[0], b[1] - a[1]];
            let len2 = u[0] * u[0] + u[1] * u[1];
            let t = ((q[0] - a[0]) * u[0] + (q[1] - a[1]) * u[1]) / len2;
            let d = ((a[0] + t * u[0] - q[0]).powi(2) + (a[1] + t * u[1] - q[1]).powi(2)).sqrt();
            let len = len2.sqrt();
            (len2 > 0.0 && d <= on_segment && t * len > eps && (1.0 - t) * len > eps).then_some(d)
        };
        let best = segs
            .iter()
            .enumerate()
            .filter_map(|(si, s)| near(s).map(|d| (d, si)))
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let Some((_, si)) = best else {
            continue;
        };
        let [a, b] = segs[si];
        let mut p = r.nodes[k];
        p[axis] = to;
        r.nodes.push(p);
        let m = (r.nodes.len() - 1) as u32;
        segs[si] = [a, m];
        segs.push([m, b]);
        split_edge(&mut r.mesh.tris, a, b, m);
    }
    r.mesh.tris.sort_by_key(|t| t.0);
}

/// Split every triangle with edge {a, b} at node `m` (on that edge), keeping orientation.
fn split_edge(tris: &mut Vec<(u8, [u32; 3])>, a: u32, b: u32, m: u32) {
    let mut extra = Vec::new();
    for (patch, t) in tris.iter_mut() {
        for k in 0..3 {
            let (x, y, z) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            if (x, y) == (a, b) || (x, y) == (b, a) {
                *t = [x, m, z];
                extra.push((*patch, [m, y, z]));
                break;
            }
        }
    }
    tris.extend(extra);
}

/// Step 1 on one region: partners inserted where one side lacks them
/// ([`insert_partners`]), then max-plane nodes take their min-plane partners' transverse
/// coordinates.
fn weld_periodic(r: &mut RegionNodes, lo: P, hi: P, eps: f64, on_segment: f64) {
    for axis in 0..3 {
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        insert_partners(r, axis, lo[axis], hi[axis], eps, on_segment);
        insert_partners(r, axis, hi[axis], lo[axis], eps, on_segment);
        let grid = Grid::new(
            eps,
            r.nodes
                .iter()
                .enumerate()
                .filter(|(_, p)| p[axis] == lo[axis])
                .map(|(k, p)| (k, vec![p[i], p[j]])),
        );
        for k in 0..r.nodes.len() {
            let p = r.nodes[k];
            if p[axis] != hi[axis] {
                continue;
            }
            if let Some(m) = grid.nearest(&[p[i], p[j]], |m| vec![r.nodes[m][i], r.nodes[m][j]]) {
                let q = r.nodes[m];
                r.nodes[k][i] = q[i];
                r.nodes[k][j] = q[j];
            }
        }
    }
}

/// Bits of chosen coordinates: an exact key (after welding, partners are bit-identical).
fn bits(p: &P, axes: &[usize]) -> Vec<u64> {
    axes.iter().map(|&a| p[a].to_bits()).collect()
}

/// Replace the triangles of patch `to` by those of patch `from` mapped through `key`: each
/// `from` triangle's nodes are looked up in `target` by their key, and the triangle is
/// reversed (the copy faces the other way). Nothing changes (and `false` is returned) if a
/// node has no partner.
fn copy_patch(
    from_tris: &[[u32; 3]],
    from_nodes: &[P],
    target: &mut RegionNodes,
    to: u8,
    key: impl Fn(&P) -> Vec<u64>,
    on_target: impl Fn(&P) -> bool,
) -> bool {
    let index: HashMap<Vec<u64>, u32> = target
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, p)| on_target(p))
        .map(|(k, p)| (key(p), k as u32))
        .collect();
    let mapped: Option<Vec<[u32; 3]>> = from_tris
        .iter()
        .map(|t| {
            let m = [0, 1, 2].map(|c| index.get(&key(&from_nodes[t[c] as usize])).copied());
            Some([m[0]?, m[2]?, m[1]?])
        })
        .collect();
    let Some(copied) = mapped else {
        return false;
    };
    target.mesh.tris.retain(|(patch, _)| *patch != to);
    target.mesh.tris.extend(copied.into_iter().map(|t| (to, t)));
    target.mesh.tris.sort_by_key(|t| t.0);
    true
}

fn patch_tris(r: &RegionNodes, patch: u8) -> Vec<[u32; 3]> {
    r.mesh
        .tris
        .iter()
        .filter(|(p, _)| *p == patch)
        .map(|(_, t)| *t)
        .collect()
}

/// Weld the manifold engine's fluid in place (module docs): F's max-side nodes take their
/// min-side partners' coordinates and each max side of F becomes its min side, translated;
/// then S is built from F ([`crate::manifold_solid`]) and returned. An error says why S
/// could not be built; the caller then keeps the Booleans' own pair.
pub fn weld_pair(
    fluid: &mut RegionNodes,
    scene: &foamexport_api::Scene,
    coord_rounding_rel: f64,
) -> Result<RegionNodes, String> {
    let b = &scene.periodic_box;
    let lo = b.origin;
    let hi = [0, 1, 2].map(|a| b.origin[a] + b.edges[a]);
    let eps = WELD_REL * b.min_edge();
    // A dropped node lies on the other side's segment within the engine's own rounding (f32
    // for the C++ library: measured, N = 100 seed 2, off by a few f32 ulps).
    let on_segment = eps.max(4.0 * coord_rounding_rel * b.edges.iter().cloned().fold(0.0, f64::max));
    weld_periodic(fluid, lo, hi, eps, on_segment);
    copy_sides(fluid, hi);
    crate::manifold_solid::solid_from_fluid(fluid, lo, hi)
}

/// Each max side of `r` takes its min side's triangles, translated and reversed.
fn copy_sides(r: &mut RegionNodes, hi: P) {
    for axis in 0..3 {
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let min_patch = 1 + 2 * axis as u8;
        let from = patch_tris(r, min_patch);
        let nodes = r.nodes.clone();
        let h = hi[axis];
        copy_patch(
            &from,
            &nodes,
            r,
            min_patch + 1,
            |p| bits(p, &[i, j]),
            |p| p[axis] == h,
        );
    }
}
