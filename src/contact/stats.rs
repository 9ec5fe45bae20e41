//! Contact statistics of any periodic scene (generated or read from a file).

use super::cells::periodic_pairs;
use super::law::{self, T_MAX};
use foamexport_api::Scene;
use std::f64::consts::PI;

/// A histogram with equal bins starting at 0: bin k counts values in [k·w, (k+1)·w).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Histogram {
    pub bin_width: f64,
    pub counts: Vec<usize>,
}

/// Statistics of the contacts (overlaps d < r_i + r_j, all periodic images) of a scene.
///
/// Forces follow the bubble law with surface tension `sigma` (N/m); the force ratio is
/// F/(2πσR̄) with R̄ the pair's mean radius. Contacts beyond the law's domain (δ > 4R̄/e, e.g.
/// nearly coincident spheres in a file) are counted in `contacts_beyond_law` and given the
/// force at the end of the domain continued linearly (the minimiser's extension).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ContactStats {
    /// Number of bubbles.
    pub bubbles: usize,
    /// Number of contacts (a bubble touching its own periodic image counts once per pair of
    /// images, and twice in that bubble's coordination).
    pub contacts: usize,
    /// Mean contacts per bubble, rattlers included as 0.
    pub mean_coordination: f64,
    /// `coordination_histogram[k]` = bubbles with exactly k contacts.
    pub coordination_histogram: Vec<usize>,
    /// Bubbles with no contact at all.
    pub bubbles_without_contact: usize,
    /// δ/R̄ over contacts: mean, 95th percentile (nearest rank), max.
    pub overlap_ratio_mean: f64,
    pub overlap_ratio_p95: f64,
    pub overlap_ratio_max: f64,
    /// Histogram of δ/R̄, bin width 0.01.
    pub overlap_ratio_histogram: Histogram,
    /// F/(2πσR̄) over contacts: mean and max.
    pub force_ratio_mean: f64,
    pub force_ratio_max: f64,
    /// Index pair (i, j) of the contact with the largest force ratio, if any.
    pub force_ratio_max_pair: Option<(usize, usize)>,
    /// Mean contact force, N.
    pub mean_force_n: f64,
    /// max over bubbles |Σ F| / mean contact force (0 without contacts).
    pub unbalanced_force: f64,
    /// Contacts with δ > 4R̄/e (outside the law).
    pub contacts_beyond_law: usize,
    /// σ used, N/m.
    pub surface_tension_n_per_m: f64,
}

/// A contact whose force ratio exceeds a cap.
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize)]
#[error("contact between bubbles {i} and {j} has F/(2πσR̄) = {ratio:.5}, above the cap {cap}")]
pub struct ForceRatioExceeded {
    pub i: usize,
    pub j: usize,
    pub ratio: f64,
    pub cap: f64,
}

impl ContactStats {
    /// `Err` naming the worst contact when `force_ratio_max ≥ cap` (or any contact lies
    /// beyond the law's domain).
    pub fn check_force_ratio(&self, cap: f64) -> Result<(), ForceRatioExceeded> {
        if self.contacts_beyond_law > 0 || self.force_ratio_max >= cap {
            let (i, j) = self.force_ratio_max_pair.unwrap_or((0, 0));
            return Err(ForceRatioExceeded {
                i,
                j,
                ratio: self.force_ratio_max,
                cap,
            });
        }
        Ok(())
    }
}

