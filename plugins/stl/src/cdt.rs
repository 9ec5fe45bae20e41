//! Constrained Delaunay triangulation of a face in a 2D chart (spade), shared by the
//! spherical and the planar faces.
//!
//! The boundary nodes are inserted in order and the loops added as constraint edges; a node
//! that merges with another one, a constraint that crosses another or passes through a
//! node is an error (the face cannot be triangulated with the shared boundary). Triangles
//! inside the face are found by parity: the outer (infinite) face is outside, and crossing
//! a constraint edge flips inside/outside — the chart's pole is chosen outside the face, so
//! this holds for any number of loops. Refinement only inserts points strictly inside
//! triangles of the face or on their interior edges (a chart centroid, or the midpoint of an
//! edge that is not a constraint), so constraint edges are never split.

use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Why a face could not be set up: a message and the boundary chords (local node pairs)
/// involved, which the caller may refine (more points on those B-rep edges) and retry.
#[derive(Debug, Clone)]
pub(crate) struct CdtFail {
    /// What went wrong.
    pub message: String,
    /// Chords involved (empty: not fixable by refining edges).
    pub chords: Vec<[usize; 2]>,
}

impl CdtFail {
    pub fn msg(message: String) -> Self {
        Self {
            message,
            chords: Vec::new(),
        }
    }
}

fn o2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let k = |p: [f64; 2]| robust::Coord { x: p[0], y: p[1] };
    robust::orient2d(k(a), k(b), k(c))
}

/// Chords of `loops` that cross chord a–b (brute force; only called on failure).
fn crossing_chords(chart: &[[f64; 2]], loops: &[Vec<usize>], a: usize, b: usize) -> Vec<[usize; 2]> {
    let mut out = Vec::new();
    for lp in loops {
        for k in 0..lp.len() {
            let (c, d) = (lp[k], lp[(k + 1) % lp.len()]);
            if [a, b].contains(&c) || [a, b].contains(&d) {
                continue;
            }
            let (pa, pb, pc, pd) = (chart[a], chart[b], chart[c], chart[d]);
            let s1 = o2(pa, pb, pc) * o2(pa, pb, pd);
            let s2 = o2(pc, pd, pa) * o2(pc, pd, pb);
            if s1 <= 0.0 && s2 <= 0.0 {
                out.push([c, d]);
            }
        }
    }
    out
}

/// A face triangulation in a chart with 3D positions per vertex.
pub(crate) struct FaceCdt {
    cdt: ConstrainedDelaunayTriangulation<Point2<f64>>,
    /// 3D position (metres) per spade vertex index.
    pub pos: Vec<[f64; 3]>,
    /// Side bit set per spade vertex (boundary nodes only; 0 for Steiner points).
    pub sides: Vec<u8>,
    /// Number of boundary nodes (vertex indices below this are boundary nodes).
    pub n_boundary: usize,
}

