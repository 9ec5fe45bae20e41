//! Windows too small to mesh, opened before the geometry is written (STEP exporter and the
//! `.geo` exporter, both modes).
//!
//! Why: the contact law leaves some pairs barely overlapping. A fresh paper-default N = 100
//! REV (seed 5) has a window of radius 40 nm (overlap 9.6 pm) beside ones of 7 µm; gmsh's
//! surface mesher joins the window's few nodes to nodes a local size away and the two
//! spheres' triangles cross ("Invalid boundary mesh (overlapping facets)"). Closing such a
//! window (treating the pair as tangent) does not help: the two surfaces then nearly touch and
//! the 3D mesher stops at "PLC Error: a segment and a facet intersect" (window radius 60 nm
//! and 1 µm tried). Growing the smaller sphere by 23 nm so that the window's radius is 2 µm
//! let gmsh mesh that REV (fluid 1.8e-6, solid 1.3e-5 off the exact volumes of the modified
//! scene). The change is far below any element size; the report lists every sphere grown.
//! PREFIX.step as the exact B-rep of the unmodified scene failed gmsh's 3D mesh the same way
//! (N = 100 seeds 5 and 35, even with the `.geo` script's refinements), so the STEP exporter
//! opens such windows too, by default to [`MIN_WINDOW_OF_MEAN_RADIUS`] of the mean radius
//! (2 µm for the paper's foam, the `.geo` default at its default mesh size); an overlap of
//! 10 pm is below any CAD kernel's tolerance anyway.

use foamexport_api::{CheckOutcome, PluginError, Scene};
use std::path::Path;

/// Default smallest window radius of the STEP exporter (`step-min-window`), as a fraction of
/// the scene's mean radius: 2 µm for the paper's foam (mean radius 200 µm).
pub const MIN_WINDOW_OF_MEAN_RADIUS: f64 = 0.01;

/// Most passes over all pairs: growing a sphere can turn a near-tangent pair with a gap
/// smaller than the growth into a new small window, which the next pass opens.
const MAX_PASSES: usize = 8;

/// One sphere grown to open a small window.
#[derive(Debug, Clone, PartialEq)]
pub struct Opened {
    /// Index of the grown sphere in the scene.
    pub sphere: usize,
    /// Index of the sphere it meets.
    pub other: usize,
    /// Window radius before, metres.
    pub window_before: f64,
    /// Radius added, metres.
    pub growth: f64,
}

/// Radius of the circle where spheres of radii `r1`, `r2` with centres `d` apart meet, if they
/// cross (neither inside the other), metres.
fn window_radius(d: f64, r1: f64, r2: f64) -> Option<f64> {
    (d < r1 + r2 && d > (r1 - r2).abs()).then(|| {
        let x = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
        (r1 * r1 - x * x).max(0.0).sqrt()
    })
}

/// Radius a sphere needs, its centre `d` from a sphere of radius `r_other`, for their window
/// to have radius `w` (`w < r_other`): the distance from its centre to that circle.
fn radius_for_window(d: f64, r_other: f64, w: f64) -> f64 {
    let c = (r_other * r_other - w * w).sqrt();
    ((d - c) * (d - c) + w * w).sqrt()
}

/// `scene` with every window of radius below `min_window` (metres) opened to `min_window` by
/// growing the smaller sphere of its pair, and the list of spheres grown. `min_window = 0`
/// returns the scene unchanged. Deterministic (pairs in index order).
pub fn open_small_windows(scene: &Scene, min_window: f64) -> Result<(Scene, Vec<Opened>), PluginError> {
    let mut out = scene.clone();
    let mut opened = Vec::new();
    if min_window <= 0.0 {
        return Ok((out, opened));
    }
    for _ in 0..MAX_PASSES {
        // The overlapping pairs come from the exact measures' periodic cell grid (each
        // unordered pair and image once, sorted), so a pass costs one `measure`, not N².
        let contacts = foamexport_measure::measure(&out)
            .map_err(|e| PluginError::BadInput(format!("windows: {e}")))?
            .contacts;
        let mut changed = false;
        // Distinct spheres only: a sphere meeting its own image would need both copies grown
        // at once (boxes smaller than a bubble; not regularised).
        for c in contacts.iter().filter(|c| c.i != c.j) {
            let (ri, rj) = (out.spheres[c.i].radius, out.spheres[c.j].radius);
            let Some(w) = window_radius(c.distance, ri, rj) else {
                continue;
            };
            if w >= min_window || min_window >= ri.min(rj) {
                continue;
            }
            let (k, o) = if ri <= rj { (c.i, c.j) } else { (c.j, c.i) };
            let r_new = radius_for_window(c.distance, out.spheres[o].radius, min_window);
            let growth = r_new - out.spheres[k].radius;
            if growth <= 0.0 {
                continue;
            }
            out.spheres[k].radius = r_new;
            opened.push(Opened {
                sphere: k,
                other: o,
                window_before: w,
                growth,
            });
            changed = true;
        }
        if !changed {
            return Ok((out, opened));
        }
    }
    Err(PluginError::CheckFailed(format!(
        "windows below {min_window:e} m still appear after {MAX_PASSES} passes of opening them ({} spheres grown)",
        opened.len()
    )))
}

