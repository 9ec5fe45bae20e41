//! The checks of an export run on the in-memory mesh, built exactly as a reader decodes the
//! written file: node coordinates as the file holds them (scaled, f32 for binary; ASCII text
//! is the shortest that reads back to the same f64), vertices merged by exact coordinate
//! equality and numbered by first appearance in triangle order, patches by first
//! appearance. [`verify_bytes`] then proves, in one linear pass, that the written bytes
//! decode to that mesh bit for bit (else the general reader decides), so checking the
//! in-memory mesh is checking the file.

use super::read::{binary_count, parse_stl, Merger};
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
            }
            local[c]
        });
        out.tris.push(t);
        out.patch.push(cur);
    }
    out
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
    if binary_count(bytes).is_some() || !bytes.is_ascii() {
        return false;
    }
    let mut pos = 0usize;
    let mut seen: Vec<(usize, usize)> = vec![(usize::MAX, 0); m.verts.len()];
    let expect = |pos: &mut usize, s: &[u8]| -> bool {
        if bytes[*pos..].starts_with(s) {
            *pos += s.len();
            true
        } else {
            false
        }
    };
    let line_end = |pos: usize| memchr::memchr(b'\n', &bytes[pos..]).map(|k| pos + k);
    let coords_match = |text: &[u8], p: &P| -> bool {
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
    };
    let mut t = 0;
    while t < m.tris.len() {
        let cur = m.patch[t];
        let name = m.patch_names[cur as usize].as_bytes();
        if name.is_empty() || name.iter().any(|c| c.is_ascii_whitespace()) {
            return false;
        }
        if !(expect(&mut pos, b"solid ") && expect(&mut pos, name) && expect(&mut pos, b"\n")) {
            return false;
        }
        while t < m.tris.len() && m.patch[t] == cur {
            if !expect(&mut pos, b"facet normal ") {
                return false;
            }
            match line_end(pos) {
                Some(e) => pos = e + 1,
                None => return false,
            }
            if !expect(&mut pos, b"outer loop\n") {
                return false;
            }
            for &v in &m.tris[t] {
                if !expect(&mut pos, b"vertex ") {
                    return false;
                }
                let Some(e) = line_end(pos) else { return false };
                let text = &bytes[pos..e];
                let (s0, len) = seen[v as usize];
                let same = s0 != usize::MAX && bytes[s0..s0 + len] == *text;
                if !same {
                    if !coords_match(text, &m.verts[v as usize]) {
                        return false;
                    }
                    if s0 == usize::MAX {
                        seen[v as usize] = (pos, text.len());
                    }
                }
                pos = e + 1;
            }
            if !expect(&mut pos, b"endloop\nendfacet\n") {
                return false;
            }
            t += 1;
        }
        if !(expect(&mut pos, b"endsolid ") && expect(&mut pos, name) && expect(&mut pos, b"\n")) {
            return false;
        }
    }
    pos == bytes.len() && !m.patch_names.is_empty()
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
