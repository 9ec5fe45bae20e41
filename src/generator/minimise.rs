//! Quasi-static equilibrium at a fixed periodic box: minimise Σ U(δ_ij) (scaled units).
//!
//! Scaled units: lengths / mean radius, forces / (2πσ·mean R), energies / (2πσ·mean R²).
//! Contacts come from a Verlet list (all periodic images within r_i + r_j + skin), rebuilt
//! with the periodic cell grid only when a bubble moved more than half the skin.
//!
//! Force evaluation is parallel over fixed chunks of the pair list, each pair writing its own
//! slot; per-bubble sums and the energy are then accumulated sequentially in pair order, so
//! results are bit-identical for any number of threads.

use crate::contact::cells::periodic_pairs;
use crate::contact::law::{log_factor_unchecked, pair_scaled, EXTENSION_SLOPE};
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
type PartJob<'a> = (usize, ((&'a mut [[f64; 3]], &'a mut [[f64; 6]]), &'a mut [Slot]));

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
        let one = |p: &Pair, s: &mut Slot| {
            let a = pos[p.i as usize];
            let b = pos[p.j as usize];
            let d = [
                b[0] + p.off[0] - a[0],
                b[1] + p.off[1] - a[1],
                b[2] + p.off[2] - a[2],
            ];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if d2 >= p.rsum * p.rsum {
                *s = Slot::default();
                return;
            }
            let dist = d2.sqrt();
            let delta = p.rsum - dist;
            if harmonic {
                let inv = if dist > 0.0 { delta / dist } else { 0.0 };
                *s = Slot {
                    fv: [d[0] * inv, d[1] * inv, d[2] * inv],
                    f: delta,
                    u: 0.5 * delta * delta,
                    ratio: 0.0,
                    k: 1.0,
                };
                return;
            }
            let mut lf = f64::INFINITY;
            let (f, u) = match solver {
                ContactSolver::ClosedForm => pair_scaled(delta, p.rbar, |t| {
                    lf = log_factor_unchecked(t);
                    lf
                }),
                _ => pair_scaled(delta, p.rbar, |t| {
                    lf = solver.log_factor(t).unwrap_or_else(|_| log_factor_unchecked(t));
                    lf
                }),
            };
            let k = if lf.is_infinite() {
                EXTENSION_SLOPE // beyond the law's end (or δ→0, where f = 0 anyway)
            } else if lf > 1.0 {
                (1.0 / (lf - 1.0)).min(EXTENSION_SLOPE)
            } else {
                EXTENSION_SLOPE
            };
            let inv = if dist > 0.0 { f / dist } else { 0.0 };
            *s = Slot {
                fv: [d[0] * inv, d[1] * inv, d[2] * inv],
                f,
                u,
                ratio: f / p.rbar,
                k,
            };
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
        let run = |(k, ((gs, bs), ss)): PartJob| -> Partial {
            let mut acc = Partial::default();
            gs.iter_mut().for_each(|g| *g = [0.0; 3]);
            if want_blocks {
                bs.iter_mut().for_each(|b| *b = [0.0; 6]);
            }
            let ps = &self.pairs[bounds[k]..bounds[k + 1]];
            for (p, s) in ps.iter().zip(ss.iter_mut()) {
                one(p, s);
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

/// Which minimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Minimiser {
    Lbfgs,
    Fire,
    /// Line-search Newton–CG on the sparse Hessian ([`super::newton_cg`]).
    NewtonCg,
}

/// Stopping rule: converged when max|ΣF_i| ≤ rel_tol·mean contact force, or ≤ abs_tol.
#[derive(Debug, Clone, Copy)]
pub struct MinOptions {
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_iter: usize,
    /// Largest displacement of any bubble in one step (scaled).
    pub max_step: f64,
    pub memory: usize,
    /// Block-Jacobi preconditioned L-BFGS (H₀ = γ·(Σ k n nᵀ + μI)⁻¹ per bubble).
    pub precondition: bool,
}

impl Default for MinOptions {
    fn default() -> Self {
        Self {
            rel_tol: 1e-3,
            abs_tol: 1e-12,
            max_iter: 100_000,
            max_step: 0.1,
            memory: 10,
            precondition: true,
        }
    }
}

/// What a minimisation did.
#[derive(Debug, Clone, Copy, Default)]
pub struct MinResult {
    pub iterations: usize,
    pub converged: bool,
    /// Stopped because no step decreased the energy (at roundoff level).
    pub stalled: bool,
    pub last: Eval,
}

fn converged(e: &Eval, o: &MinOptions) -> bool {
    e.max_net_force <= o.abs_tol || (e.contacts > 0 && e.max_net_force <= o.rel_tol * e.mean_force)
}

/// out = B v for per-bubble symmetric 3×3 blocks B (xx, xy, xz, yy, yz, zz).
pub(super) fn apply_blocks(blocks: &[[f64; 6]], v: &[f64], out: &mut [f64]) {
    for ((b, x), y) in blocks.iter().zip(v.chunks_exact(3)).zip(out.chunks_exact_mut(3)) {
        y[0] = b[0] * x[0] + b[1] * x[1] + b[2] * x[2];
        y[1] = b[1] * x[0] + b[3] * x[1] + b[4] * x[2];
        y[2] = b[2] * x[0] + b[4] * x[1] + b[5] * x[2];
    }
}

/// Vectors at least this long are processed in parallel, in fixed chunks of [`VEC_CHUNK`]
/// whose partial dot products are added in chunk order (the same bits at any thread count).
/// Below it one chunk, sequentially: rayon's overhead exceeded the work (N ≲ 20 000).
const PAR_MIN_LEN: usize = 65_536;
const VEC_CHUNK: usize = 16_384;

fn dot_seq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// a·b, in the fixed chunk order described at [`PAR_MIN_LEN`].
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    if a.len() < PAR_MIN_LEN {
        return dot_seq(a, b);
    }
    let parts: Vec<f64> = a
        .par_chunks(VEC_CHUNK)
        .zip(b.par_chunks(VEC_CHUNK))
        .map(|(x, y)| dot_seq(x, y))
        .collect();
    parts.iter().sum()
}

fn axpy_then_dot_seq(q: &mut [f64], a: f64, x: &[f64], next: Option<&[f64]>) -> f64 {
    match next {
        Some(n) => q.iter_mut().zip(x).zip(n).fold(-0.0, |acc, ((qk, xk), nk)| {
            *qk += a * xk;
            acc + nk * *qk
        }),
        None => {
            for (qk, xk) in q.iter_mut().zip(x) {
                *qk += a * xk;
            }
            0.0
        }
    }
}

/// q += a·x, then (in the same pass over memory) dot(next, q) if `next` is given, else 0.
/// The dot is summed in the order of [`dot`], so it is bit-identical to a separate one.
fn axpy_then_dot(q: &mut [f64], a: f64, x: &[f64], next: Option<&[f64]>) -> f64 {
    if q.len() < PAR_MIN_LEN {
        return axpy_then_dot_seq(q, a, x, next);
    }
    let parts: Vec<f64> = match next {
        Some(n) => q
            .par_chunks_mut(VEC_CHUNK)
            .zip(x.par_chunks(VEC_CHUNK))
            .zip(n.par_chunks(VEC_CHUNK))
            .map(|((qc, xc), nc)| axpy_then_dot_seq(qc, a, xc, Some(nc)))
            .collect(),
        None => q
            .par_chunks_mut(VEC_CHUNK)
            .zip(x.par_chunks(VEC_CHUNK))
            .map(|(qc, xc)| axpy_then_dot_seq(qc, a, xc, None))
            .collect(),
    };
    parts.iter().sum()
}

fn max_disp(d: &[[f64; 3]]) -> f64 {
    d.iter()
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .fold(0.0, f64::max)
        .sqrt()
}

/// Minimise with the chosen method.
pub fn minimise(sys: &mut System, method: Minimiser, o: &MinOptions) -> MinResult {
    match method {
        Minimiser::Lbfgs => lbfgs(sys, o),
        Minimiser::Fire => fire(sys, o),
        Minimiser::NewtonCg => super::newton_cg::hybrid(sys, o, &mut super::newton_cg::CgStats::default()),
    }
}

/// L-BFGS with a backtracking (Armijo) line search tolerant of energy roundoff, and a cap on
/// the largest per-bubble displacement.
pub fn lbfgs(sys: &mut System, o: &MinOptions) -> MinResult {
    let n = sys.pos.len();
    sys.want_blocks = o.precondition;
    let mut g = vec![[0.0; 3]; n];
    let mut gn = vec![[0.0; 3]; n];
    let mut py = vec![0.0; 3 * n];
    let mut d = vec![[0.0; 3]; n];
    let mut x0 = vec![[0.0; 3]; n];
    let mut ev = sys.evaluate(&mut g);
    let m = o.memory.max(1);
    let mut s_hist: Vec<Vec<f64>> = Vec::with_capacity(m);
    let mut y_hist: Vec<Vec<f64>> = Vec::with_capacity(m);
    let mut rho: Vec<f64> = Vec::with_capacity(m);
    let mut alpha_buf = vec![0.0; m];
    let mut it = 0;
    while it < o.max_iter {
        if converged(&ev, o) {
            return MinResult {
                iterations: it,
                converged: true,
                stalled: false,
                last: ev,
            };
        }
        it += 1;
        // Two-loop recursion: d = −H g.
        {
            let q = d.as_flattened_mut();
            let gf = g.as_flattened();
            for (qk, gk) in q.iter_mut().zip(gf) {
                *qk = -gk;
            }
            let k = s_hist.len();
            let mut sq = if k > 0 { dot(&s_hist[k - 1], q) } else { 0.0 };
            for h in (0..k).rev() {
                let a = rho[h] * sq;
                alpha_buf[h] = a;
                sq = axpy_then_dot(q, -a, &y_hist[h], h.checked_sub(1).map(|p| &s_hist[p][..]));
            }
            if o.precondition {
                let gamma = if k > 0 {
                    let y = &y_hist[k - 1];
                    apply_blocks(&sys.blocks, y, &mut py);
                    dot(&s_hist[k - 1], y) / dot(y, &py)
                } else {
                    1.0
                };
                apply_blocks(&sys.blocks, q, &mut py);
                for (qk, pk) in q.iter_mut().zip(&py) {
                    *qk = gamma * pk;
                }
            } else {
                let gamma = if k > 0 {
                    let y = &y_hist[k - 1];
                    dot(&s_hist[k - 1], y) / dot(y, y)
                } else {
                    let gm = ev.max_net_force.max(1e-300);
                    (0.01 / gm).min(1.0)
                };
                for qk in q.iter_mut() {
                    *qk *= gamma;
                }
            }
            let mut yq = if k > 0 { dot(&y_hist[0], q) } else { 0.0 };
            for h in 0..k {
                let b = rho[h] * yq;
                let next = y_hist.get(h + 1).map(|v| &v[..]);
                yq = axpy_then_dot(q, alpha_buf[h] - b, &s_hist[h], next);
            }
        }
        let mut gd = dot(g.as_flattened(), d.as_flattened());
        if gd >= 0.0 {
            s_hist.clear();
            y_hist.clear();
            rho.clear();
            let gm = ev.max_net_force.max(1e-300);
            let gamma = (0.01 / gm).min(1.0);
            for (dk, gk) in d.as_flattened_mut().iter_mut().zip(g.as_flattened()) {
                *dk = -gamma * gk;
            }
            gd = dot(g.as_flattened(), d.as_flattened());
        }
        let dm = max_disp(&d);
        let mut alpha = if dm > o.max_step { o.max_step / dm } else { 1.0 };
        x0.clone_from(&sys.pos);
        let e0 = ev.energy;
        let noise = 1e-13 * e0.abs() + 1e-300;
        let mut accepted = None;
        for _ in 0..40 {
            for ((x, a), dv) in sys.pos.iter_mut().zip(&x0).zip(&d) {
                for k in 0..3 {
                    x[k] = a[k] + alpha * dv[k];
                }
            }
            let e1 = sys.evaluate(&mut gn);
            if e1.energy <= e0 + 1e-4 * alpha * gd + noise {
                accepted = Some(e1);
                break;
            }
            // Quadratic interpolation, safeguarded.
            let denom = 2.0 * (e1.energy - e0 - gd * alpha);
            let a_new = if denom > 0.0 {
                -gd * alpha * alpha / denom
            } else {
                0.5 * alpha
            };
            alpha = a_new.clamp(0.1 * alpha, 0.5 * alpha);
        }
        match accepted {
            Some(e1) => {
                // Curvature pair.
                let mut s = Vec::new();
                let mut y = Vec::new();
                if s_hist.len() == m {
                    s = s_hist.remove(0);
                    y = y_hist.remove(0);
                    rho.remove(0);
                }
                s.clear();
                y.clear();
                s.extend(
                    sys.pos
                        .as_flattened()
                        .iter()
                        .zip(x0.as_flattened())
                        .map(|(a, b)| a - b),
                );
                y.extend(gn.as_flattened().iter().zip(g.as_flattened()).map(|(a, b)| a - b));
                let sy = dot(&s, &y);
                if sy > 1e-16 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() && sy > 0.0 {
                    rho.push(1.0 / sy);
                    s_hist.push(s);
                    y_hist.push(y);
                }
                std::mem::swap(&mut g, &mut gn);
                ev = e1;
            }
            None => {
                sys.pos.clone_from(&x0);
                if s_hist.is_empty() {
                    let last = sys.evaluate(&mut g);
                    return MinResult {
                        iterations: it,
                        converged: converged(&last, o),
                        stalled: true,
                        last,
                    };
                }
                s_hist.clear();
                y_hist.clear();
                rho.clear();
                ev = sys.evaluate(&mut g);
            }
        }
    }
    MinResult {
        iterations: it,
        converged: converged(&ev, o),
        stalled: false,
        last: ev,
    }
}

/// FIRE 2.0 (Guénolé et al. 2020), unit masses, semi-implicit Euler, displacement cap.
pub fn fire(sys: &mut System, o: &MinOptions) -> MinResult {
    let n = sys.pos.len();
    let mut g = vec![[0.0; 3]; n];
    let mut v = vec![[0.0; 3]; n];
    let (dt_max, dt_min): (f64, f64) = (1.0, 0.02);
    let mut dt: f64 = 0.1;
    let (n_delay, f_inc, f_dec, a0, f_a): (usize, f64, f64, f64, f64) = (5, 1.1, 0.5, 0.25, 0.99);
    let mut a = a0;
    let mut n_pos = 0usize;
    let mut ev = sys.evaluate(&mut g);
    for it in 0..o.max_iter {
        if converged(&ev, o) {
            return MinResult {
                iterations: it,
                converged: true,
                stalled: false,
                last: ev,
            };
        }
        let gf = g.as_flattened();
        let vf = v.as_flattened_mut();
        let p = -dot(gf, vf);
        if p > 0.0 {
            n_pos += 1;
            if n_pos > n_delay {
                dt = (dt * f_inc).min(dt_max);
                a *= f_a;
            }
        } else {
            n_pos = 0;
            if it > 0 {
                dt = (dt * f_dec).max(dt_min);
                a = a0;
            }
            for (x, vk) in sys.pos.as_flattened_mut().iter_mut().zip(vf.iter()) {
                *x -= 0.5 * dt * vk;
            }
            vf.iter_mut().for_each(|x| *x = 0.0);
        }
        // v ← v + dt F; mix; x ← x + dt v.
        for (vk, gk) in vf.iter_mut().zip(gf) {
            *vk -= dt * gk;
        }
        let vn = dot(vf, vf).sqrt();
        let fnorm = dot(gf, gf).sqrt();
        if p > 0.0 && fnorm > 0.0 {
            for (vk, gk) in vf.iter_mut().zip(gf) {
                *vk = (1.0 - a) * *vk - a * vn * gk / fnorm;
            }
        }
        let dm = max_disp(&v) * dt;
        let scale = if dm > o.max_step { o.max_step / dm } else { 1.0 };
        for (x, vk) in sys.pos.iter_mut().zip(&v) {
            for k in 0..3 {
                x[k] += scale * dt * vk[k];
            }
        }
        ev = sys.evaluate(&mut g);
    }
    MinResult {
        iterations: o.max_iter,
        converged: converged(&ev, o),
        stalled: false,
        last: ev,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The long-vector path (N ≳ 22 000 bubbles) gives the same bits on 1 and 2 threads, and
    /// the fused axpy + dot equals a separate dot.
    #[test]
    fn long_vector_products_do_not_depend_on_threads() {
        let n = 3 * PAR_MIN_LEN + 123;
        let a: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
        let b: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.11).cos()).collect();
        let c: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut q = a.clone();
                    let fused = axpy_then_dot(&mut q, 0.25, &b, Some(&c));
                    (dot(&a, &b), fused, dot(&c, &q), q)
                })
        };
        let (d1, f1, s1, q1) = run(1);
        let (d2, f2, s2, q2) = run(2);
        assert_eq!(d1.to_bits(), d2.to_bits());
        assert_eq!(f1.to_bits(), f2.to_bits());
        assert_eq!(f1.to_bits(), s1.to_bits());
        assert_eq!(s1.to_bits(), s2.to_bits());
        assert_eq!(q1, q2);
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((d1 - plain).abs() <= 1e-12 * plain.abs().max(1.0));
    }
}
