//! Periodic cell grid: finds every ball image within a reach of a point in O(1) per query.
//!
//! Why a grid and not a k-d tree: the balls of a foam have bounded radii and a roughly uniform
//! density, so a uniform grid with about one ball per cell answers "all images within
//! distance R of p" by scanning the cells that meet the cube [p − R, p + R]. The periodic
//! images are handled by "virtual" cell indices: a virtual index `v` along an axis maps to the
//! real cell `v mod n` and the lattice shift `floor(v / n)`. When the box is thinner than the
//! reach (tests with N = 1, 2, 3 balls, or a ball overlapping its own images) the scanned range
//! simply spans several periods, and the same real cell is visited once per distinct shift, so
//! every image is enumerated exactly once.

/// Coordinates are relative to the box origin (in `[0, L)` along every axis).
pub(crate) type P3 = [f64; 3];

/// Relative safety margin on the reach so that rounding in `floor(x / cell)` can never hide a
/// neighbour in the next cell.
const REACH_MARGIN: f64 = 1e-9;

/// A periodic uniform grid over the centres of a set of balls.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    n: [usize; 3],
    cell: [f64; 3],
    edges: [f64; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// Build a grid for `centres` (relative to the box origin, in `[0, L)`) in a box of
    /// `edges`, with cells about `min_cell` wide or wider (about one ball per cell).
    pub(crate) fn new(centres: &[P3], edges: [f64; 3], min_cell: f64) -> Grid {
        let count = centres.len().max(1);
        let volume = edges[0] * edges[1] * edges[2];
        // About one ball per cell, and never many more cells than balls.
        let mut target = min_cell.max((volume / count as f64).cbrt());
        if !(target.is_finite() && target > 0.0) {
            target = edges[0].max(edges[1]).max(edges[2]);
        }
        let mut n = [1usize; 3];
        loop {
            for k in 0..3 {
                n[k] = ((edges[k] / target).floor() as usize).clamp(1, 1 << 20);
            }
            let total = n[0] as u128 * n[1] as u128 * n[2] as u128;
            if total <= 4 * count as u128 + 64 {
                break;
            }
            target *= 1.25;
        }
        let cell = [
            edges[0] / n[0] as f64,
            edges[1] / n[1] as f64,
            edges[2] / n[2] as f64,
        ];
        let ncells = n[0] * n[1] * n[2];
        let mut grid = Grid {
            n,
            cell,
            edges,
            start: vec![0; ncells + 1],
            items: vec![0; centres.len()],
        };
        let ids: Vec<usize> = centres.iter().map(|c| grid.cell_id(*c)).collect();
        for &id in &ids {
            grid.start[id + 1] += 1;
        }
        for c in 0..ncells {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &id) in ids.iter().enumerate() {
            grid.items[fill[id] as usize] = i as u32;
            fill[id] += 1;
        }
        grid
    }

    /// The ball indices sorted by cell (a spatially coherent order).
    pub(crate) fn cell_order(&self) -> impl Iterator<Item = usize> + '_ {
        self.items.iter().map(|&i| i as usize)
    }

    fn index(&self, p: P3) -> [usize; 3] {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let t = (p[k] / self.cell[k]).floor();
            idx[k] = if t > 0.0 {
                (t as usize).min(self.n[k] - 1)
            } else {
                0
            };
        }
        idx
    }

    fn cell_id(&self, p: P3) -> usize {
        let idx = self.index(p);
        (idx[2] * self.n[1] + idx[1]) * self.n[0] + idx[0]
    }

    /// Call `f(j, shift)` for every ball `j` and lattice shift such that the image
    /// `centre_j + shift ∘ L` may lie at distance `< reach` from `p` (a superset; the caller
    /// tests the distance). Only cells meeting the ball of radius `reach` around `p` are
    /// scanned, a row of cells along x at a time. Visit order is deterministic.
    pub(crate) fn for_each_candidate(&self, p: P3, reach: f64, mut f: impl FnMut(usize, [i32; 3])) {
        let lmax = self.edges[0].max(self.edges[1]).max(self.edges[2]);
        let reach = reach.max(0.0) * (1.0 + REACH_MARGIN) + 8.0 * f64::EPSILON * lmax;
        let r2 = reach * reach;
        let c = self.cell;
        let n = self.n;
        let gap = |x: f64, v: i64, c: f64| {
            let lo = v as f64 * c;
            (lo - x).max(x - (lo + c)).max(0.0)
        };
        let lo_z = ((p[2] - reach) / c[2]).floor() as i64;
        let hi_z = ((p[2] + reach) / c[2]).floor() as i64;
        let lo_y = ((p[1] - reach) / c[1]).floor() as i64;
        let hi_y = ((p[1] + reach) / c[1]).floor() as i64;
        for vz in lo_z..=hi_z {
            let gz = gap(p[2], vz, c[2]);
            let rz2 = r2 - gz * gz;
            if rz2 < 0.0 {
                continue;
            }
            let (rz, sz) = wrap(vz, n[2]);
            for vy in lo_y..=hi_y {
                let gy = gap(p[1], vy, c[1]);
                let ryz2 = rz2 - gy * gy;
                if ryz2 < 0.0 {
                    continue;
                }
                let (ry, sy) = wrap(vy, n[1]);
                let w = ryz2.sqrt();
                let lo_x = ((p[0] - w) / c[0]).floor() as i64;
                let hi_x = ((p[0] + w) / c[0]).floor() as i64;
                let row = (rz * n[1] + ry) * n[0];
                let mut vx = lo_x;
                while vx <= hi_x {
                    let (rx, sx) = wrap(vx, n[0]);
                    // A run of cells in the same period: contiguous in `items`.
                    let len = (hi_x - vx).min((n[0] - 1 - rx) as i64) as usize;
                    let a = self.start[row + rx] as usize;
                    let b = self.start[row + rx + len + 1] as usize;
                    for &j in &self.items[a..b] {
                        f(j as usize, [sx, sy, sz]);
                    }
                    vx += len as i64 + 1;
                }
            }
        }
    }

    /// The vector from `p` to the image `q + shift ∘ L`, computed as `(q − p) + shift ∘ L` so
    /// that the two sides of a pair get bit-identical (negated) vectors.
    pub(crate) fn image_diff(&self, p: P3, q: P3, shift: [i32; 3]) -> P3 {
        [
            (q[0] - p[0]) + shift[0] as f64 * self.edges[0],
            (q[1] - p[1]) + shift[1] as f64 * self.edges[1],
            (q[2] - p[2]) + shift[2] as f64 * self.edges[2],
        ]
    }
}

