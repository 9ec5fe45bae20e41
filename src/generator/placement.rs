//! Random sequential addition in the periodic initial volume (scaled units).

use super::GenerateError;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Trials per bubble before placement gives up.
pub const MAX_TRIALS_PER_BUBBLE: usize = 100_000;

/// Result of the placement.
#[derive(Debug, Clone)]
pub struct Placement {
    /// Centres in [0, edge)³, same order as the radii given.
    pub centres: Vec<[f64; 3]>,
    /// Total trial points drawn.
    pub trials: usize,
}

/// Place balls of `radii` (must be sorted largest first) uniformly at random without overlap
/// (strictly: d ≥ r_i + r_j with every periodic image, tangency allowed) in the periodic cube
/// of edge `edge`. `scale` converts to metres for error messages.
pub fn place(radii: &[f64], edge: f64, rng: &mut ChaCha8Rng, scale: f64) -> Result<Placement, GenerateError> {
    let n = radii.len();
    let r_max = radii.first().cloned().unwrap_or(0.0);
    debug_assert!(radii.windows(2).all(|w| w[0] >= w[1]));
    let reach = 2.0 * r_max;
    let max_axis = ((2 * n) as f64).cbrt().ceil().max(1.0) as usize;
    let nc = ((edge / reach).floor() as usize).clamp(1, max_axis);
    let w = edge / nc as f64;
    let m = ((reach / w).ceil() as i64).max(1);
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nc * nc * nc];
    let cell_of = |p: &[f64; 3]| -> [i64; 3] {
        let mut c = [0i64; 3];
        for k in 0..3 {
            c[k] = ((p[k] / w).floor() as i64).clamp(0, nc as i64 - 1);
        }
        c
    };
    let lin = |c: [i64; 3]| ((c[0] as usize * nc) + c[1] as usize) * nc + c[2] as usize;
    let mut centres: Vec<[f64; 3]> = Vec::with_capacity(n);
    let mut trials = 0usize;
    let mut placed_volume = 0.0;
    let ncl = nc as i64;
    for (idx, &r) in radii.iter().enumerate() {
        let fail = |vol: f64| GenerateError::Placement {
            index: idx,
            radius_m: r * scale,
            volume_fraction: vol / edge.powi(3),
            trials: MAX_TRIALS_PER_BUBBLE,
        };
        if 2.0 * r > edge {
            // The ball would overlap its own periodic image.
            return Err(fail(placed_volume));
        }
        let mut ok = false;
        for _ in 0..MAX_TRIALS_PER_BUBBLE {
            trials += 1;
            let p = [
                rng.random::<f64>() * edge,
                rng.random::<f64>() * edge,
                rng.random::<f64>() * edge,
            ];
            let c = cell_of(&p);
            let mut clash = false;
            'scan: for ox in -m..=m {
                let gx = c[0] + ox;
                let sx = gx.div_euclid(ncl) as f64 * edge;
                for oy in -m..=m {
                    let gy = c[1] + oy;
                    let sy = gy.div_euclid(ncl) as f64 * edge;
                    for oz in -m..=m {
                        let gz = c[2] + oz;
                        let sz = gz.div_euclid(ncl) as f64 * edge;
                        let l = lin([gx.rem_euclid(ncl), gy.rem_euclid(ncl), gz.rem_euclid(ncl)]);
                        for &j in &cells[l] {
                            let q = centres[j as usize];
                            let d = [q[0] + sx - p[0], q[1] + sy - p[1], q[2] + sz - p[2]];
                            let rs = r + radii[j as usize];
                            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rs * rs {
                                clash = true;
                                break 'scan;
                            }
                        }
                    }
                }
            }
            if !clash {
                cells[lin(c)].push(idx as u32);
                centres.push(p);
                placed_volume += 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(fail(placed_volume));
        }
    }
    Ok(Placement { centres, trials })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::cells::periodic_pairs;
    use rand::SeedableRng;

    #[test]
    fn no_overlap_minimum_image() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut radii: Vec<f64> = (0..500).map(|_| 0.4 + 1.2 * rng.random::<f64>()).collect();
        radii.sort_by(|a, b| b.total_cmp(a));
        let v: f64 = radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let edge = (v / 0.25).cbrt();
        let p = place(&radii, edge, &mut rng, 1.0).unwrap();
        assert!(p.trials >= 500 && p.trials < 500 * 20);
        // No pair (any image) closer than the sum of radii.
        let pairs = periodic_pairs(&p.centres, &radii, [edge; 3], 0.0);
        assert!(pairs.is_empty(), "{} overlaps", pairs.len());
        // Brute-force minimum image as a second check.
        for i in 0..radii.len() {
            for j in 0..i {
                let mut d2 = 0.0;
                for k in 0..3 {
                    let mut d = p.centres[i][k] - p.centres[j][k];
                    d -= edge * (d / edge).round();
                    d2 += d * d;
                }
                assert!(d2.sqrt() >= radii[i] + radii[j]);
            }
        }
    }

    #[test]
    fn impossible_placement_is_an_error() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let radii = vec![1.0; 50];
        // Sum fraction 0.5/... : IV factor 0.5 means the balls hold twice the box.
        let v = 50.0 * 4.0 / 3.0 * std::f64::consts::PI;
        let edge = (0.5 * v).cbrt();
        match place(&radii, edge, &mut rng, 2e-4) {
            Err(GenerateError::Placement {
                index,
                radius_m,
                volume_fraction,
                ..
            }) => {
                assert!(index > 0 && index < 50);
                assert_eq!(radius_m, 2e-4);
                assert!(volume_fraction > 0.2 && volume_fraction < 1.0);
            }
            other => panic!("{other:?}"),
        }
        // One ball larger than half the box overlaps its own image.
        assert!(place(&[1.0], 1.9, &mut rng, 1.0).is_err());
        assert!(place(&[1.0], 2.0, &mut rng, 1.0).is_ok());
    }
}
