//! Checks of written STL files, from the bytes alone (what a consumer sees): vertices are
//! merged by exact equality of their coordinates, as STL readers do.
//!
//! * `stl-manifold` (per file): every edge in exactly two triangles with opposite
//!   directions, every vertex fan a single disk (no bow-tie vertices), no degenerate
//!   (repeated vertex or |cross| ≤ 1e-14·l²) or duplicate triangles, no proper crossing of a
//!   triangle edge through another triangle (uniform grid + Shewchuk's exact `orient3d`;
//!   pairs that share an edge are not tested, pairs that share one vertex only with the
//!   edges away from it). Figures: triangles, vertices, shells, Euler characteristic,
//!   genus, minimum angle, volume.
//! * `stl-periodic` (per file): for each axis, the nodes on the min and max box planes (the
//!   bounding box of all files checked together) have the same two other coordinates to
//!   the last bit, and so do the side triangles.
//! * `stl-volume` / `stl-interface` (pair): fluid + solid = box volume to 1e-9 relative;
//!   the interface triangles (not lying in one box plane) of the two files are the same
//!   with opposite orientation.

use crate::geom::{cross, dot, min_angle, norm, sub, P};
use foamexport_api::CheckOutcome;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// An STL file as read: merged vertices (file units), triangles, patch name per triangle.
#[derive(Debug, Clone, Default)]
pub struct StlMesh {
    /// Vertex positions, in the file's units.
    pub verts: Vec<P>,
    /// Triangles (vertex ids), in file order.
    pub tris: Vec<[u32; 3]>,
    /// Patch names (ASCII `solid` names; one unnamed patch for binary).
    pub patch_names: Vec<String>,
    /// Patch index per triangle.
    pub patch: Vec<u32>,
    /// Whether the file was binary.
    pub binary: bool,
}

/// Hasher for bit patterns of coordinates (multiply–rotate; the keys are not adversarial).
#[derive(Default, Clone, Copy)]
struct BitsHasher(u64);
impl std::hash::Hasher for BitsHasher {
    fn finish(&self) -> u64 {
        let h = self.0;
        (h ^ (h >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9) ^ (h >> 32)
    }
    fn write(&mut self, bytes: &[u8]) {
        for c in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..c.len()].copy_from_slice(c);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(23) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 3]);
impl std::hash::Hash for Key {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        h.write_u64(self.0[0]);
        h.write_u64(self.0[1]);
        h.write_u64(self.0[2]);
    }
}

struct Merger {
    map: HashMap<Key, u32, std::hash::BuildHasherDefault<BitsHasher>>,
    verts: Vec<P>,
}
impl Merger {
    fn id(&mut self, p: P) -> u32 {
        let k = Key([p[0].to_bits(), p[1].to_bits(), p[2].to_bits()]);
        let n = self.verts.len() as u32;
        *self.map.entry(k).or_insert_with(|| {
            self.verts.push(p);
            n
        })
    }
}