fn wrap(v: i64, n: usize) -> (usize, i32) {
    let n = n as i64;
    (v.rem_euclid(n) as usize, v.div_euclid(n) as i32)
}

/// One overlapping neighbour of a ball: the image `centre_j + shift ∘ L` at distance `d`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Neighbour {
    pub j: usize,
    pub shift: [i32; 3],
    /// Vector from the ball's centre to the image centre.
    pub diff: P3,
    /// Its length.
    pub d: f64,
}

/// Every image (other than the ball itself) that overlaps ball `i`: distance `d < r_i + r_j`.
/// The list is in the grid's deterministic visit order.
pub(crate) fn overlapping(
    grid: &Grid,
    centres: &[P3],
    radii: &[f64],
    r_max: f64,
    i: usize,
    out: &mut Vec<Neighbour>,
) {
    out.clear();
    let ci = centres[i];
    let ri = radii[i];
    grid.for_each_candidate(ci, ri + r_max, |j, shift| {
        if j == i && shift == [0, 0, 0] {
            return;
        }
        let sum = ri + radii[j];
        let diff = grid.image_diff(ci, centres[j], shift);
        let d2 = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2];
        if d2 > sum * sum * (1.0 + 1e-12) {
            return;
        }
        let d = d2.sqrt();
        if d < sum {
            out.push(Neighbour { j, shift, diff, d });
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over a wide shift range agrees with the grid, including thin boxes.
    #[test]
    fn grid_matches_brute_force() {
        let edges = [1.0, 0.7, 2.3];
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 25;
        let centres: Vec<P3> = (0..n)
            .map(|_| [rnd() * edges[0], rnd() * edges[1], rnd() * edges[2]])
            .collect();
        let radii: Vec<f64> = (0..n).map(|_| 0.05 + 0.6 * rnd()).collect();
        let rmax = radii.iter().cloned().fold(0.0, f64::max);
        for min_cell in [0.0, 0.05, 0.3, 2.0 * rmax] {
            let grid = Grid::new(&centres, edges, min_cell);
            let mut out = Vec::new();
            for i in 0..n {
                overlapping(&grid, &centres, &radii, rmax, i, &mut out);
                let mut got: Vec<(usize, [i32; 3])> = out.iter().map(|nb| (nb.j, nb.shift)).collect();
                got.sort();
                let mut want = Vec::new();
                for j in 0..n {
                    for sx in -4..=4 {
                        for sy in -4..=4 {
                            for sz in -4..=4 {
                                let s = [sx, sy, sz];
                                if j == i && s == [0, 0, 0] {
                                    continue;
                                }
                                let d = grid.image_diff(centres[i], centres[j], s);
                                let d = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                                if d < radii[i] + radii[j] {
                                    want.push((j, s));
                                }
                            }
                        }
                    }
                }
                want.sort();
                assert_eq!(got, want, "ball {i}");
            }
        }
    }
}
