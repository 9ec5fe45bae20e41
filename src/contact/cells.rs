//! A periodic cell grid that enumerates every (pair, periodic image) closer than a cutoff.
//!
//! Works for any box, including boxes smaller than the cutoff (then several images of the
//! same pair, and a ball with its own images, are reported). Cost O(N) for a fixed density.

use rayon::prelude::*;

/// One pair of balls `i ≤ j` with the image of `j` at `x_j + shift ∘ edges`.
///
/// Each unordered contact between ball i and an image of ball j appears exactly once: for
/// `i < j` any shift, for `i == j` (a ball and its own image) only shifts that are
/// lexicographically positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairImage {
    pub i: u32,
    pub j: u32,
    pub shift: [i32; 3],
}

impl PairImage {
    /// Displacement from ball i to the image of ball j.
    #[inline]
    pub fn displacement(&self, pos: &[[f64; 3]], edges: [f64; 3]) -> [f64; 3] {
        let a = pos[self.i as usize];
        let b = pos[self.j as usize];
        [
            b[0] + self.shift[0] as f64 * edges[0] - a[0],
            b[1] + self.shift[1] as f64 * edges[1] - a[1],
            b[2] + self.shift[2] as f64 * edges[2] - a[2],
        ]
    }
}

fn lex_positive(s: [i32; 3]) -> bool {
    s[0] > 0 || (s[0] == 0 && (s[1] > 0 || (s[1] == 0 && s[2] > 0)))
}

