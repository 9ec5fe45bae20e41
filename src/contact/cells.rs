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
    /// The pair of ball i and the image of ball j at `shift`, stored with i ≤ j.
    #[inline]
    fn ordered(i: usize, j: usize, shift: [i32; 3]) -> Self {
        if j >= i {
            PairImage {
                i: i as u32,
                j: j as u32,
                shift,
            }
        } else {
            PairImage {
                i: j as u32,
                j: i as u32,
                shift: [-shift[0], -shift[1], -shift[2]],
            }
        }
    }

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

/// A ball of the grid, stored in cell order with its data contiguous.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    p: [f64; 3],
    r: f64,
    j: u32,
}

/// Whether an image shift is lexicographically positive (the one of each ± pair of images
/// of a ball with itself that is listed).
pub(crate) fn lex_positive(s: [i32; 3]) -> bool {
    s[0] > 0 || (s[0] == 0 && (s[1] > 0 || (s[1] == 0 && s[2] > 0)))
}

/// Grid cells per cutoff length along each axis (when the box and count allow).
const CELLS_PER_CUTOFF: f64 = 2.0;

/// Rows of the cell shell to visit: (x offset, y offset, lowest z offset, highest z offset).
/// Cells along z are contiguous in the grid's linear order, so each row is scanned as one or
/// two runs of cells rather than cell by cell (the per-cell overhead dominated with fine
/// cells). With `half`, only rows lexicographically after (0, 0) and the row (0, 0) from
/// z offset 1 are listed; the centre cell is scanned separately.
fn shell_rows(m: [i64; 3], half: bool) -> Vec<[i64; 4]> {
    let mut v = Vec::new();
    for ox in -m[0]..=m[0] {
        for oy in -m[1]..=m[1] {
            if !half || ox > 0 || (ox == 0 && oy > 0) {
                v.push([ox, oy, -m[2], m[2]]);
            } else if ox == 0 && oy == 0 {
                v.push([0, 0, 1, m[2]]);
            }
        }
    }
    v
}

/// ⌊x⌋ for finite x within the i64 range, without a libm call (the default x86-64 target
/// has no SSE4.1 `roundsd`; `floor` was a function call per use in the scan).
#[inline]
fn ifloor(x: f64) -> i64 {
    let v = x as i64;
    if (v as f64) > x {
        v - 1
    } else {
        v
    }
}

/// (g div n, g mod n) (Euclidean) without an integer division in the common cases.
#[inline]
fn wrap_div(g: i64, n: i64) -> (i64, i64) {
    if (0..n).contains(&g) {
        (0, g)
    } else if (-n..0).contains(&g) {
        (-1, g + n)
    } else if (n..2 * n).contains(&g) {
        (1, g - n)
    } else {
        (g.div_euclid(n), g.rem_euclid(n))
    }
}

/// All (pair, image) with centre distance < `r_i + r_j + extra`.
///
/// `pos` must lie in `[0, edges)` (subtract the box origin and wrap first); `edges` > 0.
/// The output order is deterministic (by i, then by cell offset, then by j) and does not
/// depend on the number of threads.
pub fn periodic_pairs(pos: &[[f64; 3]], radii: &[f64], edges: [f64; 3], extra: f64) -> Vec<PairImage> {
    let parts = periodic_pairs_parts(pos, radii, edges, extra);
    if parts.len() == 1 {
        return parts.into_iter().next().unwrap_or_default();
    }
    let mut out = Vec::with_capacity(parts.iter().map(Vec::len).sum());
    for p in parts {
        out.extend_from_slice(&p);
    }
    out
}

/// [`periodic_pairs`] as consecutive parts (their concatenation is its output), so that a
/// caller can convert them in parallel into its own reused buffer.
pub fn periodic_pairs_parts(
    pos: &[[f64; 3]],
    radii: &[f64],
    edges: [f64; 3],
    extra: f64,
) -> Vec<Vec<PairImage>> {
    if pos.is_empty() {
        return vec![Vec::new()];
    }
    Grid::new(pos, radii, edges, extra, extra).all_pairs(pos, radii)
}

