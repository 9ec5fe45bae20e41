//! Occ mode: the turn of each sphere primitive about its centre, chosen so that its poles lie
//! far from every circle that OpenCASCADE's fragments draw on it, and its seam far from the
//! circles it misses and their crossing points (see [`seam_score`]).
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
//! sphere's neighbourhood, so a sphere and its images get the same turn. Fresh N = 100 REVs,
//! seeds 1–11: all mesh in 3D (docs/geo.md); with the fixed turn seeds 3, 4 and 5 did not.

use foamexport_api::{PluginError, Scene};
use foamexport_step::primitives::images;
use nalgebra::{UnitQuaternion, Vector3};

type V3 = Vector3<f64>;

/// Candidate pole axes: points of a Fibonacci spiral over the upper half sphere (an axis and
/// its opposite are the same choice). 256 keep the best axis within ~0.1 rad of the optimum.
const CANDIDATE_AXES: usize = 256;

/// First turn tried about the chosen pole axis after aligning gmsh's z axis with it, radians
/// (a generic start: the seam, gmsh's x-z half plane, then lies in no box side).
const SEAM_TWIST: f64 = 0.7;

/// A circle on a sphere: unit axis from the sphere's centre and angular radius (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Circle {
    axis: V3,
    angle: f64,
}

fn candidate(k: usize) -> V3 {
    foamexport_step::geom::half_sphere_spiral(k, CANDIDATE_AXES)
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
    /// min(clearance, [`seam_score`]) of the chosen turn, radians.
    pub score: f64,
}

/// Points where two of `circles` cross (unit vectors from the sphere's centre).
fn crossings(circles: &[Circle]) -> Vec<V3> {
    let mut out = Vec::new();
    for (i, c1) in circles.iter().enumerate() {
        for c2 in &circles[i + 1..] {
            let n = c1.axis.cross(&c2.axis);
            let nn = n.norm_squared();
            if nn < 1e-12 {
                continue; // the same or opposite axes: no isolated crossing
            }
            let (g, k1, k2) = (c1.axis.dot(&c2.axis), c1.angle.cos(), c2.angle.cos());
            let (a, b) = ((k1 - k2 * g) / (1.0 - g * g), (k2 - k1 * g) / (1.0 - g * g));
            let h = 1.0 - (a * k1 + b * k2);
            if h < 0.0 {
                continue;
            }
            let x0 = c1.axis * a + c2.axis * b;
            let up = n * (h / nn).sqrt();
            out.push(x0 + up);
            out.push(x0 - up);
        }
    }
    out
}

/// How well the seam, the half great circle from pole `p` through `s` to −`p`, sits among
/// `circles` and their `crossings`, radians: the smallest of, per circle, its distance from the
/// seam when the seam misses it or the angle at which the seam crosses it, and the distance of
/// every crossing point from the seam.
///
/// Why: OpenCASCADE cuts every face the seam runs through along it, and gmsh meshes those
/// faces in (longitude, latitude), where the seam is the chart's border. A seam passing
/// 0.045 rad from a circle it does not cross (fresh N = 100 REV, seed 1, the one fixed twist
/// for every sphere) left a sliver of face between the two that gmsh meshed with invalid
/// triangles; it then refined that face's edges, one of them a periodic copy, and the 2D mesh
/// stopped. Turning that sphere's seam 1.3 rad further (nearest miss 0.52 rad, crossings at
/// 1.1 rad or more) let the REV mesh.
fn seam_score(p: &V3, s: &V3, circles: &[Circle], crossings: &[V3]) -> f64 {
    use std::f64::consts::PI;
    let n = p.cross(s);
    let mut score = PI;
    for c in circles {
        // Along the seam x(φ) = p cos φ + s sin φ, φ ∈ [0, π]: x·a = ρ cos(φ − ψ).
        let (a, b) = (p.dot(&c.axis), s.dot(&c.axis));
        let (rho, psi) = (a.hypot(b), b.atan2(a));
        let hi = if psi > 0.0 { rho } else { a.abs() };
        let lo = if psi < 0.0 { -rho } else { -a.abs() };
        let k = c.angle.cos();
        let part = if lo < k && k < hi {
            // Crossing angle β: sin β = |d(x·a)/dφ| / sin θ at the crossing.
            ((rho * rho - k * k).max(0.0).sqrt() / c.angle.sin())
                .clamp(0.0, 1.0)
                .asin()
        } else if k >= hi {
            hi.clamp(-1.0, 1.0).acos() - c.angle
        } else {
            c.angle - lo.clamp(-1.0, 1.0).acos()
        };
        score = score.min(part.abs());
    }
    for v in crossings {
        let d = if v.dot(s) > 0.0 {
            v.dot(&n).abs().clamp(0.0, 1.0).asin()
        } else {
            v.dot(p)
                .clamp(-1.0, 1.0)
                .acos()
                .min((-v.dot(p)).clamp(-1.0, 1.0).acos())
        };
        score = score.min(d);
    }
    score
}

