//! Volumes of the solids of a parsed file by the divergence theorem on its exact faces
//! (formulas in [`crate::geom`]): `V = ⅓ Σ_faces ∫(x − o)·n dA`. Coordinates are taken
//! relative to the smallest vertex coordinates so that rounding stays at the 1e-15 level.
//! Also the box extents from the file's axis-aligned planes. Metres, m³.

use crate::check::{FaceM, Model, SolidM, SurfaceM};
use crate::geom::{plane_face_flux, sphere_face_flux, HalfEdge, V3};

fn reversed_loops(loops: &[Vec<HalfEdge>]) -> Vec<Vec<HalfEdge>> {
    loops
        .iter()
        .map(|lp| lp.iter().rev().map(HalfEdge::reversed).collect())
        .collect()
}

/// Flux `∫(x − o)·n dA` of a face with its outward normal.
fn face_flux(f: &FaceM, o: &V3) -> f64 {
    // Formulas want loops relative to the surface normal: reverse them when the face normal
    // is the opposite one, and negate the flux.
    let (loops, sign) = if f.same_sense {
        (std::borrow::Cow::Borrowed(&f.loops), 1.0)
    } else {
        (std::borrow::Cow::Owned(reversed_loops(&f.loops)), -1.0)
    };
    let flux = match f.surface {
        SurfaceM::Sphere(c, r) => sphere_face_flux(&loops, &c, r, o),
        SurfaceM::Plane(p, n) => plane_face_flux(&loops, &n, &p, o),
    };
    sign * flux
}

/// Reference point: the smallest coordinates of all loop vertices.
pub fn origin(m: &Model) -> V3 {
    let mut o = V3::repeat(f64::INFINITY);
    for s in &m.solids {
        for sh in &s.shells {
            for f in sh {
                for lp in &f.loops {
                    for h in lp {
                        o = o.inf(&h.p0);
                    }
                }
            }
        }
    }
    if o.iter().all(|x| x.is_finite()) {
        o
    } else {
        V3::zeros()
    }
}

/// Volume of one solid (voids subtract themselves: they point into the void), m³.
pub fn solid_volume(s: &SolidM, o: &V3) -> f64 {
    s.shells
        .iter()
        .flat_map(|sh| sh.iter())
        .map(|f| face_flux(f, o))
        .sum::<f64>()
        / 3.0
}

/// Box `[lo, hi]` from the axis-aligned planes of the solids' faces, if all three axes have
/// two distinct planes.
pub fn box_from_planes(m: &Model) -> Option<(V3, V3)> {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for s in &m.solids {
        for sh in &s.shells {
            for f in sh {
                if let SurfaceM::Plane(p, n) = f.surface {
                    for k in 0..3 {
                        if (n[k].abs() - 1.0).abs() < 1e-12 {
                            lo[k] = lo[k].min(p[k]);
                            hi[k] = hi[k].max(p[k]);
                        }
                    }
                }
            }
        }
    }
    (0..3).all(|k| hi[k] > lo[k]).then_some((lo, hi))
}
