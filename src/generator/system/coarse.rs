//! The relative-displacement Verlet test ([`Coarse`]): a sharper exact test than "the two
//! largest displacements sum to less than the skin", used with full list rebuilds (below
//! the list repairs' threshold).

use super::{keep_top2, PAR_MIN_BUBBLES};
use rayon::prelude::*;

/// Largest displacement since the rebuild for which [`Coarse::still_valid`] applies.
pub(super) const COARSE_U_MAX: f64 = 1.0;

/// Coarse cubic cells (side ≥ 2 r_max + 2 [`COARSE_U_MAX`]) of the centres at the last list
/// rebuild, for a sharper exact Verlet test than the two largest displacements.
///
/// A pair missing from the list had d₀ ≥ r_i + r_j + skin; it can overlap now only if
/// |Δ_i − Δ_j| ≥ skin (Δ: displacement since the rebuild), and then d₀ < 2 r_max + 2 u_max,
/// so i and j sat in the same or adjacent coarse cells. With m_C the mean displacement of
/// cell C and r_C (r′_C) the largest (second largest) |Δ − m_C| in it,
/// |Δ_i − Δ_j| ≤ r_A + |m_A − m_B| + r_B for adjacent cells, ≤ r_A + r′_A within a cell.
/// So the list is still valid while those bounds stay below the skin: a collective
/// (long-wavelength) motion, which the absolute test counts in full, does not force a rebuild.
pub(super) struct Coarse {
    nc: usize,
    /// Bubbles by cell (CSR).
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Coarse {
    pub(super) fn new(wrapped: &[[f64; 3]], radii: &[f64], edge: f64) -> Option<Coarse> {
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        let side = 2.0 * r_max + 2.0 * COARSE_U_MAX;
        let nc = (edge / side).floor();
        if nc.is_nan() || nc < 3.0 {
            return None;
        }
        // Larger cells stay valid (side ≥ the bound); at most 256³ cells.
        let nc = nc.min(256.0) as usize;
        let w = edge / nc as f64;
        let cell = |p: &[f64; 3]| {
            let c = p.map(|x| ((x / w).floor().max(0.0) as usize).min(nc - 1));
            (c[0] * nc + c[1]) * nc + c[2]
        };
        let ncell = nc * nc * nc;
        let mut start = vec![0u32; ncell + 1];
        let cells: Vec<usize> = wrapped.iter().map(cell).collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for k in 0..ncell {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; wrapped.len()];
        for (i, &c) in cells.iter().enumerate() {
            items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        Some(Coarse { nc, start, items })
    }

    /// The test of the type docs (sequential, fixed order; a small margin against rounding).
    pub(super) fn still_valid(&self, pos: &[[f64; 3]], refp: &[[f64; 3]], skin: f64) -> bool {
        let nc = self.nc;
        let ncell = nc * nc * nc;
        let lim = skin * (1.0 - 1e-9);
        let disp = |i: usize| {
            let (p, q) = (pos[i], refp[i]);
            [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
        };
        // Per cell: mean displacement, largest and second largest deviation from it
        // (independent per cell: in parallel for large N, the same values).
        let per_cell = |c: usize| -> ([f64; 3], f64, f64) {
            let members = &self.items[self.start[c] as usize..self.start[c + 1] as usize];
            if members.is_empty() {
                return ([0.0; 3], 0.0, 0.0);
            }
            let mut m = [0.0; 3];
            for &i in members {
                let d = disp(i as usize);
                m = [m[0] + d[0], m[1] + d[1], m[2] + d[2]];
            }
            let inv = 1.0 / members.len() as f64;
            m = m.map(|v| v * inv);
            let mut top = (0.0f64, 0.0f64);
            for &i in members {
                let d = disp(i as usize);
                let e = [d[0] - m[0], d[1] - m[1], d[2] - m[2]];
                keep_top2(&mut top, (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt());
            }
            (m, top.0, top.1)
        };
        let stats: Vec<([f64; 3], f64, f64)> = if pos.len() >= PAR_MIN_BUBBLES {
            (0..ncell).into_par_iter().map(per_cell).collect()
        } else {
            (0..ncell).map(per_cell).collect()
        };
        if stats.iter().any(|&(_, a, b)| a + b >= lim) {
            return false;
        }
        let mean: Vec<[f64; 3]> = stats.iter().map(|s| s.0).collect();
        let r1: Vec<f64> = stats.iter().map(|s| s.1).collect();
        let idx = |x: usize, y: usize, z: usize| (x * nc + y) * nc + z;
        for x in 0..nc {
            for y in 0..nc {
                for z in 0..nc {
                    let a = idx(x, y, z);
                    if self.start[a] == self.start[a + 1] {
                        continue;
                    }
                    // Half of the 26 neighbours suffices (the bound is symmetric).
                    for o in HALF_NEIGHBOURS {
                        let wrap = |c: usize, o: i64| ((c as i64 + o + nc as i64) % nc as i64) as usize;
                        let b = idx(wrap(x, o[0]), wrap(y, o[1]), wrap(z, o[2]));
                        if self.start[b] == self.start[b + 1] {
                            continue;
                        }
                        let dm = [
                            mean[a][0] - mean[b][0],
                            mean[a][1] - mean[b][1],
                            mean[a][2] - mean[b][2],
                        ];
                        let dmn = (dm[0] * dm[0] + dm[1] * dm[1] + dm[2] * dm[2]).sqrt();
                        if r1[a] + r1[b] + dmn >= lim {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}

/// 13 of the 26 neighbour offsets: one of each ± pair.
const HALF_NEIGHBOURS: [[i64; 3]; 13] = [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 1, 0],
    [1, -1, 0],
    [1, 0, 1],
    [1, 0, -1],
    [0, 1, 1],
    [0, 1, -1],
    [1, 1, 1],
    [1, 1, -1],
    [1, -1, 1],
    [1, -1, -1],
];
