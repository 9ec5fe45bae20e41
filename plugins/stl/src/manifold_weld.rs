//! Welding the manifold engine's pair to the periodic, shared-interface form the default
//! engine has by construction.
//!
//! Manifold computes F = union ∩ box and S = box − union as two Booleans on rounded
//! coordinates: the cut of an image sphere at x = L is the cut of the same polyhedral sphere
//! at x = 0, translated, and the interface of S is that of F, but each copy carries its own
//! rounding (measured: N = 20, every side node has a partner, the transverse coordinates
//! differ in the last bits). Welding moves every such node onto its partner:
//! 1. on each axis in turn, a node on the max plane takes the two transverse coordinates of
//!    the node on the min plane within `WELD_REL × edge` (in the order x, y, z, so the nodes
//!    on the box edges end up equal on all four parallel edges);
//! 2. every node of S within that distance of a node of F takes F's coordinates;
//! 3. each max side's triangles are replaced by the min side's, translated, and S's interface
//!    triangles by F's, reversed: the two Booleans triangulate the same polygons
//!    independently (N = 20: same node sets after 1–2, different triangles).
//!
//! A node moves by at most `WELD_REL × edge` (1e-9 of the box edge, the engine's
//! plane-snapping distance): far below the polyhedral spheres' own deviation from the exact
//! ones. A node without a partner is left where it is and a patch that needs it is not
//! copied; the periodic and interface checks then report the pair.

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

/// Step 1 on one region: max-plane nodes take their min-plane partners' transverse
/// coordinates.
fn weld_periodic(r: &mut RegionNodes, lo: P, hi: P, eps: f64) {
    for axis in 0..3 {
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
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

/// Step 2: every node of `solid` within `eps` of a node of `fluid` takes its coordinates.
fn weld_to(solid: &mut RegionNodes, fluid: &RegionNodes, eps: f64) {
    let grid = Grid::new(eps, fluid.nodes.iter().enumerate().map(|(k, p)| (k, p.to_vec())));
    for p in solid.nodes.iter_mut() {
        if let Some(m) = grid.nearest(p, |m| fluid.nodes[m].to_vec()) {
            *p = fluid.nodes[m];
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

/// Weld the manifold engine's pair in place (module docs): node welds, then each max side's
/// triangles become the min side's, translated (the Booleans triangulate congruent side
/// polygons independently), and S's interface becomes F's, reversed. A patch whose copy
/// lacks a partner node stays as Manifold made it; the checks then report the pair.
pub fn weld_pair(fluid: &mut RegionNodes, solid: &mut RegionNodes, scene: &foamexport_api::Scene) {
    let b = &scene.periodic_box;
    let lo = b.origin;
    let hi = [0, 1, 2].map(|a| b.origin[a] + b.edges[a]);
    let eps = WELD_REL * b.min_edge();
    weld_periodic(fluid, lo, hi, eps);
    weld_to(solid, fluid, eps);
    weld_periodic(solid, lo, hi, eps);
    copy_sides(fluid, hi);
    let iface = patch_tris(fluid, 0);
    copy_patch(&iface, &fluid.nodes, solid, 0, |p| bits(p, &[0, 1, 2]), |_| true);
    copy_sides(solid, hi);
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
