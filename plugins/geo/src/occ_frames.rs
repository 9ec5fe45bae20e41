//! Occ mode: the turn of each sphere primitive about its centre, chosen so that its poles lie
//! far from every circle that OpenCASCADE's fragments draw on it.
//!
//! Why: gmsh meshes a spherical face in its (u, v) = (longitude, latitude) chart, where a
//! mesh edge is a straight segment. Near a pole a short piece of the sphere spans a wide range
//! of longitude, so straight chords in (u, v) bend far from the arcs they stand for and cross
//! their neighbours. On a fresh paper-default N = 100 REV (seed 3) a window arc 0.17 rad from
//! the pole of the one fixed turn that every sphere got before (0.7 rad about (1, 2, 3)/√14)
//! left "1 intersections in the 1D mesh" on that sphere; gmsh split the edge on the sphere
//! only, so its periodic copy on the box side no longer matched ("curve 1892 has 2 vertices,
//! whereas correspondant 1309 has 1") and the 2D mesh stopped.
//!
//! In occ mode every fragment is a face, the caps inside other spheres too, so the pole
//! cannot be hidden in a removed part of the sphere the way the step-mode surface model hides
//! it; the best is the direction farthest (both poles) from every window circle and every
//! box-side circle of the sphere and its periodic images. The choice depends only on the
//! sphere's neighbourhood, so a sphere and its images get the same turn.

use foamexport_api::{PluginError, Scene};
use foamexport_step::primitives::images;
use nalgebra::{UnitQuaternion, Vector3};

type V3 = Vector3<f64>;

/// Candidate pole axes: points of a Fibonacci spiral over the upper half sphere (an axis and
/// its opposite are the same choice). 256 keep the best axis within ~0.1 rad of the optimum.
const CANDIDATE_AXES: usize = 256;

/// Turn about the chosen pole axis after aligning gmsh's z axis with it, radians: puts the
/// seam (gmsh's x-z half plane) in a generic plane through the axis, never a box side.
const SEAM_TWIST: f64 = 0.7;

/// A circle on a sphere: unit axis from the sphere's centre and angular radius (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Circle {
    axis: V3,
    angle: f64,
}

