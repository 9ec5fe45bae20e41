//! The triangulation of one face: boundary nodes by global id, Steiner points, triangles.

use crate::discretise::Discretised;
use foamexport_brep::Face;
use rustc_hash::FxHashMap;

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

/// The face's loops as cycles of local node ids, with the local → global table and, per
/// loop, the B-rep edge of each chord (chord k of a loop runs from its node k to node k+1).
pub(crate) fn face_loops(face: &Face, d: &Discretised) -> (Vec<u32>, Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let mut local: FxHashMap<u32, usize> = FxHashMap::default();
    let mut global = Vec::new();
    let mut loops = Vec::with_capacity(face.loops.len());
    let mut chord_edges = Vec::with_capacity(face.loops.len());
    for lp in &face.loops {
        let mut cyc = Vec::new();
        let mut edges = Vec::new();
        for &(e, fw) in lp {
            let ids = &d.edge_nodes[e];
            let n = ids.len();
            for k in 0..n - 1 {
                let g = if fw { ids[k] } else { ids[n - 1 - k] };
                let l = *local.entry(g).or_insert_with(|| {
                    global.push(g);
                    global.len() - 1
                });
                cyc.push(l);
                edges.push(e);
            }
            // The chord's far node is the next chord's near node (or the loop's first): it
            // gets its local id there, in the same order as when both ends are numbered here.
        }
        loops.push(cyc);
        chord_edges.push(edges);
    }
    (global, loops, chord_edges)
}

/// The B-rep edge of the last chord of `loops` between local nodes `a` and `b` (either
/// direction); `chord_edges` as [`face_loops`] gives them.
fn chord_edge(loops: &[Vec<usize>], chord_edges: &[Vec<usize>], a: usize, b: usize) -> Option<usize> {
    let mut found = None;
    for (lp, edges) in loops.iter().zip(chord_edges) {
        for k in 0..lp.len() {
            let (l, m) = (lp[k], lp[(k + 1) % lp.len()]);
            if (l, m) == (a, b) || (m, l) == (a, b) {
                found = Some(edges[k]);
            }
        }
    }
    found
}

/// Turn a CDT set-up failure into a [`FaceFail`] naming the edges of the chords involved.
pub(crate) fn fail(f: crate::cdt::CdtFail, loops: &[Vec<usize>], chord_edges: &[Vec<usize>]) -> FaceFail {
    let mut edges: Vec<usize> = f
        .chords
        .iter()
        .filter_map(|c| chord_edge(loops, chord_edges, c[0], c[1]))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    FaceFail {
        message: f.message,
        edges,
    }
}
