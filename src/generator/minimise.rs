//! Quasi-static equilibrium at a fixed periodic box: minimise Σ U(δ_ij) over the centres of a
//! [`System`] (scaled units) with L-BFGS or FIRE 2.0 ([`super::newton_cg`] has Newton–CG).
//!
//! Long vectors are processed in fixed chunks whose partial sums are added in order, so
//! results are bit-identical for any number of threads.

pub use super::system::{Eval, Potential, System};
use rayon::prelude::*;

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
    /// L-BFGS in local rounds once few bubbles are unbalanced ([`super::local`]).
    pub local: bool,
}

impl Default for MinOptions {
    fn default() -> Self {
        Self {
            rel_tol: 1e-3,
            abs_tol: 1e-12,
            max_iter: 100_000,
            max_step: 0.1,
            memory: MEMORY,
            precondition: true,
            local: false,
        }
    }
}

/// L-BFGS memory of the compression's relaxations below [`LARGE_SCENE_BUBBLES`] bubbles.
pub const MEMORY: usize = 10;
/// L-BFGS memory from [`LARGE_SCENE_BUBBLES`] bubbles on. Why: there the rearrangement's
/// iteration count hardly depends on the memory (N = 20 000, seeds 1–6, one thread, whole
/// runs: 20 621 / 20 868 / 21 217 iterations in all with memory 10 / 5 / 3), while the
/// two-loop recursion's 4m passes over the 3N coordinates are ~20 % of an iteration at
/// memory 10; the runs took 222 / 180 / 164 s. At N = 4 000 (seeds 1–6) memory 5 and 10
/// took the same time (16.7 s in all), so smaller scenes keep [`MEMORY`] and their outputs.
pub const LARGE_SCENE_MEMORY: usize = 3;
/// Scenes of at least this many bubbles relax with [`LARGE_SCENE_MEMORY`] (the local rounds'
/// threshold, [`super::local::LOCAL_MIN_BUBBLES`]).
pub const LARGE_SCENE_BUBBLES: usize = super::local::LOCAL_MIN_BUBBLES;