/// All (pair, image) with centre distance < `r_i + r_j + extra`.
///
/// `pos` must lie in `[0, edges)` (subtract the box origin and wrap first); `edges` > 0.
/// The output order is deterministic (by i, then by cell offset, then by j) and does not
/// depend on the number of threads.
pub fn periodic_pairs(pos: &[[f64; 3]], radii: &[f64], edges: [f64; 3], extra: f64) -> Vec<PairImage> {
    let n = pos.len();
    assert_eq!(n, radii.len());
    if n == 0 {
        return Vec::new();
    }
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let cut = (2.0 * r_max + extra).max(f64::MIN_POSITIVE);
    let mut nc = [1usize; 3];
    let mut w = [0.0; 3];
    let mut m = [1i64; 3];
    // Keep the grid at most ~2 cells per ball (a very polydisperse scene gets coarser cells).
    let max_cells_axis = ((2 * n) as f64).cbrt().ceil().max(1.0) as usize;
    for k in 0..3 {
        nc[k] = ((edges[k] / cut).floor() as usize).clamp(1, max_cells_axis.max(1));
        w[k] = edges[k] / nc[k] as f64;
        m[k] = ((cut / w[k]).ceil() as i64).max(1);
    }
    let cell_of = |p: &[f64; 3]| -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let v = (p[k] / w[k]).floor();
            c[k] = if v < 0.0 { 0 } else { (v as usize).min(nc[k] - 1) };
        }
        c
    };
    let ncell = nc[0] * nc[1] * nc[2];
    let lin = |c: [usize; 3]| (c[0] * nc[1] + c[1]) * nc[2] + c[2];
    let cells: Vec<[usize; 3]> = pos.iter().map(cell_of).collect();
    let mut start = vec![0u32; ncell + 1];
    for c in &cells {
        start[lin(*c) + 1] += 1;
    }
    for k in 0..ncell {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; n];
    for (i, c) in cells.iter().enumerate() {
        let l = lin(*c);
        items[fill[l] as usize] = i as u32;
        fill[l] += 1;
    }
    // Half shell when every axis has ≥ 2m+1 distinct cells (then no ball meets its own
    // image within the cutoff): offsets lexicographically > 0 take every ball of the
    // neighbour cell, offset 0 only j > i. Otherwise a full shell with the i ≤ j filter.
    let half = (0..3).all(|k| nc[k] as i64 > 2 * m[k]);
    // Balls sorted by cell, with their data contiguous.
    let cdata: Vec<[f64; 4]> = items
        .iter()
        .map(|&j| {
            let p = pos[j as usize];
            [p[0], p[1], p[2], radii[j as usize]]
        })
        .collect();
    let scan = |i: usize, out: &mut Vec<PairImage>| {
        let c = cells[i];
        let pi = pos[i];
        let ri = radii[i];
        for ox in -m[0]..=m[0] {
            let gx = c[0] as i64 + ox;
            let (cx, sx) = (gx.rem_euclid(nc[0] as i64), gx.div_euclid(nc[0] as i64));
            for oy in -m[1]..=m[1] {
                let gy = c[1] as i64 + oy;
                let (cy, sy) = (gy.rem_euclid(nc[1] as i64), gy.div_euclid(nc[1] as i64));
                for oz in -m[2]..=m[2] {
                    let o = [ox as i32, oy as i32, oz as i32];
                    if half && !(o == [0, 0, 0] || lex_positive(o)) {
                        continue;
                    }
                    let gz = c[2] as i64 + oz;
                    let (cz, sz) = (gz.rem_euclid(nc[2] as i64), gz.div_euclid(nc[2] as i64));
                    let shift = [sx as i32, sy as i32, sz as i32];
                    let l = lin([cx as usize, cy as usize, cz as usize]);
                    let off = [
                        sx as f64 * edges[0] - pi[0],
                        sy as f64 * edges[1] - pi[1],
                        sz as f64 * edges[2] - pi[2],
                    ];
                    let (a, b) = (start[l] as usize, start[l + 1] as usize);
                    for (q, &j) in cdata[a..b].iter().zip(&items[a..b]) {
                        let ju = j as usize;
                        let keep = if half {
                            o != [0, 0, 0] || ju > i
                        } else {
                            ju > i || (ju == i && lex_positive(shift))
                        };
                        if !keep {
                            continue;
                        }
                        let d = [q[0] + off[0], q[1] + off[1], q[2] + off[2]];
                        let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        let rc = ri + q[3] + extra;
                        if d2 < rc * rc {
                            out.push(if ju >= i {
                                PairImage {
                                    i: i as u32,
                                    j,
                                    shift,
                                }
                            } else {
                                PairImage {
                                    i: j,
                                    j: i as u32,
                                    shift: [-shift[0], -shift[1], -shift[2]],
                                }
                            });
                        }
                    }
                }
            }
        }
    };
    const CHUNK: usize = 512;
    if n <= CHUNK {
        let mut out = Vec::with_capacity(8 * n);
        for i in 0..n {
            scan(i, &mut out);
        }
        return out;
    }
    let parts: Vec<Vec<PairImage>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::with_capacity(8 * CHUNK);
            for i in b * CHUNK..((b + 1) * CHUNK).min(n) {
                scan(i, &mut out);
            }
            out
        })
        .collect();
    let mut out = Vec::with_capacity(parts.iter().map(Vec::len).sum());
    for p in parts {
        out.extend_from_slice(&p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// All pairs and images by brute force.
    fn brute(pos: &[[f64; 3]], radii: &[f64], e: [f64; 3], extra: f64) -> Vec<PairImage> {
        let mut out = Vec::new();
        let k = 4;
        for i in 0..pos.len() {
            for j in i..pos.len() {
                for sx in -k..=k {
                    for sy in -k..=k {
                        for sz in -k..=k {
                            let s = [sx, sy, sz];
                            if i == j && !lex_positive(s) {
                                continue;
                            }
                            let p = PairImage {
                                i: i as u32,
                                j: j as u32,
                                shift: s,
                            };
                            let d = p.displacement(pos, e);
                            let rc = radii[i] + radii[j] + extra;
                            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc {
                                out.push(p);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    fn key(p: &PairImage) -> (u32, u32, [i32; 3]) {
        (p.i, p.j, p.shift)
    }

    #[test]
    fn grid_equals_brute_force_any_box() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (n, edge) in [(1, 1.5), (2, 2.0), (3, 2.5), (20, 4.0), (60, 9.0), (300, 9.0)] {
            let e = [edge, edge * 1.1, edge * 0.9];
            let pos: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    [
                        rng.random::<f64>() * e[0],
                        rng.random::<f64>() * e[1],
                        rng.random::<f64>() * e[2],
                    ]
                })
                .collect();
            let radii: Vec<f64> = (0..n).map(|_| 0.5 + rng.random::<f64>()).collect();
            let mut a = periodic_pairs(&pos, &radii, e, 0.1);
            let mut b = brute(&pos, &radii, e, 0.1);
            a.sort_by_key(key);
            b.sort_by_key(key);
            assert_eq!(a, b, "n {n} edge {edge}");
        }
    }
}
