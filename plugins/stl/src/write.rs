//! STL writers. ASCII (default): one named `solid` per patch (`interface`, `xmin`, …,
//! `zmax`), the form OpenFOAM's snappyHexMesh reads as named patches; coordinates written
//! exactly as Rust's `{:e}` (shortest text that reads back to the same f64; produced with `ryu`
//! and checked against `{:e}`, each node formatted once), so periodic nodes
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

/// Append `x` exactly as Rust's `{:e}` formats it (shortest digits that read back to the
/// same f64, `d.ddde±x` form), via `ryu`'s shortest digits. Finite values only (the
/// tessellation never produces others; non-finite values fall back to `{:e}`).
pub fn push_e(buf: &mut Vec<u8>, x: f64, rb: &mut ryu::Buffer) {
    use std::io::Write as _;
    if !x.is_finite() || !push_sci(buf, rb.format_finite(x).as_bytes(), x.abs()) {
        let _ = write!(buf, "{x:e}");
    }
}

/// Append a unit-vector component `x` (a facet normal's) as `d.dddddde-k`: seven
/// significant digits, 0 ≤ k ≤ 7 (`1.000000e0`, `-5.773503e-1`), and `0e0` below 1e-7 in
/// magnitude or NaN (above 1 it is written as 1). STL normals are redundant (readers
/// recompute them or check them to ~1e-3), and seven digits are finer than binary STL's
/// f32; integer formatting instead of shortest round-trip digits made the normals ~4×
/// cheaper to write. The
/// reversed triangle's normal (the solid's interface) reads as this text with the sign
/// flipped: the cross product of the swapped edges is the exact negation.
pub fn push_unit(buf: &mut Vec<u8>, x: f64) {
    let ax = x.abs();
    if ax.is_nan() || ax < 1e-7 {
        buf.extend_from_slice(b"0e0");
        return;
    }
    if x < 0.0 {
        buf.push(b'-');
    }
    let ax = ax.min(1.0);
    // 10^-k ≤ ax < 10^(1-k) (k = 0: ax = 1); powers of ten up to 1e13 are exact.
    const TEN: [f64; 14] = [
        1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13,
    ];
    let mut k = 0;
    while k < 7 && ax * TEN[k] < 1.0 {
        k += 1;
    }
    let mut m = (ax * TEN[k + 6]).round() as u32;
    if m >= 10_000_000 {
        // Rounded up to the next power of ten.
        m = 1_000_000;
        k -= 1;
    }
    let mut d = [0u8; 8];
    let mut r = m;
    for i in (0..7).rev() {
        let idx = if i == 0 { 0 } else { i + 1 };
        d[idx] = b'0' + (r % 10) as u8;
        r /= 10;
    }
    d[1] = b'.';
    buf.extend_from_slice(&d);
    match k {
        0 => buf.extend_from_slice(b"e0"),
        _ => {
            buf.extend_from_slice(b"e-");
            buf.push(b'0' + k as u8);
        }
    }
}

/// Append `s`, `ryu`'s shortest text of a finite value of magnitude `ax`, in `{:e}`'s
/// `d.ddde±x` form. `false` (nothing appended) when the value lies exactly half-way between
/// two shortest candidates, where `ryu` and `{:e}` may round differently.
fn push_sci(buf: &mut Vec<u8>, s: &[u8], ax: f64) -> bool {
    let (neg, s) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        _ => (false, s),
    };
    let (mant, exp) = match s.iter().position(|&c| c == b'e' || c == b'E') {
        Some(i) => {
            let e = &s[i + 1..];
            let (en, e) = match e.first() {
                Some(b'-') => (true, &e[1..]),
                Some(b'+') => (false, &e[1..]),
                _ => (false, e),
            };
            let mut v: i32 = 0;
            for &c in e {
                v = v * 10 + (c - b'0') as i32;
            }
            (&s[..i], if en { -v } else { v })
        }
        None => (s, 0),
    };
    // Digits without the point; `pos` = digits before the point.
    let mut out = [0u8; 48];
    let mut digits = [0u8; 40];
    let mut nd = 0;
    let mut pos: i32 = -1;
    for &c in mant {
        if c == b'.' {
            pos = nd as i32;
        } else {
            digits[nd] = c;
            nd += 1;
        }
    }
    if pos < 0 {
        pos = nd as i32;
    }
    let mut start = 0;
    while start < nd && digits[start] == b'0' {
        start += 1;
        pos -= 1;
    }
    let mut end = nd;
    while end > start && digits[end - 1] == b'0' {
        end -= 1;
    }
    // A tie needs |x|·2^27 to be an integer (see `is_tie`); cheap pre-test.
    if start < end
        && ((ax * 134_217_728.0).fract() == 0.0 || ax >= 1e16)
        && is_tie(&digits[start..end], pos + exp - 1, ax)
    {
        // Exactly half-way between two shortest candidates: `ryu` rounds to even, Rust's
        // `{:e}` rounds up; the caller lets the standard formatter decide (rare).
        return false;
    }
    let mut o = 0;
    if neg {
        out[o] = b'-';
        o += 1;
    }
    if start == end {
        out[o..o + 3].copy_from_slice(b"0e0");
        buf.extend_from_slice(&out[..o + 3]);
        return true;
    }
    out[o] = digits[start];
    o += 1;
    if end - start > 1 {
        out[o] = b'.';
        o += 1;
        let r = &digits[start + 1..end];
        out[o..o + r.len()].copy_from_slice(r);
        o += r.len();
    }
    out[o] = b'e';
    o += 1;
    let e = pos + exp - 1;
    if e < 0 {
        out[o] = b'-';
        o += 1;
    }
    let v = e.unsigned_abs();
    if v >= 100 {
        out[o] = b'0' + (v / 100) as u8;
        out[o + 1] = b'0' + (v / 10 % 10) as u8;
        out[o + 2] = b'0' + (v % 10) as u8;
        o += 3;
    } else if v >= 10 {
        out[o] = b'0' + (v / 10) as u8;
        out[o + 1] = b'0' + (v % 10) as u8;
        o += 2;
    } else {
        out[o] = b'0' + v as u8;
        o += 1;
    }
    buf.extend_from_slice(&out[..o]);
    true
}

