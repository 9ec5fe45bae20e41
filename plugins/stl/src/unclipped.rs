//! The fluid surface **not clipped by the box** (`extra["stl-clip"] = "none"`): the boundary
//! of the union of every scene sphere and every periodic image whose ball meets the box, as
//! the manifold engine's volume-corrected polyhedral spheres ([`manifold_engine`]). This is
//! what snappyHexMesh wants (it cuts the surface with its own background mesh, and a surface
//! that stops exactly on the box sides gives it faces coincident with the cyclic patches);
//! `foamexport-openfoam` writes it into its cases.
//!
//! **Exact reference.** The exact volume and exposed areas of the unclipped union come from
//! the same power-cell measure as every other exact value (`foamexport-measure`), applied to
//! the instance balls placed in a periodic box so much larger than the scene's that no ball
//! meets another one's periodic image: the periodic measure of that scene is the free-space
//! measure of the union.
//!
//! **Check.** One closed, consistently oriented 2-manifold without self-intersections; its
//! volume equals the exact union volume within `Σ δ_i·A_i·1.1` (the manifold engine's
//! polyhedral bound, `A_i` the exact exposed area of instance `i`).
//!
//! [`manifold_engine`]: crate::manifold_engine

use crate::check;
use crate::manifold_engine::{instance_balls, unclipped_union, unit_sphere, RegionNodes};
use crate::StlError;
use foamexport_api::{CheckOutcome, PeriodicBox, Provenance, Scene, Sphere};
use std::collections::BTreeMap;
use std::path::Path;

/// Exact measures (metres) of the union of the instance balls, not clipped by the box.
#[derive(Debug, Clone)]
pub struct UnclippedExact {
    /// Volume of the union, m³.
    pub volume: f64,
    /// Area of its boundary, m².
    pub area: f64,
    /// Σ over instances of the relative radial deviation bound × radius × exposed area, m³
    /// (without the 1.1 margin): the polyhedral volume bound of the module doc.
    pub bound_m3: f64,
    /// Instance balls (scene spheres + images meeting the box).
    pub instances: usize,
}

/// The instance balls of `scene` in a periodic box with a margin of three largest radii on
/// every side, so that no ball reaches another ball's periodic image. The same instances as
/// the polyhedral union whose relative deviation bound is `dev` (reach 1 + `dev`).
fn isolated_instances(scene: &Scene, dev: f64) -> Scene {
    let balls = instance_balls(scene, 1.0 + dev);
    let r_max = balls.iter().map(|b| b.1).fold(0.0, f64::max);
    let b = &scene.periodic_box;
    let margin = 3.0 * r_max;
    Scene {
        periodic_box: PeriodicBox {
            origin: b.origin.map(|o| o - margin),
            edges: b.edges.map(|l| l + 2.0 * margin),
        },
        spheres: balls
            .iter()
            .map(|&(c, r)| Sphere { centre: c, radius: r })
            .collect(),
        provenance: Provenance::default(),
    }
}

/// Exact volume, area and polyhedral volume bound of the unclipped union at `segments`.
pub fn exact(scene: &Scene, segments: u32) -> Result<UnclippedExact, StlError> {
    let (_, _, dev) = unit_sphere(segments);
    let big = isolated_instances(scene, dev);
    let m = foamexport_measure::measure(&big)
        .map_err(|e| StlError::BadScene(format!("exact measures of the unclipped union: {e}")))?;
    let bound_m3 = big
        .spheres
        .iter()
        .zip(&m.per_sphere)
        .map(|(s, p)| dev * s.radius * p.exposed_area)
        .sum();
    Ok(UnclippedExact {
        volume: m.union_volume,
        area: m.interface_area,
        bound_m3,
        instances: big.spheres.len(),
    })
}

