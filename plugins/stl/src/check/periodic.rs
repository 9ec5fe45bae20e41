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
    for axis in 0..3 {
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let key = |p: &P| (p[i].to_bits(), p[j].to_bits());
        let mut on = [Vec::new(), Vec::new()];
        for p in &m.verts {
            if p[axis] == lo[axis] {
                on[0].push(key(p));
            } else if p[axis] == hi[axis] {
                on[1].push(key(p));
            }
        }
        let mut tris = [Vec::new(), Vec::new()];
        for t in &m.tris {
            let v = [
                m.verts[t[0] as usize],
                m.verts[t[1] as usize],
                m.verts[t[2] as usize],
            ];
            for (s, plane) in [lo[axis], hi[axis]].into_iter().enumerate() {
                if v.iter().all(|p| p[axis] == plane) {
                    let mut k = [key(&v[0]), key(&v[1]), key(&v[2])];
                    k.sort_unstable();
                    tris[s].push(k);
                }
            }
        }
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