/// Whether `ax` (> 0) is exactly the midpoint `(D + 1/2)·10^(e+1−len D)` of the digits `d`
/// (scientific exponent `e`) and the next decimal up.
fn is_tie(d: &[u8], e: i32, ax: f64) -> bool {
    if d.len() > 17 {
        return true; // cannot happen; be safe
    }
    let mut n: u64 = 0;
    for &c in d {
        n = n * 10 + (c - b'0') as u64;
    }
    let n = n * 10 + 5;
    let kk = e - d.len() as i32;
    if kk >= 0 {
        return true; // |x| ≥ 10^17: let the standard formatter handle it
    }
    let m = (-kk) as u32;
    if m > 27 {
        return false; // 5^m > n: the midpoint is not a binary fraction
    }
    let p5 = 5u64.pow(m);
    if !n.is_multiple_of(p5) {
        return false;
    }
    let q = n / p5;
    if q >= 1u64 << 53 {
        return false;
    }
    q as f64 * (0.5f64).powi(m as i32) == ax
}

/// The text `x y z` of every node (scaled by `s`), concatenated, with offsets: each node is
/// formatted once instead of once per triangle corner (about six times), and once for both
/// files of a pair.
pub struct NodeText {
    text: Vec<u8>,
    off: Vec<usize>,
}

impl NodeText {
    /// The text of `nodes` (metres) scaled by `s` (the unit factor).
    pub fn new(nodes: &[P], s: f64) -> Self {
        use rayon::prelude::*;
        let parts: Vec<(Vec<u8>, Vec<usize>)> = nodes
            .par_chunks(32_768)
            .map(|c| {
                let mut rb = ryu::Buffer::new();
                let mut buf = Vec::with_capacity(c.len() * 66);
                let mut off = Vec::with_capacity(c.len());
                for &p in c {
                    let p = scaled(p, s);
                    off.push(buf.len());
                    push_e(&mut buf, p[0], &mut rb);
                    buf.push(b' ');
                    push_e(&mut buf, p[1], &mut rb);
                    buf.push(b' ');
                    push_e(&mut buf, p[2], &mut rb);
                }
                (buf, off)
            })
            .collect();
        let total: usize = parts.iter().map(|p| p.0.len()).sum();
        let mut text = Vec::with_capacity(total);
        let mut off = Vec::with_capacity(nodes.len() + 1);
        for (b, o) in parts {
            let base = text.len();
            off.extend(o.into_iter().map(|x| x + base));
            text.extend_from_slice(&b);
        }
        off.push(text.len());
        NodeText { text, off }
    }
}

fn facets(buf: &mut Vec<u8>, nodes: &[P], nt: &NodeText, tris: &[(u8, [u32; 3])], s: f64) {
    for &(_, tr) in tris {
        let t = [
            scaled(nodes[tr[0] as usize], s),
            scaled(nodes[tr[1] as usize], s),
            scaled(nodes[tr[2] as usize], s),
        ];
        let n = unit_normal(&t);
        buf.extend_from_slice(b"facet normal ");
        push_unit(buf, n[0]);
        buf.push(b' ');
        push_unit(buf, n[1]);
        buf.push(b' ');
        push_unit(buf, n[2]);
        buf.extend_from_slice(b"\nouter loop\n");
        for &v in &tr {
            buf.extend_from_slice(b"vertex ");
            buf.extend_from_slice(&nt.text[nt.off[v as usize]..nt.off[v as usize + 1]]);
            buf.push(b'\n');
        }
        buf.extend_from_slice(b"endloop\nendfacet\n");
    }
}

/// Write `mesh` as ASCII STL with one `solid` per patch. Chunks of facets are formatted in
/// parallel and written in order, so the bytes do not depend on the thread count.
pub fn write_ascii(w: &mut dyn Write, nodes: &[P], mesh: &RegionMesh, s: f64) -> std::io::Result<()> {
    write_ascii_with(w, nodes, &NodeText::new(nodes, s), mesh, s)
}

