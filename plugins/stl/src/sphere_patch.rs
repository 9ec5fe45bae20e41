//! Spherical patches: constrained Delaunay triangulation in a stereographic chart.
//!
//! Why stereographic: it maps circles on the sphere to circles in the plane and is
//! conformal, so the planar Delaunay criterion is the spherical one and the (circle-arc)
//! boundary stays well shaped. The pole must lie outside the patch: candidates are the
//! centres of the caps cut off by each boundary circle (the cap's deepest point is inside
//! the other ball, or outside the box) and the six axis directions; a candidate is valid
//! when the loops, projected from it, enclose the patch as a bounded region (total signed
//! chart area < 0: the chart reverses orientation w.r.t. the outside view), and among the
//! valid ones the pole farthest from every boundary node is taken (least distortion).
//!
//! Refinement: a triangle is split (the chart midpoint of its longest edge inserted, or its
//! chart centroid if that edge is a boundary chord, lifted exactly onto the
//! sphere) while its exact deviation `r − dist(centre, triangle)` exceeds `tol` (the mesh
//! is near the sphere), the piece of sphere it stands for strays more than `tol` from it
//! (`off_plane`: the sphere is near the mesh; issue 5), its longest edge exceeds
//! `max_edge`, or its three nodes lie on one box side (a flat triangle there would coincide
//! with the planar side face).

use crate::cdt::FaceCdt;
use crate::discretise::Discretised;
use crate::face_mesh::{face_loops, fail, FaceFail, FaceMesh};
use crate::geom::{add, cross, dot, longest_edge, norm, scale, sphere_deviation, sub, P};
use foamexport_brep::{Brep, Curve, Face};

/// Stereographic chart of a sphere from pole `s` (unit): `z = (u·e1, u·e2) / (1 − u·s)`.
struct Chart {
    c: P,
    r: f64,
    s: P,
    e1: P,
    e2: P,
}

impl Chart {
    fn new(c: P, r: f64, s: P) -> Self {
        let a = if s[0].abs() < 0.6 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let e1 = cross(a, s);
        let e1 = scale(e1, 1.0 / norm(e1));
        let e2 = cross(s, e1);
        Self { c, r, s, e1, e2 }
    }
    fn project(&self, p: P) -> [f64; 2] {
        let u = scale(sub(p, self.c), 1.0 / self.r);
        let den = 1.0 - dot(u, self.s);
        [dot(u, self.e1) / den, dot(u, self.e2) / den]
    }
    fn lift(&self, z: [f64; 2]) -> P {
        let q = z[0] * z[0] + z[1] * z[1];
        let k = 1.0 / (q + 1.0);
        let mut out = [0.0; 3];
        #[allow(clippy::needless_range_loop)]
        for i in 0..3 {
            let u = (2.0 * z[0] * self.e1[i] + 2.0 * z[1] * self.e2[i] + (q - 1.0) * self.s[i]) * k;
            out[i] = self.c[i] + self.r * u;
        }
        out
    }
}

fn signed_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

/// Choose the pole (see module docs).
fn choose_pole(brep: &Brep, face: &Face, c: P, r: f64, pos: &[P], loops: &[Vec<usize>]) -> Option<P> {
    let mut cands: Vec<P> = Vec::new();
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        cands.push(e);
        e[k] = -1.0;
        cands.push(e);
    }
    for lp in &face.loops {
        for &(e, _) in lp {
            if let Curve::Arc { centre, normal, .. } = brep.edges[e].curve {
                let d = sub(centre, c);
                let l = norm(d);
                let d = if l > 1e-9 * r { scale(d, 1.0 / l) } else { normal };
                cands.push(d);
                cands.push(scale(d, -1.0));
            }
        }
    }
    let dirs: Vec<P> = pos.iter().map(|p| scale(sub(*p, c), 1.0 / r)).collect();
    let mut mean = [0.0; 3];
    for d in &dirs {
        mean = [mean[0] + d[0], mean[1] + d[1], mean[2] + d[2]];
    }
    if norm(mean) > 1e-6 * dirs.len() as f64 {
        cands.push(scale(mean, -1.0 / norm(mean)));
    }
    cands.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    cands.dedup();
    let mut best: Option<(f64, P)> = None;
    for s in cands {
        let clearance = dirs
            .iter()
            .map(|d| norm(sub(*d, s)))
            .fold(f64::INFINITY, f64::min);
        if clearance.is_nan() || clearance <= 1e-6 || best.is_some_and(|(b, _)| clearance <= b) {
            continue;
        }
        let ch = Chart::new(c, r, s);
        let total: f64 = loops
            .iter()
            .map(|lp| signed_area(&lp.iter().map(|&i| ch.project(pos[i])).collect::<Vec<_>>()))
            .sum();
        if total < 0.0 {
            best = Some((clearance, s));
        }
    }
    best.map(|b| b.1)
}

