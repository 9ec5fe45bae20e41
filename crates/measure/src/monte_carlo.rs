//! Monte-Carlo estimates of the porosity and the interface area: the independent cross-check
//! of the exact power-cell measures (it shares only the neighbour grid with them).
//!
//! Determinism: the samples are split into fixed chunks (porosity) or per-sphere streams
//! (area), each drawn from its own ChaCha8 stream of the seed, so the estimate does not depend
//! on the number of threads.

use crate::neighbours::{Grid, P3};
use crate::{MeasureError, Prepared};
use foamexport_api::Scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

/// A Monte-Carlo estimate with its standard error (same units as the value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// One standard error of the estimate (binomial).
    pub std_error: f64,
}

impl Estimate {
    /// |x − value| in standard errors (infinite if the error is 0 and x differs).
    pub fn z_score(&self, x: f64) -> f64 {
        let d = (x - self.value).abs();
        if d == 0.0 {
            0.0
        } else {
            d / self.std_error
        }
    }
}

const CHUNK: u64 = 1 << 16;

/// Whether `p` (scaled, inside the box) lies strictly inside some ball image.
fn inside_union(prep: &Prepared, grid: &Grid, p: P3) -> bool {
    let mut hit = false;
    grid.for_each_candidate(p, prep.r_max, |j, shift| {
        if hit {
            return;
        }
        let d = grid.image_diff(p, prep.centres[j], shift);
        let r = prep.radii[j];
        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r * r {
            hit = true;
        }
    });
    hit
}

/// Estimate the porosity (union volume / box volume) from `samples` uniform points in the box.
pub fn monte_carlo_porosity(scene: &Scene, samples: u64, seed: u64) -> Result<Estimate, MeasureError> {
    let prep = Prepared::new(scene)?;
    if samples == 0 {
        return Err(MeasureError::NoSamples);
    }
    if prep.radii.is_empty() {
        return Ok(Estimate {
            value: 0.0,
            std_error: 0.0,
        });
    }
    let grid = Grid::new(&prep.centres, prep.edges, 0.5 * prep.r_max);
    let chunks = samples.div_ceil(CHUNK);
    let hits: u64 = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(c);
            let count = CHUNK.min(samples - c * CHUNK);
            let mut hits = 0u64;
            for _ in 0..count {
                let p = [
                    rng.random::<f64>() * prep.edges[0],
                    rng.random::<f64>() * prep.edges[1],
                    rng.random::<f64>() * prep.edges[2],
                ];
                if inside_union(&prep, &grid, p) {
                    hits += 1;
                }
            }
            hits
        })
        .collect::<Vec<u64>>()
        .into_iter()
        .sum();
    let p = hits as f64 / samples as f64;
    Ok(Estimate {
        value: p,
        std_error: (p * (1.0 - p) / samples as f64).sqrt(),
    })
}

/// Estimate the interface area (m²) of the union: `samples_per_sphere` uniform points on each
/// sphere, counting those not strictly inside any other ball or image. Exact duplicates of an
/// earlier sphere contribute nothing (the earlier one owns the shared surface).
pub fn monte_carlo_interface_area(
    scene: &Scene,
    samples_per_sphere: u64,
    seed: u64,
) -> Result<Estimate, MeasureError> {
    let prep = Prepared::new(scene)?;
    if samples_per_sphere == 0 {
        return Err(MeasureError::NoSamples);
    }
    let n = prep.radii.len();
    if n == 0 {
        return Ok(Estimate {
            value: 0.0,
            std_error: 0.0,
        });
    }
    let grid = Grid::new(&prep.centres, prep.edges, 0.5 * prep.r_max);
    let per: Vec<(f64, f64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let c = prep.centres[i];
            let r = prep.radii[i];
            // Exact duplicate of an earlier sphere?
            let mut duplicate = false;
            grid.for_each_candidate(c, 1e-6 * r, |j, shift| {
                if j < i && shift == [0, 0, 0] && prep.centres[j] == c && prep.radii[j] == r {
                    duplicate = true;
                }
            });
            if duplicate {
                return (0.0, 0.0);
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let mut exposed = 0u64;
            for _ in 0..samples_per_sphere {
                let z = 2.0 * rng.random::<f64>() - 1.0;
                let phi = std::f64::consts::TAU * rng.random::<f64>();
                let s = (1.0 - z * z).max(0.0).sqrt();
                let p = [c[0] + r * s * phi.cos(), c[1] + r * s * phi.sin(), c[2] + r * z];
                // Wrap into the box, remembering the shift w so that ball i itself (the image
                // with shift −w) can be excluded.
                let mut q = p;
                let mut w = [0i32; 3];
                for k in 0..3 {
                    let f = (p[k] / prep.edges[k]).floor();
                    w[k] = f as i32;
                    q[k] = p[k] - f * prep.edges[k];
                    if q[k] >= prep.edges[k] {
                        q[k] -= prep.edges[k];
                        w[k] += 1;
                    }
                    if q[k] < 0.0 {
                        q[k] = 0.0;
                    }
                }
                let mut covered = false;
                grid.for_each_candidate(q, prep.r_max, |j, shift| {
                    if covered || (j == i && shift == [-w[0], -w[1], -w[2]]) {
                        return;
                    }
                    let d = grid.image_diff(q, prep.centres[j], shift);
                    let rj = prep.radii[j];
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rj * rj {
                        covered = true;
                    }
                });
                if !covered {
                    exposed += 1;
                }
            }
            let a = 4.0 * std::f64::consts::PI * r * r;
            let f = exposed as f64 / samples_per_sphere as f64;
            (a * f, a * a * f * (1.0 - f) / samples_per_sphere as f64)
        })
        .collect();
    let mut value = 0.0;
    let mut var = 0.0;
    for (v, s2) in per {
        value += v;
        var += s2;
    }
    let s2 = prep.scale * prep.scale;
    Ok(Estimate {
        value: value * s2,
        std_error: var.sqrt() * s2,
    })
}
