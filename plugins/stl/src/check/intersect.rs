//! Self-intersection (part of `stl-manifold`): no edge of one triangle properly crossing
//! another (uniform grid + Shewchuk's exact `orient3d`; pairs that share an edge are not
//! tested, pairs that share one vertex only with the edges away from it).
//!
//! The side of a vertex against another triangle's plane — most of the predicates — comes
//! from that triangle's `Plane`, computed once: a floating-point normal with a rigorous
//! error bound, falling back to `orient3d` only inside the bound; and exactly, from one
//! coordinate difference, for the triangles in an axis plane (the box sides, where
//! `orient3d` is 0 and always takes its slow exact path). Same signs as `orient3d`.
//!
//! [`crossings`] counts for up to two triangle sets at once (the fluid and the solid file
//! share their interface triangles): a pair counts for a set when both triangles belong to
//! it, and each pair with overlapping bounding boxes is tested once, in the first grid cell
//! both boxes share. The counts do not depend on the grid.

use super::{bbox, StlMesh};
use crate::geom::P;
use rayon::prelude::*;

fn o3(a: P, b: P, c: P, d: P) -> f64 {
    let k = |p: P| robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    };
    robust::orient3d(k(a), k(b), k(c), k(d))
}

/// −1, 0 or 1 (`f64::signum` gives 1 for +0).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// What [`Plane::side`] needs of a triangle `u0 u1 u2`, computed once per triangle.
#[derive(Clone, Copy, Debug)]
struct Plane {
    /// fl((u1 − u0) × (u2 − u0)).
    n: P,
    /// 64 ε · max|u1 − u0| · max|u2 − u0| (max-norms): with Σ|w| it bounds the rounding of
    /// n·w against the exact determinant. The error is at most ~16 ε of that product
    /// (differences 1 ε each, cross products 2 ε of the permanent |e1ᵢe2ⱼ| + |e1ⱼe2ᵢ| ≤
    /// 2·max·max, a three-term dot product 3 ε), so the bound holds 4× over.
    scale: f64,
    /// `Some((k, s))` when the triangle lies in the plane x_k = u0_k exactly: the exact
    /// determinant is then (e1 × e2)_k · (p_k − u0_k), with s the exact sign of (e1 × e2)_k
    /// (`orient2d` of the projection) and the difference's sign exact in floating point.
    axis: Option<(usize, f64)>,
}

impl Plane {
    fn new(u0: P, u1: P, u2: P) -> Self {
        let e1 = crate::geom::sub(u1, u0);
        let e2 = crate::geom::sub(u2, u0);
        let m = |e: P| e[0].abs().max(e[1].abs()).max(e[2].abs());
        let axis = (0..3).find(|&k| u0[k] == u1[k] && u0[k] == u2[k]).map(|k| {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let q = |p: P| robust::Coord { x: p[i], y: p[j] };
            (k, sign(robust::orient2d(q(u0), q(u1), q(u2))))
        });
        Plane {
            n: crate::geom::cross(e1, e2),
            scale: 64.0 * f64::EPSILON / 2.0 * m(e1) * m(e2),
            axis,
        }
    }

