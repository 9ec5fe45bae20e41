//! Loops: walking half-edges into closed loops at shared vertex ids, and grouping loops into
//! faces.
//!
//! * On a sphere, a connected patch is bounded by several loops, and a sphere can carry
//!   several patches. Each loop splits the sphere into two sides; two points lie in the same
//!   complementary component of disjoint loops iff they are on the same side of every loop,
//!   so loops are grouped by their *signature* (which side of every other loop they lie on).
//!   The point-in-loop test is topological (a fan of spherical triangles from the antipode
//!   of the point, plus exact arc-vs-chord terms, compared with the Gauss–Bonnet area), so
//!   it needs only to round to the nearest multiple of 4π.
//! * On a box side, loops with positive area (counter-clockwise about the outward normal)
//!   are outer boundaries and each hole goes to the smallest outer loop containing it
//!   (winding number).

use crate::fxhash::FxHashMap;
use crate::geom::{rotate, tri_area, V3};
use crate::measure::Geo;
use std::f64::consts::{PI, TAU};

/// A loop of `(edge id, forward)`.
pub(crate) type Loop = Vec<(usize, bool)>;

/// Walk half-edges into closed loops; every vertex must have exactly one outgoing unused
/// half-edge when a loop reaches it.
pub(crate) fn walk(g: &Geo, halfs: &[(usize, bool)]) -> Result<Vec<Loop>, String> {
    // (start vertex, half-edge index), sorted: the outgoing half-edge of a vertex is found by
    // binary search.
    let mut by_start: Vec<(usize, usize)> = halfs.iter().enumerate().map(|(i, &h)| (g.start(h), i)).collect();
    by_start.sort_unstable();
    for w in by_start.chunk_by(|a, b| a.0 == b.0) {
        if w.len() != 1 {
            return Err(format!("vertex {} has {} outgoing half-edges", w[0].0, w.len()));
        }
    }
    let next = |v: usize| -> Option<usize> {
        by_start
            .binary_search_by(|x| x.0.cmp(&v))
            .ok()
            .map(|k| by_start[k].1)
    };
    let mut used = vec![false; halfs.len()];
    let mut out = Vec::new();
    for i0 in 0..halfs.len() {
        if used[i0] {
            continue;
        }
        let first = g.start(halfs[i0]);
        let mut lp = Vec::new();
        let mut i = i0;
        loop {
            used[i] = true;
            lp.push(halfs[i]);
            let v = g.end(halfs[i]);
            if v == first {
                break;
            }
            match next(v) {
                Some(l) if !used[l] => i = l,
                _ => return Err(format!("open loop at vertex {v}")),
            }
            if lp.len() > halfs.len() {
                return Err("loop does not close".into());
            }
        }
        out.push(lp);
    }
    Ok(out)
}

/// Sample `(A, B, Δ)` pieces of half-edge `h` (an arc) fine enough that the point `p` is far
/// from each piece compared with its length.
fn pieces(g: &Geo, h: (usize, bool), p: &V3, out: &mut Vec<(V3, V3, f64)>) {
    pieces_in(g, h, p, 0.0, 1.0, out)
}

/// As [`pieces`] for the fraction range `[fa, fb]` of the half-edge.
fn pieces_in(g: &Geo, h: (usize, bool), p: &V3, fa: f64, fb: f64, out: &mut Vec<(V3, V3, f64)>) {
    let a = g.arc(h.0).expect("arc");
    let e = &g.edges[h.0];
    let (x0, dl) = if h.1 {
        (g.p(e.start), a.sweep)
    } else {
        (g.p(e.end), -a.sweep)
    };
    let at = |f: f64| a.q + rotate(&(x0 - a.q), &a.n, f * dl);
    let mut stack = vec![(fa, fb, 0u32)];
    while let Some((f0, f1, depth)) = stack.pop() {
        let (pa, pb) = (at(f0), at(f1));
        let pm = at(0.5 * (f0 + f1));
        let ok = (dl * (f1 - f0)).abs() <= PI / 8.0 && (p - pm).norm() > 3.0 * (pb - pa).norm();
        if ok || depth > 60 {
            out.push((pa, pb, dl * (f1 - f0)));
        } else {
            let fm = 0.5 * (f0 + f1);
            stack.push((fm, f1, depth + 1));
            stack.push((f0, fm, depth + 1));
        }
    }
}

