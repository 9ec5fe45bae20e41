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

/// One `(polar axis, reference direction)` per scene sphere, shared by all its periodic
/// images: [`sphere_frame`] of the sphere's faces; `None` for spheres with no face.
pub(crate) fn sphere_frames(b: &Brep) -> Vec<Option<(V3, V3)>> {
    let n = b.instances.iter().map(|i| i.sphere + 1).max().unwrap_or(0);
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (f, face) in b.faces.iter().enumerate() {
        if let Surface::Sphere { instance, .. } = face.surface {
            faces_of[b.instances[instance].sphere].push(f);
        }
    }
    faces_of
        .par_iter()
        .map(|fs| (!fs.is_empty()).then(|| sphere_frame(b, fs)))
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
/// Candidate axes, in order: towards the centres of windows (contact circles, whose caps are
/// buried in the neighbours) whose antipodal pole is off every face too, by decreasing
/// [`pole_clearance`] (first on ties) — then windows with one pole off (OCC closes the face at
/// the other pole with a degenerated edge), then z, then [`SPREAD_AXES`] directions
/// ([`spread_axis`]). The first axis whose [`seam_direction`] has zero [`SeamCost`] and whose
/// poles are [`MIN_POLE_CLEARANCE`] from every boundary arc wins; if none does, the least
/// costly. Deterministic.
///
/// Why the clearance: both consumers work in longitude–latitude space, singular at the poles.
/// gmsh's surface mesher folded its triangles where a boundary ran 1.9° from a pole (N = 100
/// REV), and OpenCASCADE's approximate (u, v) curves of arcs that swing round a pole set its
/// face areas, hence its volumes (fresh N = 400 REVs, seeds 1–3: 1.0e-6 … 3.4e-6 of the box
/// with first-window axes and arcs of up to π; 3.2e-9 … 1.5e-8 with these axes and
/// [`MAX_PIECE_SWEEP`]; 1.5e-7 … 2.2e-7 with first-window axes and that sweep).
fn sphere_frame(b: &Brep, faces: &[usize]) -> (V3, V3) {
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
    // Candidate axes in order of preference: windows with both poles off the faces (the first,
    // or by clearance), then windows with one pole off, then z and the spread axes.
    let mut both_off: Vec<(f64, V3)> = Vec::new();
    let mut one_off: Vec<V3> = Vec::new();
    for (c, r, loops) in &data {
        for a in loops.iter().flatten().filter_map(|h| h.arc.as_ref()) {
            if on_box_side(b, a) {
                continue;
            }
            let d = a.q - c;
            let u = if d.norm() > 1e-9 * r { d.normalize() } else { a.n };
            let (north, south) = (on_a_face(&u), on_a_face(&-u));
            if !north && !south {
                let clearance = pole_clearance(&data, &u).min(pole_clearance(&data, &-u));
                both_off.push((clearance, u));
            } else if !north || !south {
                one_off.push(if north { -u } else { u });
            }
        }
    }
    // Stable: ties keep face and loop order.
    both_off.sort_by(|a, b| b.0.total_cmp(&a.0));
    // (axis, its clearance when already known).
    let axes: Vec<(V3, Option<f64>)> = both_off
        .into_iter()
        .map(|(c, u)| (u, Some(c)))
        .chain(one_off.into_iter().map(|u| (u, None)))
        .take(MAX_WINDOW_AXES)
        .chain([(V3::z(), None)])
        .chain((0..SPREAD_AXES).map(|k| (spread_axis(k), None)))
        .collect();
    let mut fallback: Option<(SeamCost, V3, V3)> = None;
    for (u, known) in &axes {
        let (mut cost, x) = seam_direction(&data, u);
        let clearance = known.unwrap_or_else(|| pole_clearance(&data, u).min(pole_clearance(&data, &-u)));
        cost.poles_too_close = usize::from(clearance < MIN_POLE_CLEARANCE);
        if cost == SeamCost::default() {
            return (*u, x);
        }
        if fallback.as_ref().is_none_or(|(c, _, _)| cost < *c) {
            fallback = Some((cost, *u, x));
        }
    }
    let (_, u, x) = fallback.unwrap_or((SeamCost::default(), V3::z(), perpendicular(&V3::z())));
    (u, x)
}

/// Most window axes [`sphere_frame`] tries before it turns to z and [`spread_axis`].
const MAX_WINDOW_AXES: usize = 64;

/// Directions spread over the half sphere tried after the windows ([`spread_axis`]).
const SPREAD_AXES: usize = 64;

/// Smallest angle, radians, between a pole and a boundary arc not centred on the axis that
/// [`sphere_frame`] accepts without looking further: OCC's reader approximates each edge's
/// (u, v) curve, and one passing 1.1° from a pole on the face (u swinging by 2.8 rad) came out
/// crossing the seam it never crosses, so the reader split the face (fresh N = 100 REV,
/// seed 2). 0.1 rad ≈ 5.7°.
const MIN_POLE_CLEARANCE: f64 = 0.1;

/// The `k`-th of [`SPREAD_AXES`] directions spread over the upper half sphere.
fn spread_axis(k: usize) -> V3 {
    crate::geom::half_sphere_spiral(k, SPREAD_AXES)
}

/// Smallest angle, radians, between the poles `u` of the faces' spheres and the faces'
/// boundary arcs (exact: the arc's point nearest the pole, or an end).
///
/// Circles about the axis count too, by their angular radius: a circle of latitude is a
/// straight line in (u, v), but one close to a pole is a tiny circle that gmsh's surface
/// mesher, working in (u, v), joins to nodes far away (a 21 nm window at the pole of its
/// sphere, fresh N = 100 REV seed 5: "overlapping facets").
fn pole_clearance(data: &SphereFaces, u: &V3) -> f64 {
    let mut least = std::f64::consts::PI;
    for (c, r, loops) in data {
        let pole = c + u * *r;
        for h in loops.iter().flatten() {
            let Some(a) = &h.arc else { continue };
            let mut nearest = vec![h.p0, h.p1];
            let v0 = (h.p0 - a.q) / a.rho;
            let w0 = a.n.cross(&v0);
            let d = pole - a.q;
            let in_plane = d - a.n * d.dot(&a.n);
            if in_plane.norm() > 1e-12 * r {
                let t = in_plane
                    .dot(&w0)
                    .atan2(in_plane.dot(&v0))
                    .rem_euclid(std::f64::consts::TAU);
                if t <= a.sweep {
                    nearest.push(a.q + (v0 * t.cos() + w0 * t.sin()) * a.rho);
                }
            }
            for p in nearest {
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

/// How far a seam is from one OpenCASCADE's reader takes without splitting a face: zero
/// (the default) when it splits none; compared lexicographically.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
struct SeamCost {
    /// Faces that need a seam edge and that the seam cuts in two ([`seam_cuts_face`]).
    cut_faces: usize,
    /// Seam crossings closer than [`MIN_CROSSING_GAP`] to each other or to a vertex.
    close_crossings: usize,
    /// 1 when a boundary arc passes within [`MIN_POLE_CLEARANCE`] of a pole.
    poles_too_close: usize,
    /// Crossings above two of the worst loop of any face.
    excess_crossings: usize,
}

/// Smallest angle, radians, between two crossings of one face's loops with the seam, and
/// between a crossing and a vertex. Why: a piece of arc between two close crossings is short
/// and nearly along the meridian; OCC's reader took one (0.023 rad long, fresh N = 100 REV
/// seed 7) for a seam edge and split the face.
const MIN_CROSSING_GAP: f64 = 0.05;

/// Reference direction for polar axis `axis` of a sphere with faces `data`, and its
/// [`SeamCost`]: the first of [`SEAM_CANDIDATES`] longitudes, starting at [`perpendicular`],
/// with zero cost, else the least costly (first on ties).
///
/// Why: OCC's reader gives a face that holds a pole or has a loop around the axis (an odd
/// number of crossings) seam edges along longitude 0, and then meshes and integrates it in
/// the (u, v) strip cut along the seam; where that cut leaves the face in two pieces, it
/// splits the face (seen on fresh N = 100 REVs, in PREFIX.step and in the `.geo` model, whose
/// surface numbering then no longer matches the script). Faces that need no seam edge are
/// parametrised across longitude 0 as they are; a loop crossed more than twice is still
/// avoided there. Why the first and not the "best": seams turned as far as possible from
/// every circle, or crossing the loops the fewest times overall, gave OCC volumes off by
/// 1.0e-6 and 1.5e-6 of the first N = 100 REV's box; the plain perpendicular 3.9e-8.
fn seam_direction(data: &SphereFaces, axis: &V3) -> (SeamCost, V3) {
    let x0 = perpendicular(axis);
    let y0 = axis.cross(&x0);
    let poles: Vec<(bool, bool)> = data
        .iter()
        .map(|(c, r, loops)| {
            (
                point_in_sphere_face(loops, c, *r, &(c + axis * *r)),
                point_in_sphere_face(loops, c, *r, &(c - axis * *r)),
            )
        })
        .collect();
    let mut best: Option<(SeamCost, V3)> = None;
    for k in 0..SEAM_CANDIDATES {
        let t = std::f64::consts::TAU * k as f64 / SEAM_CANDIDATES as f64;
        let x = x0 * t.cos() + y0 * t.sin();
        let mut cost = SeamCost::default();
        for ((c, r, loops), &(north, south)) in data.iter().zip(&poles) {
            // (latitude, loop) of every crossing of this face's loops with the seam.
            let mut crossings: Vec<(f64, usize)> = Vec::new();
            let mut worst = 0;
            let mut winds = false;
            for (l, lp) in loops.iter().enumerate() {
                let before = crossings.len();
                for h in lp {
                    let Some(a) = &h.arc else { continue };
                    let u = (h.p0 - a.q) / a.rho;
                    let v = a.n.cross(&u);
                    for th in seam_crossings(a, &h.p0, c, (axis, &x)) {
                        let p = a.q + (u * th.cos() + v * th.sin()) * a.rho;
                        if (p - h.p0).norm().min((p - h.p1).norm()) < MIN_CROSSING_GAP * r {
                            cost.close_crossings += 1;
                        }
                        crossings.push((((p - c).dot(axis) / r).clamp(-1.0, 1.0).asin(), l));
                    }
                }
                let n = crossings.len() - before;
                worst = worst.max(n);
                // An odd number of crossings: the loop winds around the axis.
                winds |= n % 2 == 1;
            }
            cost.excess_crossings = cost.excess_crossings.max(worst.saturating_sub(2));
            // North to south, as `seam_cuts_face` walks them.
            crossings.sort_by(|a, b| b.0.total_cmp(&a.0));
            cost.close_crossings += crossings
                .windows(2)
                .filter(|w| w[0].0 - w[1].0 < MIN_CROSSING_GAP)
                .count();
            if (north || south || winds) && seam_cuts_face(&mut crossings, north, loops.len()) {
                cost.cut_faces += 1;
            }
        }
        if cost == SeamCost::default() {
            return (cost, x);
        }
        if best.as_ref().is_none_or(|(b, _)| cost < *b) {
            best = Some((cost, x));
        }
    }
    best.unwrap_or((SeamCost::default(), x0))
}

/// Whether the seam cuts a face in two: `crossings` are (latitude, loop) of the seam's
/// crossings with the face's `n_loops` loops, `north` whether the face holds the north pole.
///
/// Walking the seam from north to south, each piece inside the face joins the loops at its
/// two ends (a piece ending at a pole joins nothing: it is a slit). The face is genus 0, so
/// it stays in one piece exactly when these joins form a forest: a piece between two loops
/// already joined (or both ends on one loop) closes a cycle and cuts the face.
fn seam_cuts_face(crossings: &mut [(f64, usize)], north: bool, n_loops: usize) -> bool {
    crossings.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut parent: Vec<usize> = (0..n_loops).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut inside = north;
    let mut previous: Option<usize> = None;
    for &(_, l) in crossings.iter() {
        if inside {
            if let Some(p) = previous {
                let (a, b) = (root(&mut parent, p), root(&mut parent, l));
                if a == b {
                    return true;
                }
                parent[a] = b;
            }
        }
        inside = !inside;
        previous = Some(l);
    }
    false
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

/// Longest piece, radians of its circle, that an arc is written as (so a full circle is at
/// least four edges).
///
/// Why: OCC's reader approximates each edge's curve in a sphere's (u, v) space by a B-spline
/// of about 25 poles whatever the edge's length, and integrates face areas and volumes over
/// those curves. Arcs of up to π left its volumes of fresh N = 400 REVs 1e-6 … 3.4e-6 of the
/// box off; pieces of at most π/2 bring that to 1.5e-8 or less (files about 30 % larger).
pub(crate) const MAX_PIECE_SWEEP: f64 = std::f64::consts::FRAC_PI_2;

/// Per B-rep edge, the angles (from its start, about its stored normal) where it is split so
/// that every seam of [`sphere_frames`] starts and ends at vertices and no piece is longer
/// than [`MAX_PIECE_SWEEP`].
///
/// Why the seams: OCC's reader needs a vertex wherever a seam meets a face's boundary and
/// splits the edge itself when there is none — in each copy of a box side differently, which
/// breaks the congruence of the min and max sides that periodic meshing needs. Splitting every
/// arc where it crosses the seam of a sphere it lies on leaves OCC nothing to split; the split
/// points of a box-side circle and of its periodic partner are translates because the frames
/// are, and so are the even splits between them.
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
    for (s, ed) in splits.iter_mut().zip(&b.edges) {
        s.sort_by(f64::total_cmp);
        s.dedup_by(|a, b| (*a - *b).abs() < SPLIT_GAP);
        if let Curve::Arc { sweep, .. } = ed.curve {
            *s = even_pieces(s, sweep, MAX_PIECE_SWEEP);
        }
    }
    splits
}

/// `cuts` (sorted angles in (0, sweep)) with the fewest extra cuts, evenly spaced in each gap,
/// that leave no piece longer than `max`.
fn even_pieces(cuts: &[f64], sweep: f64, max: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(cuts.len() + (sweep / max) as usize + 1);
    let mut from = 0.0;
    for &to in cuts.iter().chain([&sweep]) {
        let gap = to - from;
        let k = (gap / max).ceil().max(1.0) as usize;
        out.extend((1..k).map(|i| from + gap * i as f64 / k as f64));
        out.push(to);
        from = to;
    }
    out.pop();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_piece_of_seam_with_both_ends_on_one_loop_cuts_the_face() {
        // Seam enters loop 0 and leaves through loop 0: the N = 100 seed 2 case (the face
        // holds the south pole; loop 0 crossed three times).
        let mut c = vec![(0.97, 0), (-0.99, 0), (-0.98, 0)];
        assert!(seam_cuts_face(&mut c, false, 1));
    }

    #[test]
    fn pieces_joining_different_loops_in_a_tree_leave_the_face_whole() {
        // Window 0 (north), hole 1 crossed twice, outer loop 2 once: pieces 0–1 and 1–2.
        let mut c = vec![(-0.21, 1), (0.85, 0), (-0.92, 2), (-0.90, 1)];
        assert!(!seam_cuts_face(&mut c, false, 3));
    }

    #[test]
    fn a_slit_from_a_pole_on_the_face_does_not_cut_it() {
        let mut c = vec![(0.3, 0)];
        assert!(!seam_cuts_face(&mut c, true, 1));
        // Two loops joined twice (0–1, then 1–0 again) close a cycle.
        let mut c = vec![(0.8, 0), (0.5, 1), (0.2, 1), (-0.1, 0)];
        assert!(seam_cuts_face(&mut c, false, 2));
    }

    #[test]
    fn even_pieces_keep_the_cuts_and_bound_every_piece() {
        let max = MAX_PIECE_SWEEP;
        // A full circle: four quarters.
        let full = even_pieces(&[], std::f64::consts::TAU, max);
        assert_eq!(full.len(), 3);
        // Short arcs are left alone; seam cuts are kept.
        assert!(even_pieces(&[], 1.0, max).is_empty());
        assert_eq!(even_pieces(&[0.4], 1.0, max), vec![0.4]);
        let sweep = 5.0;
        let cuts = [0.3, 4.9];
        let out = even_pieces(&cuts, sweep, max);
        assert!(cuts.iter().all(|c| out.contains(c)));
        let ends: Vec<f64> = std::iter::once(0.0)
            .chain(out.iter().copied())
            .chain([sweep])
            .collect();
        assert!(ends.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= max + 1e-15));
        // Fewest cuts: the 4.6 rad gap needs ⌈4.6 / (π/2)⌉ = 3 pieces.
        assert_eq!(out.len(), 2 + 2);
    }

    #[test]
    fn spread_axes_are_unit_and_distinct() {
        let axes: Vec<V3> = (0..SPREAD_AXES).map(spread_axis).collect();
        for (i, a) in axes.iter().enumerate() {
            assert!((a.norm() - 1.0).abs() < 1e-12 && a.z > 0.0);
            for b in &axes[i + 1..] {
                assert!(a.dot(b) < 0.999, "{a} {b}");
            }
        }
    }
}