    /// The sign (−1, 0 or 1) of `o3(u0, u1, u2, p)`, exact; `u` are this plane's corners.
    fn side(&self, u: [P; 3], p: P) -> f64 {
        if let Some((k, s2)) = self.axis {
            // o3 = −(e1 × e2)·(p − u0); a 0 orientation (degenerate triangle) gives 0 too.
            let d = p[k] - u[0][k];
            return if d > 0.0 {
                -s2
            } else if d < 0.0 {
                s2
            } else {
                0.0
            };
        }
        let w = crate::geom::sub(p, u[0]);
        let dv = crate::geom::dot(self.n, w);
        let bound = self.scale * (w[0].abs() + w[1].abs() + w[2].abs());
        if dv > bound {
            -1.0
        } else if dv < -bound {
            1.0
        } else {
            sign(o3(u[0], u[1], u[2], p))
        }
    }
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

/// Count triangle pairs of `m` where an edge of one properly crosses the other.
pub fn self_intersections(m: &StlMesh) -> usize {
    crossings(&m.verts, &m.tris, None)[0]
}

/// Crossing pairs of `tris` (ids into `verts`; equal ids = equal points) per set: `sets[t]`
/// has bit 0 / bit 1 when triangle `t` is in set 0 / 1 (`None`: all in set 0).
pub fn crossings(verts: &[P], tris: &[[u32; 3]], sets: Option<&[u8]>) -> [usize; 2] {
    let n = tris.len();
    if n == 0 {
        return [0, 0];
    }
    let set = |t: usize| sets.map_or(1, |s| s[t]);
    let (lo, hi) = bbox(verts);
    let mut mean = 0.0;
    let tb: Vec<(P, P)> = tris
        .iter()
        .map(|t| {
            let v = [verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]];
            let b = bbox(&v);
            mean += (b.1[0] - b.0[0]).max(b.1[1] - b.0[1]).max(b.1[2] - b.0[2]);
            b
        })
        .collect();
    let planes: Vec<Plane> = tris
        .par_iter()
        .map(|t| Plane::new(verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]))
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
        .map_init(
            Vec::new,
            |cell_boxes: &mut Vec<(P, P, [i64; 3], u8, u32)>, &(i, j)| {
                let key = entries[i].0 as i64;
                // The cell's boxes side by side: its ~k²/2 candidate pairs then read no global
                // array; only the pairs whose boxes overlap load their triangles.
                cell_boxes.clear();
                cell_boxes.extend(entries[i..j].iter().map(|&(_, t)| {
                    let b = &tb[t as usize];
                    (b.0, b.1, c0[t as usize], set(t as usize), t)
                }));
                let mut count = [0usize; 2];
                for (a, &(alo, ahi, ca, aset, ta)) in cell_boxes.iter().enumerate() {
                    for &(blo, bhi, cb, bset, tb2) in &cell_boxes[a + 1..] {
                        let both = aset & bset;
                        if both == 0 {
                            continue;
                        }
                        if (0..3).any(|k| ahi[k] < blo[k] || bhi[k] < alo[k]) {
                            continue;
                        }
                        // Test the pair only in the first cell both boxes share.
                        let first = {
                            let x = ca[0].max(cb[0]);
                            let y = ca[1].max(cb[1]);
                            let z = ca[2].max(cb[2]);
                            (x * dims[1] + y) * dims[2] + z
                        };
                        if first != key {
                            continue;
                        }
                        if tri_pair_crosses(verts, tris, &planes, ta as usize, tb2 as usize) {
                            count[0] += usize::from(both & 1);
                            count[1] += usize::from(both >> 1 & 1);
                        }
                    }
                }
                count
            },
        )
        .reduce(|| [0, 0], |x, y| [x[0] + y[0], x[1] + y[1]])
}

fn tri_pair_crosses(verts: &[P], tris: &[[u32; 3]], planes: &[Plane], a: usize, b: usize) -> bool {
    let (ta, tb) = (tris[a], tris[b]);
    let in_b = |v: u32| v == tb[0] || v == tb[1] || v == tb[2];
    let shared = [in_b(ta[0]), in_b(ta[1]), in_b(ta[2])];
    let corners = |t: [u32; 3]| t.map(|i| verts[i as usize]);
    let (pa, pb) = (corners(ta), corners(tb));
    match shared.iter().filter(|&&s| s).count() {
        0 => {
            // Every edge of each against the other (`seg_crosses`), the side of each vertex
            // against the other's plane computed once.
            let all = |t: &[P; 3], u: &[P; 3], plane: &Plane| {
                let s = [0, 1, 2].map(|k| plane.side(*u, t[k]));
                (0..3).any(|k| edge_crosses(t[k], t[(k + 1) % 3], s[k], s[(k + 1) % 3], u))
            };
            all(&pa, &pb, &planes[b]) || all(&pb, &pa, &planes[a])
        }
        1 => {
            // One shared vertex: only the edge of each opposite it can cross the other.
            let ka = shared.iter().position(|&s| s).unwrap_or(0);
            let kb = tb.iter().position(|&v| v == ta[ka]).unwrap_or(0);
            let far = |t: &[P; 3], k: usize, u: &[P; 3], plane: &Plane| {
                let (p, q) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                edge_crosses(p, q, plane.side(*u, p), plane.side(*u, q), u)
            };
            far(&pa, ka, &pb, &planes[b]) || far(&pb, kb, &pa, &planes[a])
        }
        _ => false, // an edge (or all) shared: not tested
    }
}