/// Contact statistics of `scene` with surface tension `sigma` (N/m).
///
/// Uses a periodic cell grid (O(N)), all periodic images (so also boxes smaller than a
/// bubble diameter). Centres outside the box are wrapped first.
pub fn contact_statistics(scene: &Scene, sigma: f64) -> ContactStats {
    let b = &scene.periodic_box;
    let n = scene.spheres.len();
    let pos: Vec<[f64; 3]> = scene
        .spheres
        .iter()
        .map(|s| {
            let w = b.wrap(s.centre);
            [w[0] - b.origin[0], w[1] - b.origin[1], w[2] - b.origin[2]]
        })
        .collect();
    let radii: Vec<f64> = scene.spheres.iter().map(|s| s.radius).collect();
    let pairs = periodic_pairs(&pos, &radii, b.edges, 0.0);
    let mut coord = vec![0usize; n];
    let mut fsum = vec![[0.0f64; 3]; n];
    let mut overlaps = Vec::with_capacity(pairs.len());
    let mut ratio_sum = 0.0;
    let mut ratio_max = 0.0f64;
    let mut max_pair = None;
    let mut force_total = 0.0;
    let mut beyond = 0usize;
    let mut contacts = 0usize;
    for p in &pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        let d = p.displacement(&pos, b.edges);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let delta = radii[i] + radii[j] - dist;
        if delta <= 0.0 {
            continue;
        }
        contacts += 1;
        let rbar = 0.5 * (radii[i] + radii[j]);
        if delta / (4.0 * rbar) > T_MAX {
            beyond += 1;
        }
        let (f_scaled, _) = law::pair_scaled(delta, rbar, law::log_factor_unchecked);
        // pair_scaled with unit mean radius: force / 2πσ (metres); ratio = that / R̄.
        let ratio = f_scaled / rbar;
        let f = 2.0 * PI * sigma * f_scaled;
        coord[i] += 1;
        coord[j] += 1;
        overlaps.push(delta / rbar);
        ratio_sum += ratio;
        if ratio > ratio_max || max_pair.is_none() {
            ratio_max = ratio.max(ratio_max);
            max_pair = Some((i, j));
        }
        force_total += f;
        if dist > 0.0 {
            for k in 0..3 {
                let u = d[k] / dist;
                fsum[i][k] -= f * u;
                fsum[j][k] += f * u;
            }
        }
    }
    let nc = contacts.max(1) as f64;
    let max_coord = coord.iter().cloned().max().unwrap_or(0);
    let mut hist = vec![0usize; max_coord + 1];
    for &c in &coord {
        hist[c] += 1;
    }
    let mean_force = force_total / nc;
    let unbalanced = if contacts == 0 || mean_force == 0.0 {
        0.0
    } else {
        fsum.iter()
            .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
            .fold(0.0, f64::max)
            / mean_force
    };
    let mut sorted = overlaps.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let p95 = if sorted.is_empty() {
        0.0
    } else {
        let rank = ((0.95 * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
        sorted[rank - 1]
    };
    let bw = 0.01;
    let max_ov = sorted.last().cloned().unwrap_or(0.0);
    let mut ov_hist = vec![0usize; (max_ov / bw).floor() as usize + 1];
    let last = ov_hist.len() - 1;
    for &o in &sorted {
        ov_hist[((o / bw).floor() as usize).min(last)] += 1;
    }
    ContactStats {
        bubbles: n,
        contacts,
        mean_coordination: if n == 0 {
            0.0
        } else {
            2.0 * contacts as f64 / n as f64
        },
        coordination_histogram: hist,
        bubbles_without_contact: coord.iter().filter(|&&c| c == 0).count(),
        overlap_ratio_mean: overlaps.iter().sum::<f64>() / nc,
        overlap_ratio_p95: p95,
        overlap_ratio_max: max_ov,
        overlap_ratio_histogram: Histogram {
            bin_width: bw,
            counts: if contacts == 0 { Vec::new() } else { ov_hist },
        },
        force_ratio_mean: ratio_sum / nc,
        force_ratio_max: ratio_max,
        force_ratio_max_pair: max_pair,
        mean_force_n: if contacts == 0 { 0.0 } else { mean_force },
        unbalanced_force: unbalanced,
        contacts_beyond_law: beyond,
        surface_tension_n_per_m: sigma,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Provenance, Sphere};

    fn scene(edge: f64, s: &[([f64; 3], f64)]) -> Scene {
        Scene {
            periodic_box: PeriodicBox::cube(edge),
            spheres: s.iter().map(|&(c, r)| Sphere { centre: c, radius: r }).collect(),
            provenance: Provenance::default(),
        }
    }

    #[test]
    fn pair_across_the_boundary() {
        let r = 1e-4;
        // Centres 0.19 mm apart through the x face: δ = 0.01 mm = 0.1 R.
        let sc = scene(
            1e-3,
            &[([0.05e-3, 0.5e-3, 0.5e-3], r), ([0.86e-3, 0.5e-3, 0.5e-3], r)],
        );
        let st = contact_statistics(&sc, 0.035);
        assert_eq!(st.contacts, 1);
        assert_eq!(st.coordination_histogram, vec![0, 2]);
        assert!((st.overlap_ratio_max - 0.1).abs() < 1e-9);
        assert!((st.force_ratio_max - 0.0186).abs() < 5e-5);
        let f = law::force(0.1 * r, r, 0.035).unwrap();
        assert!((st.mean_force_n - f).abs() < 1e-9 * f);
        // Each bubble feels one contact: unbalanced = 1.
        assert!((st.unbalanced_force - 1.0).abs() < 1e-9);
        assert!(st.check_force_ratio(0.1).is_ok());
        assert!(st.check_force_ratio(0.01).is_err());
    }

    #[test]
    fn rattler_and_self_image() {
        // One bubble larger than half the box touches its own images on ±x, ±y, ±z; the
        // forces cancel.
        let sc = scene(1.0, &[([0.5, 0.5, 0.5], 0.55)]);
        let st = contact_statistics(&sc, 0.035);
        assert_eq!(st.contacts, 3);
        assert_eq!(st.coordination_histogram[6], 1);
        assert!(st.unbalanced_force < 1e-12);
        let sc = scene(1.0, &[([0.2, 0.2, 0.2], 0.1), ([0.7, 0.7, 0.7], 0.1)]);
        let st = contact_statistics(&sc, 0.035);
        assert_eq!(st.contacts, 0);
        assert_eq!(st.bubbles_without_contact, 2);
        assert_eq!(st.mean_coordination, 0.0);
        assert_eq!(st.unbalanced_force, 0.0);
    }

    #[test]
    fn coincident_spheres_are_flagged_not_nan() {
        let sc = scene(1.0, &[([0.5, 0.5, 0.5], 0.1), ([0.5, 0.5, 0.5], 0.1)]);
        let st = contact_statistics(&sc, 0.035);
        assert_eq!(st.contacts_beyond_law, 1);
        assert!(st.force_ratio_max.is_finite());
        assert!(st.check_force_ratio(0.1).is_err());
    }
}