impl FaceCdt {
    /// Insert the boundary nodes (`chart` and `pos` per local node) and the loops (cycles
    /// of local node indices) as constraints.
    pub fn new(
        chart: &[[f64; 2]],
        pos: Vec<[f64; 3]>,
        sides: Vec<u8>,
        loops: &[Vec<usize>],
    ) -> Result<Self, CdtFail> {
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        for (i, c) in chart.iter().enumerate() {
            let h = cdt.insert(Point2::new(c[0], c[1])).map_err(|e| {
                CdtFail::msg(format!(
                    "boundary node {i} has an invalid chart position {c:?}: {e:?}"
                ))
            })?;
            if h.index() != i {
                return Err(CdtFail::msg(format!(
                    "boundary nodes {} and {i} coincide in the chart (a sliver edge shorter than the chart resolution)",
                    h.index()
                )));
            }
        }
        for (li, lp) in loops.iter().enumerate() {
            if lp.len() < 3 {
                return Err(CdtFail::msg(format!("loop {li} has only {} nodes", lp.len())));
            }
            for k in 0..lp.len() {
                let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
                if a == b {
                    return Err(CdtFail::msg(format!("loop {li} repeats node {a}")));
                }
                let (ha, hb) = (FixedVertexHandle::from_index(a), FixedVertexHandle::from_index(b));
                if cdt.exists_constraint(ha, hb) {
                    continue;
                }
                if !cdt.can_add_constraint(ha, hb) {
                    let mut chords = vec![[a, b]];
                    chords.extend(crossing_chords(chart, loops, a, b));
                    return Err(CdtFail {
                        message: format!("loop {li}: boundary edge {a}-{b} crosses another boundary edge"),
                        chords,
                    });
                }
                cdt.add_constraint(ha, hb);
                if !cdt.exists_constraint(ha, hb) {
                    return Err(CdtFail {
                        message: format!(
                            "loop {li}: boundary edge {a}-{b} passes through another boundary node"
                        ),
                        chords: vec![[a, b]],
                    });
                }
            }
        }
        Ok(Self {
            cdt,
            pos,
            sides,
            n_boundary: chart.len(),
        })
    }

    /// Triangles inside the face, counter-clockwise in the chart (local vertex indices),
    /// with their chart positions.
    pub fn inner(&self) -> Vec<([usize; 3], [[f64; 2]; 3])> {
        parity_faces(&self.cdt, true)
    }

    /// Insert Steiner points `pts` (chart positions strictly inside the face, away from its
    /// boundary) before refinement; `lift` gives their 3D positions. A point that coincides
    /// with an existing vertex is skipped.
    pub fn seed(&mut self, pts: &[[f64; 2]], lift: impl Fn([f64; 2]) -> [f64; 3]) -> Result<(), String> {
        self.insert_points(pts, &lift, "seed point")
    }

    /// Insert `pts` (chart positions; `what` names them in errors), lifting the new ones to
    /// 3D; a point on an existing vertex is skipped, one that would split a constraint edge
    /// is an error. (Inserting with a nearby vertex as spade's location hint was tried: it
    /// changed a few triangles of an N = 4 000 REV, so the walk stays spade's default.)
    fn insert_points(
        &mut self,
        pts: &[[f64; 2]],
        lift: &impl Fn([f64; 2]) -> [f64; 3],
        what: &str,
    ) -> Result<(), String> {
        let nc = self.cdt.num_constraints();
        for &q in pts {
            let before = self.cdt.num_vertices();
            let h = self
                .cdt
                .insert(Point2::new(q[0], q[1]))
                .map_err(|e| format!("{what} {q:?} rejected: {e:?}"))?;
            if self.cdt.num_vertices() == before || h.index() != self.pos.len() {
                continue; // coincides with an existing node: nothing new
            }
            self.pos.push(lift(q));
            self.sides.push(0);
        }
        if self.cdt.num_constraints() != nc {
            return Err(format!("a {what} split a boundary edge"));
        }
        Ok(())
    }

    /// Where a bad triangle (local ids, chart vertices) is split: the chart midpoint of its
    /// longest edge unless that edge is a constraint (a boundary chord, which must not be
    /// split), else its chart centroid. Why the midpoint: the lattice's triangles that are
    /// just over the tolerance are split into four well-shaped ones instead of three
    /// slivers around a centroid, which the refinement then split again (measured, N = 400
    /// REV at the default tolerance: 525 534 → 494 838 fluid triangles, −5.8 %; with a
    /// lattice factor of 0.75–1.0 the counts were 507 k–645 k, so 0.85 stays).
    fn split_point(&self, ids: [usize; 3], c: &[[f64; 2]; 3]) -> [f64; 2] {
        let l2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        let mut k = 0;
        for m in 1..3 {
            if l2(c[m], c[(m + 1) % 3]) > l2(c[k], c[(k + 1) % 3]) {
                k = m;
            }
        }
        let (a, b) = (ids[k], ids[(k + 1) % 3]);
        let edge = self
            .cdt
            .get_edge_from_neighbors(FixedVertexHandle::from_index(a), FixedVertexHandle::from_index(b));
        match edge {
            Some(e) if !self.cdt.is_constraint_edge(e.fix().as_undirected()) => {
                let (p, q) = (c[k], c[(k + 1) % 3]);
                [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0]
            }
            _ => [
                (c[0][0] + c[1][0] + c[2][0]) / 3.0,
                (c[0][1] + c[1][1] + c[2][1]) / 3.0,
            ],
        }
    }

