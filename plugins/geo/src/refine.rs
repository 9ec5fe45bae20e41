//! Local mesh sizes where two surfaces of the model come close: near-tangent sphere pairs
//! (small gaps or small overlaps) and spheres nearly tangent to a box side.
//!
//! Why: gmsh triangulates every surface with chords; where two surfaces are a gap `g` apart,
//! chords of size `s` sag by `s²/8R` and the two triangulations cross when the sag reaches the
//! gap — gmsh's 3D mesher then stops with "PLC Error: a segment and a facet intersect" (seen on
//! the SVPGen fixture, whose closest pair is 1.5e-4 R̄ apart). Near such a point the size must
//! fall to about √(2R̄g); the gap grows like ρ²/R̄ away from it, so the refinement is a ball of
//! radius √(R̄h) around the point of closest approach.

use foamexport_api::Scene;
use foamexport_step::primitives::{images, Image};

/// A spherical region of smaller elements, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Centre.
    pub centre: [f64; 3],
    /// Radius of the refined region.
    pub radius: f64,
    /// Element size inside.
    pub size: f64,
}

/// Smallest local size, as a fraction of the global size `h`.
pub const MIN_SIZE_FRACTION: f64 = 1.0 / 40.0;

fn ball(centre: [f64; 3], r_mean: f64, gap: f64, h: f64) -> Option<Ball> {
    let s = (2.0 * r_mean * gap.abs()).sqrt();
    // Chords of size h/2 are fine: no refinement needed.
    (s < 0.5 * h).then(|| Ball {
        centre,
        radius: (r_mean * h).sqrt(),
        size: s.max(MIN_SIZE_FRACTION * h),
    })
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
            }
        }
    }
    out
}
