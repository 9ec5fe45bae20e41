//! Pairwise-lens estimates of the porosity and the interface area of a periodic union of
//! balls: inclusion–exclusion truncated after the pair terms,
//!
//!   |U| ≈ Σᵢ Vᵢ − Σ_{pairs} |Bᵢ ∩ Bⱼ|,   A ≈ Σᵢ 4πrᵢ² − Σ_{pairs} (cap of i in j + cap of j in i).
//!
//! This is the estimate YADE-era scripts use (NOTES.md §3: it differs from a Monte-Carlo union
//! by ±0.0006 at porosity 0.80). It is exact when no point lies in three balls (the
//! inclusion–exclusion series stops at pairs) and otherwise removes triple regions twice, so
//! by the Bonferroni inequalities the volume is a lower bound of the exact union. It is kept
//! here as the cheap baseline the exact power-cell measures (`foamexport-measure`) are
//! compared with in `docs/accuracy.md`; foamexport itself never uses it for a decision.
//!
//! Pairs are every (pair, periodic image) with centre distance < rᵢ + rⱼ, a ball with its own
//! images included ([`crate::contact::cells::periodic_pairs`]). Nested pairs remove the
//! smaller ball's whole volume and sphere area (its surface lies inside the larger ball).
//!
//! Units: the scene in metres; volumes m³, areas m², `ssa_per_m` m⁻¹, porosity
//! dimensionless.

use crate::contact::cells::periodic_pairs;
use foamexport_api::{PluginError, Scene};
use std::f64::consts::PI;

/// The pairwise-lens estimates of a scene.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PairwiseEstimate {
    /// Σ ball volumes − Σ lens volumes, m³.
    pub union_volume: f64,
    /// `union_volume` / box volume (dimensionless).
    pub porosity: f64,
    /// Σ sphere areas − Σ areas of the caps inside the partner ball, m².
    pub interface_area: f64,
    /// `interface_area` / box volume, m⁻¹.
    pub ssa_per_m: f64,
    /// Overlapping (pair, image) terms used.
    pub pairs: usize,
}

/// Volume of the lens B₁ ∩ B₂ (m³) and the areas (m²) of sphere 1 inside ball 2 and of
/// sphere 2 inside ball 1, for radii `r1`, `r2` and centre distance `d` (metres).
///
/// Separated or tangent balls (d ≥ r₁ + r₂) give zeros; nested ones (d ≤ |r₁ − r₂|) the
/// smaller ball's volume and its whole sphere's area (coincident equal balls: one of them).
pub fn lens(r1: f64, r2: f64, d: f64) -> (f64, f64, f64) {
    // Also catches a NaN distance (no lens).
    if d.is_nan() || d >= r1 + r2 {
        return (0.0, 0.0, 0.0);
    }
    if d <= (r1 - r2).abs() {
        let rs = r1.min(r2);
        let v = 4.0 / 3.0 * PI * rs.powi(3);
        let a = 4.0 * PI * rs * rs;
        return if r1 <= r2 { (v, a, 0.0) } else { (v, 0.0, a) };
    }
    // Distance of the radical plane from each centre (negative: beyond the centre), and the
    // cap heights of each ball on the far side of it.
    let a1 = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
    let a2 = d - a1;
    let h1 = r1 - a1;
    let h2 = r2 - a2;
    let cap = |r: f64, h: f64| PI * h * h * (3.0 * r - h) / 3.0;
    (cap(r1, h1) + cap(r2, h2), 2.0 * PI * r1 * h1, 2.0 * PI * r2 * h2)
}

/// The pairwise-lens estimate of `scene` (module docs). Errors: an invalid scene.
pub fn pairwise_lens(scene: &Scene) -> Result<PairwiseEstimate, PluginError> {
    scene.validate().map_err(PluginError::BadInput)?;
    let b = &scene.periodic_box;
    // periodic_pairs wants centres in [0, edges).
    let pos: Vec<[f64; 3]> = scene
        .spheres
        .iter()
        .map(|s| {
            std::array::from_fn(|a| {
                let l = b.edges[a];
                let v = (s.centre[a] - b.origin[a]).rem_euclid(l);
                if v < l {
                    v
                } else {
                    0.0
                }
            })
        })
        .collect();
    let radii: Vec<f64> = scene.spheres.iter().map(|s| s.radius).collect();
    let mut volume: f64 = radii.iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum();
    let mut area: f64 = radii.iter().map(|r| 4.0 * PI * r * r).sum();
    let pairs = periodic_pairs(&pos, &radii, b.edges, 0.0);
    let mut used = 0;
    for p in &pairs {
        let d = p.displacement(&pos, b.edges);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let (v, a1, a2) = lens(radii[p.i as usize], radii[p.j as usize], dist);
        if v > 0.0 || a1 > 0.0 || a2 > 0.0 {
            used += 1;
        }
        volume -= v;
        area -= a1 + a2;
    }
    let vb = b.volume();
    Ok(PairwiseEstimate {
        union_volume: volume,
        porosity: volume / vb,
        interface_area: area,
        ssa_per_m: area / vb,
        pairs: used,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lens_limits() {
        // Separated and tangent: nothing.
        assert_eq!(lens(1.0, 1.0, 2.0), (0.0, 0.0, 0.0));
        assert_eq!(lens(1.0, 1.0, 3.0), (0.0, 0.0, 0.0));
        // Nested: the small ball, and only the small sphere's area.
        let (v, a1, a2) = lens(1.0, 0.5, 0.2);
        assert!((v - 4.0 / 3.0 * PI * 0.125).abs() < 1e-15);
        assert_eq!(a1, 0.0);
        assert!((a2 - PI).abs() < 1e-15);
        // Equal balls at distance d: V = π(4r + d)(2r − d)²/12; cap area 2πr(r − d/2).
        let (r, d) = (1.0, 0.7);
        let (v, a1, a2) = lens(r, r, d);
        let want = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        assert!((v - want).abs() < 1e-14, "{v} vs {want}");
        assert!((a1 - 2.0 * PI * r * (r - d / 2.0)).abs() < 1e-14 && (a1 - a2).abs() < 1e-14);
        // Continuity at the nested limit d = r₁ − r₂.
        let (v0, _, a0) = lens(1.0, 0.5, 0.5 + 1e-12);
        assert!((v0 - 4.0 / 3.0 * PI * 0.125).abs() < 1e-10 && (a0 - PI).abs() < 1e-10);
    }
}
