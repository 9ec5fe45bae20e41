//! The scene: a periodic box and the primitive spheres in it.
//!
//! Images of spheres across the periodic boundary are *derived* (by the measure and B-rep
//! code), never stored: a scene holds one primitive per bubble.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Smallest radius / largest box edge a scene may hold: below it, squared distances in the
/// box's units lose every digit of the radius (and denormal radii overflow scaled grids).
pub const MIN_RADIUS_TO_EDGE: f64 = 1e-9;

/// An axis-aligned periodic box `[origin, origin + edges)`.
///
/// `origin` and `edges` are in metres. Periodicity holds along x, y and z with periods
/// `edges[0]`, `edges[1]`, `edges[2]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodicBox {
    /// Corner with the smallest coordinates, metres.
    #[serde(default)]
    pub origin: [f64; 3],
    /// Edge lengths Lx, Ly, Lz, metres; all finite and > 0.
    pub edges: [f64; 3],
}

impl PeriodicBox {
    /// A cube of edge `l` metres with its origin at 0.
    pub fn cube(l: f64) -> Self {
        Self {
            origin: [0.0; 3],
            edges: [l; 3],
        }
    }

    /// Box volume, m³.
    pub fn volume(&self) -> f64 {
        self.edges[0] * self.edges[1] * self.edges[2]
    }

    /// Smallest edge, metres.
    pub fn min_edge(&self) -> f64 {
        self.edges[0].min(self.edges[1]).min(self.edges[2])
    }

    /// Whether the three edges are equal to the last bit.
    pub fn is_cube(&self) -> bool {
        self.edges[0] == self.edges[1] && self.edges[1] == self.edges[2]
    }

    /// Map a point (metres) into `[origin, origin + edges)` along every axis.
    ///
    /// The result is guaranteed to satisfy `origin <= x < origin + edge` even when floating
    /// point rounding of `rem_euclid` would give exactly `edge`.
    pub fn wrap(&self, p: [f64; 3]) -> [f64; 3] {
        let mut q = [0.0; 3];
        for k in 0..3 {
            let l = self.edges[k];
            let mut t = (p[k] - self.origin[k]).rem_euclid(l);
            if t >= l {
                t = 0.0;
            }
            q[k] = self.origin[k] + t;
        }
        q
    }

    /// Whether `p` (metres) lies in `[origin, origin + edges)`.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|k| p[k] >= self.origin[k] && p[k] < self.origin[k] + self.edges[k])
    }
}

/// One spherical bubble (void) primitive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sphere {
    /// Centre, metres, inside the scene's box.
    pub centre: [f64; 3],
    /// Radius, metres, finite and > 0.
    pub radius: f64,
}

/// Where a scene came from: enough to reproduce it.
///
/// `parameters` holds the generator's inputs (diameters in metres, σ in N/m, …) or, for a
/// scene read from a file, the `# key value` lines of that file, as strings in their original
/// spelling so that a text file re-writes byte for byte.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Program that made the scene (e.g. `foamexport`, `svpgen`, `yade`).
    #[serde(default)]
    pub tool: String,
    /// Version of that program, if known.
    #[serde(default)]
    pub tool_version: String,
    /// Random seed used by the generator, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Key/value parameters in a deterministic (sorted) order; units in the key's docs
    /// (`docs/formats.md`).
    #[serde(default)]
    pub parameters: BTreeMap<String, String>,
}

/// A periodic scene of primitive spheres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The periodic cell.
    #[serde(rename = "box")]
    pub periodic_box: PeriodicBox,
    /// One primitive per bubble; images are derived, never stored.
    pub spheres: Vec<Sphere>,
    /// Where the scene came from.
    #[serde(default)]
    pub provenance: Provenance,
}

