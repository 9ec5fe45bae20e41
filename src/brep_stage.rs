//! The exact B-rep stage: build the fluid/solid boundary representation
//! (`foamexport-brep`), run its own check, and cross-check it against the independent exact
//! measures (`foamexport-measure`): the two share no code, so agreement to 1e-9 is evidence
//! for both.

use crate::report::Report;
use foamexport_api::{CheckOutcome, PluginError, Scene};
use foamexport_brep::{choose_origin_shift, shifted_scene, Brep, BrepOptions};
use foamexport_measure::UnionMeasures;
use std::collections::BTreeMap;
use std::path::Path;

/// Relative agreement required between the B-rep's divergence-theorem integrals and the
/// power-cell measures.
pub const CROSS_CHECK_REL: f64 = 1e-9;

/// Rounding allowance relative to the magnitude of the summed terms.
const ROUNDING_REL: f64 = 1e-12;

/// How to place the cell origin for the B-rep (`--shift-origin`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OriginShift {
    /// Shift only if a box side comes close to a tangency or triple point (the default).
    Auto,
    /// Never shift.
    None,
    /// Shift by this vector, metres.
    By([f64; 3]),
}

/// Parse `auto`, `none` or `dx,dy,dz` (metres).
pub fn parse_origin_shift(s: &str) -> Result<OriginShift, String> {
    match s {
        "auto" => Ok(OriginShift::Auto),
        "none" => Ok(OriginShift::None),
        _ => {
            let v: Result<Vec<f64>, _> = s.split(',').map(|t| t.trim().parse::<f64>()).collect();
            match v {
                Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                    Ok(OriginShift::By([v[0], v[1], v[2]]))
                }
                _ => Err(format!("'{s}' is not auto, none or dx,dy,dz (metres)")),
            }
        }
    }
}

/// Build and check the B-rep of `scene`; record figures and a check outcome in `report`.
pub fn build_and_check(
    scene: &Scene,
    measures: &UnionMeasures,
    shift: OriginShift,
    prefix: &Path,
    report: &mut Report,
) -> anyhow::Result<Brep> {
    let options = BrepOptions::default();
    let shift_vec = match shift {
        OriginShift::None => [0.0; 3],
        OriginShift::By(v) => v,
        OriginShift::Auto => {
            let eps = 1e-9 * scene.mean_radius();
            report.time("brep_origin", || choose_origin_shift(scene, eps))
        }
    };
    let shifted = if shift_vec == [0.0; 3] {
        scene.clone()
    } else {
        shifted_scene(scene, shift_vec)
    };
    let brep = report
        .time("brep", || Brep::build(&shifted, &options))
        .map_err(|e| PluginError::BadInput(format!("B-rep: {e}")))?;
    let check = report.time("brep_check", || brep.check());

    // The policy (near-tangent contacts treated as separated) may change the volume by at
    // most `volume_change_bound`; compare within that plus the relative tolerance.
    // Rounding is relative to the terms summed (the box volume, the spheres' full areas), not
    // to the result, which can be ~0 (a space-filling bubble has no interface).
    let sphere_area: f64 = scene
        .spheres
        .iter()
        .map(|s| 4.0 * std::f64::consts::PI * s.radius * s.radius)
        .sum();
    let vol_err = (check.fluid_volume - measures.union_volume).abs();
    let vol_allow = CROSS_CHECK_REL * measures.union_volume
        + ROUNDING_REL * measures.box_volume
        + brep.stats.volume_change_bound;
    let area_err = (check.interface_area - measures.interface_area).abs();
    let area_allow = CROSS_CHECK_REL * measures.interface_area
        + ROUNDING_REL * sphere_area
        + 2.0 * std::f64::consts::PI * brep.stats.min_window.powi(2) * brep.stats.contacts_ignored as f64;
    let cross_ok = vol_err <= vol_allow && area_err <= area_allow;

    let mut figures = BTreeMap::new();
    figures.insert("fluid_volume_rel_error".into(), vol_err / measures.union_volume);
    figures.insert(
        "interface_area_rel_error".into(),
        area_err / measures.interface_area.max(f64::MIN_POSITIVE),
    );
    figures.insert("volume_sum_rel_error".into(), check.volume_sum_rel_error);
    figures.insert("fluid_genus".into(), check.fluid.genus as f64);
    figures.insert("solid_genus".into(), check.solid.genus as f64);
    figures.insert("fluid_shells".into(), check.fluid.shells as f64);
    figures.insert("solid_shells".into(), check.solid.shells as f64);
    figures.insert("periodic_max_deviation_m".into(), check.periodic_max_deviation);
    let passed = check.ok && cross_ok;
    let message = if passed {
        format!(
            "B-rep closed and periodic; fluid volume and interface area equal the exact measures to {:.1e} / {:.1e} relative; fluid genus {}, {} fluid shell(s)",
            vol_err / measures.union_volume,
            area_err / measures.interface_area.max(f64::MIN_POSITIVE),
            check.fluid.genus,
            check.fluid.shells
        )
    } else {
        let mut p = check.problems.clone();
        if !cross_ok {
            p.push(format!(
                "cross-check against the exact measures: volume error {vol_err:e} m³ (allowed {vol_allow:e}), area error {area_err:e} m² (allowed {area_allow:e})"
            ));
        }
        p.join("; ")
    };
    report.set(
        "brep",
        serde_json::json!({
            "origin_shift_m": shift_vec,
            "stats": &brep.stats,
            "check": &check,
        }),
    );
    report.add_checks([CheckOutcome {
        name: "brep".into(),
        file: prefix.to_path_buf(),
        passed,
        figures,
        message,
    }]);
    Ok(brep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_shift_parses() {
        assert_eq!(parse_origin_shift("auto").unwrap(), OriginShift::Auto);
        assert_eq!(parse_origin_shift("none").unwrap(), OriginShift::None);
        assert_eq!(
            parse_origin_shift("1e-4,0,2e-4").unwrap(),
            OriginShift::By([1e-4, 0.0, 2e-4])
        );
        assert!(parse_origin_shift("1,2").is_err());
        assert!(parse_origin_shift("nan,0,0").is_err());
    }
}
