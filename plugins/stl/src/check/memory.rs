//! The checks of an export run on the in-memory mesh, built exactly as a reader decodes the
//! written file: node coordinates as the file holds them (scaled, f32 for binary; ASCII text
//! is the shortest that reads back to the same f64), vertices merged by exact coordinate
//! equality and numbered by first appearance in triangle order, patches by first
//! appearance. [`verify_bytes`] then proves, in one linear pass, that the written bytes
//! decode to that mesh bit for bit (else the general reader decides), so checking the
//! in-memory mesh is checking the file. For ASCII the export runs that pass on the bytes as
//! it writes them ([`AsciiStream`] behind [`crate::write::Verified`]) and reads a file back
//! only if the pass fails; binary files are read back.

use super::read::{binary_count, binary_layout, parse_stl, Merger};
use super::StlMesh;
use crate::assemble::{RegionMesh, Tessellation, PATCH_NAMES};
use crate::geom::P;
use std::collections::HashSet;

/// Node coordinates as a reader decodes them from the file (`factor`: unit scale).
pub fn file_coords(nodes: &[P], factor: f64, binary: bool) -> Vec<P> {
    let dec = |x: f64| {
        if binary {
            x as f32 as f64
        } else if x.is_finite() {
            x
        } else {
            format!("{x:e}").parse().unwrap_or(x)
        }
    };
    nodes
        .iter()
        .map(|&p| {
            // As the writers scale (`write::scaled`).
            let p = if factor == 1.0 {
                p
            } else {
                [p[0] * factor, p[1] * factor, p[2] * factor]
            };
            [dec(p[0]), dec(p[1]), dec(p[2])]
        })
        .collect()
}

/// Nodes merged by exact coordinate equality: the class of every node and the class
/// positions (first-appearance order of the nodes).
pub fn merge_nodes(coords: &[P]) -> (Vec<u32>, Vec<P>) {
    let mut m = Merger::with_capacity(coords.len());
    let class = coords.iter().map(|&p| m.id(p)).collect();
    (class, m.into_verts())
}

/// The mesh a reader gets from the file written for `region` (see the module doc).
pub fn region_stl(class: &[u32], class_pos: &[P], region: &RegionMesh, binary: bool) -> StlMesh {
    region_stl_with_classes(class, class_pos, region, binary).0
}

/// [`region_stl`] and the node class of each of its vertices: vertices of two such meshes
/// have equal coordinates exactly when their classes are equal, so the classes stand in for
/// the coordinates where the two files are compared (`check::pair`).
pub fn region_stl_with_classes(
    class: &[u32],
    class_pos: &[P],
    region: &RegionMesh,
    binary: bool,
) -> (StlMesh, Vec<u32>) {
    let mut classes = Vec::new();
    let mut out = StlMesh {
        binary,
        ..Default::default()
    };
    let mut local = vec![u32::MAX; class_pos.len()];
    out.tris.reserve(region.tris.len());
    out.patch.reserve(region.tris.len());
    if binary {
        out.patch_names.push(String::new());
    }
    let mut last: Option<u8> = None;
    let mut cur = 0u32;
    for &(patch, tr) in &region.tris {
        if !binary && last != Some(patch) {
            // A new `solid` line; names are found by position, as the reader does.
            let name = PATCH_NAMES[patch as usize];
            cur = match out.patch_names.iter().position(|n| n == name) {
                Some(i) => i as u32,
                None => {
                    out.patch_names.push(name.to_string());
                    (out.patch_names.len() - 1) as u32
                }
            };
            last = Some(patch);
        }
        let t = tr.map(|n| {
            let c = class[n as usize] as usize;
            if local[c] == u32::MAX {
                local[c] = out.verts.len() as u32;
                out.verts.push(class_pos[c]);
                classes.push(c as u32);
            }
            local[c]
        });
        out.tris.push(t);
        out.patch.push(cur);
    }
    (out, classes)
}

/// Whether `a` and `b` are the same decoded mesh, coordinates to the bit.
fn same_mesh(a: &StlMesh, b: &StlMesh) -> bool {
    a.binary == b.binary
        && a.patch_names == b.patch_names
        && a.patch == b.patch
        && a.tris == b.tris
        && a.verts.len() == b.verts.len()
        && a.verts
            .iter()
            .zip(&b.verts)
            .all(|(p, q)| (0..3).all(|k| p[k].to_bits() == q[k].to_bits()))
}

