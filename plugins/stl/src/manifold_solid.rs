//! The manifold engine's solid S = box − union, built from its welded fluid F = union ∩ box
//! instead of from a second Boolean.
//!
//! Why: Manifold's two Booleans triangulate the interface and the box sides independently,
//! and where they round or collapse differently S's interface has nodes that F's lacks
//! (measured: paper-default N = 100 REVs seeds 6 and 8, one extra node and triangle each), so
//! a weld of the two could not give S the interface of F without breaking S's manifold.
//! Built from F, S shares F's interface by construction:
//! - S's interface is F's, reversed;
//! - on each min side, S's patch is the rest of the square: a constrained Delaunay
//!   triangulation (spade) of the square's corners and the boundary of F's patch there, with
//!   that boundary as constraints, keeping the triangles outside F's patch (parity, as for
//!   the exact engine's faces: [`crate::cdt::parity_faces`]);
//! - each max side's patch is the min side's, translated (F is already periodic, so every
//!   node of the min side has its partner there).
//!
//! Nodes are F's plus the box corners: no node moves, so S's volume is the box's minus F's
//! up to rounding, and every check still runs on the result.

use crate::assemble::RegionMesh;
use crate::cdt::parity_faces;
use crate::geom::P;
use crate::manifold_engine::RegionNodes;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::{BTreeSet, HashMap, HashSet};

/// Exact position key.
fn key(p: &P) -> [u64; 3] {
    p.map(f64::to_bits)
}

/// S from the welded fluid `f` of a box `[lo, hi]` (module doc). An error names the side
/// whose patch could not be built; the caller then keeps the Booleans' own pair.
pub fn solid_from_fluid(f: &RegionNodes, lo: P, hi: P) -> Result<RegionNodes, String> {
    let mut nodes = f.nodes.clone();
    let mut index: HashMap<[u64; 3], u32> = HashMap::with_capacity(nodes.len() + 8);
    for (k, p) in nodes.iter().enumerate() {
        index.entry(key(p)).or_insert(k as u32);
    }
    for c in 0..8 {
        let p: P = std::array::from_fn(|a| if c >> a & 1 == 0 { lo[a] } else { hi[a] });
        index.entry(key(&p)).or_insert_with(|| {
            nodes.push(p);
            (nodes.len() - 1) as u32
        });
    }
    let mut tris: Vec<(u8, [u32; 3])> = f
        .mesh
        .tris
        .iter()
        .filter(|(patch, _)| *patch == 0)
        .map(|(_, t)| (0, [t[0], t[2], t[1]]))
        .collect();
    for axis in 0..3 {
        let min_patch = 1 + 2 * axis as u8;
        let side = complement_side(f, &nodes, &index, axis, lo, hi)
            .map_err(|e| format!("solid side {}: {e}", ["x", "y", "z"][axis]))?;
        // The max side: translated, reversed (outward normal +axis).
        let partner = |v: u32| -> Result<u32, String> {
            let mut q = nodes[v as usize];
            q[axis] = hi[axis];
            index.get(&key(&q)).copied().ok_or_else(|| {
                format!(
                    "solid side {}: node {:?} has no periodic partner",
                    ["x", "y", "z"][axis],
                    nodes[v as usize]
                )
            })
        };
        let copy: Vec<[u32; 3]> = side
            .iter()
            .map(|t| Ok([partner(t[0])?, partner(t[2])?, partner(t[1])?]))
            .collect::<Result<_, String>>()?;
        tris.extend(side.into_iter().map(|t| (min_patch, t)));
        tris.extend(copy.into_iter().map(|t| (min_patch + 1, t)));
    }
    Ok(RegionNodes {
        nodes,
        mesh: RegionMesh { tris },
    })
}