/// How far, metres, the part of the sphere that a chart triangle stands for (the lift of
/// the straight chart triangle `z`, counter-clockwise) strays from the flat triangle `t`
/// (3D, same order; stored orientation `t[0], t[2], t[1]`): its largest distance below the
/// plane of `t` (the side of the sphere's centre), or, if `t` is inverted (its outward side
/// faces the centre), its largest distance from that plane on either side.
///
/// `sphere_deviation` bounds one side of the tolerance: every point of the flat triangle is
/// near the sphere. This bounds the other side: the piece of sphere the triangle replaces
/// must be near it. The two differ when a chart triangle whose vertices are close together
/// in 3D stands for a large part of the sphere, e.g. the initial CDT of a patch that is a
/// whole ball minus a window (or a cap cut off by a box side) whose sagitta is below the
/// tolerance (issue 5): all its boundary nodes lie on the tiny circle, so the triangles of
/// the boundary polygon are flat pieces across the window, within the tolerance of the
/// sphere, inverted, standing for the rest of the ball (up to `2r` from their plane). The
/// refinement then grows the mesh out from the window over the ball.
///
/// A correctly oriented triangle whose region is the spherical triangle radially over it
/// has its region above its plane (by at most the deviation), so this splits nothing that
/// the deviation test accepts: meshes of ordinary patches do not change.
///
/// Exact: the height `n·(x − c)` is linear on the sphere, so its extremes over the region
/// are at the sphere's points `c ± r·n` if they lie in the region, else on the lift of one
/// of the three chart edges, where the height is a ratio of quadratics in the edge
/// parameter (stationary points: one quadratic equation per edge), or at a vertex.
fn off_plane(ch: &Chart, t: &[P; 3], z: &[[f64; 2]; 3]) -> f64 {
    // Outward normal of the stored orientation (t0, t2, t1).
    let n = cross(sub(t[2], t[0]), sub(t[1], t[0]));
    let l = norm(n);
    if l.is_nan() || l <= 0.0 {
        return f64::INFINITY;
    }
    let n = scale(n, 1.0 / l);
    let height = |p: P| dot(n, sub(p, ch.c));
    let h0 = (height(t[0]) + height(t[1]) + height(t[2])) / 3.0;
    let (mut low, mut high) = (h0, h0);
    // The sphere's extreme points along ±n, unless one is the pole (outside every bounded
    // chart triangle).
    let ns = dot(n, ch.s);
    for sign in [1.0, -1.0] {
        if sign * ns < 1.0 - 1e-12 {
            let b = ch.project(add(ch.c, scale(n, sign * ch.r)));
            let inside = (0..3).all(|k| {
                let (p, q) = (z[k], z[(k + 1) % 3]);
                (q[0] - p[0]) * (b[1] - p[1]) - (q[1] - p[1]) * (b[0] - p[0]) >= 0.0
            });
            if inside {
                low = low.min(sign * ch.r);
                high = high.max(sign * ch.r);
            }
        }
    }
    // On edge z0 + τ·w: n·u = (2 z·m + (|z|² − 1)·ns) / (|z|² + 1), m = (n·e1, n·e2).
    let m = [dot(n, ch.e1), dot(n, ch.e2)];
    for k in 0..3 {
        let (z0, z1) = (z[k], z[(k + 1) % 3]);
        let w = [z1[0] - z0[0], z1[1] - z0[1]];
        let q0 = z0[0] * z0[0] + z0[1] * z0[1];
        let q1 = 2.0 * (z0[0] * w[0] + z0[1] * w[1]);
        let q2 = w[0] * w[0] + w[1] * w[1];
        let wm = w[0] * m[0] + w[1] * m[1];
        let g = ns - (z0[0] * m[0] + z0[1] * m[1]);
        // d/dτ (n·u) = 0  ⇔  a2·τ² + a1·τ + a0 = 0.
        let (a2, a1, a0) = (-q2 * wm, 2.0 * q2 * g, wm * (q0 + 1.0) + q1 * g);
        let mut roots = [f64::NAN; 2];
        if a2 == 0.0 {
            if a1 != 0.0 {
                roots[0] = -a0 / a1;
            }
        } else {
            let disc = a1 * a1 - 4.0 * a2 * a0;
            if disc >= 0.0 {
                let q = -0.5 * (a1 + disc.sqrt().copysign(a1));
                roots[0] = q / a2;
                if q != 0.0 {
                    roots[1] = a0 / q;
                }
            }
        }
        for tau in roots {
            if tau > 0.0 && tau < 1.0 {
                let x = height(ch.lift([z0[0] + tau * w[0], z0[1] + tau * w[1]]));
                low = low.min(x);
                high = high.max(x);
            }
        }
    }
    if h0 > 0.0 {
        h0 - low
    } else {
        (h0 - low).max(high - h0)
    }
}