/// Check that `bytes` decode (as [`parse_stl`] reads them) to exactly `m`. A linear pass over
/// the layout this exporter writes; any other layout goes through the general reader.
pub fn verify_bytes(bytes: &[u8], m: &StlMesh) -> Result<(), String> {
    let fast = if m.binary {
        binary_matches(bytes, m)
    } else {
        ascii_matches(bytes, m)
    };
    if fast {
        return Ok(());
    }
    let read = parse_stl(bytes)?;
    if same_mesh(&read, m) {
        Ok(())
    } else {
        Err(format!(
            "decodes to {} triangles / {} vertices, not the checked mesh ({} / {})",
            read.tris.len(),
            read.verts.len(),
            m.tris.len(),
            m.verts.len()
        ))
    }
}

fn binary_matches(bytes: &[u8], m: &StlMesh) -> bool {
    if binary_count(bytes) != Some(m.tris.len())
        || m.patch_names.len() != 1
        || !m.patch_names[0].is_empty()
        || m.patch.iter().any(|&p| p != 0)
    {
        return false;
    }
    m.tris.iter().enumerate().all(|(t, tr)| {
        let b = &bytes[84 + 50 * t + 12..84 + 50 * t + 48];
        tr.iter().enumerate().all(|(k, &v)| {
            let p = m.verts[v as usize];
            (0..3).all(|c| {
                let o = 12 * k + 4 * c;
                let x = f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as f64;
                x.to_bits() == p[c].to_bits()
            })
        })
    })
}

/// The exact ASCII layout of `write::write_ascii`, with every coordinate decoding to `m`'s.
/// Under this layout the reader sees: one `solid NAME` line per patch run, three `vertex`
/// lines per facet (other lines ignored), so its result is `m` when the names and the
/// coordinates match. A vertex's text is parsed the first time; later corners of the same
/// vertex only compare bytes with that text.
fn ascii_matches(bytes: &[u8], m: &StlMesh) -> bool {
    let mut stream = AsciiStream::new(m);
    stream.feed(bytes);
    stream.finish()
}

/// Where an [`AsciiStream`] is in the layout this exporter writes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Expect {
    /// `solid NAME` of the next patch, or the end of the file.
    Solid,
    /// `facet normal …` of the patch's next triangle, or `endsolid NAME` after its last.
    Facet,
    OuterLoop,
    Vertex(usize),
    EndLoop,
    EndFacet,
    /// A line did not match: the stream is not the fast layout.
    Failed,
}

/// The linear check of [`verify_bytes`] for ASCII, fed the bytes in pieces as they are
/// written (see [`crate::write::Verified`]): the export then proves what it hands to the file,
/// in order, without reading the file back. Lines may be split across pieces.
pub struct AsciiStream<'m> {
    m: &'m StlMesh,
    state: Expect,
    /// Triangle the lines belong to; patch of the current `solid`.
    t: usize,
    patch: u32,
    /// An unfinished line carried over to the next piece.
    carry: Vec<u8>,
    /// The text each vertex was first verified with (offset, length into `texts`): a later
    /// occurrence only compares bytes.
    seen: Vec<(u32, u32)>,
    texts: Vec<u8>,
    /// Bytes so far, and the first 1000 of them (the binary-layout test of `binary_count`).
    len: usize,
    head: Vec<u8>,
}

impl<'m> AsciiStream<'m> {
    /// A stream expected to decode to `m`.
    pub fn new(m: &'m StlMesh) -> Self {
        AsciiStream {
            m,
            state: Expect::Solid,
            t: 0,
            patch: 0,
            carry: Vec::new(),
            seen: vec![(u32::MAX, 0); m.verts.len()],
            texts: Vec::new(),
            len: 0,
            head: Vec::new(),
        }
    }

    /// The next `bytes` of the file.
    pub fn feed(&mut self, mut bytes: &[u8]) {
        self.len += bytes.len();
        if self.head.len() < 1000 {
            let k = (1000 - self.head.len()).min(bytes.len());
            self.head.extend_from_slice(&bytes[..k]);
        }
        if self.state == Expect::Failed {
            return;
        }
        if !self.carry.is_empty() {
            match memchr::memchr(b'\n', bytes) {
                None => {
                    self.carry.extend_from_slice(bytes);
                    return;
                }
                Some(e) => {
                    let mut line = std::mem::take(&mut self.carry);
                    line.extend_from_slice(&bytes[..e]);
                    self.line(&line);
                    bytes = &bytes[e + 1..];
                }
            }
        }
        while let Some(e) = memchr::memchr(b'\n', bytes) {
            if self.state == Expect::Failed {
                return;
            }
            self.line(&bytes[..e]);
            bytes = &bytes[e + 1..];
        }
        self.carry.extend_from_slice(bytes);
    }

    /// Whether the bytes fed decode, by this linear pass, to exactly the mesh.
    pub fn finish(self) -> bool {
        let binary_like = binary_layout(&self.head, self.len).is_some();
        self.state == Expect::Solid
            && self.t == self.m.tris.len()
            && self.carry.is_empty()
            && !binary_like
            && !self.m.patch_names.is_empty()
    }

