//! The triangulation of one face: boundary nodes by global id, Steiner points, triangles.

use crate::discretise::Discretised;
use foamexport_brep::Face;
use std::collections::HashMap;

/// Mesh of one face in the face's stored orientation (spheres: normal away from the
/// centre; planes: the box's outward normal).
#[derive(Debug, Clone, Default)]
pub(crate) struct FaceMesh {
    /// Global node ids of local nodes `0..boundary.len()`.
    pub boundary: Vec<u32>,
    /// Positions (metres) of the Steiner points, local ids `boundary.len()..`.
    pub interior: Vec<[f64; 3]>,
    /// Triangles in local ids.
    pub tris: Vec<[u32; 3]>,
}

/// Why a face failed: a message, and the B-rep edges whose refinement may fix it.
#[derive(Debug, Clone)]
pub(crate) struct FaceFail {
    /// What went wrong.
    pub message: String,
    /// Edges to refine (empty: not fixable that way).
    pub edges: Vec<usize>,
}

impl From<String> for FaceFail {
    fn from(message: String) -> Self {
        Self {
            message,
            edges: Vec::new(),
        }
    }
}

/// The face's loops as cycles of local node ids, with the local → global table and the
/// B-rep edge of each chord (keyed by local node pair, both orders).
#[allow(clippy::type_complexity)]
pub(crate) fn face_loops(
    face: &Face,
    d: &Discretised,
) -> (Vec<u32>, Vec<Vec<usize>>, HashMap<(usize, usize), usize>) {
    let mut chord_edge = HashMap::new();
    let mut local: HashMap<u32, usize> = HashMap::new();
    let mut global = Vec::new();
    let mut loops = Vec::with_capacity(face.loops.len());
    for lp in &face.loops {
        let mut cyc = Vec::new();
        for &(e, fw) in lp {
            let ids = &d.edge_nodes[e];
            let n = ids.len();
            let mut lid = |g: u32| {
                *local.entry(g).or_insert_with(|| {
                    global.push(g);
                    global.len() - 1
                })
            };
            for k in 0..n - 1 {
                let (g, h) = if fw {
                    (ids[k], ids[k + 1])
                } else {
                    (ids[n - 1 - k], ids[n - 2 - k])
                };
                let (l, m) = (lid(g), lid(h));
                chord_edge.insert((l, m), e);
                chord_edge.insert((m, l), e);
                cyc.push(l);
            }
        }
        loops.push(cyc);
    }
    (global, loops, chord_edge)
}

/// Turn a CDT set-up failure into a [`FaceFail`] naming the edges of the chords involved.
pub(crate) fn fail(f: crate::cdt::CdtFail, chord_edge: &HashMap<(usize, usize), usize>) -> FaceFail {
    let mut edges: Vec<usize> = f
        .chords
        .iter()
        .filter_map(|c| chord_edge.get(&(c[0], c[1])).copied())
        .collect();
    edges.sort_unstable();
    edges.dedup();
    FaceFail {
        message: f.message,
        edges,
    }
}