    /// Refine: while a triangle is `bad` (given its 3D vertices, their side bits and its
    /// chart vertices, counter-clockwise), insert its [`Self::split_point`] (lifted to 3D
    /// by `lift`). At most `max_passes` passes and `max_points` Steiner points; returns the
    /// number of bad triangles left.
    ///
    /// `bad` must depend on the triangle alone. Then a pass tests only the triangles made
    /// since the last one: every triangle that an insertion creates has the inserted vertex
    /// as a corner (the point splits its triangle or edge, and each Delaunay flip makes two
    /// triangles on it), so a triangle whose corners are all older than the last pass's test
    /// was tested then and found good — unless it was bad and survived (its split point
    /// coincided with a vertex), which is why those are re-tested. Same triangles, same
    /// order, same points as testing every triangle every pass; the predicates (`off_plane`
    /// above all) were most of the tessellation time.
    pub fn refine(
        &mut self,
        bad: impl Fn(&[[f64; 3]; 3], [u8; 3], &[[f64; 2]; 3]) -> bool,
        lift: impl Fn([f64; 2]) -> [f64; 3],
        max_passes: usize,
        max_points: usize,
    ) -> Result<usize, String> {
        let key = |mut ids: [usize; 3]| {
            ids.sort_unstable();
            ids
        };
        let mut left = 0;
        // Vertices below `tested` existed at the last pass's test.
        let mut tested = 0;
        let mut still_bad: std::collections::HashSet<[usize; 3]> = Default::default();
        for _ in 0..max_passes {
            let mut todo = Vec::new();
            let mut bad_now = std::collections::HashSet::new();
            for (ids, c) in self.inner() {
                if ids.iter().all(|&v| v < tested) && !still_bad.contains(&key(ids)) {
                    continue;
                }
                let p = [self.pos[ids[0]], self.pos[ids[1]], self.pos[ids[2]]];
                let s = [self.sides[ids[0]], self.sides[ids[1]], self.sides[ids[2]]];
                if bad(&p, s, &c) {
                    todo.push(self.split_point(ids, &c));
                    bad_now.insert(key(ids));
                }
            }
            left = todo.len();
            if todo.is_empty() {
                return Ok(0);
            }
            if self.pos.len() + todo.len() > max_points {
                return Ok(left);
            }
            tested = self.pos.len();
            still_bad = bad_now;
            self.insert_points(&todo, &lift, "Steiner point")?;
        }
        Ok(left)
    }
}

