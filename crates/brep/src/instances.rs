//! Image instances and contacts.
//!
//! An *instance* is a primitive sphere translated by a shift `s ∈ {−1,0,1}³` (in box
//! edges) whose ball meets the closed box. Only balls that meet the box can hide a point of
//! the box, so instances are all the arrangement ever needs; with `r < L` (guaranteed by
//! `Scene::validate`) no shift beyond ±1 can meet the box. Ids are sorted by (sphere, shift).
//!
//! Contacts are decided once per *primitive* pair and relative shift, so every periodic
//! image of a pair gets the same decision (the tangency policy of `docs/geometry.md`).

use crate::degeneracy::{shift_vec, BrepError, Degeneracy, DegeneracyKind};
use crate::fxhash::{FxHashMap, FxHashSet};
use crate::geom::{v3, V3};
use crate::power;
use rayon::prelude::*;

/// One image instance (internal, coordinates relative to the box origin, metres).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inst {
    pub sphere: usize,
    pub shift: [i32; 3],
    pub c: V3,
    pub r: f64,
}

/// Counts and bounds of what the tangency policy changed.
#[derive(Debug, Clone, Default)]
pub(crate) struct PolicyReport {
    pub duplicates_merged: usize,
    pub nested_dropped: usize,
    pub contacts_ignored: usize,
    pub buried_by_tangency: usize,
    pub near_tangent_separated: usize,
    pub volume_change_bound: f64,
}

/// Everything the builder needs about the balls.
pub(crate) struct Prepared {
    pub l: V3,
    pub eps: f64,
    pub inst: Vec<Inst>,
    pub index: FxHashMap<(usize, [i32; 3]), usize>,
    /// Per instance: sorted ids of the instances whose balls properly overlap it (contacts
    /// kept by the policy).
    pub contacts: Vec<Vec<usize>>,
    pub report: PolicyReport,
}

impl Prepared {
    /// Instance id of `a` shifted by `ds`, if that image is an instance.
    pub fn shifted(&self, a: usize, ds: [i32; 3]) -> Option<usize> {
        let i = &self.inst[a];
        let s = [i.shift[0] + ds[0], i.shift[1] + ds[1], i.shift[2] + ds[2]];
        self.index.get(&(i.sphere, s)).copied()
    }

    pub fn is_contact(&self, a: usize, b: usize) -> bool {
        self.contacts[a].binary_search(&b).is_ok()
    }

    /// Signed clearance of `p` from the balls in `contacts[a]` except `skip`: min over them
    /// of `|p − c| − r` (metres), with the ball attaining it.
    pub fn ball_clearance(&self, p: &V3, a: usize, skip: &[usize]) -> (f64, Option<usize>) {
        let mut best = (f64::INFINITY, None);
        for &d in &self.contacts[a] {
            if skip.contains(&d) {
                continue;
            }
            let i = &self.inst[d];
            let c = (p - i.c).norm() - i.r;
            if c < best.0 {
                best = (c, Some(d));
            }
        }
        best
    }

    /// Signed clearance of `p` from the box surface, positive inside, metres.
    pub fn box_clearance(&self, p: &V3) -> f64 {
        let mut m = f64::INFINITY;
        for k in 0..3 {
            m = m.min(p[k]).min(self.l[k] - p[k]);
        }
        m
    }

    pub fn degenerate(&self, kind: DegeneracyKind, ids: &[usize], clearance: f64) -> BrepError {
        let mut spheres: Vec<usize> = ids.iter().map(|&a| self.inst[a].sphere).collect();
        spheres.sort_unstable();
        spheres.dedup();
        BrepError::Degenerate(Degeneracy {
            kind,
            instances: ids.to_vec(),
            spheres,
            clearance,
        })
    }
}