/// A periodic cell grid of balls (centres in [0, edges)), kept so that the balls near a
/// point can be found later ([`Grid::near`]): a Verlet list whose few fast balls moved past
/// their skin is repaired by re-listing only their pairs.
#[derive(Debug, Clone)]
pub struct Grid {
    edges: [f64; 3],
    /// The cutoff beyond r_i + r_j of [`Grid::all_pairs`].
    extra: f64,
    r_max: f64,
    /// Cells per axis, cell widths, and the shell half-width of [`Grid::all_pairs`] (m)
    /// and of [`Grid::near`] (m_near), in cells.
    nc: [usize; 3],
    w: [f64; 3],
    m: [i64; 3],
    m_near: [i64; 3],
    /// Whether the half shell applies (see [`Grid::new`]).
    half: bool,
    cells: Vec<[usize; 3]>,
    start: Vec<u32>,
    cdata: Vec<Candidate>,
    /// Per axis x, y: (cell + offset) → (wrapped cell, image shift), offsets up to the
    /// larger shell.
    wrap_tables: Vec<Vec<(usize, i32)>>,
    rows_near: Vec<[i64; 4]>,
}

impl Grid {
    /// The grid of balls at `pos` (in [0, edges)), sized for the cutoff r_i + r_j + `extra`
    /// of [`Grid::all_pairs`], and able to answer [`Grid::near`] with a reach of up to
    /// `near_extra` (≥ `extra`) beyond r_i + r_j.
    pub fn new(pos: &[[f64; 3]], radii: &[f64], edges: [f64; 3], extra: f64, near_extra: f64) -> Self {
        let n = pos.len();
        assert_eq!(n, radii.len());
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        let cut = (2.0 * r_max + extra).max(f64::MIN_POSITIVE);
        let cut_near = (2.0 * r_max + near_extra.max(extra)).max(f64::MIN_POSITIVE);
        let mut nc = [1usize; 3];
        let mut w = [0.0; 3];
        let mut m = [1i64; 3];
        let mut m_near = [1i64; 3];
        // Keep the grid at most ~2 cells per ball (a very polydisperse scene gets coarser cells).
        let max_cells_axis = ((2 * n.max(1)) as f64).cbrt().ceil().max(1.0) as usize;
        for k in 0..3 {
            // Cells of half the cutoff (m = 2): the scanned shell is 2.5 cutoffs wide instead of
            // 3, i.e. ~40 % fewer candidate pairs (measured: the list rebuild dominated).
            nc[k] = ((edges[k] * CELLS_PER_CUTOFF / cut).floor() as usize).clamp(1, max_cells_axis.max(1));
            w[k] = edges[k] / nc[k] as f64;
            m[k] = ((cut / w[k]).ceil() as i64).max(1);
            m_near[k] = ((cut_near / w[k]).ceil() as i64).max(m[k]);
        }
        let cell_of = |p: &[f64; 3]| -> [usize; 3] {
            let mut c = [0usize; 3];
            for k in 0..3 {
                let v = ifloor(p[k] / w[k]);
                c[k] = if v < 0 { 0 } else { (v as usize).min(nc[k] - 1) };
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
        let cdata: Vec<Candidate> = items
            .iter()
            .map(|&j| {
                let p = pos[j as usize];
                Candidate {
                    p,
                    r: radii[j as usize],
                    j,
                }
            })
            .collect();
        // Per axis: (cell + offset) → (wrapped cell, image shift), without integer division.
        let wrap_tables: Vec<Vec<(usize, i32)>> = (0..2)
            .map(|k| {
                let (n_k, m_k) = (nc[k] as i64, m_near[k]);
                (0..n_k)
                    .flat_map(|c| (-m_k..=m_k).map(move |o| c + o))
                    .map(|g| (g.rem_euclid(n_k) as usize, g.div_euclid(n_k) as i32))
                    .collect()
            })
            .collect();
        Grid {
            edges,
            extra,
            r_max,
            nc,
            w,
            m,
            m_near,
            half,
            cells,
            start,
            cdata,
            wrap_tables,
            rows_near: shell_rows(m_near, false),
        }
    }

    /// Every (pair, image) of the grid's balls closer than r_i + r_j + `extra` (the output of
    /// [`periodic_pairs`], as consecutive parts). `pos` and `radii` are the grid's input.
    pub fn all_pairs(&self, pos: &[[f64; 3]], radii: &[f64]) -> Vec<Vec<PairImage>> {
        let n = pos.len();
        let rows = shell_rows(self.m, self.half);
        let extra = self.extra;
        let scan = |i: usize, out: &mut Vec<PairImage>| {
            let c = self.cells[i];
            if self.half {
                let l = self.lin(c);
                self.visit(i, pos[i], radii[i], l, l, [0; 3], true, out);
            }
            self.runs(
                pos[i],
                c,
                radii[i] + self.r_max + extra,
                &rows,
                |la, lb, shift| self.visit(i, pos[i], radii[i], la, lb, shift, false, out),
            );
        };
        const CHUNK: usize = 512;
        if n <= CHUNK {
            let mut out = Vec::with_capacity(8 * n);
            for i in 0..n {
                scan(i, &mut out);
            }
            return vec![out];
        }
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|b| {
                let mut out = Vec::with_capacity(8 * CHUNK);
                for i in b * CHUNK..((b + 1) * CHUNK).min(n) {
                    scan(i, &mut out);
                }
                out
            })
            .collect()
    }

    /// Calls `f(j, shift)` for every ball j of the grid and every image shift with
    /// |x_j + shift ∘ edges − p| < r + r_j + `reach` (grid centres; `p` in [0, edges),
    /// `reach` at most the grid's `near_extra`), in cell order. Ball indices are the
    /// grid's input order; a ball at p itself is reported too (at shift 0).
    pub fn near(&self, p: [f64; 3], r: f64, reach: f64, mut f: impl FnMut(u32, [i32; 3])) {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let v = ifloor(p[k] / self.w[k]);
            c[k] = if v < 0 {
                0
            } else {
                (v as usize).min(self.nc[k] - 1)
            };
        }
        self.runs(p, c, r + self.r_max + reach, &self.rows_near, |la, lb, shift| {
            let off = [
                shift[0] as f64 * self.edges[0] - p[0],
                shift[1] as f64 * self.edges[1] - p[1],
                shift[2] as f64 * self.edges[2] - p[2],
            ];
            for q in &self.cdata[self.start[la] as usize..self.start[lb + 1] as usize] {
                let d = [q.p[0] + off[0], q.p[1] + off[1], q.p[2] + off[2]];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let rc = r + q.r + reach;
                if d2 < rc * rc {
                    f(q.j, shift);
                }
            }
        });
    }

