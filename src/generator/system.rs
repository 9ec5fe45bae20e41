//! The particle system at a fixed periodic box and its energy/gradient (scaled units).
//!
//! Scaled units: lengths / mean radius, forces / (2πσ·mean R), energies / (2πσ·mean R²).
//! Contacts come from a Verlet list (all periodic images within r_i + r_j + skin), rebuilt
//! with the periodic cell grid only when a bubble moved more than half the skin.
//!
//! The pair list is split into a fixed number of ranges evaluated in parallel; each range
//! writes its pairs' slots and sums its forces into its own buffer in pair order, and the
//! buffers are added in range order, so results are bit-identical for any number of threads.

use crate::contact::cells::periodic_pairs;
use crate::contact::law::{log_factor_unchecked, pair_scaled_with_t, EXTENSION_SLOPE, T_MAX};
use crate::contact::ContactSolver;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub(super) i: u32,
    pub(super) j: u32,
    pub(super) off: [f64; 3],
    pub(super) rsum: f64,
    pub(super) rbar: f64,
}

/// Per-pair evaluation slot: force vector on j (= −force on i), |f|, energy.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Slot {
    pub(super) fv: [f64; 3],
    pub(super) f: f64,
    pub(super) u: f64,
    pub(super) ratio: f64,
    /// dF/dδ (scaled).
    pub(super) k: f64,
}

/// An overlapping pair of one evaluation: its index in the range, centre-to-centre vector,
/// distance, overlap δ, t = δ/4R̄ and L(t) (+∞ until computed, and beyond the law's end).
#[derive(Debug, Clone, Copy)]
struct Near {
    pair: u32,
    d: [f64; 3],
    dist: f64,
    delta: f64,
    t: f64,
    l: f64,
}

/// Outcome of one energy/gradient evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct Eval {
    pub energy: f64,
    /// max over bubbles |Σ F| (scaled).
    pub max_net_force: f64,
    /// Mean contact force (scaled) over overlapping pairs.
    pub mean_force: f64,
    pub contacts: usize,
    /// max F/(2πσR̄) over contacts.
    pub max_ratio: f64,
}

impl Eval {
    /// max |ΣF| / mean contact force (0 without contacts).
    pub fn unbalanced(&self) -> f64 {
        if self.contacts == 0 || self.mean_force == 0.0 {
            0.0
        } else {
            self.max_net_force / self.mean_force
        }
    }
}

/// Pair potential the minimiser sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Potential {
    /// The Chan bubble law ([`pair_scaled`], with its C¹ extension).
    Chan,
    /// Harmonic soft spheres, f = δ, U = δ²/2 (scaled): no Lambert W, uniform stiffness.
    /// Only for removing overlaps below jamming, where the zero-energy minimum is the same
    /// for any repulsive potential.
    Harmonic,
}

/// The particle system in scaled units.
pub struct System {
    /// Centres (unwrapped while minimising; [`System::wrap`] folds them).
    pub pos: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    pub edge: f64,
    pub skin: f64,
    pub solver: ContactSolver,
    pub potential: Potential,
    pub(super) pairs: Vec<Pair>,
    pub(super) slots: Vec<Slot>,
    /// Per-range force (and block) buffers of [`System::evaluate`], PARTS × N each.
    part_grad: Vec<[f64; 3]>,
    part_blocks: Vec<[f64; 6]>,
    /// Per-range lists of overlapping pairs (reused between evaluations).
    near: Vec<Vec<Near>>,
    ref_pos: Vec<[f64; 3]>,
    /// Verlet-list rebuilds so far.
    pub rebuilds: usize,
    /// Energy/gradient evaluations so far.
    pub evaluations: usize,
    /// Compute the block-Jacobi preconditioner (inverse 3×3 blocks) at each evaluation.
    pub want_blocks: bool,
    /// Inverse of (Σ k n nᵀ + μ I) per bubble: xx, xy, xz, yy, yz, zz.
    pub blocks: Vec<[f64; 6]>,
}

const PAR_MIN_PAIRS: usize = 4096;
/// Fixed number of pair ranges of [`System::evaluate`] (independent of the thread count).
const PARTS: usize = 4;

/// One pair range of [`System::evaluate`]: its index, force and block buffers, and slots.
type PartJob<'a> = (
    usize,
    (
        ((&'a mut [[f64; 3]], &'a mut [[f64; 6]]), &'a mut [Slot]),
        &'a mut Vec<Near>,
    ),
);

