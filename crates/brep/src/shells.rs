//! Shells: connected components of a region's boundary (faces joined through shared edges),
//! each with its Euler–Poincaré figures.

use crate::{Face, Shell};

fn find(p: &mut [usize], mut x: usize) -> usize {
    while p[x] != x {
        p[x] = p[p[x]];
        x = p[x];
    }
    x
}

/// Shells of the region made of `region` (face id, orientation), in the order of their first
/// face.
pub(crate) fn shells(faces: &[Face], edges: &[crate::Edge], region: &[(usize, bool)]) -> Vec<Shell> {
    const NONE: usize = usize::MAX;
    let n = region.len();
    let mut parent: Vec<usize> = (0..n).collect();
    // First region face (index into `region`) using each edge.
    let mut first: Vec<usize> = vec![NONE; edges.len()];
    for (i, &(f, _)) in region.iter().enumerate() {
        for lp in &faces[f].loops {
            for &(e, _) in lp {
                let j = first[e];
                if j == NONE {
                    first[e] = i;
                } else {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    if a != b {
                        parent[a.max(b)] = a.min(b);
                    }
                }
            }
        }
    }
    drop(first);
    // Groups in the order of their first face (roots are the smallest member, but the slot
    // order is what matters: first appearance while scanning faces in order).
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot: Vec<usize> = vec![NONE; n];
    for i in 0..n {
        let r = find(&mut parent, i);
        if slot[r] == NONE {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    // Distinct vertices / edges per shell by stamping with the shell index.
    let mut vstamp: Vec<usize> = vec![NONE; edges.iter().map(|e| e.start.max(e.end) + 1).max().unwrap_or(0)];
    let mut estamp: Vec<usize> = vec![NONE; edges.len()];
    groups
        .into_iter()
        .enumerate()
        .map(|(s, fs)| {
            let (mut nv, mut ne) = (0usize, 0usize);
            let mut inner = 0usize;
            for &i in &fs {
                let f = &faces[region[i].0];
                inner += f.loops.len().saturating_sub(1);
                for lp in &f.loops {
                    for &(e, _) in lp {
                        if estamp[e] != s {
                            estamp[e] = s;
                            ne += 1;
                        }
                        for v in [edges[e].start, edges[e].end] {
                            if vstamp[v] != s {
                                vstamp[v] = s;
                                nv += 1;
                            }
                        }
                    }
                }
            }
            let euler = nv as i64 - ne as i64 + fs.len() as i64 - inner as i64;
            Shell {
                counts: [nv, ne, fs.len(), inner],
                euler,
                genus: (2 - euler) / 2,
                faces: fs,
            }
        })
        .collect()
}