/// One coarse piece: (half-edge index, f0, f1, midpoint, chord length, unit A, unit B,
/// arc-vs-chord term).
type Piece = (usize, f64, f64, V3, f64, V3, V3, f64);

/// A loop cut once into coarse pieces (sweep ≤ π/8) with the point-independent arc-vs-chord
/// term precomputed, so that testing many points against it is cheap.
pub(crate) struct CoarseLoop {
    /// (half-edge, f0, f1, A, B, midpoint, chord length, unit A, unit B, segment term)
    pieces: Vec<Piece>,
    halfs: Vec<(usize, bool)>,
}

/// Arc-vs-chord term of a piece from unit vectors `ua` to `ub` swept by `dl` on the arc
/// with normal `n`, centre `q` on sphere (c, r).
fn seg_term(n: &V3, q: &V3, c: &V3, r: f64, ua: &V3, ub: &V3, dl: f64) -> f64 {
    let cq = (q - c).dot(n);
    let (nc, sgn) = if cq >= 0.0 { (*n, 1.0) } else { (-n, -1.0) };
    sgn * dl * (1.0 - cq.abs() / r) - tri_area(&nc, ua, ub)
}

pub(crate) fn coarse(g: &Geo, lp: &[(usize, bool)], c: &V3, r: f64) -> Result<CoarseLoop, String> {
    let mut pieces = Vec::new();
    for (hi, &h) in lp.iter().enumerate() {
        let a = g.arc(h.0).ok_or("segment on a sphere")?;
        let nseg = ((a.sweep / (PI / 8.0)).ceil() as usize).max(1);
        let dl = if h.1 { a.sweep } else { -a.sweep } / nseg as f64;
        // Each piece starts where the previous one ended (the same fraction, so the same
        // point): compute it once.
        let mut pa = g.point_at(h, 0.0);
        for k in 0..nseg {
            let f0 = k as f64 / nseg as f64;
            let f1 = (k + 1) as f64 / nseg as f64;
            let pb = g.point_at(h, f1);
            let pm = g.point_at(h, 0.5 * (f0 + f1));
            let ua = (pa - c) / r;
            let ub = (pb - c) / r;
            let st = seg_term(&a.n, &a.q, c, r, &ua, &ub, dl);
            pieces.push((hi, f0, f1, pm, (pb - pa).norm(), ua, ub, st));
            pa = pb;
        }
    }
    Ok(CoarseLoop {
        pieces,
        halfs: lp.to_vec(),
    })
}

/// Whether point `x` (on sphere c, r) lies left of the loop `cl` (left-area `left` on the
/// unit sphere).
pub(crate) fn sphere_contains(
    g: &Geo,
    cl: &CoarseLoop,
    c: &V3,
    r: f64,
    x: &V3,
    left: f64,
) -> Result<bool, String> {
    let ph = (x - c) / r;
    let z = -ph;
    let mut s = 0.0;
    let mut buf = Vec::new();
    for &(hi, f0, f1, pm, chord, ua, ub, st) in &cl.pieces {
        if (x - pm).norm() > 3.0 * chord {
            s += tri_area(&z, &ua, &ub) + st;
            continue;
        }
        let h = cl.halfs[hi];
        let a = g.arc(h.0).ok_or("segment on a sphere")?;
        buf.clear();
        // `pieces_in` works on the half-edge's own fractions.
        pieces_in(g, h, x, f0, f1, &mut buf);
        for (pa, pb, dl) in &buf {
            let ua = (pa - c) / r;
            let ub = (pb - c) / r;
            s += tri_area(&z, &ua, &ub) + seg_term(&a.n, &a.q, c, r, &ua, &ub, *dl);
        }
    }
    let k = (left - s) / (4.0 * PI);
    let kr = k.round();
    if (k - kr).abs() > 0.1 || !(kr == 0.0 || kr == 1.0) {
        return Err(format!("point-in-loop test inconclusive ({k})"));
    }
    Ok(kr == 1.0)
}

