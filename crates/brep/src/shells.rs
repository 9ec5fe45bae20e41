//! Shells: connected components of a region's boundary (faces joined through shared edges),
//! each with its Euler–Poincaré figures.

use crate::{Face, Shell};
use std::collections::{BTreeSet, HashMap};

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
    let n = region.len();
    let mut parent: Vec<usize> = (0..n).collect();
    let mut first: HashMap<usize, usize> = HashMap::new();
    for (i, &(f, _)) in region.iter().enumerate() {
        for lp in &faces[f].loops {
            for &(e, _) in lp {
                match first.get(&e) {
                    Some(&j) => {
                        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                    None => {
                        first.insert(e, i);
                    }
                }
            }
        }
    }
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    let mut slot: HashMap<usize, usize> = HashMap::new();
    for i in 0..n {
        let r = find(&mut parent, i);
        let s = *slot.entry(r).or_insert_with(|| {
            groups.push((r, Vec::new()));
            groups.len() - 1
        });
        groups[s].1.push(i);
    }
    groups
        .into_iter()
        .map(|(_, fs)| {
            let mut vs = BTreeSet::new();
            let mut es = BTreeSet::new();
            let mut inner = 0usize;
            for &i in &fs {
                let f = &faces[region[i].0];
                inner += f.loops.len().saturating_sub(1);
                for lp in &f.loops {
                    for &(e, _) in lp {
                        es.insert(e);
                        vs.insert(edges[e].start);
                        vs.insert(edges[e].end);
                    }
                }
            }
            let euler = vs.len() as i64 - es.len() as i64 + fs.len() as i64 - inner as i64;
            Shell {
                counts: [vs.len(), es.len(), fs.len(), inner],
                euler,
                genus: (2 - euler) / 2,
                faces: fs,
            }
        })
        .collect()
}
