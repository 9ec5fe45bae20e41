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

use crate::geom::{rotate, tri_area, V3};
use crate::measure::Geo;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// A loop of `(edge id, forward)`.
pub(crate) type Loop = Vec<(usize, bool)>;

/// Walk half-edges into closed loops; every vertex must have exactly one outgoing unused
/// half-edge when a loop reaches it.
pub(crate) fn walk(g: &Geo, halfs: &[(usize, bool)]) -> Result<Vec<Loop>, String> {
    let mut by_start: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, &h) in halfs.iter().enumerate() {
        by_start.entry(g.start(h)).or_default().push(i);
    }
    for (v, l) in &by_start {
        if l.len() != 1 {
            return Err(format!("vertex {v} has {} outgoing half-edges", l.len()));
        }
    }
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
            match by_start.get(&v) {
                Some(l) if !used[l[0]] => i = l[0],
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
        for k in 0..nseg {
            let f0 = k as f64 / nseg as f64;
            let f1 = (k + 1) as f64 / nseg as f64;
            let pa = g.point_at(h, f0);
            let pb = g.point_at(h, f1);
            let pm = g.point_at(h, 0.5 * (f0 + f1));
            let ua = (pa - c) / r;
            let ub = (pb - c) / r;
            let st = seg_term(&a.n, &a.q, c, r, &ua, &ub, dl);
            pieces.push((hi, f0, f1, pm, (pb - pa).norm(), ua, ub, st));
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

/// Group the loops on sphere (c, r) into faces (lists of loop indices).
pub(crate) fn group_sphere_loops(g: &Geo, loops: &[Loop], c: &V3, r: f64) -> Result<Vec<Vec<usize>>, String> {
    let m = loops.len();
    if m <= 1 {
        return Ok((0..m).map(|i| vec![i]).collect());
    }
    let left: Vec<f64> = loops.iter().map(|lp| g.sphere_loop_left_area(lp, c, r)).collect();
    let pts: Vec<V3> = loops.iter().map(|lp| g.point_at(lp[0], 0.5)).collect();
    let cls = loops
        .iter()
        .map(|lp| coarse(g, lp, c, r))
        .collect::<Result<Vec<_>, _>>()?;
    let mut sigs: Vec<Vec<bool>> = vec![vec![true; m]; m];
    for j in 0..m {
        for i in 0..m {
            if i != j {
                sigs[j][i] = sphere_contains(g, &cls[i], c, r, &pts[j], left[i])?;
            }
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

/// Winding number of loop `lp` (on a plane with unit normal `w`) around `x`.
fn winding(g: &Geo, lp: &[(usize, bool)], w: &V3, x: &V3) -> i64 {
    let mut s = 0.0;
    let mut buf = Vec::new();
    for &h in lp {
        buf.clear();
        if g.arc(h.0).is_some() {
            pieces(g, h, x, &mut buf);
        } else {
            let (a, b) = (g.p(g.start(h)), g.p(g.end(h)));
            buf.push((a, b, 0.0));
        }
        for (pa, pb, _) in &buf {
            let (u, v) = (pa - x, pb - x);
            s += w.dot(&u.cross(&v)).atan2(u.dot(&v));
        }
    }
    (s / TAU).round() as i64
}

/// Group planar loops (outward normal `w`) into faces: each face is an outer loop followed
/// by its holes.
pub(crate) fn group_plane_loops(g: &Geo, loops: &[Loop], w: &V3) -> Result<Vec<Vec<usize>>, String> {
    let area: Vec<f64> = loops
        .iter()
        .map(|lp| g.loop_vector_area(lp, &V3::zeros()).dot(w))
        .collect();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    let mut outer_of = HashMap::new();
    for (i, &a) in area.iter().enumerate() {
        if a > 0.0 {
            outer_of.insert(i, faces.len());
            faces.push(vec![i]);
        }
    }
    for (i, &a) in area.iter().enumerate() {
        if a > 0.0 {
            continue;
        }
        let x = g.point_at(loops[i][0], 0.5);
        let mut best: Option<(f64, usize)> = None;
        for (j, &aj) in area.iter().enumerate() {
            let better = match best {
                None => true,
                Some(b) => aj < b.0,
            };
            if aj > 0.0 && better && winding(g, &loops[j], w, &x) == 1 {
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