/// Partial sums of one range of pair slots.
#[derive(Debug, Clone, Copy, Default)]
struct Partial {
    energy: f64,
    fsum: f64,
    contacts: usize,
    max_ratio: f64,
    ksum: f64,
}

impl System {
    pub fn new(pos: Vec<[f64; 3]>, radii: Vec<f64>, edge: f64, solver: ContactSolver) -> Self {
        let mut s = System {
            pos,
            radii,
            edge,
            // 0.5 rather than 0.3: about half the list rebuilds (a rebuild costs ~5 force
            // evaluations) for a few more non-contact pairs, which cost little.
            skin: 0.5,
            solver,
            potential: Potential::Chan,
            pairs: Vec::new(),
            slots: Vec::new(),
            part_grad: Vec::new(),
            part_blocks: Vec::new(),
            near: vec![Vec::new(); PARTS],
            ref_pos: Vec::new(),
            rebuilds: 0,
            evaluations: 0,
            want_blocks: false,
            blocks: Vec::new(),
        };
        s.rebuild();
        s
    }

    /// Fold centres into [0, edge) (call only between minimisations).
    pub fn wrap(&mut self) {
        let l = self.edge;
        for p in &mut self.pos {
            for c in p.iter_mut() {
                let mut t = c.rem_euclid(l);
                if t >= l {
                    t = 0.0;
                }
                *c = t;
            }
        }
    }

    /// Affine rescale of the box and centres to a new edge; rebuilds the list.
    pub fn rescale(&mut self, new_edge: f64) {
        self.wrap();
        let f = new_edge / self.edge;
        for p in &mut self.pos {
            for c in p.iter_mut() {
                *c *= f;
            }
        }
        self.edge = new_edge;
        self.wrap();
        self.rebuild();
    }

    /// Rebuild the Verlet list from the current (possibly unwrapped) centres.
    pub fn rebuild(&mut self) {
        let l = self.edge;
        let mut wrapped = Vec::with_capacity(self.pos.len());
        let mut img = Vec::with_capacity(self.pos.len());
        for p in &self.pos {
            let mut w = [0.0; 3];
            let mut n = [0i32; 3];
            for k in 0..3 {
                let q = (p[k] / l).floor();
                let mut t = p[k] - q * l;
                let mut qi = q as i32;
                if t >= l {
                    t -= l;
                    qi += 1;
                }
                if t < 0.0 {
                    t = 0.0;
                }
                w[k] = t;
                n[k] = qi;
            }
            wrapped.push(w);
            img.push(n);
        }
        let raw = periodic_pairs(&wrapped, &self.radii, [l; 3], self.skin);
        self.pairs.clear();
        self.pairs.extend(raw.iter().map(|p| {
            let (i, j) = (p.i as usize, p.j as usize);
            // wrapped = pos − n·L  ⇒ shift for unwrapped centres is s + n_i − n_j.
            let s = [
                p.shift[0] + img[i][0] - img[j][0],
                p.shift[1] + img[i][1] - img[j][1],
                p.shift[2] + img[i][2] - img[j][2],
            ];
            let rsum = self.radii[i] + self.radii[j];
            Pair {
                i: p.i,
                j: p.j,
                off: [s[0] as f64 * l, s[1] as f64 * l, s[2] as f64 * l],
                rsum,
                rbar: 0.5 * rsum,
            }
        }));
        self.slots.resize(self.pairs.len(), Slot::default());
        self.ref_pos.clone_from(&self.pos);
        self.rebuilds += 1;
    }

    fn maybe_rebuild(&mut self) {
        // Exact Verlet criterion: no pair can have come closer than the skin while the two
        // largest displacements sum to less than the skin.
        let (mut a, mut b) = (0.0f64, 0.0f64);
        for (p, q) in self.pos.iter().zip(&self.ref_pos) {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            let m = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if m > b {
                if m > a {
                    b = a;
                    a = m;
                } else {
                    b = m;
                }
            }
        }
        if a.sqrt() + b.sqrt() >= self.skin {
            self.rebuild();
        }
    }

