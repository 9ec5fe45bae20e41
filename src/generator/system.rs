//! The particle system at a fixed periodic box and its energy/gradient (scaled units).
//!
//! Scaled units: lengths / mean radius, forces / (2πσ·mean R), energies / (2πσ·mean R²).
//! Contacts come from a Verlet list (all periodic images within r_i + r_j + skin), rebuilt
//! with the periodic cell grid only when a bubble moved more than half the skin. From
//! 10 000 bubbles on, the list is instead repaired: only the pairs of the
//! bubbles that moved more than a third of the skin are listed afresh (`System::refresh`;
//! in a rearrangement the fast bubbles are few, and a whole rebuild cost ~7 evaluations).
//!
//! The pair list is split into a fixed number of ranges evaluated in parallel; each range
//! lists its overlapping pairs and sums their forces into its own buffer in pair order, and the
//! buffers are added in range order, so results are bit-identical for any number of threads.

use crate::contact::cells::{periodic_pairs_parts, Grid, PairImage};
use crate::contact::law::{log_factor_unchecked, pair_scaled_with_t, EXTENSION_SLOPE, T_MAX};
use crate::contact::ContactSolver;
use coarse::{Coarse, COARSE_U_MAX};
use rayon::prelude::*;
use repair::{near_reach, Repair, PARTIAL_MIN_BUBBLES};

mod coarse;
mod repair;

/// A Verlet pair (24 bytes: the list is streamed at every evaluation, and at N = 100 000
/// its former 48-byte records plus a 56-byte slot per pair cleared at every evaluation
/// no longer fit in cache): bubble i, bubble j, r_i + r_j, and the periodic image of j as
/// whole box lengths (the offset is `shift · edge`, computed when used).
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub(super) i: u32,
    pub(super) j: u32,
    pub(super) rsum: f64,
    pub(super) shift: [i16; 3],
}

/// Per-pair evaluation result: force vector on j (= −force on i), |f|, energy.
#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    fv: [f64; 3],
    f: f64,
    u: f64,
    ratio: f64,
    /// dF/dδ (scaled).
    k: f64,
}

/// An overlapping pair of one evaluation: its index in the range, centre-to-centre vector,
/// distance, overlap δ, t = δ/4R̄ and L(t) (+∞ until computed, and beyond the law's end);
/// after the force pass also its force |F| and stiffness dF/dδ (what the Newton–CG
/// Hessian needs: only overlapping pairs carry results, there are no per-pair slots).
#[derive(Debug, Clone, Copy)]
pub(super) struct Near {
    pub(super) pair: u32,
    pub(super) d: [f64; 3],
    pub(super) dist: f64,
    delta: f64,
    t: f64,
    l: f64,
    pub(super) f: f64,
    pub(super) k: f64,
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
    /// Per-range force (and block) buffers of [`System::evaluate`], PARTS × N each.
    part_grad: Vec<[f64; 3]>,
    part_blocks: Vec<[f64; 6]>,
    /// Per-range lists of overlapping pairs of the last evaluation, in pair order (ranges
    /// in order: together the overlapping pairs in list order).
    pub(super) near: Vec<Vec<Near>>,
    ref_pos: Vec<[f64; 3]>,
    /// Coarse cells of the centres at the last rebuild, for the relative-displacement test.
    coarse: Option<Coarse>,
    /// Verlet-list rebuilds so far.
    pub rebuilds: usize,
    /// Partial repairs of the list so far (`System::refresh`).
    pub refreshes: usize,
    /// Bubbles re-listed by the refreshes so far.
    pub refreshed_bubbles: usize,
    /// Repair the list by re-listing the pairs of the bubbles that moved (from
    /// [`PARTIAL_MIN_BUBBLES`] bubbles on) instead of rebuilding it whole.
    partial: bool,
    /// What the repairs need, from the last rebuild (partial mode only).
    repair: Option<Repair>,
    /// Energy/gradient evaluations so far.
    pub evaluations: usize,
    /// Compute the block-Jacobi preconditioner (inverse 3×3 blocks) at each evaluation.
    pub want_blocks: bool,
    /// Inverse of (Σ k n nᵀ + μ I) per bubble: xx, xy, xz, yy, yz, zz.
    pub blocks: Vec<[f64; 6]>,
    /// Bubbles held fixed (empty: none): their gradient is zero and they do not count in
    /// `max_net_force`; pairs of two fixed bubbles are left out of the list (constant
    /// energy). The sub-systems of [`super::local`] freeze the shell around their region.
    pub(super) frozen: Vec<bool>,
}

const PAR_MIN_PAIRS: usize = 4096;

/// Update the two largest values seen so far, `top` = (largest, second largest), with `x`.
/// The pair does not depend on the order of the values.
fn keep_top2(top: &mut (f64, f64), x: f64) {
    if x > top.1 {
        if x > top.0 {
            *top = (x, top.0);
        } else {
            top.1 = x;
        }
    }
}