/// A cap `{y on the sphere (c, r) : (y − c)·d ≥ h}` holding the whole loop `lp` (unit
/// axis `d`, height `h` in metres), and whether points outside it lie left of the loop;
/// `None` when the cap is not clearly smaller than a hemisphere or the left area does not
/// clearly pick a side.
fn outside_side(
    g: &Geo,
    lp: &[(usize, bool)],
    c: &V3,
    r: f64,
    left: f64,
) -> Result<Option<(V3, f64, bool)>, String> {
    let mut sum = V3::zeros();
    for &h in lp {
        g.arc(h.0).ok_or("segment on a sphere")?;
        sum += g.p(g.start(h)) - c;
    }
    let nrm = sum.norm();
    if !nrm.is_finite() || nrm <= 0.0 {
        return Ok(None);
    }
    let d = sum / nrm;
    // Lowest point of each arc along d: q + ρ(cos φ e1 + sin φ e2), φ ∈ [0, sweep], gives
    // (q − c)·d + ρ(b cos φ + s sin φ), smallest at an end or at φ = atan2(s, b) + π.
    let mut low = f64::INFINITY;
    for &(e, _) in lp {
        let a = g.arc(e).ok_or("segment on a sphere")?;
        let e1 = (g.p(g.edges[e].start) - a.q) / a.rho;
        let e2 = a.n.cross(&e1);
        let (b, sn) = (e1.dot(&d), e2.dot(&d));
        let base = (a.q - c).dot(&d);
        let (cs, ss) = (a.sweep.cos(), a.sweep.sin());
        let mut m = (b).min(b * cs + sn * ss);
        let mut phi = sn.atan2(b) + PI;
        if phi >= TAU {
            phi -= TAU;
        }
        if phi <= a.sweep {
            m = m.min(-(b * b + sn * sn).sqrt());
        }
        low = low.min(base + a.rho * m);
    }
    let h = low - 1e-6 * r;
    if !h.is_finite() || h <= 0.2 * r {
        return Ok(None);
    }
    // Unit-sphere area of the cap.
    let a = TAU * (1.0 - h / r);
    Ok(if left < a + 0.1 {
        Some((d, h, false))
    } else if left > 4.0 * PI - a - 0.1 {
        Some((d, h, true))
    } else {
        None
    })
}

/// Group the loops on sphere (c, r) into faces (lists of loop indices).
pub(crate) fn group_sphere_loops(g: &Geo, loops: &[Loop], c: &V3, r: f64) -> Result<Vec<Vec<usize>>, String> {
    let m = loops.len();
    if m <= 1 {
        return Ok((0..m).map(|i| vec![i]).collect());
    }
    let left: Vec<f64> = loops.iter().map(|lp| g.sphere_loop_left_area(lp, c, r)).collect();
    let pts: Vec<V3> = loops.iter().map(|lp| g.point_at(lp[0], 0.5)).collect();
    // A loop lies inside a small cap around its arcs; a point well outside that cap is on the
    // loop's big side, which is its left side iff the left area is the big one. That answers
    // most pairs without the fan test (whose answer there is the same); the loops cut into
    // pieces for the fan test are made only when needed.
    let caps = loops
        .iter()
        .zip(&left)
        .map(|(lp, &lf)| outside_side(g, lp, c, r, lf))
        .collect::<Result<Vec<_>, _>>()?;
    let mut cls: Vec<Option<CoarseLoop>> = (0..m).map(|_| None).collect();
    let mut sigs: Vec<Vec<bool>> = vec![vec![true; m]; m];
    for j in 0..m {
        for i in 0..m {
            if i == j {
                continue;
            }
            sigs[j][i] = match caps[i] {
                Some((d, h, side)) if (pts[j] - c).dot(&d) < h => side,
                _ => {
                    if cls[i].is_none() {
                        cls[i] = Some(coarse(g, &loops[i], c, r)?);
                    }
                    let cl = cls[i].as_ref().expect("made above");
                    sphere_contains(g, cl, c, r, &pts[j], left[i])?
                }
            };
        }
    }
    let mut groups: Vec<(Vec<bool>, Vec<usize>)> = Vec::new();
    for (j, s) in sigs.into_iter().enumerate() {
        match groups.iter_mut().find(|(gs, _)| *gs == s) {
            Some((_, l)) => l.push(j),
            None => groups.push((s, vec![j])),
        }
    }
    Ok(groups.into_iter().map(|(_, l)| l).collect())
}

