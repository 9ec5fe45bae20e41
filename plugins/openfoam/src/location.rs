//! `locationInMesh`: a point inside the fluid, chosen from the sphere set, not guessed.
//!
//! Candidates are the bubble centres, largest bubble first. Each is moved to the nearest
//! background cell centre plus a fixed irrational-looking offset (0.137, 0.243, 0.311 cell),
//! so it lies on no cell face or edge of the background mesh, and accepted if it is inside
//! its bubble and farther than `1.5 ×` the largest cell edge from every sphere surface (the
//! spheres and their periodic images) and from the box sides. Lengths in metres, case coordinates `[0, L]`.

use foamexport_api::Scene;

/// The chosen point and its clearance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    /// The point, metres.
    pub point: [f64; 3],
    /// Distance to the nearest sphere surface (including images), metres.
    pub clearance: f64,
    /// Index of the bubble that contains it.
    pub bubble: usize,
}

/// Offset from a cell centre, in cells: keeps the point off every background face and edge.
pub const OFFSET: [f64; 3] = [0.137, 0.243, 0.311];

/// Distance from `p` to the nearest sphere surface of the scene (every periodic image),
/// metres.
pub fn surface_clearance(scene: &Scene, p: [f64; 3]) -> f64 {
    let e = scene.periodic_box.edges;
    let mut best = f64::INFINITY;
    for s in &scene.spheres {
        for sx in -1i32..=1 {
            for sy in -1i32..=1 {
                for sz in -1i32..=1 {
                    let sh = [sx, sy, sz];
                    let mut d2 = 0.0;
                    for a in 0..3 {
                        let d = p[a] - (s.centre[a] + sh[a] as f64 * e[a]);
                        d2 += d * d;
                    }
                    best = best.min((d2.sqrt() - s.radius).abs());
                }
            }
        }
    }
    best
}

/// Choose the point for a background mesh of cell sizes `h` (metres) on `[0, L]`; `None` if
/// no bubble centre gives one far enough from every surface.
pub fn choose(scene: &Scene, h: [f64; 3]) -> Option<Location> {
    let e = scene.periodic_box.edges;
    let hmax = h[0].max(h[1]).max(h[2]);
    let need = 1.5 * hmax;
    let mut order: Vec<usize> = (0..scene.spheres.len()).collect();
    order.sort_by(|&a, &b| scene.spheres[b].radius.total_cmp(&scene.spheres[a].radius));
    for i in order {
        let c = scene.spheres[i].centre;
        let mut p = [0.0; 3];
        for a in 0..3 {
            let n = (e[a] / h[a]).round() as i64;
            let k = ((c[a] / h[a]).floor() as i64).clamp(0, n - 1);
            p[a] = (k as f64 + 0.5 + OFFSET[a]) * h[a];
        }
        let s = &scene.spheres[i];
        let inside = (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f64>().sqrt() < s.radius;
        let off_sides = (0..3).all(|a| p[a] > need && p[a] < e[a] - need);
        if !inside || !off_sides {
            continue;
        }
        let clearance = surface_clearance(scene, p);
        if clearance > need {
            return Some(Location {
                point: p,
                clearance,
                bubble: i,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Provenance, Sphere};

    fn scene() -> Scene {
        Scene {
            periodic_box: PeriodicBox::cube(1e-3),
            spheres: vec![
                Sphere {
                    centre: [0.3e-3, 0.3e-3, 0.3e-3],
                    radius: 0.25e-3,
                },
                Sphere {
                    centre: [0.5e-3, 0.5e-3, 0.5e-3],
                    radius: 0.3e-3,
                },
                Sphere {
                    centre: [0.8e-3, 0.2e-3, 0.7e-3],
                    radius: 0.2e-3,
                },
            ],
            provenance: Provenance::default(),
        }
    }

    #[test]
    fn location_is_inside_a_bubble_and_clear_of_every_surface() {
        let s = scene();
        let h = [1e-3 / 20.0; 3];
        let l = choose(&s, h).expect("a location");
        let b = &s.spheres[l.bubble];
        let r = (0..3)
            .map(|a| (l.point[a] - b.centre[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(r < b.radius);
        // Farther than one cell (here 1.5) from every sphere surface, by brute force.
        for sp in &s.spheres {
            let d = (0..3)
                .map(|a| (l.point[a] - sp.centre[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((d - sp.radius).abs() > h[0], "{d} {}", sp.radius);
        }
        assert!(l.clearance > 1.5 * h[0]);
        // Off every background face: no coordinate is a multiple of h/2.
        for (a, (x, ha)) in l.point.iter().zip(h).enumerate() {
            let f = (x / (0.5 * ha)).fract();
            assert!(f > 0.05 && f < 0.95, "{a}: {f}");
        }
    }

    #[test]
    fn largest_bubble_first_and_none_when_too_coarse() {
        let s = scene();
        assert_eq!(choose(&s, [1e-3 / 20.0; 3]).unwrap().bubble, 1);
        assert!(choose(&s, [1e-3 / 2.0; 3]).is_none());
    }
}