/// [`write_ascii`] with the node text `nt` (of `nodes` scaled by `s`) made beforehand.
pub fn write_ascii_with(
    w: &mut dyn Write,
    nodes: &[P],
    nt: &NodeText,
    mesh: &RegionMesh,
    s: f64,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    // Facets per chunk and chunks per block: the block's buffers (~1 MB each) are reused
    // from block to block, so the writer touches ~10 MB of fresh memory whatever the file
    // size (fresh pages are costly on VMs) and the bytes it hands to the kernel are still in
    // cache. Fixed sizes: the bytes do not depend on the thread count.
    const CHUNK: usize = 4_096;
    const BLOCK: usize = 8;
    let mut bufs: Vec<Vec<u8>> = (0..BLOCK).map(|_| Vec::with_capacity(CHUNK * 330)).collect();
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
        for block in seg.chunks(CHUNK * BLOCK) {
            let used = block.len().div_ceil(CHUNK);
            bufs[..used]
                .par_iter_mut()
                .zip(block.par_chunks(CHUNK))
                .for_each(|(buf, c)| {
                    buf.clear();
                    facets(buf, nodes, nt, c, s);
                });
            for b in &bufs[..used] {
                w.write_all(b)?;
            }
        }
        w.write_all(format!("endsolid {name}\n").as_bytes())?;
        i = j;
    }
    Ok(())
}

/// A writer that feeds every byte the inner writer accepts, in order, to the linear check
/// that they decode to a mesh ([`crate::check::memory::AsciiStream`]): the export proves the
/// bytes it writes without reading the file back.
pub struct Verified<'w, 'm> {
    inner: &'w mut dyn Write,
    stream: crate::check::memory::AsciiStream<'m>,
}

impl<'w, 'm> Verified<'w, 'm> {
    /// Bytes written through `inner` are checked against `mesh`.
    pub fn new(inner: &'w mut dyn Write, mesh: &'m crate::check::StlMesh) -> Self {
        Verified {
            inner,
            stream: crate::check::memory::AsciiStream::new(mesh),
        }
    }

    /// Whether everything written decodes, by the linear check, to the mesh.
    pub fn finish(self) -> bool {
        self.stream.finish()
    }
}

impl Write for Verified<'_, '_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.stream.feed(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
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

#[cfg(test)]
mod tests {
    #[test]
    fn push_e_matches_std_e() {
        let mut rb = ryu::Buffer::new();
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || crate::geom::xorshift64(&mut state);
        let mut vals = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            1e16,
            1e15,
            123456.0,
            1.5e-5,
            1e-7,
        ];
        for _ in 0..400_000 {
            let b = next();
            let x = f64::from_bits(b);
            if x.is_finite() {
                vals.push(x);
            }
            let u = (b >> 11) as f64 / (1u64 << 53) as f64;
            vals.push(u);
            vals.push(u * 1e-4 - 3e-5);
            vals.push((u * 2.0 - 1.0) as f32 as f64);
        }
        let mut buf = Vec::new();
        for &x in &vals {
            buf.clear();
            super::push_e(&mut buf, x, &mut rb);
            assert_eq!(std::str::from_utf8(&buf).unwrap(), format!("{x:e}"), "{x:?}");
        }
    }

    /// Normal components: seven significant digits (relative error ≤ 5e-7 after parsing),
    /// `0e0` below 1e-7, and the negation's text is the text with a leading `-`.
    #[test]
    fn unit_components_keep_seven_digits() {
        let mut state: u64 = 0xD1B5_4A32_D192_ED03;
        let mut vals: Vec<f64> = vec![
            1.0,
            0.1,
            0.01,
            1e-7,
            9.9999996e-8,
            0.99999995,
            0.099999995,
            0.5,
            1.0 - 1e-17,
        ];
        for k in 0..200_000 {
            let u = (crate::geom::xorshift64(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
            vals.push(u * 10f64.powi(-(k % 9)));
        }
        let mut buf = Vec::new();
        for &x in &vals {
            for y in [x, -x] {
                buf.clear();
                super::push_unit(&mut buf, y);
                let text = std::str::from_utf8(&buf).unwrap();
                let back: f64 = text.parse().unwrap();
                if y.abs() < 1e-7 {
                    assert_eq!(text, "0e0", "{y:e}");
                } else {
                    assert!((back - y).abs() <= 5.0000001e-7 * y.abs(), "{y:e} -> {text}");
                    let (m, e) = text.trim_start_matches('-').split_once('e').unwrap();
                    assert_eq!(m.len(), 8, "{text}");
                    assert!((-7..=0).contains(&e.parse::<i32>().unwrap()), "{text}");
                }
            }
            buf.clear();
            super::push_unit(&mut buf, x);
            let pos = String::from_utf8(buf.clone()).unwrap();
            buf.clear();
            super::push_unit(&mut buf, -x);
            let neg = String::from_utf8(buf.clone()).unwrap();
            assert_eq!(
                neg,
                if pos == "0e0" {
                    pos.clone()
                } else {
                    format!("-{pos}")
                }
            );
        }
    }
}