/// Signed angle (radians) from `u` to `v` about `w`.
fn angle(w: &V3, u: &V3, v: &V3) -> f64 {
    w.dot(&u.cross(v)).atan2(u.dot(v))
}

/// Winding number of loop `lp` (on a plane with unit normal `w`) around `x`. A run of
/// half-edges inside a box that does not hold `x` subtends the plain angle between its ends
/// (a box not holding `x` lies in an open half-plane seen from `x`), so only the half-edges
/// whose box holds `x` are cut into pieces.
fn winding(g: &Geo, lp: &[(usize, bool)], pl: &PlaneLoop, w: &V3, x: &V3) -> i64 {
    let (xu, xv) = (x[pl.ua], x[pl.va]);
    let mut s = 0.0;
    let mut buf = Vec::new();
    for ch in &pl.chunks {
        if !inside(&ch.1, xu, xv) {
            s += angle(w, &(ch.2 - x), &(ch.3 - x));
            continue;
        }
        for k in ch.0.clone() {
            let h = lp[k];
            let (a, b) = (g.p(g.start(h)), g.p(g.end(h)));
            if !inside(&pl.boxes[k], xu, xv) {
                s += angle(w, &(a - x), &(b - x));
                continue;
            }
            buf.clear();
            if g.arc(h.0).is_some() {
                pieces(g, h, x, &mut buf);
            } else {
                buf.push((a, b, 0.0));
            }
            for (pa, pb, _) in &buf {
                s += angle(w, &(pa - x), &(pb - x));
            }
        }
    }
    (s / TAU).round() as i64
}

fn inside(b: &[f64; 4], u: f64, v: f64) -> bool {
    u >= b[0] && u <= b[1] && v >= b[2] && v <= b[3]
}

/// A planar loop's boxes for [`winding`]: per half-edge, and per run of half-edges (range,
/// box, start point, end point).
struct PlaneLoop {
    ua: usize,
    va: usize,
    boxes: Vec<[f64; 4]>,
    chunks: Vec<(std::ops::Range<usize>, [f64; 4], V3, V3)>,
}

impl PlaneLoop {
    fn new(g: &Geo, lp: &[(usize, bool)], ua: usize, va: usize) -> Self {
        const RUN: usize = 16;
        let boxes: Vec<[f64; 4]> = lp.iter().map(|&h| plane_box(g, &[h], ua, va)).collect();
        let chunks = (0..lp.len())
            .step_by(RUN)
            .map(|k0| {
                let k1 = (k0 + RUN).min(lp.len());
                let mut b = boxes[k0];
                for bx in &boxes[k0 + 1..k1] {
                    b = [b[0].min(bx[0]), b[1].max(bx[1]), b[2].min(bx[2]), b[3].max(bx[3])];
                }
                (k0..k1, b, g.p(g.start(lp[k0])), g.p(g.end(lp[k1 - 1])))
            })
            .collect();
        Self {
            ua,
            va,
            boxes,
            chunks,
        }
    }
}

/// Group planar loops (outward normal `w`) into faces: each face is an outer loop followed
/// by its holes.
pub(crate) fn group_plane_loops(g: &Geo, loops: &[Loop], w: &V3) -> Result<Vec<Vec<usize>>, String> {
    let area: Vec<f64> = loops
        .iter()
        .map(|lp| g.loop_vector_area(lp, &V3::zeros()).dot(w))
        .collect();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    let mut outer_of = FxHashMap::default();
    for (i, &a) in area.iter().enumerate() {
        if a > 0.0 {
            outer_of.insert(i, faces.len());
            faces.push(vec![i]);
        }
    }
    // Outer loops whose bounding box (in the plane) holds a hole's test point; a loop winds
    // zero times around any point outside its box, so only these need the winding test.
    let (ua, va) = {
        let k = (0..3)
            .max_by(|&x, &y| w[x].abs().total_cmp(&w[y].abs()))
            .unwrap_or(0);
        ((k + 1) % 3, (k + 2) % 3)
    };
    let outers: Vec<usize> = (0..loops.len()).filter(|&j| area[j] > 0.0).collect();
    let boxes: Vec<[f64; 4]> = outers.iter().map(|&j| plane_box(g, &loops[j], ua, va)).collect();
    let grid = BoxGrid::new(&boxes);
    let mut prepared: Vec<Option<PlaneLoop>> = (0..outers.len()).map(|_| None).collect();
    for (i, &a) in area.iter().enumerate() {
        if a > 0.0 {
            continue;
        }
        let x = g.point_at(loops[i][0], 0.5);
        let mut best: Option<(f64, usize)> = None;
        for &k in grid.at(x[ua], x[va]) {
            let bx = &boxes[k];
            if x[ua] < bx[0] || x[ua] > bx[1] || x[va] < bx[2] || x[va] > bx[3] {
                continue;
            }
            let j = outers[k];
            let aj = area[j];
            let better = match best {
                None => true,
                Some(b) => aj < b.0,
            };
            if !better {
                continue;
            }
            let pl = prepared[k].get_or_insert_with(|| PlaneLoop::new(g, &loops[j], ua, va));
            if winding(g, &loops[j], pl, w, &x) == 1 {
                best = Some((aj, j));
            }
        }
        match best {
            Some((_, j)) => faces[outer_of[&j]].push(i),
            None => return Err(format!("hole loop {i} (area {a:e}) in no outer loop")),
        }
    }
    Ok(faces)
}

