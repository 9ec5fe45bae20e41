//! `stl-periodic` (per file): for each axis, the nodes on the min and max box planes have
//! the same two other coordinates to the last bit, and so do the side triangles.

use super::{outcome, StlMesh};
use crate::geom::P;
use foamexport_api::CheckOutcome;
use std::collections::BTreeMap;
use std::path::Path;

/// `stl-periodic` for one file against the box planes `lo`, `hi`.
pub fn periodic_outcome(file: &Path, m: &StlMesh, lo: P, hi: P) -> CheckOutcome {
    let mut fig = BTreeMap::new();
    let mut msgs = Vec::new();
    let mut passed = true;
    // Per axis and side (min, max): the nodes and the triangles in that plane, keyed by
    // their two other coordinates' bits. One pass over the nodes, one over the triangles.
    type Key = (u64, u64);
    let key = |p: &P, axis: usize| (p[(axis + 1) % 3].to_bits(), p[(axis + 2) % 3].to_bits());
    let mut on: [[Vec<Key>; 2]; 3] = Default::default();
    let mut tris: [[Vec<[Key; 3]>; 2]; 3] = Default::default();
    for p in &m.verts {
        for axis in 0..3 {
            if p[axis] == lo[axis] {
                on[axis][0].push(key(p, axis));
            } else if p[axis] == hi[axis] {
                on[axis][1].push(key(p, axis));
            }
        }
    }
    for t in &m.tris {
        let v = [
            m.verts[t[0] as usize],
            m.verts[t[1] as usize],
            m.verts[t[2] as usize],
        ];
        for axis in 0..3 {
            for (s, plane) in [lo[axis], hi[axis]].into_iter().enumerate() {
                if v.iter().all(|p| p[axis] == plane) {
                    let mut k = [key(&v[0], axis), key(&v[1], axis), key(&v[2], axis)];
                    k.sort_unstable();
                    tris[axis][s].push(k);
                }
            }
        }
    }
    for axis in 0..3 {
        let (on, tris) = (&mut on[axis], &mut tris[axis]);
        for s in 0..2 {
            on[s].sort_unstable();
            tris[s].sort_unstable();
        }
        let name = ["x", "y", "z"][axis];
        fig.insert(format!("{name}_side_nodes"), on[0].len() as f64);
        fig.insert(format!("{name}_side_triangles"), tris[0].len() as f64);
        if on[0] != on[1] || tris[0] != tris[1] {
            passed = false;
            msgs.push(format!(
                "{name}: min side {} nodes / {} triangles, max side {} / {} (not congruent)",
                on[0].len(),
                tris[0].len(),
                on[1].len(),
                tris[1].len()
            ));
        }
    }
    let message = if passed {
        "opposite box sides congruent: node and triangle sets identical after translation".into()
    } else {
        msgs.join("; ")
    };
    outcome("stl-periodic", file, passed, fig, message)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The golden pair passes; a node of a max-side triangle moved within its plane, or a
    /// min-side triangle removed, fails and names that axis.
    #[test]
    fn sides_must_be_translated_copies() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/stl");
        let m = super::super::read_stl(&dir.join("small_solid.stl")).unwrap();
        let (lo, hi) = super::super::bbox(&m.verts);
        let f = Path::new("x.stl");
        assert!(periodic_outcome(f, &m, lo, hi).passed);
        for axis in 0..3 {
            let in_plane =
                |m: &StlMesh, t: usize, c: f64| m.tris[t].iter().all(|&v| m.verts[v as usize][axis] == c);
            let t_max = (0..m.tris.len()).find(|&t| in_plane(&m, t, hi[axis])).unwrap();
            let mut moved = m.clone();
            let v = moved.tris[t_max][0] as usize;
            let o = (axis + 1) % 3;
            moved.verts[v][o] += 1e-9 * (hi[o] - lo[o]);
            let t_min = (0..m.tris.len()).find(|&t| in_plane(&m, t, lo[axis])).unwrap();
            let mut removed = m.clone();
            removed.tris.remove(t_min);
            for broken in [moved, removed] {
                let out = periodic_outcome(f, &broken, lo, hi);
                assert!(!out.passed);
                let name = ["x", "y", "z"][axis];
                assert!(out.message.starts_with(&format!("{name}:")), "{}", out.message);
            }
        }
    }
}