/// The unclipped fluid surface and its checks (see the module doc): the mesh in metres, all
/// in patch 0 (`interface`), and the outcomes for `file` (its name in the report). The
/// caller refuses the export if an outcome failed.
pub fn mesh_checked(
    scene: &Scene,
    segments: u32,
    file: &Path,
) -> Result<(RegionNodes, Vec<CheckOutcome>), StlError> {
    let (surface, instances) = unclipped_union(scene, segments)?;
    let x = exact(scene, segments)?;
    debug_assert_eq!(instances, x.instances);
    let coords = check::memory::file_coords(&surface.nodes, 1.0, false);
    let (class, class_pos) = check::memory::merge_nodes(&coords);
    let m = check::memory::region_stl(&class, &class_pos, &surface.mesh, false);
    let fig = check::figures(&m, true);
    let mut out = vec![check::manifold_outcome(file, &fig)];
    let bound = x.bound_m3 * 1.1 + 1e-12 * x.volume;
    let err = fig.volume - x.volume;
    let mut f = BTreeMap::new();
    f.insert("mesh_volume_m3".into(), fig.volume);
    f.insert("exact_volume_m3".into(), x.volume);
    f.insert("error_m3".into(), err);
    f.insert("relative_error".into(), err / x.volume);
    f.insert("bound_m3".into(), bound);
    f.insert("segments".into(), segments as f64);
    f.insert("instances".into(), instances as f64);
    f.insert("area_exact_m2".into(), x.area);
    out.push(CheckOutcome {
        name: "stl-volume".into(),
        file: file.to_path_buf(),
        passed: err.abs() <= bound,
        figures: f,
        message: format!(
            "unclipped fluid surface ({segments} segments, {instances} spheres with images): mesh {:e} m³ vs exact {:e} m³: error {:+.3e} m³ ({:+.2e} relative), bound Σ δ·A·1.1 = {:.3e} m³",
            fig.volume,
            x.volume,
            err,
            err / x.volume,
            bound
        ),
    });
    Ok((surface, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(spheres: &[([f64; 3], f64)]) -> Scene {
        Scene {
            periodic_box: PeriodicBox {
                origin: [0.0; 3],
                edges: [1.0; 3],
            },
            spheres: spheres
                .iter()
                .map(|&(c, r)| Sphere { centre: c, radius: r })
                .collect(),
            provenance: Provenance::default(),
        }
    }

    #[test]
    fn exact_volume_of_a_corner_ball_is_eight_lens_free_balls() {
        // A ball of radius 0.2 at the corner: 8 instances, far apart (distance 1 > 0.4),
        // so the unclipped union is 8 whole balls.
        let s = scene(&[([0.0, 0.0, 0.0], 0.2)]);
        let x = exact(&s, 32).unwrap();
        assert_eq!(x.instances, 8);
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 0.2f64.powi(3);
        assert!(
            (x.volume - 8.0 * ball).abs() < 1e-12 * ball,
            "{} vs {}",
            x.volume,
            8.0 * ball
        );
        let area = 4.0 * std::f64::consts::PI * 0.04;
        assert!((x.area - 8.0 * area).abs() < 1e-12 * area);
    }

    #[test]
    fn exact_volume_of_two_overlapping_balls_is_the_lens_formula() {
        // Two balls inside the box (no images), radii 0.2 and 0.15, centres 0.25 apart.
        let (r1, r2, d) = (0.2f64, 0.15f64, 0.25f64);
        let s = scene(&[([0.4, 0.5, 0.5], r1), ([0.4 + d, 0.5, 0.5], r2)]);
        let x = exact(&s, 32).unwrap();
        assert_eq!(x.instances, 2);
        let pi = std::f64::consts::PI;
        let lens = pi
            * (r1 + r2 - d).powi(2)
            * (d * d + 2.0 * d * r2 - 3.0 * r2 * r2 + 2.0 * d * r1 + 6.0 * r1 * r2 - 3.0 * r1 * r1)
            / (12.0 * d);
        let v = 4.0 / 3.0 * pi * (r1.powi(3) + r2.powi(3)) - lens;
        assert!((x.volume - v).abs() < 1e-12 * v, "{} vs {v}", x.volume);
    }

    #[test]
    fn the_checked_surface_passes_on_a_ball_crossing_a_side() {
        let s = scene(&[([0.05, 0.5, 0.5], 0.2), ([0.3, 0.5, 0.5], 0.15)]);
        let (m, out) = mesh_checked(&s, 32, Path::new("x_fluid.stl")).unwrap();
        assert!(!m.mesh.tris.is_empty());
        for o in &out {
            assert!(o.passed, "{}: {}", o.name, o.message);
        }
        // The surface reaches outside the box (x < 0): it is not clipped.
        assert!(m.nodes.iter().any(|p| p[0] < -0.1));
    }
}