/// Spacing factor of the seed lattice: its edge is `LATTICE_FACTOR · √(6 r tol)`, the edge of
/// the equilateral triangle whose deviation from the sphere is `tol` (circumradius
/// `√(2 r tol)`), shortened because the Fibonacci lattice is not exactly equilateral.
const LATTICE_FACTOR: f64 = 0.85;

/// Seeds for a spherical patch, in the chart: the points of a Fibonacci lattice of the whole
/// sphere, at the spacing the tolerance allows (and `max_edge`), that lie inside the patch
/// (even–odd test against the chart loops) and at least half a spacing from every boundary
/// chord. Why: refining from the boundary alone by centroid insertion grades the mesh and
/// over-refines (about 2–3× the triangles a uniform mesh at the same tolerance needs); a
/// quasi-uniform lattice gives nearly the fewest triangles, and the refinement that follows
/// only repairs the few that still deviate. The chart is conformal and maps circles to
/// circles, so the chart's Delaunay triangulation of the lattice is the sphere's.
fn lattice_seeds(
    ch: &Chart,
    tol: f64,
    max_edge: Option<f64>,
    pos: &[P],
    chart: &[[f64; 2]],
    loops: &[Vec<usize>],
    max_points: usize,
) -> Vec<[f64; 2]> {
    let r = ch.r;
    let mut a = LATTICE_FACTOR * (6.0 * r * tol).sqrt();
    if let Some(m) = max_edge {
        a = a.min(LATTICE_FACTOR * m);
    }
    if a.is_nan() || a <= 0.0 || a >= r {
        return Vec::new();
    }
    // Area per point of a triangular lattice of edge a: (√3/2)·a².
    let n = (4.0 * std::f64::consts::PI * r * r / (0.75f64.sqrt() * a * a)).ceil();
    if !n.is_finite() || n > max_points as f64 * 8.0 {
        return Vec::new();
    }
    let n = n as usize;
    let chords: Vec<(P, P)> = loops
        .iter()
        .flat_map(|lp| (0..lp.len()).map(move |k| (lp[k], lp[(k + 1) % lp.len()])))
        .map(|(i, j)| (pos[i], pos[j]))
        .collect();
    let near_chord = ChordGrid::new(&chords, a);
    let crossings = RayCrossings::new(chart, loops);
    let clear2 = 0.25 * a * a;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut out = Vec::new();
    for k in 0..n {
        let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
        let rho = (1.0 - z * z).max(0.0).sqrt();
        let (sp, cp) = (golden * k as f64).sin_cos();
        let u = [rho * cp, rho * sp, z];
        if 1.0 - dot(u, ch.s) < 1e-9 {
            continue; // the pole: outside every patch
        }
        let p = add(ch.c, scale(u, r));
        let q = ch.project(p);
        if crossings.inside(q) && !near_chord.within(p, clear2) {
            out.push(q);
        }
    }
    out
}

/// Boundary chords (3D segments) on a grid of cell `h`: each chord is listed in every cell
/// its bounding box, widened by `h/2`, overlaps, so a point's own cell lists every chord
/// within `h/2` of it. The (cell, chord) entries are one vector sorted by the cell's index
/// in the grid's box (one integer), searched by cell: no hashing, no allocation per cell.
/// Cells per axis of a [`ChordGrid`] key: three axes fit one `u64`.
const MAX_DIM: i64 = 1 << 21;

