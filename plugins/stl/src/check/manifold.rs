//! `stl-manifold` (per file): every edge in exactly two triangles with opposite directions,
//! every vertex fan a single disk (no bow-tie vertices), no degenerate (repeated vertex or
//! |cross| ≤ 1e-14·l²) or duplicate triangles, no self-intersection (see
//! [`super::intersect`]), volume > 0. Figures: triangles, vertices, shells, Euler
//! characteristic, genus, minimum angle, volume, area.
//!
//! Vertex ids are dense, so grouping by vertex is a counting sort (linear): the fast path
//! (`fans`) walks each vertex's group as it is; the defect count (`defects`) also sorts
//! each small group, which gives exactly the vectors of a global sort.

use super::{bbox, outcome, StlMesh};
use crate::geom::{cross, dot, min_angle, norm, sub, P};
use foamexport_api::CheckOutcome;
use std::collections::BTreeMap;
use std::path::Path;

/// Figures of one closed surface.
#[derive(Debug, Clone, Default)]
pub struct Figures {
    /// Counts.
    pub triangles: usize,
    /// Distinct vertices.
    pub vertices: usize,
    /// Undirected edges.
    pub edges: usize,
    /// Edges not used exactly twice.
    pub bad_edges: usize,
    /// Edges used twice in the same direction.
    pub misoriented_edges: usize,
    /// Vertices whose fan is not one disk.
    pub bowtie_vertices: usize,
    /// Degenerate triangles.
    pub degenerate: usize,
    /// Duplicate triangles.
    pub duplicates: usize,
    /// Proper edge–triangle crossings.
    pub self_intersections: usize,
    /// Connected components.
    pub shells: usize,
    /// V − E + F.
    pub euler: i64,
    /// Total genus Σ (2 − χᵢ)/2.
    pub genus: i64,
    /// Smallest angle, degrees.
    pub min_angle_deg: f64,
    /// Enclosed volume (file units³), divergence theorem.
    pub volume: f64,
    /// Area (file units²).
    pub area: f64,
}

fn find(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        p[x as usize] = p[p[x as usize] as usize];
        x = p[x as usize];
    }
    x
}

/// `items` bucketed by `key` (< `nkeys`), in input order within a bucket (a counting sort).
/// Returns the items and the bucket starts.
fn bucket<T: Copy + Default>(
    items: impl Iterator<Item = T> + Clone,
    key: impl Fn(&T) -> u32,
    nkeys: usize,
) -> (Vec<T>, Vec<u32>) {
    let mut start = vec![0u32; nkeys + 1];
    let mut n = 0usize;
    for x in items.clone() {
        start[key(&x) as usize + 1] += 1;
        n += 1;
    }
    for k in 0..nkeys {
        start[k + 1] += start[k];
    }
    let mut fill: Vec<u32> = start[..nkeys].to_vec();
    let mut out = vec![T::default(); n];
    for x in items {
        let k = key(&x) as usize;
        out[fill[k] as usize] = x;
        fill[k] += 1;
    }
    (out, start)
}

/// `items` sorted: bucketed by `key` (< `nkeys`), then each bucket sorted. Equal to a global
/// `sort_unstable` when the order is by `key` first. Returns the items and the bucket starts.
fn bucket_sort<T: Ord + Copy + Default>(
    items: impl Iterator<Item = T> + Clone,
    key: impl Fn(&T) -> u32,
    nkeys: usize,
) -> (Vec<T>, Vec<u32>) {
    let (mut out, start) = bucket(items, key, nkeys);
    for k in 0..nkeys {
        let g = &mut out[start[k] as usize..start[k + 1] as usize];
        if g.len() > 1 {
            g.sort_unstable();
        }
    }
    (out, start)
}

/// Topology and geometry figures of `m` (with the self-intersection count when asked).
///
/// One counting sort of the corners by vertex decides a closed oriented manifold (`fans`); only a
/// mesh that is not one gets its defects counted by the three sorts of `defects`.
pub fn figures(m: &StlMesh, self_intersection: bool) -> Figures {
    let mut f = counts(m);
    geometry(m, &mut f);
    if !fans(m, &mut f) {
        defects(m, &mut f);
    }
    if self_intersection {
        f.self_intersections = super::intersect::self_intersections(m);
    }
    f
}

/// The figures before any pass: the counts of `m`, the minimum angle at its upper bound.
fn counts(m: &StlMesh) -> Figures {
    Figures {
        triangles: m.tris.len(),
        vertices: m.verts.len(),
        min_angle_deg: 180.0,
        ..Default::default()
    }
}