/// Fixed number of pair ranges of [`System::evaluate`] (independent of the thread count).
const PARTS: usize = 4;

/// One pair range of [`System::evaluate`]: its index, force and block buffers, near list.
type PartJob<'a> = (
    usize,
    ((&'a mut [[f64; 3]], &'a mut [[f64; 6]]), &'a mut Vec<Near>),
);

/// Bubbles per chunk of the parallel O(N) passes of [`System::evaluate`] (fixed: per-bubble
/// results do not depend on the chunking; reductions are max, order-independent).
const BUBBLE_CHUNK: usize = 8192;
/// Below this many bubbles the O(N) passes run sequentially (rayon's overhead).
const PAR_MIN_BUBBLES: usize = 16_384;

/// Partial sums of one range of pair slots.
#[derive(Debug, Clone, Copy, Default)]
struct Partial {
    energy: f64,
    fsum: f64,
    contacts: usize,
    max_ratio: f64,
    ksum: f64,
}

/// The list record of bubble i ≤ j with j's image at `shift` box lengths (for the
/// unwrapped centres). The centres are wrapped between minimisations and a bubble moves at
/// most `max_step` per step, so the shift stays far inside i16.
fn listed(i: u32, j: u32, shift: [i32; 3], radii: &[f64]) -> Pair {
    let s16 = |v: i32| i16::try_from(v).expect("periodic image shift beyond ±32767 box lengths");
    Pair {
        i,
        j,
        rsum: radii[i as usize] + radii[j as usize],
        shift: shift.map(s16),
    }
}

/// The list record of a grid pair found among the wrapped centres: wrapped = pos − n·L
/// (n = `img`), so the shift for the unwrapped centres is s + n_i − n_j.
fn pair_of(p: &PairImage, img: &[[i32; 3]], radii: &[f64]) -> Pair {
    let (i, j) = (p.i as usize, p.j as usize);
    let shift = std::array::from_fn(|k| p.shift[k] + img[i][k] - img[j][k]);
    listed(p.i, p.j, shift, radii)
}

/// `p` folded into [0, l) per axis and the box lengths taken off (as in
/// [`System::wrapped_images`]).
fn wrap_point(p: [f64; 3], l: f64) -> ([f64; 3], [i32; 3]) {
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
    (w, n)
}

impl System {
    pub fn new(pos: Vec<[f64; 3]>, radii: Vec<f64>, edge: f64, solver: ContactSolver) -> Self {
        Self::with_frozen(pos, radii, edge, solver, Vec::new())
    }

    /// A system whose bubbles with `frozen[i]` are held fixed (see [`System::frozen`];
    /// empty: none).
    pub(super) fn with_frozen(
        pos: Vec<[f64; 3]>,
        radii: Vec<f64>,
        edge: f64,
        solver: ContactSolver,
        frozen: Vec<bool>,
    ) -> Self {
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
            part_grad: Vec::new(),
            part_blocks: Vec::new(),
            near: vec![Vec::new(); PARTS],
            ref_pos: Vec::new(),
            coarse: None,
            rebuilds: 0,
            refreshes: 0,
            refreshed_bubbles: 0,
            partial: false,
            repair: None,
            evaluations: 0,
            want_blocks: false,
            blocks: Vec::new(),
            frozen,
        };
        s.partial = s.pos.len() >= PARTIAL_MIN_BUBBLES;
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

    /// The centres folded into [0, edge) and the whole box lengths n taken off each
    /// (wrapped = pos − n·edge), the grid's input.
    fn wrapped_images(&self) -> (Vec<[f64; 3]>, Vec<[i32; 3]>) {
        self.pos.iter().map(|&p| wrap_point(p, self.edge)).unzip()
    }