/// The key of `cell` (inside the box from `lo`, `dims` cells): its index in the box, the
/// offsets clamped to `dims`.
fn cell_key(cell: [i64; 3], lo: [i64; 3], dims: [i64; 3]) -> u64 {
    let k = [0, 1, 2].map(|c| cell[c].saturating_sub(lo[c]).clamp(0, dims[c] - 1));
    ((k[0] * dims[1] + k[1]) * dims[2] + k[2]) as u64
}

struct ChordGrid<'a> {
    chords: &'a [(P, P)],
    h: f64,
    /// First and last cell of the grid's box, and its size in cells (at most `MAX_DIM`).
    lo: [i64; 3],
    hi: [i64; 3],
    dims: [i64; 3],
    entries: Vec<(u64, u32)>,
}

impl<'a> ChordGrid<'a> {
    fn new(chords: &'a [(P, P)], h: f64) -> Self {
        let cells = |&(b0, b1): &(P, P)| {
            let lo = [0, 1, 2].map(|c| ((b0[c].min(b1[c]) - 0.5 * h) / h).floor() as i64);
            let hi = [0, 1, 2].map(|c| ((b0[c].max(b1[c]) + 0.5 * h) / h).floor() as i64);
            (lo, hi)
        };
        let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
        for ch in chords {
            let (a, b) = cells(ch);
            for c in 0..3 {
                lo[c] = lo[c].min(a[c]);
                hi[c] = hi[c].max(b[c]);
            }
        }
        // The box spans the sphere (the chords lie on it) in cells of the seeding spacing,
        // which `lattice_seeds` bounds (≲ 10⁴ cells per axis). Beyond `MAX_DIM` cells an
        // axis would share keys between cells: a cell then lists more chords than its own,
        // which `within` tests exactly all the same.
        let dims = [0, 1, 2].map(|c| hi[c].saturating_sub(lo[c]).saturating_add(1).clamp(1, MAX_DIM));
        let mut entries = Vec::with_capacity(4 * chords.len());
        for (k, ch) in chords.iter().enumerate() {
            let (a, b) = cells(ch);
            // A chord longer than a few cells (never at the seeding spacing) is listed in
            // its whole box; bounded by the box of the sphere.
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        entries.push((cell_key([x, y, z], lo, dims), k as u32));
                    }
                }
            }
        }
        entries.sort_unstable();
        Self {
            chords,
            h,
            lo,
            hi,
            dims,
            entries,
        }
    }

    /// Whether a chord passes within `√d2` (≤ h/2) of `p`.
    fn within(&self, p: P, d2: f64) -> bool {
        let cell = [0, 1, 2].map(|c| (p[c] / self.h).floor() as i64);
        if (0..3).any(|c| cell[c] < self.lo[c] || cell[c] > self.hi[c]) {
            return false; // no chord is listed outside the grid's box
        }
        let key = cell_key(cell, self.lo, self.dims);
        let start = self.entries.partition_point(|e| e.0 < key);
        self.entries[start..]
            .iter()
            .take_while(|e| e.0 == key)
            .any(|&(_, k)| segment_distance2(p, self.chords[k as usize]) < d2)
    }
}

