//! Frames of the `SPHERICAL_SURFACE`s (polar axis and seam direction, one per scene sphere
//! and shared by its periodic images) and the seam splits of the arcs that follow from them.
//!
//! Why a module of its own: readers (OpenCASCADE, and gmsh through it) parametrise a sphere
//! by longitude and latitude about this frame; where its seam and poles fall decides whether
//! they split faces and edges themselves, and how distorted the parametric space they mesh in
//! is.

use crate::entities::perpendicular;
use crate::geom::point_in_sphere_face;
use crate::geom::{v3, Arc, HalfEdge, V3};
use crate::nesting::stored_loops;
use foamexport_brep::{Brep, Curve, Surface};
use rayon::prelude::*;

/// How the polar axis of each sphere's `SPHERICAL_SURFACE`s is chosen (see [`sphere_frame`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frames {
    /// The first window whose poles are both off the faces (default): OpenCASCADE's volumes
    /// of the N = 100 REV within 3.9e-8 of the box.
    #[default]
    FirstWindow,
    /// Of those windows, the one whose poles are farthest from every face: what gmsh's
    /// surface mesher needs (it meshes in longitude–latitude space, singular at the poles; a
    /// boundary 1.9° from a pole folded its triangles on the N = 100 REV). OpenCASCADE's own
    /// volume integration is worse with these frames (1.6e-6 of that box), so only the `.geo`
    /// exporter's surface model uses them.
    PoleClearance,
}

/// One `(polar axis, reference direction)` per scene sphere, shared by all its periodic
/// images: [`sphere_frame`] of the sphere's faces; `None` for spheres with no face.
pub(crate) fn sphere_frames(b: &Brep, policy: Frames) -> Vec<Option<(V3, V3)>> {
    let n = b.instances.iter().map(|i| i.sphere + 1).max().unwrap_or(0);
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (f, face) in b.faces.iter().enumerate() {
        if let Surface::Sphere { instance, .. } = face.surface {
            faces_of[b.instances[instance].sphere].push(f);
        }
    }
    faces_of
        .par_iter()
        .map(|fs| (!fs.is_empty()).then(|| sphere_frame(b, fs, policy)))
        .collect()
}

/// (centre, radius, stored loops) of each spherical face in `faces`.
type SphereFaces = Vec<(V3, f64, Vec<Vec<HalfEdge>>)>;

/// Polar axis and reference direction of the `SPHERICAL_SURFACE`s of one scene sphere, given
/// all its faces (on every periodic image).
///
/// Why one frame for a sphere and all its images: OCC's reader gives every face that winds
/// around the polar axis a seam edge (the half meridian at longitude 0). A circle on a box side
/// bounds a face of one image on the min side and of another on the max side; with translated
/// frames their seams are translates, so [`seam_splits`] cuts the two circles at translated
/// points and the two sides stay congruent, as gmsh's periodic meshing needs.
///
/// Axis: towards the centre of a window (contact circle), whose cap is buried in the neighbour,
/// whose antipodal pole is off every face too — the first (faces, then loop order) for
/// [`Frames::FirstWindow`], the one with the largest [`pole_clearance`] (first on ties) for
/// [`Frames::PoleClearance`] — else the first with one pole off (OCC then closes the face at
/// the other pole with a degenerated edge); a sphere without windows keeps z. Reference
/// direction: [`seam_direction`]. Deterministic.
fn sphere_frame(b: &Brep, faces: &[usize], policy: Frames) -> (V3, V3) {
    let data: SphereFaces = faces
        .iter()
        .filter_map(|&f| match b.faces[f].surface {
            Surface::Sphere { centre, radius, .. } => Some((v3(centre), radius, stored_loops(b, f))),
            Surface::Plane { .. } => None,
        })
        .collect();
    let on_a_face = |u: &V3| {
        data.iter()
            .any(|(c, r, loops)| point_in_sphere_face(loops, c, *r, &(c + u * *r)))
    };
    let mut one_pole_off = None;
    let mut best: Option<(f64, V3)> = None;
    for (c, r, loops) in &data {
        for a in loops.iter().flatten().filter_map(|h| h.arc.as_ref()) {
            if on_box_side(b, a) {
                continue;
            }
            let d = a.q - c;
            let u = if d.norm() > 1e-9 * r { d.normalize() } else { a.n };
            let (north, south) = (on_a_face(&u), on_a_face(&-u));
            if !north && !south {
                if policy == Frames::FirstWindow {
                    return (u, seam_direction(&data, &u));
                }
                let clearance = pole_clearance(&data, &u).min(pole_clearance(&data, &-u));
                if best.is_none_or(|(c, _)| clearance > c) {
                    best = Some((clearance, u));
                }
            }
            if one_pole_off.is_none() && (!north || !south) {
                one_pole_off = Some(if north { -u } else { u });
            }
        }
    }
    let u = best.map(|(_, u)| u).or(one_pole_off).unwrap_or_else(V3::z);
    (u, seam_direction(&data, &u))
}