/// Bounding box `[u0, u1, v0, v1]` (metres, slightly widened) of a planar loop in the
/// in-plane coordinates `ua`, `va`: arcs by their whole circle, segments by their ends.
fn plane_box(g: &Geo, lp: &[(usize, bool)], ua: usize, va: usize) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    let mut add = |u: f64, v: f64, h: f64| {
        b[0] = b[0].min(u - h);
        b[1] = b[1].max(u + h);
        b[2] = b[2].min(v - h);
        b[3] = b[3].max(v + h);
    };
    for &h in lp {
        match g.arc(h.0) {
            Some(a) => add(a.q[ua], a.q[va], a.rho),
            None => {
                for x in [g.p(g.start(h)), g.p(g.end(h))] {
                    add(x[ua], x[va], 0.0);
                }
            }
        }
    }
    let pad = 1e-9 * ((b[1] - b[0]).abs() + (b[3] - b[2]).abs()) + f64::MIN_POSITIVE;
    [b[0] - pad, b[1] + pad, b[2] - pad, b[3] + pad]
}

/// A uniform grid over a set of boxes: each cell lists (ascending) the boxes meeting it.
struct BoxGrid {
    lo: [f64; 2],
    cell: [f64; 2],
    n: usize,
    cells: Vec<Vec<usize>>,
}

impl BoxGrid {
    fn new(boxes: &[[f64; 4]]) -> Self {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for b in boxes {
            lo = [lo[0].min(b[0]), lo[1].min(b[2])];
            hi = [hi[0].max(b[1]), hi[1].max(b[3])];
        }
        let n = ((boxes.len() as f64).sqrt().ceil() as usize).clamp(1, 256);
        let span = [hi[0] - lo[0], hi[1] - lo[1]];
        let usable = |x: f64| x.is_finite() && x > 0.0;
        if boxes.is_empty() || !usable(span[0]) || !usable(span[1]) {
            return Self {
                lo: [0.0; 2],
                cell: [f64::INFINITY; 2],
                n: 1,
                cells: vec![(0..boxes.len()).collect()],
            };
        }
        let cell = [span[0] / n as f64, span[1] / n as f64];
        let mut g = Self {
            lo,
            cell,
            n,
            cells: vec![Vec::new(); n * n],
        };
        for (k, b) in boxes.iter().enumerate() {
            let (i0, i1) = (g.idx(b[0], 0), g.idx(b[1], 0));
            let (j0, j1) = (g.idx(b[2], 1), g.idx(b[3], 1));
            for i in i0..=i1 {
                for j in j0..=j1 {
                    g.cells[i * n + j].push(k);
                }
            }
        }
        g
    }

    fn idx(&self, x: f64, d: usize) -> usize {
        let t = ((x - self.lo[d]) / self.cell[d]).floor();
        if t.is_nan() || t < 0.0 {
            0
        } else {
            (t as usize).min(self.n - 1)
        }
    }

    /// Boxes that may hold the point `(u, v)` (a superset, ascending).
    fn at(&self, u: f64, v: f64) -> &[usize] {
        &self.cells[self.idx(u, 0) * self.n + self.idx(v, 1)]
    }
}