/// Volume, area, degenerate triangles and the minimum angle.
fn geometry(m: &StlMesh, f: &mut Figures) {
    let pos = |i: u32| m.verts[i as usize];
    // Reference point for volumes: the bounding-box centre (better conditioning).
    let (lo, hi) = bbox(&m.verts);
    let o = [
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (lo[2] + hi[2]) / 2.0,
    ];
    let mut vol = 0.0;
    for t in &m.tris {
        let (a, b, c) = (pos(t[0]), pos(t[1]), pos(t[2]));
        let (ra, rb, rc) = (sub(a, o), sub(b, o), sub(c, o));
        vol += dot(ra, cross(rb, rc)) / 6.0;
        let n = cross(sub(b, a), sub(c, a));
        let l2 = |p: P, q: P| dot(sub(p, q), sub(p, q));
        let longest2 = l2(a, b).max(l2(b, c)).max(l2(c, a));
        let nn = norm(n);
        f.area += nn / 2.0;
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || nn <= 1e-14 * longest2 {
            f.degenerate += 1;
        } else {
            f.min_angle_deg = f.min_angle_deg.min(min_angle(&[a, b, c]).to_degrees());
        }
    }
    f.volume = vol;
}

/// The fast path of the topology figures, for a closed oriented manifold; `false` (and `f`'s
/// topology untouched) when `m` is not one.
///
/// The corners `(v, p, q, t)` of the triangles, grouped by vertex: at each vertex, the
/// seconds `p` are the heads of its outgoing half-edges and the thirds `q` the tails of its
/// incoming ones. When at every vertex the seconds are distinct and the link p → q is a
/// single cycle through all of them (the fan is one disk), the thirds are a permutation of
/// the seconds, so each half-edge v → p occurs once and its twin p → v once: every edge is
/// in exactly two triangles with opposite directions, the manifold condition that
/// [`defects`] counts the violations of. A duplicate triangle of such a mesh can only be the other
/// half of a two-triangle shell (all three of its edges are used twice already), so the
/// duplicates are those shells.
fn fans(m: &StlMesh, f: &mut Figures) -> bool {
    let nv = m.verts.len();
    let corners = m
        .tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3], t[(k + 2) % 3])));
    let (corners, start) = bucket(corners, |c| c.0, nv);
    // Shells by vertex: each edge v → p (v < p) joins its ends, and a triangle's shell is its
    // first vertex's. Vertices number half the triangles, and an edge's ends lie close in
    // the numbering: a smaller, more local union–find than one over triangles.
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    for v in 0..nv {
        let g = &corners[start[v] as usize..start[v + 1] as usize];
        if g.is_empty() {
            continue;
        }
        // Walk the fan from g[0], each step to the first corner whose second is this one's
        // third: g.len() steps must return to g[0] and not before. The corners visited are
        // then distinct (a repeat before the return would cycle without g[0]), so all of them
        // are visited; a repeated second could not be (its later corner is never the first
        // match): the seconds are distinct and the link is one cycle.
        let mut at = 0;
        for step in 1..=g.len() {
            let Some(next) = g.iter().position(|c| c.1 == g[at].2) else {
                return false;
            };
            if (next == 0) != (step == g.len()) {
                return false;
            }
            at = next;
        }
        for c in g.iter().filter(|c| c.1 as usize > v) {
            let (x, y) = (find(&mut parent, v as u32), find(&mut parent, c.1));
            if x != y {
                parent[x.max(y) as usize] = x.min(y);
            }
        }
    }
    let mut comp_v = vec![0usize; nv];
    let mut comp_f = vec![0usize; nv];
    for t in &m.tris {
        let r = find(&mut parent, t[0]);
        comp_f[r as usize] += 1;
    }
    for v in 0..nv {
        if start[v] < start[v + 1] {
            let r = find(&mut parent, v as u32);
            comp_v[r as usize] += 1;
        }
    }
    f.edges = corners.len() / 2;
    for (nvc, &nf) in comp_v.iter().zip(&comp_f) {
        if nf == 0 {
            continue;
        }
        f.shells += 1;
        f.duplicates += usize::from(nf == 2);
        let chi = *nvc as i64 - (3 * nf / 2) as i64 + nf as i64;
        f.euler += chi;
        f.genus += (2 - chi) / 2;
    }
    true
}