/// The triangles of `cdt` on one side of its constraints, counter-clockwise in the chart
/// (vertex indices), with their chart positions: by parity, a triangle on the convex hull is
/// inside when its hull edge is a constraint and outside otherwise, and crossing a constraint
/// flips inside and outside. `inside` picks which set.
pub(crate) fn parity_faces(
    cdt: &ConstrainedDelaunayTriangulation<Point2<f64>>,
    inside: bool,
) -> Vec<([usize; 3], [[f64; 2]; 3])> {
    let nf = cdt.num_all_faces();
    let mut state = vec![0u8; nf]; // 0 unknown, 1 outside, 2 inside
    let mut stack = Vec::new();
    for e in cdt.convex_hull() {
        let inner = if e.face().is_outer() {
            e.rev().face()
        } else {
            e.face()
        };
        if let Some(f) = inner.as_inner() {
            let s = if cdt.is_constraint_edge(e.fix().as_undirected()) {
                2
            } else {
                1
            };
            if state[f.fix().index()] == 0 {
                state[f.fix().index()] = s;
                stack.push(f.fix());
            }
        }
    }
    while let Some(f) = stack.pop() {
        let s = state[f.index()];
        for e in cdt.face(f).adjacent_edges() {
            let Some(nb) = e.rev().face().as_inner() else {
                continue;
            };
            let ni = nb.fix().index();
            if state[ni] != 0 {
                continue;
            }
            let flip = cdt.is_constraint_edge(e.fix().as_undirected());
            state[ni] = if flip { 3 - s } else { s };
            stack.push(nb.fix());
        }
    }
    cdt.inner_faces()
        .filter(|f| state[f.fix().index()] == if inside { 2 } else { 1 })
        .map(|f| {
            let v = f.vertices();
            let ids = [v[0].fix().index(), v[1].fix().index(), v[2].fix().index()];
            let pts = [
                [v[0].position().x, v[0].position().y],
                [v[1].position().x, v[1].position().y],
                [v[2].position().x, v[2].position().y],
            ];
            (ids, pts)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Square with a square hole, refined by area and edge length: the incremental passes
    /// give the same vertices and triangles as testing every triangle every pass.
    #[test]
    fn incremental_refinement_equals_testing_every_triangle() {
        let chart = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.4, 0.4],
            [0.4, 0.6],
            [0.6, 0.6],
            [0.6, 0.4],
        ];
        let pos: Vec<[f64; 3]> = chart.iter().map(|c| [c[0], c[1], 0.0]).collect();
        let loops = vec![vec![0, 1, 2, 3], vec![4, 5, 6, 7]];
        let area = |c: &[[f64; 2]; 3]| {
            0.5 * ((c[1][0] - c[0][0]) * (c[2][1] - c[0][1]) - (c[1][1] - c[0][1]) * (c[2][0] - c[0][0]))
        };
        // Finer near the hole's corner (0.4, 0.4): many passes.
        let bad = |_: &[[f64; 3]; 3], _: [u8; 3], c: &[[f64; 2]; 3]| {
            let m = [
                (c[0][0] + c[1][0] + c[2][0]) / 3.0,
                (c[0][1] + c[1][1] + c[2][1]) / 3.0,
            ];
            let d = ((m[0] - 0.4).powi(2) + (m[1] - 0.4).powi(2)).sqrt();
            area(c) > 2e-4 * (0.05 + d)
        };
        let lift = |z: [f64; 2]| [z[0], z[1], 0.0];
        let mut fast = FaceCdt::new(&chart, pos.clone(), vec![0; 8], &loops).unwrap();
        assert_eq!(fast.refine(bad, lift, 60, 100_000).unwrap(), 0);
        // Reference: every triangle tested on every pass.
        let mut full = FaceCdt::new(&chart, pos, vec![0; 8], &loops).unwrap();
        let mut passes = 0;
        loop {
            let todo: Vec<[f64; 2]> = full
                .inner()
                .into_iter()
                .filter(|(ids, c)| bad(&[full.pos[ids[0]], full.pos[ids[1]], full.pos[ids[2]]], [0; 3], c))
                .map(|(ids, c)| full.split_point(ids, &c))
                .collect();
            if todo.is_empty() {
                break;
            }
            full.insert_points(&todo, &lift, "test point").unwrap();
            passes += 1;
        }
        assert!(passes >= 5, "{passes} passes: the test should exercise several");
        assert!(full.pos.len() > 500, "{} vertices", full.pos.len());
        let bits = |f: &FaceCdt| f.pos.iter().map(|p| p.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&fast), bits(&full));
        let tris = |f: &FaceCdt| f.inner().into_iter().map(|(ids, _)| ids).collect::<Vec<_>>();
        assert_eq!(tris(&fast), tris(&full));
    }
}