/// Squared distance from `p` to the segment `(b0, b1)`.
fn segment_distance2(p: P, (b0, b1): (P, P)) -> f64 {
    let e = sub(b1, b0);
    let w = sub(p, b0);
    let ee = dot(e, e);
    let t = if ee > 0.0 {
        (dot(w, e) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = sub(w, scale(e, t));
    dot(d, d)
}

/// Even–odd point-in-patch test in the chart: the loops' chart edges bucketed by their y
/// range, so a query reads only the edges that its horizontal ray can cross.
struct RayCrossings {
    edges: Vec<([f64; 2], [f64; 2])>,
    y0: f64,
    dy: f64,
    buckets: Vec<Vec<u32>>,
}

impl RayCrossings {
    fn new(chart: &[[f64; 2]], loops: &[Vec<usize>]) -> Self {
        let edges: Vec<([f64; 2], [f64; 2])> = loops
            .iter()
            .flat_map(|lp| (0..lp.len()).map(move |k| (chart[lp[k]], chart[lp[(k + 1) % lp.len()]])))
            .collect();
        let (y0, y1) = edges
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
                (a.min(e.0[1]).min(e.1[1]), b.max(e.0[1]).max(e.1[1]))
            });
        let nb = ((edges.len() as f64).sqrt().ceil() as usize).max(1);
        let dy = ((y1 - y0) / nb as f64).max(f64::MIN_POSITIVE);
        let mut buckets = vec![Vec::new(); nb];
        let bucket = |y: f64| (((y - y0) / dy).floor().max(0.0) as usize).min(nb - 1);
        for (k, e) in edges.iter().enumerate() {
            let (a, b) = (bucket(e.0[1].min(e.1[1])), bucket(e.0[1].max(e.1[1])));
            for v in &mut buckets[a..=b] {
                v.push(k as u32);
            }
        }
        Self {
            edges,
            y0,
            dy,
            buckets,
        }
    }

    /// Whether `q` is inside: a ray towards +x crosses the loops an odd number of times.
    fn inside(&self, q: [f64; 2]) -> bool {
        let nb = self.buckets.len();
        let b = (q[1] - self.y0) / self.dy;
        if b.is_nan() || b < 0.0 || b >= nb as f64 + 1.0 {
            return false; // outside the loops' y range (or not finite)
        }
        let list = &self.buckets[(b.floor() as usize).min(nb - 1)];
        let mut inside = false;
        for &k in list {
            let (s0, s1) = self.edges[k as usize];
            if (s0[1] > q[1]) != (s1[1] > q[1]) {
                let x = s0[0] + (q[1] - s0[1]) / (s1[1] - s0[1]) * (s1[0] - s0[0]);
                if x > q[0] {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

/// Mesh one spherical face.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_sphere(
    brep: &Brep,
    face_id: usize,
    centre: P,
    r: f64,
    d: &Discretised,
    tol: f64,
    max_edge: Option<f64>,
    max_points: usize,
) -> Result<FaceMesh, FaceFail> {
    let face = &brep.faces[face_id];
    let (boundary, loops, chord_edges) = face_loops(face, d);
    let pos: Vec<P> = boundary.iter().map(|&g| d.nodes[g as usize]).collect();
    let sides: Vec<u8> = boundary.iter().map(|&g| d.sides[g as usize]).collect();
    let pole = choose_pole(brep, face, centre, r, &pos, &loops)
        .ok_or_else(|| "no stereographic pole outside the patch".to_string())?;
    let ch = Chart::new(centre, r, pole);
    let chart: Vec<[f64; 2]> = pos.iter().map(|p| ch.project(*p)).collect();
    let seeds = lattice_seeds(&ch, tol, max_edge, &pos, &chart, &loops, max_points);
    let mut cdt = FaceCdt::new(&chart, pos, sides, &loops).map_err(|f| fail(f, &loops, &chord_edges))?;
    cdt.seed(&seeds, |z| ch.lift(z))?;
    let slack = tol * (1.0 + 1e-9);
    let left = cdt.refine(
        |t, s, z| {
            (s[0] & s[1] & s[2]) != 0
                || sphere_deviation(centre, r, t) > slack
                || max_edge.is_some_and(|m| longest_edge(t) > m)
                || off_plane(&ch, t, z) > slack
        },
        |z| ch.lift(z),
        60,
        max_points,
    )?;
    if left > 0 {
        return Err(format!(
            "refinement stopped with {left} triangles still deviating more than the tolerance {tol} m"
        )
        .into());
    }
    let tris: Vec<[u32; 3]> = cdt
        .inner()
        .into_iter()
        // Chart CCW = inward normal; stored orientation is outward: swap two vertices.
        .map(|(v, _)| [v[0] as u32, v[2] as u32, v[1] as u32])
        .collect();
    if tris.is_empty() {
        return Err(String::from("no triangle inside the patch").into());
    }
    let nb = cdt.n_boundary;
    Ok(FaceMesh {
        boundary,
        interior: cdt.pos[nb..].to_vec(),
        tris,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ChordGrid::within` agrees with testing every chord: chords on a sphere off the
    /// origin (negative cells too), queries on and near it, clearances up to h/2.
    #[test]
    fn chord_grid_finds_every_chord_within_reach() {
        fn rnd(state: &mut u64) -> f64 {
            (crate::geom::xorshift64(state) >> 11) as f64 / (1u64 << 53) as f64
        }
        let st = &mut 0x9E37_79B9_7F4A_7C15u64;
        let (c, r, h) = ([-3.0e-4, 1.0e-4, 2.0e-4], 2.0e-4, 3.0e-5);
        let on_sphere = |st: &mut u64, jitter: f64| {
            let (z, phi) = (2.0 * rnd(st) - 1.0, 2.0 * std::f64::consts::PI * rnd(st));
            let rho = (1.0 - z * z).sqrt();
            let rr = r * (1.0 + jitter * (2.0 * rnd(st) - 1.0));
            [
                c[0] + rr * rho * phi.cos(),
                c[1] + rr * rho * phi.sin(),
                c[2] + rr * z,
            ]
        };
        let chords: Vec<(P, P)> = (0..300)
            .map(|_| {
                let a = on_sphere(st, 0.0);
                let step = [0, 1, 2].map(|_| (2.0 * rnd(st) - 1.0) * 1.5 * h);
                (a, add(a, step))
            })
            .collect();
        let grid = ChordGrid::new(&chords, h);
        let near = |p: P, d2: f64| chords.iter().any(|&c| segment_distance2(p, c) < d2);
        let mut hits = [0usize; 2];
        for k in 0..20_000 {
            let p = if k % 10 == 0 {
                [rnd(st), rnd(st), rnd(st)].map(|x| (x - 0.5) * 1e-3)
            } else {
                on_sphere(st, 0.05)
            };
            let d2 = (0.5 * h * rnd(st)).powi(2);
            let want = near(p, d2);
            assert_eq!(grid.within(p, d2), want, "{p:?} {d2}");
            hits[usize::from(want)] += 1;
        }
        assert!(hits.iter().all(|&n| n > 500), "{hits:?}");
    }

    /// Chart positions of `t`, reordered so that the chart triangle is counter-clockwise.
    fn ccw(ch: &Chart, mut t: [P; 3]) -> ([P; 3], [[f64; 2]; 3]) {
        let mut z = t.map(|p| ch.project(p));
        let o = (z[1][0] - z[0][0]) * (z[2][1] - z[0][1]) - (z[1][1] - z[0][1]) * (z[2][0] - z[0][0]);
        if o < 0.0 {
            t.swap(1, 2);
            z.swap(1, 2);
        }
        (t, z)
    }

    fn on_sphere(c: P, r: f64, axis: P, theta: f64, phi: f64) -> P {
        // A point at angle `theta` from `axis`, azimuth `phi`.
        let a = if axis[0].abs() < 0.6 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let e1 = scale(cross(a, axis), 1.0 / norm(cross(a, axis)));
        let e2 = cross(axis, e1);
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        add(
            c,
            scale(
                add(scale(axis, ct), scale(add(scale(e1, cp), scale(e2, sp)), st)),
                r,
            ),
        )
    }

    #[test]
    fn a_triangle_across_a_window_around_the_pole_stands_for_the_ball() {
        let (c, r) = ([1.0, 2.0, 3.0], 0.5);
        let s = [0.0, 0.6, 0.8];
        let ch = Chart::new(c, r, s);
        let t = [0.0, 2.1, 4.2].map(|phi| on_sphere(c, r, s, 0.01, phi));
        let (t, z) = ccw(&ch, t);
        assert!(sphere_deviation(c, r, &t) < 1e-4 * r);
        let off = off_plane(&ch, &t, &z);
        assert!(off > 1.9 * r, "{off}");
    }

    #[test]
    fn small_well_shaped_triangles_are_within_their_deviation() {
        let (c, r) = ([0.3, -0.2, 0.1], 2.0);
        let s = [0.0, 0.0, 1.0];
        let ch = Chart::new(c, r, s);
        for (k, axis) in [
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.8, 0.6],
            [0.6, 0.0, 0.8],
        ]
        .into_iter()
        .enumerate()
        {
            for size in [0.3, 0.05, 1e-3] {
                let t = [0.0, 2.0, 4.3].map(|phi| on_sphere(c, r, axis, size, phi + k as f64));
                let (t, z) = ccw(&ch, t);
                let dev = sphere_deviation(c, r, &t);
                let off = off_plane(&ch, &t, &z);
                assert!(
                    off <= dev * (1.0 + 1e-9) + 1e-15,
                    "axis {axis:?} size {size}: {off} > {dev}"
                );
            }
        }
    }
}