/// The L-BFGS memory for a scene of `n` bubbles ([`MEMORY`], [`LARGE_SCENE_MEMORY`]).
pub fn memory_for(n: usize) -> usize {
    if n >= LARGE_SCENE_BUBBLES {
        LARGE_SCENE_MEMORY
    } else {
        MEMORY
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

pub(super) fn converged(e: &Eval, o: &MinOptions) -> bool {
    e.max_net_force <= o.abs_tol || (e.contacts > 0 && e.max_net_force <= o.rel_tol * e.mean_force)
}

fn apply_blocks_seq(blocks: &[[f64; 6]], v: &[f64], out: &mut [f64]) {
    for ((b, x), y) in blocks.iter().zip(v.chunks_exact(3)).zip(out.chunks_exact_mut(3)) {
        y[0] = b[0] * x[0] + b[1] * x[1] + b[2] * x[2];
        y[1] = b[1] * x[0] + b[3] * x[1] + b[4] * x[2];
        y[2] = b[2] * x[0] + b[4] * x[1] + b[5] * x[2];
    }
}

/// out = B v for per-bubble symmetric 3×3 blocks B (xx, xy, xz, yy, yz, zz); per-bubble
/// results, so the parallel chunks give the same bits as one sequential pass.
pub(super) fn apply_blocks(blocks: &[[f64; 6]], v: &[f64], out: &mut [f64]) {
    if v.len() < PAR_MIN_LEN {
        return apply_blocks_seq(blocks, v, out);
    }
    let c = VEC_CHUNK / 3 * 3;
    blocks
        .par_chunks(c / 3)
        .zip(v.par_chunks(c))
        .zip(out.par_chunks_mut(c))
        .for_each(|((b, x), y)| apply_blocks_seq(b, x, y));
}

/// out[k] = f(a[k], b[k]) elementwise, in parallel chunks for long vectors.
pub(super) fn zip_map(out: &mut [f64], a: &[f64], b: &[f64], f: impl Fn(f64, f64) -> f64 + Sync) {
    let seq = |o: &mut [f64], x: &[f64], y: &[f64]| {
        for ((ok, xk), yk) in o.iter_mut().zip(x).zip(y) {
            *ok = f(*xk, *yk);
        }
    };
    if out.len() < PAR_MIN_LEN {
        return seq(out, a, b);
    }
    out.par_chunks_mut(VEC_CHUNK)
        .zip(a.par_chunks(VEC_CHUNK))
        .zip(b.par_chunks(VEC_CHUNK))
        .for_each(|((o, x), y)| seq(o, x, y));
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

/// q[k] ← f(q[k], x[k]) (x[k] = 0 without `x`), then, in the same pass over memory,
/// dot(next, q) if `next` is given, else 0. The dot is summed in the order of [`dot`]
/// (chunk by chunk, from −0), so it is bit-identical to a separate one.
fn map_then_dot(
    q: &mut [f64],
    x: Option<&[f64]>,
    next: Option<&[f64]>,
    f: impl Fn(f64, f64) -> f64 + Sync,
) -> f64 {
    let seq = |q: &mut [f64], x: Option<&[f64]>, next: Option<&[f64]>| -> f64 {
        let mut acc = -0.0;
        for k in 0..q.len() {
            let v = f(q[k], x.map_or(0.0, |x| x[k]));
            q[k] = v;
            if let Some(n) = next {
                acc += n[k] * v;
            }
        }
        if next.is_some() {
            acc
        } else {
            0.0
        }
    };
    if q.len() < PAR_MIN_LEN {
        return seq(q, x, next);
    }
    let parts: Vec<f64> = q
        .par_chunks_mut(VEC_CHUNK)
        .enumerate()
        .map(|(c, qc)| {
            let r = c * VEC_CHUNK..c * VEC_CHUNK + qc.len();
            seq(qc, x.map(|x| &x[r.clone()]), next.map(|n| &n[r.clone()]))
        })
        .collect();
    parts.iter().sum()
}

/// q += a·x, then dot(next, q) if `next` is given, else 0 ([`map_then_dot`]).
fn axpy_then_dot(q: &mut [f64], a: f64, x: &[f64], next: Option<&[f64]>) -> f64 {
    map_then_dot(q, Some(x), next, |qk, xk| qk + a * xk)
}

/// q = −g, then dot(s, q) if `s` is given, else 0 ([`map_then_dot`]).
fn neg_then_dot(q: &mut [f64], g: &[f64], s: Option<&[f64]>) -> f64 {
    map_then_dot(q, Some(g), s, |_, gk| -gk)
}

/// q ← c·q, then dot(y, q) if `y` is given, else 0 ([`map_then_dot`]).
fn scale_then_dot(q: &mut [f64], c: f64, y: Option<&[f64]>) -> f64 {
    map_then_dot(q, None, y, |qk, _| qk * c)
}

/// s = x − x0 and y = g − g0, with s·y, s·s and y·y from the same pass (each summed in the
/// order of [`dot`]: the same bits as separate passes).
fn curvature_pair(s: &mut [f64], y: &mut [f64], x: &[f64], x0: &[f64], g: &[f64], g0: &[f64]) -> [f64; 3] {
    let seq = |s: &mut [f64], y: &mut [f64], x: &[f64], x0: &[f64], g: &[f64], g0: &[f64]| {
        let mut acc = [-0.0f64; 3];
        for k in 0..s.len() {
            let sk = x[k] - x0[k];
            let yk = g[k] - g0[k];
            s[k] = sk;
            y[k] = yk;
            acc[0] += sk * yk;
            acc[1] += sk * sk;
            acc[2] += yk * yk;
        }
        acc
    };
    if s.len() < PAR_MIN_LEN {
        return seq(s, y, x, x0, g, g0);
    }
    let parts: Vec<[f64; 3]> = s
        .par_chunks_mut(VEC_CHUNK)
        .zip(y.par_chunks_mut(VEC_CHUNK))
        .zip(x.par_chunks(VEC_CHUNK))
        .zip(x0.par_chunks(VEC_CHUNK))
        .zip(g.par_chunks(VEC_CHUNK).zip(g0.par_chunks(VEC_CHUNK)))
        .map(|((((sc, yc), xc), x0c), (gc, g0c))| seq(sc, yc, xc, x0c, gc, g0c))
        .collect();
    let mut tot = [0.0f64; 3];
    for (c, t) in tot.iter_mut().enumerate() {
        *t = parts.iter().map(|p| p[c]).sum();
    }
    tot
}

fn max_disp(d: &[[f64; 3]]) -> f64 {
    d.iter()
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .fold(0.0, f64::max)
        .sqrt()
}

/// Armijo backtracking along `d` (flattened 3N) from the current centres, which are saved in
/// `x0`: the first step is capped so that no bubble moves more than `max_step`; a step is
/// accepted when the energy falls by 1e-4·α·(g·d), up to the energy's rounding (1e-13
/// relative); otherwise α shrinks by safeguarded quadratic interpolation, 40 times at most.
/// On success the centres are at the accepted point and its gradient is in `gn`; on failure
/// the centres are at the last trial (the caller restores `x0`).
pub(super) fn line_search(
    sys: &mut System,
    x0: &mut Vec<[f64; 3]>,
    d: &[f64],
    gd: f64,
    e0: f64,
    max_step: f64,
    gn: &mut [[f64; 3]],
) -> Option<Eval> {
    let dm = d
        .chunks_exact(3)
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .fold(0.0, f64::max)
        .sqrt();
    let mut alpha = if dm > max_step { max_step / dm } else { 1.0 };
    x0.clone_from(&sys.pos);
    let noise = 1e-13 * e0.abs() + 1e-300;
    for _ in 0..40 {
        zip_map(sys.pos.as_flattened_mut(), x0.as_flattened(), d, |a, dv| {
            a + alpha * dv
        });
        let e1 = sys.evaluate(gn);
        if e1.energy <= e0 + 1e-4 * alpha * gd + noise {
            return Some(e1);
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
    None
}

/// Minimise with the chosen method.
pub fn minimise(sys: &mut System, method: Minimiser, o: &MinOptions) -> MinResult {
    match method {
        Minimiser::Lbfgs => super::local::lbfgs_local(sys, o, &mut super::local::LocalStats::default()),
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
    // s·y and y·y of the newest curvature pair (γ of the unpreconditioned recursion).
    let mut sy_yy = (0.0, 1.0);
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
        // Two-loop recursion: d = −H g. Dot products come out of the passes that precede
        // them (the same bits as separate passes: see the helpers), and g·d out of the last.
        let mut gd_fused = None;
        {
            let q = d.as_flattened_mut();
            let gf = g.as_flattened();
            let k = s_hist.len();
            let mut sq = neg_then_dot(q, gf, k.checked_sub(1).map(|p| &s_hist[p][..]));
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
                zip_map(q, &py, &py, |pk, _| gamma * pk);
            }
            let mut yq = if o.precondition {
                if k > 0 {
                    dot(&y_hist[0], q)
                } else {
                    0.0
                }
            } else {
                // γ = s·y / y·y of the newest pair, both kept from its pass.
                let gamma = if k > 0 {
                    sy_yy.0 / sy_yy.1
                } else {
                    let gm = ev.max_net_force.max(1e-300);
                    (0.01 / gm).min(1.0)
                };
                scale_then_dot(q, gamma, y_hist.first().map(|v| &v[..]))
            };
            for h in 0..k {
                let b = rho[h] * yq;
                let next = y_hist.get(h + 1).map(|v| &v[..]);
                if next.is_none() {
                    gd_fused = Some(axpy_then_dot(q, alpha_buf[h] - b, &s_hist[h], Some(gf)));
                } else {
                    yq = axpy_then_dot(q, alpha_buf[h] - b, &s_hist[h], next);
                }
            }
        }
        // dot(g, d) = Σ g_k d_k: the fused pass sums next·q in the same order.
        let mut gd = gd_fused.unwrap_or_else(|| dot(g.as_flattened(), d.as_flattened()));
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
        let accepted = line_search(sys, &mut x0, d.as_flattened(), gd, ev.energy, o.max_step, &mut gn);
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
                s.resize(3 * n, 0.0);
                y.resize(3 * n, 0.0);
                let [sy, ss, yy] = curvature_pair(
                    &mut s,
                    &mut y,
                    sys.pos.as_flattened(),
                    x0.as_flattened(),
                    gn.as_flattened(),
                    g.as_flattened(),
                );
                if sy > 1e-16 * ss.sqrt() * yy.sqrt() && sy > 0.0 {
                    rho.push(1.0 / sy);
                    s_hist.push(s);
                    y_hist.push(y);
                    sy_yy = (sy, yy);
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
            crate::generator::tests::with_threads(threads, || {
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