/// S's triangles on the min side of `axis` (node ids into `nodes`, outward normal −axis).
fn complement_side(
    f: &RegionNodes,
    nodes: &[P],
    index: &HashMap<[u64; 3], u32>,
    axis: usize,
    lo: P,
    hi: P,
) -> Result<Vec<[u32; 3]>, String> {
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let min_patch = 1 + 2 * axis as u8;
    // Directed edges of F's patch; its boundary is the edges whose reverse is absent.
    let directed: HashSet<(u32, u32)> = f
        .mesh
        .tris
        .iter()
        .filter(|(p, _)| *p == min_patch)
        .flat_map(|(_, t)| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    let boundary: BTreeSet<(u32, u32)> = directed
        .iter()
        .filter(|(a, b)| !directed.contains(&(*b, *a)))
        .copied()
        .collect();
    let mut verts: BTreeSet<u32> = boundary.iter().flat_map(|&(a, b)| [a, b]).collect();
    for c in 0..4 {
        let mut p = lo;
        p[i] = if c & 1 == 0 { lo[i] } else { hi[i] };
        p[j] = if c & 2 == 0 { lo[j] } else { hi[j] };
        verts.insert(index[&key(&p)]);
    }
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut local: HashMap<u32, usize> = HashMap::with_capacity(verts.len());
    let ids: Vec<u32> = verts.into_iter().collect();
    for (k, &v) in ids.iter().enumerate() {
        let p = nodes[v as usize];
        if p[axis] != lo[axis] {
            return Err(format!("boundary node {p:?} is off the side plane"));
        }
        let h = cdt
            .insert(Point2::new(p[i], p[j]))
            .map_err(|e| format!("node {p:?} rejected: {e:?}"))?;
        if h.index() != k {
            return Err(format!(
                "nodes {p:?} and {:?} coincide",
                nodes[ids[h.index()] as usize]
            ));
        }
        local.insert(v, k);
    }
    for &(a, b) in &boundary {
        let (ha, hb) = (
            FixedVertexHandle::from_index(local[&a]),
            FixedVertexHandle::from_index(local[&b]),
        );
        if !cdt.can_add_constraint(ha, hb) {
            return Err(format!(
                "boundary edge {:?}–{:?} crosses another one",
                nodes[a as usize], nodes[b as usize]
            ));
        }
        cdt.add_constraint(ha, hb);
        if !cdt.exists_constraint(ha, hb) {
            return Err(format!(
                "boundary edge {:?}–{:?} passes through a node",
                nodes[a as usize], nodes[b as usize]
            ));
        }
    }
    // Chart counter-clockwise = normal +axis; the min side's outward normal is −axis.
    Ok(parity_faces(&cdt, false)
        .into_iter()
        .map(|(v, _)| [ids[v[0]], ids[v[2]], ids[v[1]]])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fluid that is one square hole through the x sides only (a prism x ∈ [0, 1], y, z ∈
    /// [0.25, 0.75] inside the unit box, its side patches on x = 0 and x = 1): S's x sides
    /// are the squares minus the hole, its y and z sides the whole squares, and S is closed.
    #[test]
    fn the_solid_is_the_rest_of_the_box() {
        let (a, b) = (0.25, 0.75);
        let mut nodes = Vec::new();
        for x in [0.0, 1.0] {
            for (y, z) in [(a, a), (b, a), (b, b), (a, b)] {
                nodes.push([x, y, z]);
            }
        }
        // Interface: the prism's four walls, outward from the fluid (towards ±y, ±z).
        let mut tris = Vec::new();
        for k in 0..4u32 {
            let (p, q) = (k, (k + 1) % 4);
            tris.push((0u8, [p, q + 4, p + 4]));
            tris.push((0u8, [p, q, q + 4]));
        }
        // Side patches: x = 0 with normal −x, x = 1 with normal +x.
        tris.push((1, [0, 2, 1]));
        tris.push((1, [0, 3, 2]));
        tris.push((2, [4, 5, 6]));
        tris.push((2, [4, 6, 7]));
        let f = RegionNodes {
            nodes,
            mesh: RegionMesh { tris },
        };
        let s = solid_from_fluid(&f, [0.0; 3], [1.0; 3]).unwrap();
        // Every edge used twice, in opposite directions.
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for (_, t) in &s.mesh.tris {
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *count.entry((u, v)).or_default() += 1;
                assert!(count[&(u, v)] == 1, "edge {u}-{v} twice in one direction");
            }
        }
        for &(u, v) in count.keys() {
            assert!(count.contains_key(&(v, u)), "edge {u}-{v} has no partner");
        }
        // Signed volume: the box minus the prism.
        let vol: f64 = s
            .mesh
            .tris
            .iter()
            .map(|(_, t)| {
                let [p, q, r] = t.map(|k| s.nodes[k as usize]);
                (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                    + p[2] * (q[0] * r[1] - q[1] * r[0]))
                    / 6.0
            })
            .sum();
        assert!((vol - (1.0 - 0.25)).abs() < 1e-12, "{vol}");
        // Sorted by patch, every patch present.
        assert!(s.mesh.tris.windows(2).all(|w| w[0].0 <= w[1].0));
        let patches: BTreeSet<u8> = s.mesh.tris.iter().map(|t| t.0).collect();
        assert_eq!(patches.len(), 7);
    }
}