/// Whether edge pq, whose ends lie on sides `sp`, `sq` of triangle `u`'s plane, properly
/// crosses `u` (`seg_crosses` with the two plane sides given).
fn edge_crosses(p: P, q: P, sp: f64, sq: f64, u: &[P; 3]) -> bool {
    if !(sp > 0.0 && sq < 0.0 || sp < 0.0 && sq > 0.0) {
        return false;
    }
    let t1 = o3(p, q, u[0], u[1]);
    let t2 = o3(p, q, u[1], u[2]);
    let t3 = o3(p, q, u[2], u[0]);
    t1 > 0.0 && t2 > 0.0 && t3 > 0.0 || t1 < 0.0 && t2 < 0.0 && t3 < 0.0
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
            // Coarse grid values: many exact coplanarities and touchings.
            (crate::geom::xorshift64(&mut state) % 5) as f64 * 0.25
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
        let planes: Vec<Plane> = m
            .tris
            .iter()
            .map(|t| {
                Plane::new(
                    m.verts[t[0] as usize],
                    m.verts[t[1] as usize],
                    m.verts[t[2] as usize],
                )
            })
            .collect();
        let mut hits = 0;
        for a in 0..m.tris.len() {
            for b in a + 1..m.tris.len() {
                let r = reference(&m, a, b);
                assert_eq!(tri_pair_crosses(&m.verts, &m.tris, &planes, a, b), r, "{a} {b}");
                hits += r as usize;
            }
        }
        assert!(hits > 0);
        // Two sets at once count what each set counts alone.
        let sets: Vec<u8> = (0..m.tris.len()).map(|t| [1u8, 2, 3][t % 3]).collect();
        let both = crossings(&m.verts, &m.tris, Some(&sets));
        for (k, bit) in [(0, 1u8), (1, 2u8)] {
            let only: Vec<[u32; 3]> = (0..m.tris.len())
                .filter(|&t| sets[t] & bit != 0)
                .map(|t| m.tris[t])
                .collect();
            assert_eq!(both[k], crossings(&m.verts, &only, None)[0]);
            assert!(both[k] > 0);
        }
    }

    /// `Plane::side` gives `orient3d`'s sign: random points, points nearly on the plane
    /// (one ulp off, and exactly on it), axis-plane and degenerate triangles, at the scale
    /// of the exports (metres, ~1e-4) and at unit scale.
    #[test]
    fn plane_side_matches_orient3d() {
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut rnd = || (crate::geom::xorshift64(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        let mut checked = [0usize; 3];
        for case in 0..200_000 {
            let scale = if case % 2 == 0 { 1e-4 } else { 1.0 };
            let mut pt = || [rnd() * scale, rnd() * scale, rnd() * scale];
            let (u0, mut u1, mut u2) = (pt(), pt(), pt());
            match case % 5 {
                1 => {
                    // In an axis plane.
                    let k = case % 3;
                    u1[k] = u0[k];
                    u2[k] = u0[k];
                }
                2 => u2 = u1, // degenerate
                _ => {}
            }
            let mut p = pt();
            match case % 7 {
                1 => {
                    // On the plane to rounding: a point of the triangle, nudged by an ulp.
                    let (a, b) = (rnd(), rnd());
                    for k in 0..3 {
                        p[k] = u0[k] + a * (u1[k] - u0[k]) + b * (u2[k] - u0[k]);
                    }
                    if case % 2 == 0 {
                        p[0] = f64::from_bits(p[0].to_bits() + 1);
                    }
                }
                2 => p = u1,
                3 => {
                    p = u0;
                    p[(case / 7) % 3] = f64::from_bits(p[(case / 7) % 3].to_bits() + 1);
                }
                _ => {}
            }
            let plane = Plane::new(u0, u1, u2);
            let want = sign(o3(u0, u1, u2, p));
            let got = plane.side([u0, u1, u2], p);
            assert_eq!(got, want, "case {case}: {u0:?} {u1:?} {u2:?} {p:?}");
            checked[(want + 1.0) as usize] += 1;
        }
        assert!(checked.iter().all(|&c| c > 1_000), "{checked:?}");
    }
}