/// Read an ASCII or binary STL (binary when the size is `84 + 50·count`).
pub fn read_stl(path: &Path) -> Result<StlMesh, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_stl(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Parse STL bytes (see [`read_stl`]).
pub fn parse_stl(bytes: &[u8]) -> Result<StlMesh, String> {
    let mut m = Merger {
        map: HashMap::default(),
        verts: Vec::new(),
    };
    let mut out = StlMesh::default();
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        let looks_ascii =
            bytes.starts_with(b"solid") && bytes[..bytes.len().min(1000)].windows(5).any(|w| w == b"facet");
        if bytes.len() == 84 + 50 * count && !looks_ascii {
            out.binary = true;
            out.patch_names.push(String::new());
            for t in 0..count {
                let b = &bytes[84 + 50 * t..84 + 50 * t + 50];
                let f = |o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as f64;
                let mut tri = [0u32; 3];
                for (k, v) in tri.iter_mut().enumerate() {
                    let o = 12 + 12 * k;
                    *v = m.id([f(o), f(o + 4), f(o + 8)]);
                }
                out.tris.push(tri);
                out.patch.push(0);
            }
            out.verts = m.verts;
            return Ok(out);
        }
    }
    // Pure ASCII (the common case) is UTF-8; `is_ascii` is much cheaper than `from_utf8`.
    if !bytes.is_ascii() {
        std::str::from_utf8(bytes).map_err(|_| "neither binary STL nor UTF-8 text".to_string())?;
    }
    // Reserve from a size estimate (an ASCII facet of this exporter is ~250 bytes).
    let est = bytes.len() / 250;
    out.tris.reserve(est);
    out.patch.reserve(est);
    m.map.reserve(est / 2 + 16);
    m.verts.reserve(est / 2 + 16);
    let mut cur = 0u32;
    let mut pending: Vec<u32> = Vec::with_capacity(3);
    // Same tokenisation as `str::lines` + `split_ascii_whitespace`, on bytes.
    let tb = bytes;
    let is_ws = |c: u8| c.is_ascii_whitespace();
    let mut ln = 0usize;
    let mut start = 0usize;
    while start < tb.len() {
        let end = match memchr::memchr(b'\n', &tb[start..]) {
            Some(k) => start + k,
            None => tb.len(),
        };
        let line = &tb[start..end];
        start = end + 1;
        ln += 1;
        let mut i = 0;
        while i < line.len() && is_ws(line[i]) {
            i += 1;
        }
        let next_tok = |i: &mut usize| -> Option<&[u8]> {
            while *i < line.len() && is_ws(line[*i]) {
                *i += 1;
            }
            if *i >= line.len() {
                return None;
            }
            let s0 = *i;
            while *i < line.len() && !is_ws(line[*i]) {
                *i += 1;
            }
            Some(&line[s0..*i])
        };
        match next_tok(&mut i) {
            Some(b"solid") => {
                let mut parts: Vec<&str> = Vec::new();
                while let Some(t) = next_tok(&mut i) {
                    // Token boundaries are ASCII, so each token is valid UTF-8.
                    parts.push(std::str::from_utf8(t).unwrap_or_default());
                }
                let name = parts.join(" ");
                cur = match out.patch_names.iter().position(|n| *n == name) {
                    Some(i) => i as u32,
                    None => {
                        out.patch_names.push(name);
                        (out.patch_names.len() - 1) as u32
                    }
                };
            }
            Some(b"vertex") => {
                let mut p = [0.0; 3];
                for c in p.iter_mut() {
                    let t = next_tok(&mut i)
                        .ok_or_else(|| format!("line {ln}: vertex with fewer than 3 coordinates"))?;
                    let t = std::str::from_utf8(t).unwrap_or_default();
                    *c = t
                        .parse::<f64>()
                        .map_err(|_| format!("line {ln}: bad coordinate {t:?}"))?;
                }
                pending.push(m.id(p));
                if pending.len() == 3 {
                    out.tris.push([pending[0], pending[1], pending[2]]);
                    out.patch.push(cur);
                    pending.clear();
                }
            }
            Some(b"endloop") if !pending.is_empty() => {
                return Err(format!("line {ln}: a facet with {} vertices", pending.len()));
            }
            _ => {}
        }
    }
    if out.patch_names.is_empty() {
        return Err("no `solid` found: not an STL file".into());
    }
    out.verts = m.verts;
    Ok(out)
}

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