/// Pole axes, best first by [`clearance`], that [`sphere_turns`] tries seams for.
const POLES_TRIED: usize = 8;

/// Seam directions tried per pole axis (evenly spread turns about it).
const TWISTS_TRIED: usize = 32;

/// Per sphere of `scene`: the turn that takes gmsh's sphere primitive (poles on z, seam in
/// the x-z half plane) to the pole axis and seam of largest min([`clearance`],
/// [`seam_score`]) among the [`POLES_TRIED`] axes of largest clearance and [`TWISTS_TRIED`]
/// seams each (first one on ties: deterministic).
pub fn sphere_turns(scene: &Scene) -> Result<Vec<SphereTurn>, PluginError> {
    let all = circles(scene)?;
    Ok(all
        .iter()
        .map(|cs| {
            let mut poles: Vec<(f64, usize)> = (0..CANDIDATE_AXES)
                .map(|k| (clearance(&candidate(k), cs), k))
                .collect();
            poles.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
            let xs = crossings(cs);
            let mut best: Option<(f64, UnitQuaternion<f64>, f64)> = None;
            for &(clear, k) in poles.iter().take(POLES_TRIED) {
                let d = candidate(k);
                let align =
                    UnitQuaternion::rotation_between(&V3::z(), &d).unwrap_or_else(UnitQuaternion::identity);
                for j in 0..TWISTS_TRIED {
                    let tw = SEAM_TWIST + std::f64::consts::TAU * j as f64 / TWISTS_TRIED as f64;
                    let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(d), tw) * align;
                    let score = clear.min(seam_score(&d, &(q * V3::x()), cs, &xs));
                    if best.as_ref().is_none_or(|b| score > b.0) {
                        best = Some((score, q, clear));
                    }
                }
            }
            let (score, q, clear) = best.expect("at least one candidate");
            let (axis, angle) = q
                .axis_angle()
                .map(|(a, t)| ([a[0], a[1], a[2]], t))
                .unwrap_or(([0.0, 0.0, 1.0], 0.0));
            SphereTurn {
                axis,
                angle,
                clearance: clear,
                score,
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
    fn seam_score_measures_misses_crossing_angles_and_crossing_points() {
        // Seam from z through +x to −z (the x-z half plane, x ≥ 0).
        let (p, s) = (V3::z(), V3::x());
        // A small circle 0.1 rad beside the seam's plane: missed by 0.1.
        let beside = Circle {
            axis: V3::y(),
            angle: std::f64::consts::FRAC_PI_2 - 0.1,
        };
        assert!((seam_score(&p, &s, &[beside], &[]) - 0.1).abs() < 1e-12);
        // A circle centred on the seam: crossed at right angles.
        let across = Circle {
            axis: V3::x(),
            angle: 1.0,
        };
        assert!((seam_score(&p, &s, &[across], &[]) - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
        // A crossing point 0.25 rad from the seam, and one behind the poles' plane.
        let v = V3::new(0.25f64.cos(), 0.25f64.sin(), 0.0);
        assert!((seam_score(&p, &s, &[], &[v]) - 0.25).abs() < 1e-12);
        let behind = V3::new(-0.6f64.sin(), 0.0, 0.6f64.cos());
        assert!((seam_score(&p, &s, &[], &[behind]) - 0.6).abs() < 1e-12);
        // Two circles crossing: their crossing points satisfy both.
        let c2 = Circle {
            axis: V3::new(0.0, 1.0, 1.0).normalize(),
            angle: 1.2,
        };
        let xs = crossings(&[across, c2]);
        assert_eq!(xs.len(), 2);
        for x in xs {
            assert!((x.norm() - 1.0).abs() < 1e-12);
            assert!((x.dot(&across.axis) - 1f64.cos()).abs() < 1e-12);
            assert!((x.dot(&c2.axis) - 1.2f64.cos()).abs() < 1e-12);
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