/// The report entry `name` (`step-windows`, `geo-windows`) for opened windows: which spheres
/// grew, by how much, and what that did to the exact fluid volume (m³, relative). `what`
/// names the file that describes the grown scene.
pub fn windows_report(
    name: &str,
    what: &str,
    original: &Scene,
    opened_scene: &Scene,
    opened: &[Opened],
    min_window: f64,
    file: &Path,
) -> Result<CheckOutcome, PluginError> {
    let measure = |s: &Scene| {
        foamexport_measure::measure(s)
            .map(|m| m.union_volume)
            .map_err(|e| PluginError::BadInput(format!("windows: {e}")))
    };
    let (before, after) = (measure(original)?, measure(opened_scene)?);
    let max_growth = opened.iter().map(|g| g.growth).fold(0.0, f64::max);
    let list: Vec<String> = opened
        .iter()
        .map(|g| {
            format!(
                "sphere {} +{:.3e} m (window with sphere {} was {:.3e} m)",
                g.sphere, g.growth, g.other, g.window_before
            )
        })
        .collect();
    let mut figures = std::collections::BTreeMap::new();
    figures.insert("windows_opened".into(), opened.len() as f64);
    figures.insert("min_window_m".into(), min_window);
    figures.insert("max_growth_m".into(), max_growth);
    figures.insert("fluid_volume_rel_change".into(), (after - before) / before);
    Ok(CheckOutcome {
        name: name.into(),
        file: file.to_path_buf(),
        passed: true,
        figures,
        message: format!(
            "{} window(s) below {min_window:.3e} m opened by growing the smaller sphere ({what} describes that scene; fluid volume {:+.2e} relative): {}",
            opened.len(),
            (after - before) / before,
            list.join("; ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Sphere};

    fn pair(gap: f64) -> Scene {
        // Radii 0.3 and 0.12 mm, centres `0.42 mm + gap` apart along x, in a 2 mm box.
        Scene {
            periodic_box: PeriodicBox::cube(2e-3),
            spheres: vec![
                Sphere {
                    centre: [0.5e-3, 1e-3, 1e-3],
                    radius: 0.3e-3,
                },
                Sphere {
                    centre: [0.5e-3 + 0.42e-3 + gap, 1e-3, 1e-3],
                    radius: 0.12e-3,
                },
            ],
            provenance: Default::default(),
        }
    }

    fn window_of(s: &Scene) -> Option<f64> {
        let d = s.spheres[1].centre[0] - s.spheres[0].centre[0];
        window_radius(d, s.spheres[0].radius, s.spheres[1].radius)
    }

    #[test]
    fn a_tiny_window_is_opened_to_the_minimum_by_the_smaller_sphere() {
        let s = pair(-1e-11);
        let w0 = window_of(&s).unwrap();
        assert!(w0 < 1e-7, "{w0}");
        let (t, opened) = open_small_windows(&s, 2e-6).unwrap();
        assert_eq!(opened.len(), 1);
        assert_eq!((opened[0].sphere, opened[0].other), (1, 0));
        assert_eq!(t.spheres[0], s.spheres[0]);
        let w = window_of(&t).unwrap();
        assert!((w - 2e-6).abs() < 1e-12, "{w}");
        // Growth ≈ w² / (2 r_eff): 4e-12 / (2 · 0.3 · 0.12 / 0.42 mm) ≈ 23 nm.
        assert!(
            opened[0].growth > 1e-8 && opened[0].growth < 5e-8,
            "{}",
            opened[0].growth
        );
    }

    #[test]
    fn large_windows_separated_pairs_and_zero_minimum_are_left_alone() {
        // A 13 µm window, a 1 nm gap, and a tiny window with the rule off.
        for (gap, min) in [(-1e-6, 2e-6), (1e-9, 2e-6), (-1e-11, 0.0)] {
            let s = pair(gap);
            let (t, opened) = open_small_windows(&s, min).unwrap();
            assert!(opened.is_empty(), "gap {gap}: {opened:?}");
            assert_eq!(t, s);
        }
    }

    #[test]
    fn windows_through_the_periodic_boundary_are_found() {
        let mut s = pair(-1e-11);
        // Move the pair across x = 0: sphere 1 now meets sphere 0's image at x + L.
        let l = s.periodic_box.edges[0];
        s.spheres[0].centre[0] = l - 0.1e-3;
        s.spheres[1].centre[0] = l - 0.1e-3 + 0.42e-3 - 1e-11 - l;
        let (t, opened) = open_small_windows(&s, 2e-6).unwrap();
        assert_eq!(opened.len(), 1);
        let d = t.spheres[1].centre[0] + l - t.spheres[0].centre[0];
        let w = window_radius(d, t.spheres[0].radius, t.spheres[1].radius).unwrap();
        assert!((w - 2e-6).abs() < 1e-12, "{w}");
    }
}