    /// Energy and gradient (∂E/∂x = −force) at the current centres.
    pub fn evaluate(&mut self, grad: &mut [[f64; 3]]) -> Eval {
        self.maybe_rebuild();
        self.evaluations += 1;
        let pos = &self.pos;
        let solver = self.solver;
        let harmonic = self.potential == Potential::Harmonic;
        // Pass 1 of a range: the geometry of every pair; the slots of pairs that do not
        // overlap are cleared, the overlapping ones are listed in `near` (in pair order).
        let geometry = |ps: &[Pair], ss: &mut [Slot], near: &mut Vec<Near>| {
            near.clear();
            for (idx, (p, s)) in ps.iter().zip(ss.iter_mut()).enumerate() {
                let a = pos[p.i as usize];
                let b = pos[p.j as usize];
                let d = [
                    b[0] + p.off[0] - a[0],
                    b[1] + p.off[1] - a[1],
                    b[2] + p.off[2] - a[2],
                ];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                *s = Slot::default();
                if d2 >= p.rsum * p.rsum {
                    continue;
                }
                let dist = d2.sqrt();
                let delta = p.rsum - dist;
                if delta <= 0.0 {
                    continue; // rounding at touch: no force, no energy
                }
                near.push(Near {
                    pair: idx as u32,
                    d,
                    dist,
                    delta,
                    t: delta / (4.0 * p.rbar),
                    l: f64::INFINITY,
                });
            }
        };
        // Pass 2: L(t) of every overlapping pair, in a loop of independent evaluations (the
        // rational approximations of W₋₁ are long dependency chains; interleaved with the
        // geometry and the scatter they ran at a quarter of their throughput, measured).
        let log_factors = |near: &mut [Near]| {
            if harmonic {
                return;
            }
            for q in near.iter_mut() {
                if q.t < T_MAX {
                    q.l = match solver {
                        ContactSolver::ClosedForm => log_factor_unchecked(q.t),
                        _ => solver
                            .log_factor(q.t)
                            .unwrap_or_else(|_| log_factor_unchecked(q.t)),
                    };
                }
            }
        };
        // Pass 3: force, energy and stiffness of one overlapping pair.
        let slot_of = |p: &Pair, q: &Near| -> Slot {
            let inv_dist = |f: f64| if q.dist > 0.0 { f / q.dist } else { 0.0 };
            if harmonic {
                let inv = inv_dist(q.delta);
                return Slot {
                    fv: [q.d[0] * inv, q.d[1] * inv, q.d[2] * inv],
                    f: q.delta,
                    u: 0.5 * q.delta * q.delta,
                    ratio: 0.0,
                    k: 1.0,
                };
            }
            let (f, u) = pair_scaled_with_t(q.delta, p.rbar, q.t, q.l);
            let lf = q.l;
            let k = if lf.is_infinite() {
                EXTENSION_SLOPE // beyond the law's end
            } else if lf > 1.0 {
                (1.0 / (lf - 1.0)).min(EXTENSION_SLOPE)
            } else {
                EXTENSION_SLOPE
            };
            let inv = inv_dist(f);
            Slot {
                fv: [q.d[0] * inv, q.d[1] * inv, q.d[2] * inv],
                f,
                u,
                ratio: f / p.rbar,
                k,
            }
        };
        // The pairs are split into PARTS fixed contiguous ranges; each range evaluates its
        // slots in order and scatters its forces (and preconditioner blocks) into its own
        // buffer; the buffers are then added in range order. Fixed ranges and orders: the
        // same result for any number of threads. (A per-bubble gather through an adjacency
        // list was measured slower: its random reads of the slots cost more than the second
        // core gained.)
        let n = pos.len();
        let want_blocks = self.want_blocks;
        let m = self.pairs.len();
        let bounds: Vec<usize> = (0..=PARTS).map(|k| k * m / PARTS).collect();
        if self.part_grad.len() != PARTS * n {
            self.part_grad = vec![[0.0; 3]; PARTS * n];
        }
        if self.part_blocks.len() != PARTS * n {
            self.part_blocks = vec![[0.0; 6]; PARTS * n];
        }
        let run = |(k, (((gs, bs), ss), near)): PartJob| -> Partial {
            let mut acc = Partial::default();
            gs.iter_mut().for_each(|g| *g = [0.0; 3]);
            if want_blocks {
                bs.iter_mut().for_each(|b| *b = [0.0; 6]);
            }
            let ps = &self.pairs[bounds[k]..bounds[k + 1]];
            geometry(ps, ss, near);
            log_factors(near);
            for q in near.iter() {
                let p = &ps[q.pair as usize];
                let s = slot_of(p, q);
                ss[q.pair as usize] = s;
                if s.f == 0.0 && s.u == 0.0 {
                    continue;
                }
                acc.energy += s.u;
                acc.fsum += s.f;
                acc.contacts += 1;
                acc.max_ratio = acc.max_ratio.max(s.ratio);
                let (i, j) = (p.i as usize, p.j as usize);
                if i == j {
                    continue; // a bubble and its own image: no net force
                }
                for (c, fc) in s.fv.iter().enumerate() {
                    gs[i][c] += fc;
                    gs[j][c] -= fc;
                }
                if want_blocks && s.f > 0.0 {
                    // Normal stiffness block k n nᵀ (n = fv / f).
                    let c = s.k / (s.f * s.f);
                    let v = s.fv;
                    let b = [
                        c * v[0] * v[0],
                        c * v[0] * v[1],
                        c * v[0] * v[2],
                        c * v[1] * v[1],
                        c * v[1] * v[2],
                        c * v[2] * v[2],
                    ];
                    for (q, bq) in b.iter().enumerate() {
                        bs[i][q] += bq;
                        bs[j][q] += bq;
                    }
                    acc.ksum += s.k;
                }
            }
            acc
        };
        let mut slot_parts: Vec<&mut [Slot]> = Vec::with_capacity(PARTS);
        let mut rest: &mut [Slot] = &mut self.slots;
        for k in 0..PARTS {
            let (a, b) = rest.split_at_mut(bounds[k + 1] - bounds[k]);
            slot_parts.push(a);
            rest = b;
        }
        let jobs = self
            .part_grad
            .chunks_mut(n.max(1))
            .zip(self.part_blocks.chunks_mut(n.max(1)))
            .zip(slot_parts)
            .zip(self.near.iter_mut())
            .enumerate();
        let partials: Vec<Partial> = if m >= PAR_MIN_PAIRS {
            jobs.collect::<Vec<_>>().into_par_iter().map(run).collect()
        } else {
            jobs.map(run).collect()
        };
        let mut tot = Partial::default();
        for q in &partials {
            tot.energy += q.energy;
            tot.fsum += q.fsum;
            tot.contacts += q.contacts;
            tot.max_ratio = tot.max_ratio.max(q.max_ratio);
            tot.ksum += q.ksum;
        }
        let (e, fsum, contacts, max_ratio, ksum) =
            (tot.energy, tot.fsum, tot.contacts, tot.max_ratio, tot.ksum);
        for (b, g) in grad.iter_mut().enumerate() {
            let mut a = self.part_grad[b];
            for k in 1..PARTS {
                let q = self.part_grad[k * n + b];
                a = [a[0] + q[0], a[1] + q[1], a[2] + q[2]];
            }
            *g = a;
        }
        if want_blocks {
            self.blocks.resize(n, [0.0; 6]);
            for (b, out) in self.blocks.iter_mut().enumerate() {
                let mut a = self.part_blocks[b];
                for k in 1..PARTS {
                    let q = &self.part_blocks[k * n + b];
                    for (x, y) in a.iter_mut().zip(q) {
                        *x += y;
                    }
                }
                *out = a;
            }
        }
        let max_net = grad
            .iter()
            .map(|g| g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
            .fold(0.0, f64::max)
            .sqrt();
        if want_blocks {
            // Invert (B + μI) per bubble, μ = 5 % of the mean contact stiffness.
            let mu = if contacts > 0 {
                0.05 * ksum / contacts as f64
            } else {
                1.0
            }
            .max(1e-6);
            for b in self.blocks.iter_mut() {
                let (a11, a12, a13, a22, a23, a33) = (b[0] + mu, b[1], b[2], b[3] + mu, b[4], b[5] + mu);
                let c11 = a22 * a33 - a23 * a23;
                let c12 = a13 * a23 - a12 * a33;
                let c13 = a12 * a23 - a13 * a22;
                let c22 = a11 * a33 - a13 * a13;
                let c23 = a12 * a13 - a11 * a23;
                let c33 = a11 * a22 - a12 * a12;
                let det = a11 * c11 + a12 * c12 + a13 * c13;
                let id = 1.0 / det;
                *b = [c11 * id, c12 * id, c13 * id, c22 * id, c23 * id, c33 * id];
            }
        }
        Eval {
            energy: e,
            max_net_force: max_net,
            mean_force: if contacts > 0 { fsum / contacts as f64 } else { 0.0 },
            contacts,
            max_ratio,
        }
    }
}