    /// Rebuild the Verlet list from the current (possibly unwrapped) centres.
    pub fn rebuild(&mut self) {
        let l = self.edge;
        let (wrapped, img) = self.wrapped_images();
        let grid = self
            .partial
            .then(|| Grid::new(&wrapped, &self.radii, [l; 3], self.skin, near_reach(self.skin)));
        let mut parts = match &grid {
            Some(g) => g.all_pairs(&wrapped, &self.radii),
            None => periodic_pairs_parts(&wrapped, &self.radii, [l; 3], self.skin),
        };
        if !self.frozen.is_empty() {
            let fz = &self.frozen;
            for p in &mut parts {
                p.retain(|q| !(fz[q.i as usize] && fz[q.j as usize]));
            }
        }
        let radii = &self.radii;
        let to_pair = |p: &PairImage| pair_of(p, &img, radii);
        // Convert the parts in parallel into one reused buffer (no fresh 24-byte-per-pair
        // allocation, i.e. no page faults, per rebuild): each part writes its own slice.
        let total: usize = parts.iter().map(Vec::len).sum();
        // Every record is overwritten below: only the growth is initialised.
        self.pairs.truncate(total);
        self.pairs.resize(
            total,
            Pair {
                i: 0,
                j: 0,
                rsum: 0.0,
                shift: [0; 3],
            },
        );
        let mut slices: Vec<(&[PairImage], &mut [Pair])> = Vec::with_capacity(parts.len());
        let mut rest: &mut [Pair] = &mut self.pairs;
        for p in &parts {
            let (a, b) = rest.split_at_mut(p.len());
            slices.push((p, a));
            rest = b;
        }
        let convert = |(src, dst): (&[PairImage], &mut [Pair])| {
            for (d, p) in dst.iter_mut().zip(src) {
                *d = to_pair(p);
            }
        };
        if total >= PAR_MIN_PAIRS {
            slices.into_par_iter().for_each(convert);
        } else {
            slices.into_iter().for_each(convert);
        }
        self.ref_pos.clone_from(&self.pos);
        self.coarse = if self.partial {
            None
        } else {
            Coarse::new(&wrapped, &self.radii, l)
        };
        self.repair = grid.map(|grid| Repair::after_rebuild(grid, img, &self.pos, &self.pairs));
        self.rebuilds += 1;
    }

