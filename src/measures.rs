//! The exact measures of a scene (`foamexport-measure`) and its contact statistics
//! ([`crate::contact`]), added to the report.

use crate::cli::RunArgs;
use crate::contact::Histogram;
use crate::report::Report;
use foamexport_api::Scene;
use foamexport_measure::UnionMeasures;
use serde::Serialize;

/// `bins` equal bins from 0 to the largest value (the report's histogram convention).
fn histogram_from_zero(values: &[f64], bins: usize) -> Histogram {
    let hi = values.iter().copied().fold(0.0, f64::max);
    if values.is_empty() || hi <= 0.0 {
        return Histogram {
            bin_width: 0.0,
            counts: if values.is_empty() {
                Vec::new()
            } else {
                vec![values.len()]
            },
        };
    }
    let bin_width = hi / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in values {
        counts[((v / bin_width) as usize).min(bins - 1)] += 1;
    }
    Histogram { bin_width, counts }
}

/// Summary of the windows (openings between bubbles).
#[derive(Debug, Serialize)]
struct WindowSummary {
    count: usize,
    equivalent_radius_mean_m: f64,
    equivalent_radius_min_m: f64,
    equivalent_radius_max_m: f64,
    histogram: Histogram,
}

fn window_summary(m: &UnionMeasures) -> WindowSummary {
    let radii: Vec<f64> = m.windows.iter().map(|w| w.equivalent_radius).collect();
    let n = radii.len();
    WindowSummary {
        count: n,
        equivalent_radius_mean_m: if n > 0 {
            radii.iter().sum::<f64>() / n as f64
        } else {
            0.0
        },
        equivalent_radius_min_m: radii.iter().copied().fold(f64::INFINITY, f64::min).min(f64::MAX),
        equivalent_radius_max_m: radii.iter().copied().fold(0.0, f64::max),
        histogram: histogram_from_zero(&radii, 20),
    }
}

/// Measure `scene` and store the figures in `report`; returns the measures for later stages.
pub fn add_to_report(scene: &Scene, args: &RunArgs, report: &mut Report) -> anyhow::Result<UnionMeasures> {
    let m = report.time("measure", || foamexport_measure::measure(scene))?;
    let sum_area: f64 = scene
        .spheres
        .iter()
        .map(|s| 4.0 * std::f64::consts::PI * s.radius * s.radius)
        .sum();
    report.set("porosity", m.porosity);
    report.set("porosity_open", m.clusters.porosity_open);
    report.set("porosity_closed", m.clusters.porosity_closed);
    report.set("union_volume_m3", m.union_volume);
    report.set("interface_area_m2", m.interface_area);
    report.set("ssa_per_m", m.ssa_per_m);
    report.set("ssa_overlap_ratio", m.interface_area / sum_area);
    report.set(
        "clusters",
        serde_json::json!({
            "count": m.clusters.count,
            "isolated": m.clusters.isolated,
            "open_components": m.clusters.open_components,
            "hidden": m.clusters.hidden,
            "porosity_open": m.clusters.porosity_open,
            "porosity_closed": m.clusters.porosity_closed,
        }),
    );
    report.set("windows", window_summary(&m));

    let sigma = args
        .surface_tension
        .unwrap_or(crate::generator::GeneratorParams::default().surface_tension);
    let stats = report.time("contacts", || crate::contact::contact_statistics(scene, sigma));
    report.set("coordination_mean", stats.mean_coordination);
    report.set("coordination_histogram", &stats.coordination_histogram);
    report.set("force_ratio_mean", stats.force_ratio_mean);
    report.set("force_ratio_max", stats.force_ratio_max);
    report.set("unbalanced_force", stats.unbalanced_force);
    report.set("contacts", &stats);

    if let Some(samples) = args.monte_carlo {
        let seed = args.seed.unwrap_or(1);
        let (p, a) = report.time("monte_carlo", || {
            let p = foamexport_measure::monte_carlo_porosity(scene, samples as u64, seed);
            let per_sphere = (samples / scene.spheres.len().max(1)).max(1);
            let a = foamexport_measure::monte_carlo_interface_area(scene, per_sphere as u64, seed);
            (p, a)
        });
        let (p, a) = (p?, a?);
        let v = scene.periodic_box.volume();
        report.set(
            "monte_carlo",
            serde_json::json!({
                "samples": samples,
                "porosity": p.value,
                "porosity_std_error": p.std_error,
                "porosity_z": if p.std_error > 0.0 { (m.porosity - p.value) / p.std_error } else { 0.0 },
                "ssa_per_m": a.value / v,
                "ssa_std_error_per_m": a.std_error / v,
                "ssa_z": if a.std_error > 0.0 { (m.interface_area - a.value) / a.std_error } else { 0.0 },
            }),
        );
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_bins_cover_zero_to_max() {
        let h = histogram_from_zero(&[0.0, 0.5, 1.0, 1.0], 2);
        assert_eq!(h.counts, vec![1, 3]);
        assert_eq!(h.bin_width, 0.5);
        assert_eq!(histogram_from_zero(&[0.0, 0.0], 5).counts, vec![2]);
        assert!(histogram_from_zero(&[], 5).counts.is_empty());
    }
}