/// Samples per arc in [`pole_clearance`].
const CLEARANCE_SAMPLES: usize = 32;

/// Smallest angle, radians, between the poles `u` of the faces' spheres and the faces'
/// boundary arcs (sampled at [`CLEARANCE_SAMPLES`] points each: the clearance only ranks
/// candidate axes, so an error of half a sample spacing does not matter).
fn pole_clearance(data: &SphereFaces, u: &V3) -> f64 {
    let mut least = std::f64::consts::PI;
    for (c, r, loops) in data {
        for h in loops.iter().flatten() {
            let Some(a) = &h.arc else { continue };
            let v0 = h.p0 - a.q;
            let w = a.n.cross(&v0);
            for k in 0..=CLEARANCE_SAMPLES {
                let t = a.sweep * k as f64 / CLEARANCE_SAMPLES as f64;
                let p = a.q + v0 * t.cos() + w * t.sin();
                let cos = ((p - c) / *r).dot(u).clamp(-1.0, 1.0);
                least = least.min(cos.acos());
            }
        }
    }
    least
}

/// Whether arc `a` lies on a side of the box (its circle is a sphere's section by the side).
fn on_box_side(b: &Brep, a: &Arc) -> bool {
    let bx = &b.periodic_box;
    (0..3).any(|k| {
        let tol = 1e-9 * bx.edges[k];
        a.n[k].abs() > 1.0 - 1e-12
            && ((a.q[k] - bx.origin[k]).abs() < tol || (a.q[k] - bx.origin[k] - bx.edges[k]).abs() < tol)
    })
}

/// Candidate seam longitudes tried by [`seam_direction`].
const SEAM_CANDIDATES: usize = 64;

/// Reference direction for polar axis `axis` of a sphere with faces `data`: the first of
/// [`SEAM_CANDIDATES`] longitudes, starting at [`perpendicular`], whose seam crosses no loop
/// more than twice (else the one with the fewest crossings of its worst loop).
///
/// Why: inside a face the seam is cut into pieces by the loops it crosses; a loop crossed three
/// times leaves a piece with both ends on that loop, which cuts the face in two, and OCC's
/// reader then splits the face (seen on the N = 100 REV). Why the first and not the "best":
/// seams turned as far as possible from every circle, or crossing the loops the fewest times
/// overall, gave OCC volumes off by 1.0e-6 and 1.5e-6 of that REV's box; the plain
/// perpendicular 3.9e-8.
fn seam_direction(data: &SphereFaces, axis: &V3) -> V3 {
    let x0 = perpendicular(axis);
    let y0 = axis.cross(&x0);
    let mut best = (usize::MAX, x0);
    for k in 0..SEAM_CANDIDATES {
        let t = std::f64::consts::TAU * k as f64 / SEAM_CANDIDATES as f64;
        let x = x0 * t.cos() + y0 * t.sin();
        let worst = data
            .iter()
            .flat_map(|(c, _, loops)| loops.iter().map(move |lp| (c, lp)))
            .map(|(c, lp)| {
                lp.iter()
                    .filter_map(|h| {
                        h.arc
                            .as_ref()
                            .map(|a| seam_crossings(a, &h.p0, c, (axis, &x)).len())
                    })
                    .sum::<usize>()
            })
            .max()
            .unwrap_or(0);
        if worst <= 2 {
            return x;
        }
        if worst < best.0 {
            best = (worst, x);
        }
    }
    best.1
}

