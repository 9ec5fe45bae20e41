//! Local mesh sizes where two surfaces of the model come close: near-tangent sphere pairs
//! (small gaps or small overlaps), spheres nearly tangent to a box side, and narrow necks of
//! spherical faces (see [`neck_balls`]).
//!
//! Why: gmsh triangulates every surface with chords; where two surfaces are a gap `g` apart,
//! chords of size `s` sag by `s²/8R` and the two triangulations cross when the sag reaches the
//! gap — gmsh's 3D mesher then stops with "PLC Error: a segment and a facet intersect" (seen on
//! the SVPGen fixture, whose closest pair is 1.5e-4 R̄ apart). Near such a point the size must
//! fall to about √(2R̄g); the gap grows like ρ²/R̄ away from it, so the refinement is a ball of
//! radius √(R̄h) around the point of closest approach.

use foamexport_api::Scene;
use foamexport_step::primitives::{images, Image};

/// A spherical region of smaller elements (gmsh's `Ball` field), metres: `size` within `core`
/// of `centre`, growing linearly to the global size over a further `thickness`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Centre.
    pub centre: [f64; 3],
    /// Radius of the region at the small size.
    pub core: f64,
    /// Width of the transition to the global size beyond `core`.
    pub thickness: f64,
    /// Element size inside `core`.
    pub size: f64,
}

/// How fast the element size may grow away from a narrow neck (size per distance): the neck
/// widens quadratically away from its narrowest point, so linear growth stays below its width.
pub const NECK_GROWTH: f64 = 0.5;

/// Element size at a neck, as a fraction of its width.
pub const NECK_SIZE: f64 = 0.5;

/// A neck narrower than this fraction of the global size gets its own refinement.
pub const NECK_FRACTION: f64 = 0.25;

/// Two crossing circles whose crossing points are closer than this fraction of the global
/// size get a refinement there. Why more than [`NECK_FRACTION`]: the face between the crossing
/// points can be a digon (a sliver of sphere between a box side and a window, both arcs
/// from one crossing point to the other); at the global size each arc is one segment, the two
/// segments coincide and the sliver's triangles fold onto the neighbours', and gmsh's 3D mesher
/// then leaves the volume empty ("Found void region"; a fresh N = 100 REV, chord 0.32 h).
pub const CROSSING_FRACTION: f64 = 1.0;

/// Smallest neck size, as a fraction of the global size: below it gmsh's geometric
/// tolerances (1e-8 of the model) are the limit, not the mesh size.
pub const MIN_NECK_FRACTION: f64 = 1e-4;

/// Smallest local size, as a fraction of the global size `h`.
pub const MIN_SIZE_FRACTION: f64 = 1.0 / 40.0;

fn ball(centre: [f64; 3], r_mean: f64, gap: f64, h: f64) -> Option<Ball> {
    let s = (2.0 * r_mean * gap.abs()).sqrt();
    // Chords of size h/2 are fine: no refinement needed.
    (s < 0.5 * h).then(|| Ball {
        centre,
        core: 0.5 * (r_mean * h).sqrt(),
        thickness: 0.5 * (r_mean * h).sqrt(),
        size: s.max(MIN_SIZE_FRACTION * h),
    })
}

/// A window or box-side circle smaller than this fraction of the global size gets a graded
/// refinement of its own ([`small_circle_ball`]).
pub const SMALL_CIRCLE_FRACTION: f64 = 2.0 * MIN_SIZE_FRACTION / NECK_SIZE;

/// A graded ball at a circle of radius `rho` (metres) centred at `q` when the circle is
/// smaller than [`SMALL_CIRCLE_FRACTION`] of `h`: size [`NECK_SIZE`]·ρ (at least
/// [`MIN_NECK_FRACTION`]·h) within 2ρ, growing by [`NECK_GROWTH`] to `h`.
///
/// Why: the near-tangent pair's [`ball`] has a constant size, floored at
/// [`MIN_SIZE_FRACTION`]·h; around a window far smaller than that floor (a fresh N = 100 REV,
/// seed 5, has one of radius 40 nm) gmsh joins the window's short segments to nodes a floor
/// size away, and the two spheres' long thin triangles cross ("Invalid boundary mesh
/// (overlapping facets)"). Growing from the circle's own size leaves no such slivers and costs a
/// few hundred triangles.
fn small_circle_ball(q: [f64; 3], rho: f64, h: f64) -> Option<Ball> {
    (rho < SMALL_CIRCLE_FRACTION * h).then(|| {
        let size = (NECK_SIZE * rho).max(MIN_NECK_FRACTION * h);
        Ball {
            centre: q,
            core: 2.0 * rho,
            thickness: (h - size) / NECK_GROWTH,
            size,
        }
    })
}