    fn name(&self, patch: u32) -> Option<&'m [u8]> {
        let name = self.m.patch_names[patch as usize].as_bytes();
        (!name.is_empty() && !name.iter().any(|c| c.is_ascii_whitespace())).then_some(name)
    }

    fn line(&mut self, line: &[u8]) {
        let m = self.m;
        let named = |prefix: &[u8], name: &[u8]| line.strip_prefix(prefix) == Some(name);
        self.state = if !line.is_ascii() {
            Expect::Failed
        } else {
            match self.state {
                Expect::Solid => {
                    let cur = m.patch.get(self.t).copied();
                    match cur.and_then(|c| self.name(c).map(|n| (c, n))) {
                        Some((c, name)) if named(b"solid ", name) => {
                            self.patch = c;
                            Expect::Facet
                        }
                        _ => Expect::Failed,
                    }
                }
                Expect::Facet => {
                    if self.t < m.tris.len() && m.patch[self.t] == self.patch {
                        if line.starts_with(b"facet normal ") {
                            Expect::OuterLoop
                        } else {
                            Expect::Failed
                        }
                    } else {
                        match self.name(self.patch) {
                            Some(name) if named(b"endsolid ", name) => Expect::Solid,
                            _ => Expect::Failed,
                        }
                    }
                }
                Expect::OuterLoop if line == b"outer loop" => Expect::Vertex(0),
                Expect::Vertex(k) => match line.strip_prefix(b"vertex ") {
                    Some(text) if self.vertex(m.tris[self.t][k], text) => {
                        if k < 2 {
                            Expect::Vertex(k + 1)
                        } else {
                            Expect::EndLoop
                        }
                    }
                    _ => Expect::Failed,
                },
                Expect::EndLoop if line == b"endloop" => Expect::EndFacet,
                Expect::EndFacet if line == b"endfacet" => {
                    self.t += 1;
                    Expect::Facet
                }
                _ => Expect::Failed,
            }
        };
    }

    /// Whether `text` reads back to vertex `v`'s coordinates, to the bit.
    fn vertex(&mut self, v: u32, text: &[u8]) -> bool {
        let (s0, len) = self.seen[v as usize];
        if s0 != u32::MAX {
            let (s0, len) = (s0 as usize, len as usize);
            if self.texts[s0..s0 + len] == *text {
                return true;
            }
        }
        if !coords_match(text, &self.m.verts[v as usize]) {
            return false;
        }
        if s0 == u32::MAX && self.texts.len() < u32::MAX as usize / 2 {
            self.seen[v as usize] = (self.texts.len() as u32, text.len() as u32);
            self.texts.extend_from_slice(text);
        }
        true
    }
}

/// Whether `text` is three space-separated numbers that parse to `p` to the bit.
fn coords_match(text: &[u8], p: &P) -> bool {
    let mut toks = text.split(|&c| c == b' ');
    for x in p {
        let Some(t) = toks.next() else { return false };
        if t.is_empty() || t.iter().any(|c| c.is_ascii_whitespace()) {
            return false;
        }
        match std::str::from_utf8(t).ok().and_then(|s| s.parse::<f64>().ok()) {
            Some(v) if v.to_bits() == x.to_bits() => {}
            _ => return false,
        }
    }
    toks.next().is_none()
}

/// Crossing counts `[fluid, solid]` from one pass over the faces of both regions (the
/// interface triangles are shared, so tested once; a pair counts for a region when both
/// triangles are in it). Equal to the per-file counts: the same pairs, the same exact tests,
/// vertex identity by coordinate class. `None` if a face occurs twice in one region.
pub fn union_crossings(
    tess: &Tessellation,
    regions: [&[(usize, bool)]; 2],
    skip: &HashSet<usize>,
    class: &[u32],
    class_pos: &[P],
) -> Option<[usize; 2]> {
    let mut mask = vec![0u8; tess.face_tris.len()];
    for (r, faces) in regions.iter().enumerate() {
        for &(f, _) in faces.iter() {
            if skip.contains(&f) {
                continue;
            }
            if mask[f] & (1 << r) != 0 {
                return None;
            }
            mask[f] |= 1 << r;
        }
    }
    let mut tris = Vec::new();
    let mut sets = Vec::new();
    for (f, ft) in tess.face_tris.iter().enumerate() {
        if mask[f] == 0 {
            continue;
        }
        for tr in ft {
            tris.push(tr.map(|n| class[n as usize]));
            sets.push(mask[f]);
        }
    }
    Some(super::intersect::crossings(class_pos, &tris, Some(&sets)))
}