/// The topology figures with every defect counted: three sorts (triangles, half-edges,
/// corners). For meshes that [`fans`] refuses, and the reference it is tested against.
fn defects(m: &StlMesh, f: &mut Figures) {
    let nv = m.verts.len();
    // Duplicates.
    let canon = m.tris.iter().map(|t| {
        let mut s = *t;
        s.sort_unstable();
        s
    });
    let (canon, _) = bucket_sort(canon, |s| s[0], nv);
    f.duplicates = canon.windows(2).filter(|w| w[0] == w[1]).count();
    drop(canon);
    // Edges: (lo, hi, forward, triangle).
    let half = m.tris.iter().enumerate().flat_map(|(ti, t)| {
        (0..3).map(move |k| {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            (a.min(b), a.max(b), a < b, ti as u32)
        })
    });
    let (he, _) = bucket_sort(half, |h| h.0, nv);
    let mut parent: Vec<u32> = (0..m.tris.len() as u32).collect();
    let mut i = 0;
    while i < he.len() {
        let mut j = i;
        while j < he.len() && he[j].0 == he[i].0 && he[j].1 == he[i].1 {
            j += 1;
        }
        f.edges += 1;
        if j - i != 2 {
            f.bad_edges += 1;
        } else if he[i].2 == he[i + 1].2 {
            f.misoriented_edges += 1;
        }
        for k in i + 1..j {
            let (x, y) = (find(&mut parent, he[i].3), find(&mut parent, he[k].3));
            if x != y {
                parent[x as usize] = y;
            }
        }
        i = j;
    }
    drop(he);
    // Fans: per vertex, link p → q for each corner (v, p, q); one cycle = one disk. The
    // triangle rides along (last key) for the vertex counts of the shells.
    let corners = m
        .tris
        .iter()
        .enumerate()
        .flat_map(|(ti, t)| (0..3).map(move |k| (t[k], t[(k + 1) % 3], t[(k + 2) % 3], ti as u32)));
    let (corners, start) = bucket_sort(corners, |c| c.0, nv);
    // Shells: per component (root) its vertices and triangles; every triangle has three
    // half-edges, so a component's half-edge count is 3 × its triangles.
    let root: Vec<u32> = (0..m.tris.len() as u32).map(|t| find(&mut parent, t)).collect();
    let mut comp_v = vec![0usize; m.tris.len()];
    let mut comp_f = vec![0usize; m.tris.len()];
    for &r in &root {
        comp_f[r as usize] += 1;
    }
    let mut roots: Vec<u32> = Vec::new();
    for v in 0..nv {
        let g = &corners[start[v] as usize..start[v + 1] as usize];
        if g.is_empty() {
            continue;
        }
        let mut seen = 1;
        let mut cur = g[0].2;
        let mut ok = true;
        while cur != g[0].1 {
            match g.iter().find(|c| c.1 == cur) {
                Some(c) => {
                    cur = c.2;
                    seen += 1;
                    if seen > g.len() {
                        ok = false;
                        break;
                    }
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if !ok || seen != g.len() {
            f.bowtie_vertices += 1;
        }
        roots.clear();
        roots.extend(g.iter().map(|c| root[c.3 as usize]));
        roots.sort_unstable();
        roots.dedup();
        for &r in &roots {
            comp_v[r as usize] += 1;
        }
    }
    for (nvc, &nf) in comp_v.iter().zip(&comp_f) {
        if nf == 0 {
            continue;
        }
        f.shells += 1;
        let chi = *nvc as i64 - (3 * nf / 2) as i64 + nf as i64;
        f.euler += chi;
        f.genus += (2 - chi) / 2;
    }
}

/// `stl-manifold` outcome for one file.
pub fn manifold_outcome(file: &Path, f: &Figures) -> CheckOutcome {
    let passed = f.triangles > 0
        && f.bad_edges == 0
        && f.misoriented_edges == 0
        && f.bowtie_vertices == 0
        && f.degenerate == 0
        && f.duplicates == 0
        && f.self_intersections == 0
        && f.volume > 0.0;
    let mut fig = BTreeMap::new();
    for (k, v) in [
        ("triangles", f.triangles as f64),
        ("vertices", f.vertices as f64),
        ("edges", f.edges as f64),
        ("bad_edges", f.bad_edges as f64),
        ("misoriented_edges", f.misoriented_edges as f64),
        ("bowtie_vertices", f.bowtie_vertices as f64),
        ("degenerate", f.degenerate as f64),
        ("duplicates", f.duplicates as f64),
        ("self_intersections", f.self_intersections as f64),
        ("shells", f.shells as f64),
        ("euler", f.euler as f64),
        ("genus", f.genus as f64),
        ("min_angle_deg", f.min_angle_deg),
        ("volume", f.volume),
        ("area", f.area),
    ] {
        fig.insert(k.to_string(), v);
    }
    let message = format!(
        "{} triangles, {} vertices, {} shells, genus {}, min angle {:.3}°: {}",
        f.triangles,
        f.vertices,
        f.shells,
        f.genus,
        f.min_angle_deg,
        if passed {
            "closed, oriented 2-manifold".to_string()
        } else {
            format!(
                "NOT a closed oriented manifold: {} edges not used twice, {} misoriented, {} bow-tie vertices, {} degenerate, {} duplicate triangles, {} self-intersections, volume {:e}",
                f.bad_edges, f.misoriented_edges, f.bowtie_vertices, f.degenerate, f.duplicates, f.self_intersections, f.volume
            )
        }
    );
    outcome("stl-manifold", file, passed, fig, message)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::P;

    /// Figures by the three-sort reference alone.
    fn reference(m: &StlMesh) -> Figures {
        let mut f = counts(m);
        geometry(m, &mut f);
        defects(m, &mut f);
        f
    }

    fn octahedron(shift: f64) -> (Vec<P>, Vec<[u32; 3]>) {
        let v = vec![
            [1.0 + shift, 0.0, 0.0],
            [-1.0 + shift, 0.0, 0.0],
            [shift, 1.0, 0.0],
            [shift, -1.0, 0.0],
            [shift, 0.0, 1.0],
            [shift, 0.0, -1.0],
        ];
        let t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        (v, t)
    }

    fn mesh(verts: Vec<P>, tris: Vec<[u32; 3]>) -> StlMesh {
        let n = tris.len();
        StlMesh {
            verts,
            tris,
            patch_names: vec![String::new()],
            patch: vec![0; n],
            binary: false,
        }
    }

    /// Two octahedra; `touch`: the second shares the first's vertex 0 (a bow-tie vertex).
    fn two(touch: bool) -> StlMesh {
        let (mut v, mut t) = octahedron(0.0);
        let (v2, t2) = octahedron(if touch { 2.0 } else { 5.0 });
        let base = v.len() as u32;
        let map = |i: u32| if touch && i == 1 { 0 } else { base + i };
        v.extend(v2);
        t.extend(t2.iter().map(|tr| tr.map(map)));
        mesh(v, t)
    }

    /// The one-sort fast path gives the reference's figures on closed manifolds (and the
    /// defects of the rest through the fallback), and refuses every broken case.
    #[test]
    fn fast_topology_matches_reference() {
        let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/stl");
        let mut cases: Vec<(&str, StlMesh, bool)> = vec![
            (
                "octahedron",
                {
                    let (v, t) = octahedron(0.0);
                    mesh(v, t)
                },
                true,
            ),
            ("two octahedra", two(false), true),
            ("bow-tie", two(true), false),
        ];
        for name in ["small_fluid.stl", "small_solid.stl"] {
            let m = super::super::read_stl(&golden.join(name)).unwrap();
            cases.push(("golden", m, true));
        }
        let base = cases[4].1.clone();
        let mut holed = base.clone();
        holed.tris.remove(17);
        cases.push(("a triangle removed", holed, false));
        let mut flipped = base.clone();
        flipped.tris[5].swap(1, 2);
        cases.push(("a triangle flipped", flipped, false));
        let mut twice = base.clone();
        twice.tris.push(twice.tris[9]);
        cases.push(("a triangle twice", twice, false));
        let mut pillow = base.clone();
        let n = pillow.verts.len() as u32;
        pillow
            .verts
            .extend([[9.0, 0.0, 0.0], [9.0, 1.0, 0.0], [9.0, 0.0, 1.0]]);
        pillow.tris.push([n, n + 1, n + 2]);
        pillow.tris.push([n, n + 2, n + 1]);
        cases.push(("plus a two-triangle shell", pillow, true));
        for (name, m, manifold) in &cases {
            let (fast, reference) = (figures(m, false), reference(m));
            assert_eq!(format!("{fast:?}"), format!("{reference:?}"), "{name}");
            let mut probe = Figures::default();
            assert_eq!(fans(m, &mut probe), *manifold, "{name}");
            let defects = fast.bad_edges + fast.misoriented_edges + fast.bowtie_vertices;
            assert_eq!(defects == 0, *manifold, "{name}: {fast:?}");
        }
        assert_eq!(figures(&cases[1].1, false).shells, 2);
        let pillow = &cases[cases.len() - 1].1;
        assert_eq!(figures(pillow, false).duplicates, 1);
    }
}