fn candidate(k: usize) -> V3 {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - (k as f64 + 0.5) / CANDIDATE_AXES as f64;
    let rho = (1.0 - z * z).sqrt();
    let phi = golden * k as f64;
    V3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// Smallest angle, radians, from either pole ±`d` to any of `circles`.
fn clearance(d: &V3, circles: &[Circle]) -> f64 {
    circles
        .iter()
        .map(|c| {
            let alpha = d.dot(&c.axis).clamp(-1.0, 1.0).acos();
            (alpha - c.angle)
                .abs()
                .min((std::f64::consts::PI - alpha - c.angle).abs())
        })
        .fold(std::f64::consts::PI, f64::min)
}

/// The circles on each sphere of `scene`, in its own frame: windows with every overlapping
/// sphere or image, and the box-side circles of every image that meets the box.
fn circles(scene: &Scene) -> Result<Vec<Vec<Circle>>, PluginError> {
    let b = &scene.periodic_box;
    let mut out = vec![Vec::new(); scene.spheres.len()];
    let contacts = foamexport_measure::measure(scene)
        .map_err(|e| PluginError::BadInput(format!("geo: {e}")))?
        .contacts;
    for c in &contacts {
        let (si, sj) = (&scene.spheres[c.i], &scene.spheres[c.j]);
        let offset = V3::from_fn(|k, _| sj.centre[k] + f64::from(c.shift[k]) * b.edges[k] - si.centre[k]);
        let d = offset.norm();
        if d <= (si.radius - sj.radius).abs() || d == 0.0 {
            continue; // one ball inside the other: no circle
        }
        let u = offset / d;
        // Angle at each centre between the centre line and the circle (law of cosines).
        let at = |r: f64, other: f64| {
            ((d * d + r * r - other * other) / (2.0 * d * r))
                .clamp(-1.0, 1.0)
                .acos()
        };
        out[c.i].push(Circle {
            axis: u,
            angle: at(si.radius, sj.radius),
        });
        out[c.j].push(Circle {
            axis: -u,
            angle: at(sj.radius, si.radius),
        });
    }
    for im in images(scene) {
        for k in 0..3 {
            for (plane, sign) in [(b.origin[k], -1.0), (b.origin[k] + b.edges[k], 1.0)] {
                let h = (plane - im.centre[k]) * sign; // signed distance towards the side
                if h.abs() < im.radius {
                    let mut axis = V3::zeros();
                    axis[k] = sign;
                    out[im.sphere].push(Circle {
                        axis,
                        angle: (h / im.radius).acos(),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// The turn of one sphere primitive about its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereTurn {
    /// Unit rotation axis.
    pub axis: [f64; 3],
    /// Rotation angle, radians.
    pub angle: f64,
    /// Smallest angle, radians, from either pole to any circle on the sphere.
    pub clearance: f64,
}

/// Per sphere of `scene`: the turn that takes gmsh's sphere primitive (poles on z, seam in
/// the x-z half plane) to poles on the axis of largest [`clearance`] from the sphere's circles.
pub fn sphere_turns(scene: &Scene) -> Result<Vec<SphereTurn>, PluginError> {
    let all = circles(scene)?;
    Ok(all
        .iter()
        .map(|cs| {
            let (mut best, mut best_clear) = (candidate(0), -1.0);
            for k in 0..CANDIDATE_AXES {
                let d = candidate(k);
                let c = clearance(&d, cs);
                if c > best_clear {
                    (best, best_clear) = (d, c);
                }
            }
            let align =
                UnitQuaternion::rotation_between(&V3::z(), &best).unwrap_or_else(UnitQuaternion::identity);
            let twist = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(best), SEAM_TWIST);
            let q = twist * align;
            let (axis, angle) = q
                .axis_angle()
                .map(|(a, t)| ([a[0], a[1], a[2]], t))
                .unwrap_or(([0.0, 0.0, 1.0], 0.0));
            SphereTurn {
                axis,
                angle,
                clearance: best_clear,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Sphere};

    fn rotate(axis: [f64; 3], angle: f64, v: V3) -> V3 {
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(V3::from(axis)), angle) * v
    }

    #[test]
    fn poles_keep_away_from_windows_and_box_sides() {
        // Three overlapping spheres, one crossing the x = 0 side.
        let scene = Scene {
            periodic_box: PeriodicBox::cube(2e-3),
            spheres: vec![
                Sphere {
                    centre: [0.1e-3, 1e-3, 1e-3],
                    radius: 0.3e-3,
                },
                Sphere {
                    centre: [0.5e-3, 1e-3, 1e-3],
                    radius: 0.2e-3,
                },
                Sphere {
                    centre: [0.2e-3, 1.4e-3, 1e-3],
                    radius: 0.25e-3,
                },
            ],
            provenance: Default::default(),
        };
        let cs = circles(&scene).unwrap();
        // Sphere 0: windows with 1 and 2, and the circle of the x = 0 side twice (the sphere
        // at x = 0 and its image crossing x = L: the same circle in the sphere's frame).
        assert_eq!(cs[0].len(), 4, "{:?}", cs[0]);
        for (k, t) in sphere_turns(&scene).unwrap().into_iter().enumerate() {
            let clear = t.clearance;
            let pole = rotate(t.axis, t.angle, V3::z());
            let measured = clearance(&pole, &cs[k]);
            assert!(
                (measured - clear).abs() < 1e-9,
                "sphere {k}: {measured} vs {clear}"
            );
            // Three or four circles leave room far from all of them.
            assert!(clear > 0.3, "sphere {k}: clearance {clear}");
        }
    }

    #[test]
    fn clearance_is_the_angle_to_the_nearest_circle_from_either_pole() {
        let c = [Circle {
            axis: V3::x(),
            angle: 0.5,
        }];
        assert!((clearance(&V3::x(), &c) - 0.5).abs() < 1e-12);
        assert!((clearance(&-V3::x(), &c) - 0.5).abs() < 1e-12);
        assert!((clearance(&V3::z(), &c) - (std::f64::consts::FRAC_PI_2 - 0.5)).abs() < 1e-12);
    }
}
