//! STL writers. ASCII (default): one named `solid` per patch (`interface`, `xmin`, …,
//! `zmax`), the form OpenFOAM's snappyHexMesh reads as named patches; coordinates written
//! with Rust's `{:e}` (shortest text that reads back to the same f64), so periodic nodes
//! keep their exact equality through the file. Binary (`stl-binary`): written with
//! `stl_io` (f32, no patch names). Lengths are multiplied by the unit factor (m → 1,
//! mm → 1e3, µm → 1e6) at write time only.

use crate::assemble::{RegionMesh, PATCH_NAMES};
use crate::geom::{cross, norm, sub, P};
use std::io::Write;

fn scaled(p: P, s: f64) -> P {
    if s == 1.0 {
        p
    } else {
        [p[0] * s, p[1] * s, p[2] * s]
    }
}

fn unit_normal(t: &[P; 3]) -> P {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let l = norm(n);
    if l > 0.0 {
        [n[0] / l, n[1] / l, n[2] / l]
    } else {
        [0.0; 3]
    }
}

fn facets(buf: &mut String, nodes: &[P], tris: &[(u8, [u32; 3])], s: f64) {
    use std::fmt::Write as _;
    for &(_, tr) in tris {
        let t = [
            scaled(nodes[tr[0] as usize], s),
            scaled(nodes[tr[1] as usize], s),
            scaled(nodes[tr[2] as usize], s),
        ];
        let n = unit_normal(&t);
        let _ = writeln!(buf, "facet normal {:e} {:e} {:e}\nouter loop", n[0], n[1], n[2]);
        for p in &t {
            let _ = writeln!(buf, "vertex {:e} {:e} {:e}", p[0], p[1], p[2]);
        }
        buf.push_str("endloop\nendfacet\n");
    }
}

/// Write `mesh` as ASCII STL with one `solid` per patch. Chunks of facets are formatted in
/// parallel and written in order, so the bytes do not depend on the thread count.
pub fn write_ascii(w: &mut dyn Write, nodes: &[P], mesh: &RegionMesh, s: f64) -> std::io::Result<()> {
    use rayon::prelude::*;
    const CHUNK: usize = 16_384;
    let tris = &mesh.tris;
    let mut i = 0;
    while i < tris.len() {
        let patch = tris[i].0;
        let mut j = i;
        while j < tris.len() && tris[j].0 == patch {
            j += 1;
        }
        let name = PATCH_NAMES[patch as usize];
        w.write_all(format!("solid {name}\n").as_bytes())?;
        let seg = &tris[i..j];
        for block in seg.chunks(CHUNK * 16) {
            let parts: Vec<String> = block
                .par_chunks(CHUNK)
                .map(|c| {
                    let mut buf = String::with_capacity(c.len() * 260);
                    facets(&mut buf, nodes, c, s);
                    buf
                })
                .collect();
            for p in parts {
                w.write_all(p.as_bytes())?;
            }
        }
        w.write_all(format!("endsolid {name}\n").as_bytes())?;
        i = j;
    }
    Ok(())
}

/// Write `mesh` as binary STL (f32) with `stl_io`.
pub fn write_binary(w: &mut dyn Write, nodes: &[P], mesh: &RegionMesh, s: f64) -> std::io::Result<()> {
    let tris: Vec<stl_io::Triangle> = mesh
        .tris
        .iter()
        .map(|&(_, tr)| {
            let t = [
                scaled(nodes[tr[0] as usize], s),
                scaled(nodes[tr[1] as usize], s),
                scaled(nodes[tr[2] as usize], s),
            ];
            let n = unit_normal(&t);
            let f = |p: P| stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32]);
            stl_io::Triangle {
                normal: stl_io::Normal::new([n[0] as f32, n[1] as f32, n[2] as f32]),
                vertices: [f(t[0]), f(t[1]), f(t[2])],
            }
        })
        .collect();
    let mut w = w;
    stl_io::write_stl(&mut w, tris.iter())
}
