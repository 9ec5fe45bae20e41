//! Folding periodic images back onto one primitive per bubble.
//!
//! Generators such as SVPGen list a bubble that crosses the box boundary once per periodic
//! image; a plain list may repeat a sphere the same way. Once every centre is wrapped into
//! the box those images land on (nearly) the same point. Two spheres are the same bubble when
//! their wrapped centres are within `tolerance` (Euclidean, minimum-image) and their radii
//! differ by at most `tolerance`; the relation is closed transitively (union-find).
//!
//! Neighbours are found with a hashed cell grid whose cells are at least `tolerance` wide,
//! so the cost is linear in the number of spheres rather than quadratic (SVPGen files can
//! have 10⁵ lines).

use foamexport_api::{PeriodicBox, PluginError, Sphere};
use std::collections::HashMap;

/// Default fold tolerance, metres: SVPGen writes 6 significant digits, so images of a
/// millimetre-scale bubble differ by about 10⁻⁹ m; 1 µm is far above that and far below any
/// real distance between distinct bubbles.
pub const DEFAULT_FOLD_TOLERANCE: f64 = 1e-6;

/// Upper bound on cells per axis (keeps the cell index arithmetic far from overflow).
const MAX_CELLS_PER_AXIS: f64 = (1u64 << 20) as f64;

/// One sphere offered to [`fold`].
#[derive(Debug, Clone, Copy)]
pub struct Candidate {
    /// The sphere with its centre already wrapped into the box.
    pub sphere: Sphere,
    /// Whether this copy should be kept over its images (e.g. it was inside the source box).
    pub preferred: bool,
}

/// The tolerance from `--fold-tolerance`, or the default; must be finite and >= 0.
pub fn resolve_tolerance(option: Option<f64>) -> Result<f64, PluginError> {
    match option {
        None => Ok(DEFAULT_FOLD_TOLERANCE),
        Some(t) if t.is_finite() && t >= 0.0 => Ok(t),
        Some(t) => Err(PluginError::BadInput(format!(
            "fold tolerance {t:e} is not a finite length >= 0"
        ))),
    }
}

struct UnionFind(Vec<usize>);

impl UnionFind {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    /// Join two sets; the smaller index becomes the root, so a root is its set's first member.
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi] = lo;
        }
    }
}

/// Fold images: returns the indices (ascending, i.e. in input order) of the candidates kept,
/// one per bubble. The kept member of a bubble is its first preferred candidate, or its first
/// candidate if none is preferred. Centres must lie in `b` (use [`PeriodicBox::wrap`]).
pub fn fold(b: &PeriodicBox, candidates: &[Candidate], tolerance: f64) -> Vec<usize> {
    let mut n = [1i64; 3];
    let mut cell = [0.0f64; 3];
    for k in 0..3 {
        let l = b.edges[k];
        let cells = if tolerance > 0.0 {
            // One cell fewer than fits, so rounding can never make a cell narrower than the
            // tolerance.
            ((l / tolerance).floor() - 1.0).clamp(1.0, MAX_CELLS_PER_AXIS)
        } else {
            MAX_CELLS_PER_AXIS
        };
        n[k] = cells as i64;
        cell[k] = l / cells;
    }
    let index = |p: [f64; 3]| -> [i64; 3] {
        let mut c = [0i64; 3];
        for k in 0..3 {
            let t = ((p[k] - b.origin[k]) / cell[k]).floor();
            c[k] = (t as i64).clamp(0, n[k] - 1);
        }
        c
    };
    let close = |s: &Sphere, t: &Sphere| -> bool {
        if (s.radius - t.radius).abs() > tolerance {
            return false;
        }
        let mut d2 = 0.0;
        for k in 0..3 {
            let l = b.edges[k];
            let d = (s.centre[k] - t.centre[k]).abs();
            let d = d.min((l - d).abs());
            d2 += d * d;
        }
        d2.sqrt() <= tolerance
    };

    let mut uf = UnionFind((0..candidates.len()).collect());
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut neighbours: Vec<[i64; 3]> = Vec::with_capacity(27);
    for (i, c) in candidates.iter().enumerate() {
        let home = index(c.sphere.centre);
        neighbours.clear();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let d = [dx, dy, dz];
                    let mut q = [0i64; 3];
                    for k in 0..3 {
                        q[k] = (home[k] + d[k]).rem_euclid(n[k]);
                    }
                    neighbours.push(q);
                }
            }
        }
        // With fewer than 3 cells on an axis the periodic neighbours repeat.
        neighbours.sort_unstable();
        neighbours.dedup();
        for q in &neighbours {
            if let Some(members) = grid.get(q) {
                for &j in members {
                    if close(&c.sphere, &candidates[j].sphere) {
                        uf.union(i, j);
                    }
                }
            }
        }
        grid.entry(home).or_default().push(i);
    }

    // Per bubble (root): first candidate and first preferred candidate.
    let mut chosen: HashMap<usize, (usize, Option<usize>)> = HashMap::new();
    for (i, c) in candidates.iter().enumerate() {
        let root = uf.find(i);
        let e = chosen.entry(root).or_insert((i, None));
        if c.preferred && e.1.is_none() {
            e.1 = Some(i);
        }
    }
    let mut kept: Vec<usize> = chosen
        .into_values()
        .map(|(first, preferred)| preferred.unwrap_or(first))
        .collect();
    kept.sort_unstable();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(x: f64, y: f64, z: f64, r: f64, preferred: bool) -> Candidate {
        Candidate {
            sphere: Sphere {
                centre: [x, y, z],
                radius: r,
            },
            preferred,
        }
    }

    #[test]
    fn keeps_preferred_member_and_input_order() {
        let b = PeriodicBox::cube(1e-3);
        let c = [
            cand(5e-4, 5e-4, 5e-4, 1e-4, false),
            cand(1e-4, 1e-4, 1e-4, 1e-4, true),
            cand(5e-4 + 1e-7, 5e-4, 5e-4, 1e-4, true),
        ];
        assert_eq!(fold(&b, &c, 1e-6), vec![1, 2]);
    }

    #[test]
    fn folds_across_the_periodic_boundary() {
        let b = PeriodicBox::cube(1e-3);
        let c = [
            cand(1e-3 - 1e-8, 0.0, 0.0, 1e-4, false),
            cand(1e-8, 0.0, 0.0, 1e-4, false),
        ];
        assert_eq!(fold(&b, &c, 1e-6), vec![0]);
    }

    #[test]
    fn tiny_grids_and_zero_tolerance_work() {
        let b = PeriodicBox::cube(1.0);
        let c = [cand(0.1, 0.1, 0.1, 0.1, false), cand(0.1, 0.1, 0.1, 0.1, false)];
        assert_eq!(fold(&b, &c, 0.6), vec![0]);
        assert_eq!(fold(&b, &c, 0.0), vec![0]);
        let d = [cand(0.1, 0.1, 0.1, 0.1, false), cand(0.9, 0.9, 0.9, 0.1, false)];
        assert_eq!(fold(&b, &d, 0.0), vec![0, 1]);
    }
}