/// Smallest angle (radians along the arc) between a split and an arc end or another split.
const SPLIT_GAP: f64 = 1e-6;

/// Angles θ ∈ (0, sweep), about the arc's normal from `p0`, where arc `a` (starting at `p0`)
/// meets the seam of the sphere centred at `c` with frame `(z, x)`.
fn seam_crossings(a: &Arc, p0: &V3, c: &V3, (z, x): (&V3, &V3)) -> Vec<f64> {
    let (q, n, rho, sweep) = (&a.q, &a.n, a.rho, a.sweep);
    let y = z.cross(x);
    let u = (p0 - q) / rho;
    let v = n.cross(&u);
    // (q − c)·y + ρ (cos θ u·y + sin θ v·y) = 0 on the seam's plane.
    let (ca, cb, d) = (rho * u.dot(&y), rho * v.dot(&y), (q - c).dot(&y));
    let m = ca.hypot(cb);
    if m == 0.0 || d.abs() >= m {
        return Vec::new();
    }
    let phase = cb.atan2(ca);
    let spread = (-d / m).clamp(-1.0, 1.0).acos();
    [phase + spread, phase - spread]
        .iter()
        .map(|t| t.rem_euclid(std::f64::consts::TAU))
        .filter(|&t| t > SPLIT_GAP && t < sweep - SPLIT_GAP)
        .filter(|&t| (q + (u * t.cos() + v * t.sin()) * rho - c).dot(x) > 0.0)
        .collect()
}

/// Per B-rep edge, the angles (from its start, about its stored normal) where it is split so
/// that every seam of [`sphere_frames`] starts and ends at vertices.
///
/// Why: OCC's reader needs a vertex wherever a seam meets a face's boundary and splits the
/// edge itself when there is none — in each copy of a box side differently, which breaks the
/// congruence of the min and max sides that periodic meshing needs. Splitting every arc where
/// it crosses the seam of a sphere it lies on leaves OCC nothing to split; the split points
/// of a box-side circle and of its periodic partner are translates because the frames are.
pub(crate) fn seam_splits(b: &Brep, frames: &[Option<(V3, V3)>]) -> Vec<Vec<f64>> {
    let mut splits: Vec<Vec<f64>> = vec![Vec::new(); b.edges.len()];
    for face in &b.faces {
        let Surface::Sphere { centre, instance, .. } = face.surface else {
            continue;
        };
        let Some((z, x)) = frames[b.instances[instance].sphere] else {
            continue;
        };
        let c = v3(centre);
        for &(e, _) in face.loops.iter().flatten() {
            let ed = &b.edges[e];
            if let Curve::Arc {
                centre,
                normal,
                radius,
                sweep,
            } = ed.curve
            {
                let p0 = v3(b.vertices[ed.start].position);
                let arc = Arc {
                    q: v3(centre),
                    n: v3(normal),
                    rho: radius,
                    sweep,
                };
                splits[e].extend(seam_crossings(&arc, &p0, &c, (&z, &x)));
            }
        }
    }
    for s in &mut splits {
        s.sort_by(f64::total_cmp);
        s.dedup_by(|a, b| (*a - *b).abs() < SPLIT_GAP);
    }
    splits
}