    fn maybe_rebuild(&mut self) {
        if self.partial {
            return self.maybe_refresh();
        }
        // Exact Verlet criterion: no pair can have come closer than the skin while the two
        // largest displacements sum to less than the skin.
        // The two largest of a multiset do not depend on the order of the scan: chunks in
        // parallel, merged in chunk order.
        fn top2(pos: &[[f64; 3]], refp: &[[f64; 3]]) -> (f64, f64) {
            let mut top = (0.0f64, 0.0f64);
            for (p, q) in pos.iter().zip(refp) {
                let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                keep_top2(&mut top, d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            }
            top
        }
        let (a, b) = if self.pos.len() >= PAR_MIN_BUBBLES {
            let parts: Vec<(f64, f64)> = self
                .pos
                .par_chunks(BUBBLE_CHUNK)
                .zip(self.ref_pos.par_chunks(BUBBLE_CHUNK))
                .map(|(p, q)| top2(p, q))
                .collect();
            parts.iter().fold((0.0f64, 0.0f64), |(a, b), &(x, y)| {
                // Merge two top-two pairs (a ≥ b, x ≥ y).
                if x > a {
                    (x, a.max(y))
                } else {
                    (a, b.max(x))
                }
            })
        } else {
            top2(&self.pos, &self.ref_pos)
        };
        if a.sqrt() + b.sqrt() >= self.skin
            && !self.coarse.as_ref().is_some_and(|c| {
                a.sqrt() < COARSE_U_MAX && c.still_valid(&self.pos, &self.ref_pos, self.skin)
            })
        {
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
        // Pass 1 of a range: the geometry of every pair; the overlapping ones are listed in
        // `near` (in pair order).
        let edge = self.edge;
        let geometry = |ps: &[Pair], near: &mut Vec<Near>| {
            // Branch-free compaction: every pair's record is written to the next free slot,
            // which advances only for an overlapping pair. A branch on the overlap test is
            // mispredicted for a fraction of the pairs (a quarter of them do not overlap, in
            // no pattern), and each miss discards the centre loads in flight.
            near.clear();
            near.reserve(ps.len());
            let spare = &mut near.spare_capacity_mut()[..ps.len()];
            let mut kept = 0usize;
            for (idx, p) in ps.iter().enumerate() {
                let a = pos[p.i as usize];
                let b = pos[p.j as usize];
                let off = p.shift.map(|s| s as f64 * edge);
                let d = [b[0] + off[0] - a[0], b[1] + off[1] - a[1], b[2] + off[2] - a[2]];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let dist = d2.sqrt();
                let delta = p.rsum - dist;
                // δ ≤ 0 also when rounding right at touch: no force, no energy.
                let overlaps = d2 < p.rsum * p.rsum && delta > 0.0;
                spare[kept].write(Near {
                    pair: idx as u32,
                    d,
                    dist,
                    delta,
                    t: delta / (2.0 * p.rsum),
                    l: f64::INFINITY,
                    f: 0.0,
                    k: 0.0,
                });
                kept += overlaps as usize;
            }
            // SAFETY: slots 0..kept were all written in the loop (the slot at `kept` is
            // written before `kept` can move past it) and kept ≤ ps.len() ≤ the capacity.
            unsafe { near.set_len(kept) };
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
        // Pass 3: force, energy and stiffness of one overlapping pair. The stiffness (a
        // division) only for the preconditioner blocks and the Newton Hessian, which both
        // evaluate with `want_blocks` ([`Hessian::assemble`] reads it from `near`).
        let want_blocks = self.want_blocks;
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
            let rbar = 0.5 * p.rsum;
            let (f, u) = pair_scaled_with_t(q.delta, rbar, q.t, q.l);
            let lf = q.l;
            let k = if !want_blocks {
                0.0
            } else if lf.is_infinite() {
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
                ratio: f / rbar,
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
        let m = self.pairs.len();
        let bounds: Vec<usize> = (0..=PARTS).map(|k| k * m / PARTS).collect();
        if self.part_grad.len() != PARTS * n {
            self.part_grad = vec![[0.0; 3]; PARTS * n];
        }
        if self.part_blocks.len() != PARTS * n {
            self.part_blocks = vec![[0.0; 6]; PARTS * n];
        }
        let run = |(k, ((gs, bs), near)): PartJob| -> Partial {
            let mut acc = Partial::default();
            gs.iter_mut().for_each(|g| *g = [0.0; 3]);
            if want_blocks {
                bs.iter_mut().for_each(|b| *b = [0.0; 6]);
            }
            let ps = &self.pairs[bounds[k]..bounds[k + 1]];
            geometry(ps, near);
            log_factors(near);
            for q in near.iter_mut() {
                let p = &ps[q.pair as usize];
                let s = slot_of(p, q);
                q.f = s.f;
                q.k = s.k;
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
        let jobs = self
            .part_grad
            .chunks_mut(n.max(1))
            .zip(self.part_blocks.chunks_mut(n.max(1)))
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
        // Sum the range buffers per bubble (in range order), the largest net force, and the
        // inverse blocks (B + μI)⁻¹, μ = 5 % of the mean contact stiffness, in one pass over
        // fixed chunks of bubbles (per-bubble results and a max: independent of the chunking).
        let mu = if contacts > 0 {
            0.05 * ksum / contacts as f64
        } else {
            1.0
        }
        .max(1e-6);
        if want_blocks {
            self.blocks.resize(n, [0.0; 6]);
        }
        let part_grad = &self.part_grad;
        let part_blocks = &self.part_blocks;
        let frozen = &self.frozen;
        let finish = |c0: usize, gc: &mut [[f64; 3]], bc: &mut [[f64; 6]]| -> f64 {
            let mut mx = 0.0f64;
            for (o, g) in gc.iter_mut().enumerate() {
                let b = c0 + o;
                if !frozen.is_empty() && frozen[b] {
                    *g = [0.0; 3];
                    continue;
                }
                let mut a = part_grad[b];
                for k in 1..PARTS {
                    let q = part_grad[k * n + b];
                    a = [a[0] + q[0], a[1] + q[1], a[2] + q[2]];
                }
                *g = a;
                mx = mx.max(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            }
            for (o, out) in bc.iter_mut().enumerate() {
                let b = c0 + o;
                let mut a = part_blocks[b];
                for k in 1..PARTS {
                    let q = &part_blocks[k * n + b];
                    for (x, y) in a.iter_mut().zip(q) {
                        *x += y;
                    }
                }
                let (a11, a12, a13, a22, a23, a33) = (a[0] + mu, a[1], a[2], a[3] + mu, a[4], a[5] + mu);
                let c11 = a22 * a33 - a23 * a23;
                let c12 = a13 * a23 - a12 * a33;
                let c13 = a12 * a23 - a13 * a22;
                let c22 = a11 * a33 - a13 * a13;
                let c23 = a12 * a13 - a11 * a23;
                let c33 = a11 * a22 - a12 * a12;
                let det = a11 * c11 + a12 * c12 + a13 * c13;
                let id = 1.0 / det;
                *out = [c11 * id, c12 * id, c13 * id, c22 * id, c23 * id, c33 * id];
            }
            mx
        };
        let blocks: &mut [[f64; 6]] = if want_blocks { &mut self.blocks } else { &mut [] };
        let max2 = if n >= PAR_MIN_BUBBLES {
            let maxes: Vec<f64> = if want_blocks {
                grad.par_chunks_mut(BUBBLE_CHUNK)
                    .zip(blocks.par_chunks_mut(BUBBLE_CHUNK))
                    .enumerate()
                    .map(|(c, (gc, bc))| finish(c * BUBBLE_CHUNK, gc, bc))
                    .collect()
            } else {
                grad.par_chunks_mut(BUBBLE_CHUNK)
                    .enumerate()
                    .map(|(c, gc)| finish(c * BUBBLE_CHUNK, gc, &mut []))
                    .collect()
            };
            maxes.into_iter().fold(0.0, f64::max)
        } else {
            finish(0, grad, blocks)
        };
        let max_net = max2.sqrt();
        Eval {
            energy: e,
            max_net_force: max_net,
            mean_force: if contacts > 0 { fsum / contacts as f64 } else { 0.0 },
            contacts,
            max_ratio,
        }
    }
}