impl Scene {
    /// Sum of sphere volumes (4/3)π r³, m³; counts overlaps twice.
    pub fn sum_sphere_volume(&self) -> f64 {
        self.spheres
            .iter()
            .map(|s| 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3))
            .sum()
    }

    /// Largest radius, metres (0 for an empty scene).
    pub fn max_radius(&self) -> f64 {
        self.spheres.iter().map(|s| s.radius).fold(0.0, f64::max)
    }

    /// Mean radius, metres (0 for an empty scene).
    pub fn mean_radius(&self) -> f64 {
        if self.spheres.is_empty() {
            0.0
        } else {
            self.spheres.iter().map(|s| s.radius).sum::<f64>() / self.spheres.len() as f64
        }
    }

    /// Check the invariants every plugin may rely on: finite positive box edges, finite
    /// centres inside the box, finite radii in `(0, min edge)`.
    ///
    /// Returns a message naming the first offending sphere (0-based index) and value.
    pub fn validate(&self) -> Result<(), String> {
        let b = &self.periodic_box;
        for k in 0..3 {
            if !(b.edges[k].is_finite() && b.edges[k] > 0.0) {
                return Err(format!(
                    "box edge {} = {} is not a positive finite length",
                    k, b.edges[k]
                ));
            }
            if !b.origin[k].is_finite() {
                return Err(format!("box origin {} = {} is not finite", k, b.origin[k]));
            }
        }
        let max_edge = b.edges[0].max(b.edges[1]).max(b.edges[2]);
        for (i, s) in self.spheres.iter().enumerate() {
            if !(s.radius.is_finite() && s.radius > 0.0) {
                return Err(format!(
                    "sphere {i}: radius {} is not a positive finite length",
                    s.radius
                ));
            }
            if s.radius < MIN_RADIUS_TO_EDGE * max_edge {
                return Err(format!(
                    "sphere {i}: radius {} is below {MIN_RADIUS_TO_EDGE:e} × the box edge {max_edge} (too small to measure in f64)",
                    s.radius
                ));
            }
            if s.radius >= b.min_edge() {
                return Err(format!(
                    "sphere {i}: radius {} is not smaller than the box edge {}",
                    s.radius,
                    b.min_edge()
                ));
            }
            if !s.centre.iter().all(|c| c.is_finite()) {
                return Err(format!("sphere {i}: centre {:?} is not finite", s.centre));
            }
            if !b.contains(s.centre) {
                return Err(format!("sphere {i}: centre {:?} lies outside the box", s.centre));
            }
        }
        Ok(())
    }

    /// [`Scene::validate`], and at least one sphere: what every exporter needs before it
    /// builds anything (an empty scene has no foam to export). The message names the first
    /// offending sphere and value, or says the scene is empty.
    pub fn validate_for_export(&self) -> Result<(), String> {
        self.validate()?;
        if self.spheres.is_empty() {
            return Err("the scene has no spheres: there is no foam to export".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_stays_inside_even_at_rounding_edge() {
        let b = PeriodicBox::cube(1.0);
        let q = b.wrap([-1e-18, 1.0, 2.5]);
        assert!(b.contains(q), "{q:?}");
        assert_eq!(q[1], 0.0);
        assert_eq!(q[2], 0.5);
    }

    #[test]
    fn validate_names_the_sphere() {
        let mut s = Scene {
            periodic_box: PeriodicBox::cube(1.0),
            spheres: vec![
                Sphere {
                    centre: [0.5; 3],
                    radius: 0.1,
                },
                Sphere {
                    centre: [0.5; 3],
                    radius: -1.0,
                },
            ],
            provenance: Provenance::default(),
        };
        let e = s.validate().unwrap_err();
        assert!(e.contains("sphere 1") && e.contains("-1"), "{e}");
        s.spheres[1].radius = 2.0;
        assert!(s.validate().unwrap_err().contains("box edge"));
        s.spheres[1] = Sphere {
            centre: [1.0, 0.0, 0.0],
            radius: 0.1,
        };
        assert!(s.validate().unwrap_err().contains("outside"));
    }
}