    #[inline]
    fn lin(&self, c: [usize; 3]) -> usize {
        (c[0] * self.nc[1] + c[1]) * self.nc[2] + c[2]
    }

    /// Candidates of the cells with linear indices la..=lb, all at image `shift` of ball i
    /// at `pi` with radius `ri` (the filter of [`Grid::all_pairs`]: each pair once over a
    /// scan of every ball).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn visit(
        &self,
        i: usize,
        pi: [f64; 3],
        ri: f64,
        la: usize,
        lb: usize,
        shift: [i32; 3],
        centre: bool,
        out: &mut Vec<PairImage>,
    ) {
        let off = [
            shift[0] as f64 * self.edges[0] - pi[0],
            shift[1] as f64 * self.edges[1] - pi[1],
            shift[2] as f64 * self.edges[2] - pi[2],
        ];
        // Locals, not fields through `self`: `out.push` writes memory, so the compiler
        // reloaded them on every candidate.
        let (half, extra) = (self.half, self.extra);
        // Lowest j kept: every j (half shell, neighbour cell), j > i (half shell, centre
        // cell) or j ≥ i with j = i only for a lexicographically positive image (full
        // shell); the same filter as testing each candidate, hoisted.
        let j_min = if half && !centre {
            0
        } else if !half && lex_positive(shift) {
            i
        } else {
            i + 1
        };
        for q in &self.cdata[self.start[la] as usize..self.start[lb + 1] as usize] {
            let ju = q.j as usize;
            if ju < j_min {
                continue;
            }
            let d = [q.p[0] + off[0], q.p[1] + off[1], q.p[2] + off[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let rc = ri + q.r + extra;
            if d2 < rc * rc {
                out.push(PairImage::ordered(i, ju, shift));
            }
        }
    }

    /// Calls `f(la, lb, shift)` for every run of cells of the shell `rows`
    /// around the point `pi` in cell `c` that meets the ball of radius `cut` around it (a
    /// per-ball cutoff, e.g. r_i + r_max + extra rather than 2 r_max + extra; rows and z
    /// runs trimmed to that ball). The margin keeps the pruning conservative under
    /// rounding, so the output is exactly that of the untrimmed shell, in its order
    /// (measured: ~3× fewer candidates for the paper's polydispersity).
    #[inline]
    fn runs(
        &self,
        pi: [f64; 3],
        c: [usize; 3],
        cut: f64,
        rows: &[[i64; 4]],
        mut f: impl FnMut(usize, usize, [i32; 3]),
    ) {
        let w = self.w;
        // Distance from coordinate `x` to the (unwrapped) cell interval [g·w, (g+1)·w].
        let gap = |x: f64, g: i64, w: f64| {
            let (lo, hi) = (g as f64 * w, (g + 1) as f64 * w);
            // Plain comparisons: `f64::max`'s NaN rules cost extra instructions here.
            if x < lo {
                lo - x
            } else if x > hi {
                x - hi
            } else {
                0.0
            }
        };
        // z bounds by multiplication: the rounding differs from a division by an ulp or so,
        // far inside the pruning margin below, so the same cells are visited.
        let inv_wz = 1.0 / w[2];
        let nz = self.nc[2] as i64;
        // The wrap tables hold offsets up to the larger shell (m_near).
        let mt = self.m_near;
        let cut_m = cut + 1e-9 * (cut + w[0] + w[1] + w[2]);
        let cut2 = cut_m * cut_m;
        for row in rows {
            let gx = c[0] as i64 + row[0];
            let gy = c[1] as i64 + row[1];
            let (dx, dy) = (gap(pi[0], gx, w[0]), gap(pi[1], gy, w[1]));
            let rxy = dx * dx + dy * dy;
            if rxy >= cut2 {
                continue;
            }
            let h = (cut2 - rxy).sqrt();
            let z_lo = ifloor((pi[2] - h) * inv_wz);
            let z_hi = ifloor((pi[2] + h) * inv_wz);
            let (cx, sx) = self.wrap_tables[0][c[0] * (2 * mt[0] as usize + 1) + (row[0] + mt[0]) as usize];
            let (cy, sy) = self.wrap_tables[1][c[1] * (2 * mt[1] as usize + 1) + (row[1] + mt[1]) as usize];
            let base = self.lin([cx, cy, 0]);
            // Split the z range into runs of one image shift each (bounded: g advances).
            let (mut g, end) = ((c[2] as i64 + row[2]).max(z_lo), (c[2] as i64 + row[3]).min(z_hi));
            while g <= end {
                let (sz, cz) = wrap_div(g, nz);
                let run_end = end.min((sz + 1) * nz - 1);
                let cz = cz as usize;
                let len = (run_end - g) as usize;
                f(base + cz, base + cz + len, [sx, sy, sz as i32]);
                g = run_end + 1;
            }
        }
    }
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

    /// [`Grid::near`] reports exactly the brute-force (ball, image) within its reach of a
    /// query point, in boxes with and without the half shell.
    #[test]
    fn near_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (n, edge) in [(1, 1.5), (3, 2.5), (20, 4.0), (300, 9.0), (2000, 16.0)] {
            let e = [edge, edge * 1.1, edge * 0.9];
            let mut point = || {
                [
                    rng.random::<f64>() * e[0],
                    rng.random::<f64>() * e[1],
                    rng.random::<f64>() * e[2],
                ]
            };
            let pos: Vec<[f64; 3]> = (0..n).map(|_| point()).collect();
            let queries: Vec<[f64; 3]> = (0..30).map(|_| point()).collect();
            let radii: Vec<f64> = (0..n).map(|_| 0.5 + rng.random::<f64>()).collect();
            let grid = Grid::new(&pos, &radii, e, 0.1, 1.2);
            let mut found_any = false;
            for (k, p) in queries.iter().enumerate() {
                let (r, reach) = (0.3 + 0.02 * k as f64, [0.1, 0.7, 1.2][k % 3]);
                let mut a = Vec::new();
                grid.near(*p, r, reach, |j, s| a.push((j, s)));
                let mut b = Vec::new();
                let k4 = 4;
                for (j, q) in pos.iter().enumerate() {
                    for sx in -k4..=k4 {
                        for sy in -k4..=k4 {
                            for sz in -k4..=k4 {
                                let s = [sx, sy, sz];
                                let d: Vec<f64> = (0..3).map(|c| q[c] + s[c] as f64 * e[c] - p[c]).collect();
                                let rc = r + radii[j] + reach;
                                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc {
                                    b.push((j as u32, s));
                                }
                            }
                        }
                    }
                }
                a.sort();
                b.sort();
                found_any |= !b.is_empty();
                assert_eq!(a, b, "n {n} edge {edge} query {k}");
            }
            assert!(found_any, "n {n}: an empty test");
        }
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
