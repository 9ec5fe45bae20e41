//! Reading STL bytes (ASCII or binary) into an [`StlMesh`]: vertices merged by exact
//! equality of their coordinates, as STL readers do.

use crate::geom::P;
use std::collections::HashMap;
use std::path::Path;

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

pub(crate) struct Merger {
    map: HashMap<Key, u32, std::hash::BuildHasherDefault<BitsHasher>>,
    verts: Vec<P>,
}
impl Merger {
    /// An empty merger with room for `n` vertices.
    pub(crate) fn with_capacity(n: usize) -> Self {
        let mut m = Merger {
            map: HashMap::default(),
            verts: Vec::with_capacity(n),
        };
        m.map.reserve(n);
        m
    }
    /// The merged vertex positions, by id.
    pub(crate) fn into_verts(self) -> Vec<P> {
        self.verts
    }
    pub(crate) fn id(&mut self, p: P) -> u32 {
        let k = Key([p[0].to_bits(), p[1].to_bits(), p[2].to_bits()]);
        let n = self.verts.len() as u32;
        *self.map.entry(k).or_insert_with(|| {
            self.verts.push(p);
            n
        })
    }
}

/// The triangle count if `bytes` read as a binary STL: the size is `84 + 50·count` and the
/// start does not look like ASCII (`solid` … `facet` in the first 1000 bytes).
pub(crate) fn binary_count(bytes: &[u8]) -> Option<usize> {
    binary_layout(&bytes[..bytes.len().min(1000)], bytes.len())
}

/// [`binary_count`] from the first 1000 bytes `head` of a file of `len` bytes.
pub(crate) fn binary_layout(head: &[u8], len: usize) -> Option<usize> {
    if len < 84 || head.len() < 84 {
        return None;
    }
    let count = u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as usize;
    let looks_ascii = head.starts_with(b"solid") && head.windows(5).any(|w| w == b"facet");
    (len == 84 + 50 * count && !looks_ascii).then_some(count)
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
    if let Some(count) = binary_count(bytes) {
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