/// Topology and geometry figures of `m`.
pub fn figures(m: &StlMesh, self_intersection: bool) -> Figures {
    let mut f = Figures {
        triangles: m.tris.len(),
        vertices: m.verts.len(),
        min_angle_deg: 180.0,
        ..Default::default()
    };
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
        let l = norm(sub(a, b)).max(norm(sub(b, c))).max(norm(sub(c, a)));
        f.area += norm(n) / 2.0;
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || norm(n) <= 1e-14 * l * l {
            f.degenerate += 1;
        } else {
            f.min_angle_deg = f.min_angle_deg.min(min_angle(&[a, b, c]).to_degrees());
        }
    }
    f.volume = vol;
    // Duplicates.
    let mut canon: Vec<[u32; 3]> = m
        .tris
        .iter()
        .map(|t| {
            let mut s = *t;
            s.sort_unstable();
            s
        })
        .collect();
    canon.sort_unstable();
    f.duplicates = canon.windows(2).filter(|w| w[0] == w[1]).count();
    // Edges: (lo, hi, forward, triangle).
    let mut he: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(3 * m.tris.len());
    for (ti, t) in m.tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            he.push((a.min(b), a.max(b), a < b, ti as u32));
        }
    }
    he.par_sort_unstable();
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
    // Fans: per vertex, link p → q for each corner (v, p, q); one cycle = one disk.
    let mut corners: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * m.tris.len());
    for t in &m.tris {
        for k in 0..3 {
            corners.push((t[k], t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    corners.par_sort_unstable();
    let mut i = 0;
    while i < corners.len() {
        let mut j = i;
        while j < corners.len() && corners[j].0 == corners[i].0 {
            j += 1;
        }
        let g = &corners[i..j];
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
        i = j;
    }
    // Shells, Euler, genus.
    let mut comp: BTreeMap<u32, (Vec<u32>, usize, usize)> = BTreeMap::new();
    for (ti, t) in m.tris.iter().enumerate() {
        let r = find(&mut parent, ti as u32);
        let e = comp.entry(r).or_default();
        e.0.extend_from_slice(t);
        e.2 += 1;
    }
    for h in he.iter() {
        let r = find(&mut parent, h.3);
        if let Some(e) = comp.get_mut(&r) {
            e.1 += 1;
        }
    }
    f.shells = comp.len();
    for (_, (mut vs, half, nf)) in comp {
        vs.sort_unstable();
        vs.dedup();
        let chi = vs.len() as i64 - (half / 2) as i64 + nf as i64;
        f.euler += chi;
        f.genus += (2 - chi) / 2;
    }
    if self_intersection {
        f.self_intersections = self_intersections(m);
    }
    f
}

/// Bounding box of points.
pub fn bbox(v: &[P]) -> (P, P) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn o3(a: P, b: P, c: P, d: P) -> f64 {
    let k = |p: P| robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    };
    robust::orient3d(k(a), k(b), k(c), k(d))
}

/// Whether segment pq properly crosses the interior of triangle abc (exact predicates).
#[cfg(test)]
fn seg_crosses(p: P, q: P, a: P, b: P, c: P) -> bool {
    let s1 = o3(a, b, c, p);
    let s2 = o3(a, b, c, q);
    if !(s1 > 0.0 && s2 < 0.0 || s1 < 0.0 && s2 > 0.0) {
        return false;
    }
    let t1 = o3(p, q, a, b);
    let t2 = o3(p, q, b, c);
    let t3 = o3(p, q, c, a);
    t1 > 0.0 && t2 > 0.0 && t3 > 0.0 || t1 < 0.0 && t2 < 0.0 && t3 < 0.0
}

/// Count triangle pairs where an edge of one properly crosses the other.
pub fn self_intersections(m: &StlMesh) -> usize {
    let n = m.tris.len();
    if n == 0 {
        return 0;
    }
    let (lo, hi) = bbox(&m.verts);
    let mut mean = 0.0;
    let tb: Vec<(P, P)> = m
        .tris
        .iter()
        .map(|t| {
            let v = [
                m.verts[t[0] as usize],
                m.verts[t[1] as usize],
                m.verts[t[2] as usize],
            ];
            let b = bbox(&v);
            mean += (b.1[0] - b.0[0]).max(b.1[1] - b.0[1]).max(b.1[2] - b.0[2]);
            b
        })
        .collect();
    let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let cell = (2.0 * mean / n as f64).max(ext / 512.0).max(f64::MIN_POSITIVE);
    let dims: Vec<i64> = (0..3)
        .map(|k| (((hi[k] - lo[k]) / cell).floor() as i64 + 1).max(1))
        .collect();
    let ci = |x: f64, k: usize| (((x - lo[k]) / cell).floor() as i64).clamp(0, dims[k] - 1);
    // First cell of each box (`ci` is monotone, so the first cell two boxes share is the
    // component-wise max of their first cells).
    let c0: Vec<[i64; 3]> = tb
        .iter()
        .map(|b| [ci(b.0[0], 0), ci(b.0[1], 1), ci(b.0[2], 2)])
        .collect();
    let mut entries: Vec<(u64, u32)> = Vec::with_capacity(4 * n);
    for (ti, b) in tb.iter().enumerate() {
        for x in c0[ti][0]..=ci(b.1[0], 0) {
            for y in c0[ti][1]..=ci(b.1[1], 1) {
                for z in c0[ti][2]..=ci(b.1[2], 2) {
                    let key = ((x * dims[1] + y) * dims[2] + z) as u64;
                    entries.push((key, ti as u32));
                }
            }
        }
    }
    entries.par_sort_unstable();
    let mut groups = Vec::new();
    let mut i = 0;
    while i < entries.len() {
        let mut j = i;
        while j < entries.len() && entries[j].0 == entries[i].0 {
            j += 1;
        }
        if j - i > 1 {
            groups.push((i, j));
        }
        i = j;
    }
    groups
        .par_iter()
        .map(|&(i, j)| {
            let key = entries[i].0 as i64;
            let mut count = 0;
            for a in i..j {
                for b in a + 1..j {
                    let (ta, tb2) = (entries[a].1 as usize, entries[b].1 as usize);
                    let (ba, bb) = (&tb[ta], &tb[tb2]);
                    if (0..3).any(|k| ba.1[k] < bb.0[k] || bb.1[k] < ba.0[k]) {
                        continue;
                    }
                    // Test the pair only in the first cell both boxes share.
                    let first = {
                        let (ca, cb) = (&c0[ta], &c0[tb2]);
                        let x = ca[0].max(cb[0]);
                        let y = ca[1].max(cb[1]);
                        let z = ca[2].max(cb[2]);
                        (x * dims[1] + y) * dims[2] + z
                    };
                    if first != key {
                        continue;
                    }
                    if tri_pair_crosses(m, ta, tb2) {
                        count += 1;
                    }
                }
            }
            count
        })
        .sum()
}

fn tri_pair_crosses(m: &StlMesh, a: usize, b: usize) -> bool {
    let (ta, tb) = (m.tris[a], m.tris[b]);
    let shared = ta.iter().filter(|v| tb.contains(v)).count();
    if shared >= 2 {
        return false;
    }
    let pa = |t: [u32; 3], k: usize| m.verts[t[k % 3] as usize];
    // Same tests as `seg_crosses` on every edge of `t` (edges at a shared vertex skipped),
    // with the orientation of each vertex of `t` against `u`'s plane computed once.
    let test = |t: [u32; 3], u: [u32; 3]| {
        let (u0, u1, u2) = (pa(u, 0), pa(u, 1), pa(u, 2));
        let mut s = [0.0f64; 3];
        for k in 0..3 {
            if !(shared == 1 && u.contains(&t[k])) {
                s[k] = o3(u0, u1, u2, pa(t, k));
            }
        }
        (0..3).any(|k| {
            let (e0, e1) = (t[k], t[(k + 1) % 3]);
            if shared == 1 && (u.contains(&e0) || u.contains(&e1)) {
                return false;
            }
            let (s1, s2) = (s[k], s[(k + 1) % 3]);
            if !(s1 > 0.0 && s2 < 0.0 || s1 < 0.0 && s2 > 0.0) {
                return false;
            }
            let (p, q) = (pa(t, k), pa(t, k + 1));
            let t1 = o3(p, q, u0, u1);
            let t2 = o3(p, q, u1, u2);
            let t3 = o3(p, q, u2, u0);
            t1 > 0.0 && t2 > 0.0 && t3 > 0.0 || t1 < 0.0 && t2 < 0.0 && t3 < 0.0
        })
    };
    test(ta, tb) || test(tb, ta)
}

fn outcome(
    name: &str,
    file: &Path,
    passed: bool,
    figures: BTreeMap<String, f64>,
    message: String,
) -> CheckOutcome {
    CheckOutcome {
        name: name.into(),
        file: file.to_path_buf(),
        passed,
        figures,
        message,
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

fn interface_set(m: &StlMesh, lo: P, hi: P, reverse: bool) -> Vec<[[u64; 3]; 3]> {
    let mut v: Vec<[[u64; 3]; 3]> = m
        .tris
        .iter()
        .filter(|t| {
            let p = [
                m.verts[t[0] as usize],
                m.verts[t[1] as usize],
                m.verts[t[2] as usize],
            ];
            !(0..3).any(|k| p.iter().all(|q| q[k] == lo[k]) || p.iter().all(|q| q[k] == hi[k]))
        })
        .map(|t| {
            let mut k: Vec<[u64; 3]> = t
                .iter()
                .map(|&i| {
                    let p = m.verts[i as usize];
                    [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()]
                })
                .collect();
            if reverse {
                k.swap(1, 2);
            }
            let r = (0..3).min_by_key(|&s| k[s]).unwrap_or(0);
            k.rotate_left(r);
            [k[0], k[1], k[2]]
        })
        .collect();
    v.par_sort_unstable();
    v
}

/// Pair checks: `stl-volume` (fluid + solid = box) and `stl-interface`.
pub fn pair_outcomes(
    fluid: (&Path, &StlMesh, &Figures),
    solid: (&Path, &StlMesh, &Figures),
) -> Vec<CheckOutcome> {
    let mut all = fluid.1.verts.clone();
    all.extend_from_slice(&solid.1.verts);
    let (lo, hi) = bbox(&all);
    let bv = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    let sum = fluid.2.volume + solid.2.volume;
    let rel = (sum - bv).abs() / bv;
    let mut fig = BTreeMap::new();
    fig.insert("fluid_volume".into(), fluid.2.volume);
    fig.insert("solid_volume".into(), solid.2.volume);
    fig.insert("box_volume".into(), bv);
    fig.insert("sum_rel_error".into(), rel);
    fig.insert("porosity".into(), fluid.2.volume / bv);
    let vol = outcome(
        "stl-volume",
        fluid.0,
        rel <= 1e-9,
        fig,
        format!(
            "fluid {:e} + solid {:e} = {:e} vs box {:e} (relative error {:.2e}, bound 1e-9); porosity {:.6}",
            fluid.2.volume,
            solid.2.volume,
            sum,
            bv,
            rel,
            fluid.2.volume / bv
        ),
    );
    let fi = interface_set(fluid.1, lo, hi, false);
    let si = interface_set(solid.1, lo, hi, true);
    let same = fi == si;
    let mut fig = BTreeMap::new();
    fig.insert("fluid_interface_triangles".into(), fi.len() as f64);
    fig.insert("solid_interface_triangles".into(), si.len() as f64);
    let itf = outcome(
        "stl-interface",
        solid.0,
        same,
        fig,
        if same {
            format!(
                "{} interface triangles identical with opposite orientation",
                fi.len()
            )
        } else {
            format!(
                "interface differs: fluid {} triangles, solid {}",
                fi.len(),
                si.len()
            )
        },
    );
    vec![vol, itf]
}

/// Check a pair of files written by this exporter (or any pair of STLs).
pub fn check_pair(fluid: &Path, solid: &Path) -> Result<Vec<CheckOutcome>, String> {
    let (mf, ms) = rayon::join(|| read_stl(fluid), || read_stl(solid));
    let (mf, ms) = (mf?, ms?);
    let (ff, fs) = rayon::join(|| figures(&mf, true), || figures(&ms, true));
    let mut all = mf.verts.clone();
    all.extend_from_slice(&ms.verts);
    let (lo, hi) = bbox(&all);
    let mut out = vec![
        manifold_outcome(fluid, &ff),
        manifold_outcome(solid, &fs),
        periodic_outcome(fluid, &mf, lo, hi),
        periodic_outcome(solid, &ms, lo, hi),
    ];
    out.extend(pair_outcomes((fluid, &mf, &ff), (solid, &ms, &fs)));
    Ok(out)
}

/// Paths `files` as (fluid, solid) by suffix.
pub fn split_pair(files: &[PathBuf]) -> Option<(PathBuf, PathBuf)> {
    let f = files
        .iter()
        .find(|p| p.to_string_lossy().ends_with("_fluid.stl"))?;
    let s = files
        .iter()
        .find(|p| p.to_string_lossy().ends_with("_solid.stl"))?;
    Some((f.clone(), s.clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The original pair test: `seg_crosses` on every edge, both ways.
    fn reference(m: &StlMesh, a: usize, b: usize) -> bool {
        let (ta, tb) = (m.tris[a], m.tris[b]);
        let shared = ta.iter().filter(|v| tb.contains(v)).count();
        if shared >= 2 {
            return false;
        }
        let pa = |t: [u32; 3], k: usize| m.verts[t[k % 3] as usize];
        let test = |t: [u32; 3], u: [u32; 3]| {
            (0..3).any(|k| {
                let (e0, e1) = (t[k], t[(k + 1) % 3]);
                if shared == 1 && (u.contains(&e0) || u.contains(&e1)) {
                    return false;
                }
                seg_crosses(pa(t, k), pa(t, k + 1), pa(u, 0), pa(u, 1), pa(u, 2))
            })
        };
        test(ta, tb) || test(tb, ta)
    }

    #[test]
    fn pair_test_matches_reference() {
        let mut state: u64 = 12345;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Coarse grid values: many exact coplanarities and touchings.
            (state % 5) as f64 * 0.25
        };
        let verts: Vec<P> = (0..40).map(|_| [rnd(), rnd(), rnd()]).collect();
        let tris: Vec<[u32; 3]> = (0..300u32)
            .map(|k| [k % 40, (k * 7 + 3) % 40, (k * 13 + 11) % 40])
            .collect();
        let m = StlMesh {
            verts,
            tris,
            ..Default::default()
        };
        let mut hits = 0;
        for a in 0..m.tris.len() {
            for b in a + 1..m.tris.len() {
                let r = reference(&m, a, b);
                assert_eq!(tri_pair_crosses(&m, a, b), r, "{a} {b}");
                hits += r as usize;
            }
        }
        assert!(hits > 0);
    }
}