/// The part of an image's sphere that is not on any face: inside another ball, or beyond a
/// box side. Unit axis from the sphere's centre and angular radius, radians.
#[derive(Debug, Clone, Copy)]
struct Cap {
    axis: [f64; 3],
    angle: f64,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The caps removed from `a` by the other images and the box sides; `None` when no point of
/// `a`'s sphere is on a face (it lies inside another ball).
fn removed_caps(a: &Image, ims: &[Image], scene: &Scene) -> Option<Vec<Cap>> {
    let r = a.radius;
    let mut caps = Vec::new();
    for c in ims {
        let d: [f64; 3] = std::array::from_fn(|k| c.centre[k] - a.centre[k]);
        let dist = dot(d, d).sqrt();
        if dist == 0.0 && c.radius == r {
            continue; // a itself (or a duplicate, which the B-rep treats as one sphere)
        }
        if dist >= r + c.radius || dist + c.radius <= r {
            continue; // apart, or c inside a: no cap
        }
        if dist + r <= c.radius {
            return None; // a inside c
        }
        // The radical plane is at x from a's centre along d.
        let x = (dist * dist + r * r - c.radius * c.radius) / (2.0 * dist);
        caps.push(Cap {
            axis: d.map(|v| v / dist),
            angle: (x / r).clamp(-1.0, 1.0).acos(),
        });
    }
    let b = &scene.periodic_box;
    for k in 0..3 {
        for (side, outward) in [(b.origin[k], -1.0), (b.origin[k] + b.edges[k], 1.0)] {
            let x = outward * (side - a.centre[k]);
            if x < r {
                let mut axis = [0.0; 3];
                axis[k] = outward;
                caps.push(Cap {
                    axis,
                    angle: (x / r).clamp(-1.0, 1.0).acos(),
                });
            }
        }
    }
    Some(caps)
}

/// Balls at the narrow necks of `a`'s faces: two removed caps that nearly touch leave a strip
/// of sphere between them as narrow as their gap (or, when they overlap a little, a pair of
/// crossing points as close as their chord) — the near-triple points of three surfaces, such as
/// a window 0.66 µm from a box side on the SVPGen fixture's sphere centred at a box corner.
/// gmsh's surface mesher fails on such a neck at the global size, retries with split boundary
/// curves and so breaks their periodic copies. The size is the neck's width, growing by
/// [`NECK_GROWTH`] away from it; necks inside a third cap are not on any face and are skipped.
fn neck_balls(a: &Image, caps: &[Cap], h: f64, out: &mut Vec<Ball>) {
    let r = a.radius;
    for (i, c1) in caps.iter().enumerate() {
        for (j, c2) in caps.iter().enumerate().skip(i + 1) {
            let cos_between = dot(c1.axis, c2.axis).clamp(-1.0, 1.0);
            let sin_between = (1.0 - cos_between * cos_between).sqrt();
            if sin_between < 1e-12 {
                continue; // concentric circles: no neck point (the gap is uniform)
            }
            let between = cos_between.acos();
            let gap = between - c1.angle - c2.angle;
            let width = if gap > 0.0 {
                gap * r
            } else {
                // The two circles cross where p·d1 = cos θ1, p·d2 = cos θ2, |p| = 1.
                let (k1, k2) = (c1.angle.cos(), c2.angle.cos());
                let s2 = sin_between * sin_between;
                let alpha = (k1 - cos_between * k2) / s2;
                let beta = (k2 - cos_between * k1) / s2;
                let in_plane = alpha * alpha + beta * beta + 2.0 * alpha * beta * cos_between;
                if in_plane >= 1.0 {
                    continue; // one cap inside the other: no crossing
                }
                2.0 * ((1.0 - in_plane) / s2).sqrt() * sin_between * r
            };
            let limit = if gap > 0.0 {
                NECK_FRACTION
            } else {
                CROSSING_FRACTION
            };
            if width >= limit * h {
                continue;
            }
            // The neck's middle: along the great circle from d1 to d2, at θ1 + gap/2.
            let t = c1.angle + 0.5 * gap;
            let perp: [f64; 3] =
                std::array::from_fn(|k| (c2.axis[k] - c1.axis[k] * cos_between) / sin_between);
            let dir: [f64; 3] = std::array::from_fn(|k| c1.axis[k] * t.cos() + perp[k] * t.sin());
            let buried = caps
                .iter()
                .enumerate()
                .any(|(k, c)| k != i && k != j && dot(dir, c.axis) > c.angle.cos());
            if buried {
                continue;
            }
            let size = (NECK_SIZE * width).max(MIN_NECK_FRACTION * h);
            out.push(Ball {
                centre: std::array::from_fn(|k| a.centre[k] + dir[k] * r),
                core: 2.0 * width,
                thickness: (h - size) / NECK_GROWTH,
                size,
            });
        }
    }
}

/// Refinement balls for `scene` at global size `h` (metres), over every image that meets the
/// box (so the refinement is periodic), in a deterministic order.
pub fn balls(scene: &Scene, h: f64) -> Vec<Ball> {
    let ims: Vec<Image> = images(scene);
    let b = &scene.periodic_box;
    let mut out = Vec::new();
    for (i, a) in ims.iter().enumerate() {
        for c in &ims[i + 1..] {
            let d: [f64; 3] = std::array::from_fn(|k| c.centre[k] - a.centre[k]);
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let gap = dist - a.radius - c.radius;
            if dist == 0.0 || gap.abs() >= h {
                continue;
            }
            let t = (a.radius + 0.5 * gap) / dist;
            let p = std::array::from_fn(|k| a.centre[k] + d[k] * t);
            out.extend(ball(p, 0.5 * (a.radius + c.radius), gap, h));
            if gap < 0.0 {
                // The window: radical plane at x from a's centre, circle of radius ρ.
                let x = (dist * dist + a.radius * a.radius - c.radius * c.radius) / (2.0 * dist);
                let rho = (a.radius * a.radius - x * x).max(0.0).sqrt();
                let q = std::array::from_fn(|k| a.centre[k] + d[k] * x / dist);
                out.extend(small_circle_ball(q, rho, h));
            }
        }
        for k in 0..3 {
            for side in [b.origin[k], b.origin[k] + b.edges[k]] {
                let gap = (a.centre[k] - side).abs() - a.radius;
                if gap.abs() >= h {
                    continue;
                }
                let mut p = a.centre;
                p[k] = side;
                out.extend(ball(p, a.radius, gap, h));
                if gap < 0.0 {
                    let dist = (a.centre[k] - side).abs();
                    out.extend(small_circle_ball(
                        p,
                        (a.radius * a.radius - dist * dist).sqrt(),
                        h,
                    ));
                }
            }
        }
    }
    for a in &ims {
        if let Some(caps) = removed_caps(a, &ims, scene) {
            neck_balls(a, &caps, h, &mut out);
        }
    }
    periodic_copies(out, scene, h)
}

/// `balls` with every translate by box edges whose region meets the box. Why: gmsh copies the
/// mesh of a periodic side's curves from the opposite side, so a size asked for on one side only
/// is lost there (the SVPGen neck is on the top side; the bottom side, meshed first, knew nothing
/// of it).
fn periodic_copies(balls: Vec<Ball>, scene: &Scene, h: f64) -> Vec<Ball> {
    let b = &scene.periodic_box;
    let mut out = balls.clone();
    for ball in &balls {
        for shift in (0..27).map(|n| [n % 3, (n / 3) % 3, n / 9].map(|s| f64::from(s) - 1.0)) {
            if shift == [0.0; 3] {
                continue;
            }
            let centre: [f64; 3] = std::array::from_fn(|k| ball.centre[k] + shift[k] * b.edges[k]);
            let outside: f64 = (0..3)
                .map(|k| {
                    let below = (b.origin[k] - centre[k]).max(0.0);
                    let above = (centre[k] - b.origin[k] - b.edges[k]).max(0.0);
                    (below + above).powi(2)
                })
                .sum();
            if outside.sqrt() >= ball.core + ball.thickness {
                continue;
            }
            let present = out
                .iter()
                .any(|o| o.size == ball.size && (0..3).all(|k| (o.centre[k] - centre[k]).abs() <= 1e-9 * h));
            if !present {
                out.push(Ball { centre, ..*ball });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Sphere};

    const L: f64 = 1e-3;
    const R: f64 = 0.3e-3;
    const CENTRE: [f64; 3] = [0.5e-3, 0.5e-3, 0.5e-3];

    fn scene(spheres: Vec<Sphere>) -> Scene {
        Scene {
            periodic_box: PeriodicBox::cube(L),
            spheres,
            provenance: Default::default(),
        }
    }

    fn sphere(centre: [f64; 3], radius: f64) -> Sphere {
        Sphere { centre, radius }
    }

    /// A sphere with neighbours along +x and +y whose windows on it are `gap` radians apart
    /// (equal radii: a window's angular radius θ has cos θ = d / 2r).
    fn necked(gap: f64) -> Vec<Sphere> {
        let theta = 0.25 * std::f64::consts::PI - 0.5 * gap;
        let d = 2.0 * R * theta.cos();
        vec![
            sphere(CENTRE, R),
            sphere([CENTRE[0] + d, CENTRE[1], CENTRE[2]], R),
            sphere([CENTRE[0], CENTRE[1] + d, CENTRE[2]], R),
        ]
    }

    fn neck_point() -> [f64; 3] {
        let s = R * std::f64::consts::FRAC_1_SQRT_2;
        [CENTRE[0] + s, CENTRE[1] + s, CENTRE[2]]
    }

    fn near(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    #[test]
    fn a_narrow_neck_gets_a_ball_of_half_its_width() {
        let gap = 1e-3;
        let h = 0.3 * R;
        let bs = balls(&scene(necked(gap)), h);
        let at_neck: Vec<_> = bs
            .iter()
            .filter(|b| near(b.centre, neck_point(), 1e-12))
            .collect();
        assert_eq!(at_neck.len(), 1, "{bs:?}");
        let b = at_neck[0];
        assert!((b.size - NECK_SIZE * gap * R).abs() < 1e-9 * R, "{b:?}");
        assert!((b.core - 2.0 * gap * R).abs() < 1e-9 * R, "{b:?}");
        assert!(
            (b.size + NECK_GROWTH * b.thickness - h).abs() < 1e-9 * h,
            "reaches h: {b:?}"
        );
    }

    #[test]
    fn a_wide_neck_gets_none() {
        // gap · R = 0.3 h > NECK_FRACTION · h
        let h = 0.3 * R;
        let bs = balls(&scene(necked(0.3 * h / R)), h);
        assert!(bs.iter().all(|b| !near(b.centre, neck_point(), 1e-9)), "{bs:?}");
    }

    #[test]
    fn a_neck_inside_a_third_ball_is_on_no_face_and_gets_none() {
        let mut spheres = necked(1e-3);
        let p = neck_point();
        spheres.push(sphere(p, 0.1 * R));
        let bs = balls(&scene(spheres), 0.3 * R);
        assert!(bs.iter().all(|b| !near(b.centre, p, 1e-9)), "{bs:?}");
    }

    #[test]
    fn balls_near_a_side_are_copied_to_the_opposite_side() {
        let ball = Ball {
            centre: [1e-6, 0.5e-3, 0.5e-3],
            core: 2e-6,
            thickness: 1e-5,
            size: 1e-6,
        };
        let far = Ball {
            centre: [0.5e-3; 3],
            ..ball
        };
        let out = periodic_copies(vec![ball, far], &scene(vec![]), 1e-4);
        assert_eq!(out.len(), 3, "{out:?}");
        assert!(near(out[2].centre, [1e-6 + L, 0.5e-3, 0.5e-3], 1e-15), "{out:?}");
    }
}