/// All primitive pairs `(i, j, t)` whose balls overlap or touch (`|c_j + t∘L − c_i| ≤
/// r_i + r_j`), canonical: `i < j`, or `i == j` with `t` lexicographically positive.
/// Coordinates relative to the box origin. Uses a periodic cell grid when the box holds at
/// least 3 cells of `2 r_max` per axis, brute force otherwise.
pub(crate) fn periodic_pairs(prims: &[(V3, f64)], l: &V3) -> Vec<(usize, usize, [i32; 3])> {
    let rmax = prims.iter().map(|p| p.1).fold(0.0, f64::max);
    let mut out = Vec::new();
    if prims.is_empty() {
        return out;
    }
    let h = 2.0 * rmax * (1.0 + 1e-12);
    let nc: Vec<i64> = (0..3).map(|k| ((l[k] / h).floor() as i64).max(1)).collect();
    let keep = |i: usize, j: usize, t: [i32; 3]| i < j || (i == j && t > [0, 0, 0]);
    let touch = |i: usize, j: usize, t: [i32; 3]| {
        let d = (prims[j].0 + shift_vec(t, l) - prims[i].0).norm();
        d <= prims[i].1 + prims[j].1
    };
    if nc.iter().all(|&n| n >= 3) {
        let cell_of = |c: &V3| -> [i64; 3] {
            let mut q = [0i64; 3];
            for k in 0..3 {
                q[k] = ((c[k] / l[k] * nc[k] as f64).floor() as i64).clamp(0, nc[k] - 1);
            }
            q
        };
        let mut grid: FxHashMap<[i64; 3], Vec<usize>> = FxHashMap::default();
        for (i, p) in prims.iter().enumerate() {
            grid.entry(cell_of(&p.0)).or_default().push(i);
        }
        // Per sphere in parallel; the pairs are sorted below (keys are unique), so the order
        // of collection does not matter.
        let near = |i: usize| -> Vec<(usize, usize, [i32; 3])> {
            let mut found = Vec::new();
            let ci = cell_of(&prims[i].0);
            for ox in -1..=1i64 {
                for oy in -1..=1i64 {
                    for oz in -1..=1i64 {
                        let o = [ox, oy, oz];
                        let mut cell = [0i64; 3];
                        let mut t = [0i32; 3];
                        for k in 0..3 {
                            let c = ci[k] + o[k];
                            t[k] = c.div_euclid(nc[k]) as i32;
                            cell[k] = c.rem_euclid(nc[k]);
                        }
                        if let Some(js) = grid.get(&cell) {
                            for &j in js {
                                if keep(i, j, t) && touch(i, j, t) {
                                    found.push((i, j, t));
                                }
                            }
                        }
                    }
                }
            }
            found
        };
        let parts: Vec<Vec<(usize, usize, [i32; 3])>> = (0..prims.len()).into_par_iter().map(near).collect();
        out = parts.concat();
    } else {
        for i in 0..prims.len() {
            for j in i..prims.len() {
                for tx in -2..=2 {
                    for ty in -2..=2 {
                        for tz in -2..=2 {
                            let t = [tx, ty, tz];
                            if keep(i, j, t) && touch(i, j, t) {
                                out.push((i, j, t));
                            }
                        }
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
}

enum PairClass {
    Contact,
    Separate,
    Ignored(f64),
    Drop(usize, f64, bool),
}

fn classify(i: usize, j: usize, d: f64, ri: f64, rj: f64, eps: f64, min_window: f64) -> PairClass {
    if i != j && d <= eps && (ri - rj).abs() <= eps {
        return PairClass::Drop(j, 0.0, false);
    }
    let small = if ri < rj || (ri == rj && i > j) { i } else { j };
    let (rs, rb) = (ri.min(rj), ri.max(rj));
    if d >= ri + rj {
        return PairClass::Separate;
    }
    if d <= rb - rs {
        return PairClass::Drop(small, 0.0, false);
    }
    let rho = power::window_radius(d, ri, rj);
    if rho < min_window {
        let lens = power::lens_volume(d, ri, rj);
        if ri + rj - d <= d - (rb - rs) {
            return PairClass::Ignored(lens);
        }
        let vs = 4.0 / 3.0 * std::f64::consts::PI * rs.powi(3);
        return PairClass::Drop(small, vs - lens, true);
    }
    PairClass::Contact
}

/// Apply the duplicate / nesting / tangency policy, make the instances and their contacts.
pub(crate) fn prepare(
    spheres: &[foamexport_api::Sphere],
    origin: [f64; 3],
    edges: [f64; 3],
    eps: f64,
    min_window: f64,
) -> Result<Prepared, BrepError> {
    let o = v3(origin);
    let l = v3(edges);
    let prims: Vec<(V3, f64)> = spheres.iter().map(|s| (v3(s.centre) - o, s.radius)).collect();
    // Widen the pair search by eps so that near-tangent separated pairs are counted.
    let widened: Vec<(V3, f64)> = prims.iter().map(|p| (p.0, p.1 + 0.5 * eps)).collect();
    let pairs = periodic_pairs(&widened, &l);
    let mut report = PolicyReport::default();
    let mut dropped = vec![false; prims.len()];
    let mut classes = Vec::with_capacity(pairs.len());
    for &(i, j, t) in &pairs {
        let d = (prims[j].0 + shift_vec(t, &l) - prims[i].0).norm();
        let c = classify(i, j, d, prims[i].1, prims[j].1, eps, min_window);
        match &c {
            PairClass::Drop(k, dv, tangency) if !dropped[*k] => {
                dropped[*k] = true;
                if *tangency {
                    report.buried_by_tangency += 1;
                    report.volume_change_bound += dv;
                } else if d <= eps && (prims[i].1 - prims[j].1).abs() <= eps {
                    report.duplicates_merged += 1;
                } else {
                    report.nested_dropped += 1;
                }
            }
            PairClass::Separate if d < prims[i].1 + prims[j].1 + eps => {
                report.near_tangent_separated += 1;
            }
            _ => {}
        }
        classes.push(c);
    }
    // Contacts among kept primitives (adjacency both ways) and ignored pairs.
    let mut adj: Vec<Vec<(usize, [i32; 3])>> = vec![Vec::new(); prims.len()];
    let mut adj_set: FxHashSet<(usize, usize, [i32; 3])> = FxHashSet::default();
    let mut ignored = Vec::new();
    for (&(i, j, t), c) in pairs.iter().zip(&classes) {
        if dropped[i] || dropped[j] {
            continue;
        }
        let nt = [-t[0], -t[1], -t[2]];
        match c {
            PairClass::Contact => {
                adj[i].push((j, t));
                adj[j].push((i, nt));
                adj_set.insert((i, j, t));
                adj_set.insert((j, i, nt));
            }
            PairClass::Ignored(v) => {
                report.contacts_ignored += 1;
                report.volume_change_bound += v;
                ignored.push((i, j, t));
            }
            _ => {}
        }
    }
    // Instances.
    let mut inst = Vec::new();
    let mut index = FxHashMap::default();
    for (i, p) in prims.iter().enumerate() {
        if dropped[i] {
            continue;
        }
        let (c, r) = (p.0, p.1);
        for sx in -1..=1 {
            for sy in -1..=1 {
                for sz in -1..=1 {
                    let s = [sx, sy, sz];
                    let mut g2 = 0.0;
                    for k in 0..3 {
                        let g = match s[k] {
                            0 => 0.0,
                            1 => c[k],
                            _ => l[k] - c[k],
                        };
                        g2 += g * g;
                    }
                    if g2 > 0.0 && (g2.sqrt() - r).abs() <= eps {
                        // The image touches the box at one point: on a side, an edge or a
                        // corner depending on how many axes it is shifted along.
                        let kind = match s.iter().filter(|&&x| x != 0).count() {
                            1 => DegeneracyKind::SphereTangentToBox,
                            2 => DegeneracyKind::CircleTangentToBoxEdge,
                            _ => DegeneracyKind::SphereThroughBoxCorner,
                        };
                        return Err(BrepError::Degenerate(Degeneracy {
                            kind,
                            instances: vec![],
                            spheres: vec![i],
                            clearance: g2.sqrt() - r,
                        }));
                    }
                    if g2 <= r * r {
                        index.insert((i, s), inst.len());
                        inst.push(Inst {
                            sphere: i,
                            shift: s,
                            c: c + shift_vec(s, &l),
                            r,
                        });
                    }
                }
            }
        }
    }
    let mut contacts = vec![Vec::new(); inst.len()];
    for (a, ia) in inst.iter().enumerate() {
        for &(j, t) in &adj[ia.sphere] {
            let s = [ia.shift[0] + t[0], ia.shift[1] + t[1], ia.shift[2] + t[2]];
            if let Some(&b) = index.get(&(j, s)) {
                contacts[a].push(b);
            }
        }
        contacts[a].sort_unstable();
        contacts[a].dedup();
    }
    // A dropped contact is only safe when no third sphere meets both of its spheres there.
    for &(i, j, t) in &ignored {
        let cj = prims[j].0 + shift_vec(t, &l);
        for &(k, u) in &adj[i] {
            let ut = [u[0] - t[0], u[1] - t[1], u[2] - t[2]];
            if !adj_set.contains(&(j, k, ut)) {
                continue;
            }
            let ck = prims[k].0 + shift_vec(u, &l);
            match power::triple_points(&prims[i].0, prims[i].1, &cj, prims[j].1, &ck, prims[k].1) {
                power::Triple::Two(_) | power::Triple::Tangent { .. } => {
                    return Err(BrepError::Degenerate(Degeneracy {
                        kind: DegeneracyKind::AmbiguousTangency,
                        instances: vec![],
                        spheres: vec![i, j, k],
                        clearance: (cj - prims[i].0).norm() - prims[i].1 - prims[j].1,
                    }));
                }
                _ => {}
            }
        }
    }
    Ok(Prepared {
        l,
        eps,
        inst,
        index,
        contacts,
        report,
    })
}
