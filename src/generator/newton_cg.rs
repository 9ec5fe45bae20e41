//! Truncated Newton (line-search Newton–CG) on the sparse Hessian of the pair energy.
//!
//! Why: the relaxations of a packing far above jamming are dominated by slow collective modes;
//! L-BFGS needs one full force evaluation (Verlet list, Lambert W) per step and thousands of
//! steps, while a CG iteration on the assembled Hessian costs one sparse product over the
//! contacts only (no list, no Lambert W), tens of times cheaper. Near equilibrium Newton also
//! converges superlinearly to the tight tolerances the final state needs.
//!
//! Per contact (n = unit vector from i to the image of j, r the distance, F the force,
//! k = dF/dδ) the 3×3 block is K = k n nᵀ − (F/r)(I − n nᵀ); H_ii = H_jj = K, H_ij = −K.
//! The tangential term makes H indefinite away from equilibrium: CG stops at negative
//! curvature (Nocedal & Wright, Algorithm 7.1) and the line search does the rest.
//!
//! Everything is summed in a fixed order, so results do not depend on the thread count.

use super::minimise::{apply_blocks, dot, line_search, MinOptions, MinResult, System};

/// CG products per Newton step at most (hitting it is counted in [`CgStats::capped`]).
const MAX_CG: usize = 2000;

/// Levenberg–Marquardt shift, as a fraction of the mean contact stiffness.
const LM_SHIFT: f64 = 0.05;

/// One contact's Hessian block (symmetric: xx, xy, xz, yy, yz, zz) between bubbles i and j.
#[derive(Debug, Clone, Copy)]
struct Block {
    i: u32,
    j: u32,
    k: [f64; 6],
}

/// The sparse Hessian: contact blocks (scaled units).
pub struct Hessian {
    blocks: Vec<Block>,
    /// Levenberg–Marquardt shift λ: the product is (H + λI)v.
    pub shift: f64,
    /// Mean normal stiffness k over the contacts.
    pub mean_stiffness: f64,
}

impl Hessian {
    /// Assemble from the last evaluation of `sys` (call right after [`System::evaluate`] with
    /// `want_blocks` set: only then does it keep the contact stiffnesses).
    pub fn assemble(sys: &System) -> Hessian {
        debug_assert!(
            sys.want_blocks,
            "Hessian::assemble needs an evaluation with want_blocks"
        );
        let mut blocks = Vec::new();
        let mut ksum = 0.0;
        // The overlapping pairs of the last evaluation, in list order (the ranges in order).
        let m = sys.pairs.len();
        let parts = sys.near.len();
        for (k, near) in sys.near.iter().enumerate() {
            let ps = &sys.pairs[k * m / parts..(k + 1) * m / parts];
            for q in near {
                let p = &ps[q.pair as usize];
                if q.f <= 0.0 || p.i == p.j {
                    continue;
                }
                let (d, r, s) = (q.d, q.dist, q);
                if r <= 0.0 {
                    continue;
                }
                let n = [d[0] / r, d[1] / r, d[2] / r];
                let t = s.f / r;
                let c = s.k + t;
                ksum += s.k;
                blocks.push(Block {
                    i: p.i,
                    j: p.j,
                    k: [
                        c * n[0] * n[0] - t,
                        c * n[0] * n[1],
                        c * n[0] * n[2],
                        c * n[1] * n[1] - t,
                        c * n[1] * n[2],
                        c * n[2] * n[2] - t,
                    ],
                });
            }
        }
        let mean_stiffness = if blocks.is_empty() {
            1.0
        } else {
            ksum / blocks.len() as f64
        };
        Hessian {
            blocks,
            shift: 0.0,
            mean_stiffness,
        }
    }

    /// y = H v (v, y flattened 3N).
    pub fn apply(&self, v: &[f64], y: &mut [f64]) {
        let l = self.shift;
        for (yk, vk) in y.iter_mut().zip(v) {
            *yk = l * vk;
        }
        for b in &self.blocks {
            let (i, j) = (3 * b.i as usize, 3 * b.j as usize);
            let u = [v[j] - v[i], v[j + 1] - v[i + 1], v[j + 2] - v[i + 2]];
            let k = &b.k;
            let w = [
                k[0] * u[0] + k[1] * u[1] + k[2] * u[2],
                k[1] * u[0] + k[3] * u[1] + k[4] * u[2],
                k[2] * u[0] + k[4] * u[1] + k[5] * u[2],
            ];
            for c in 0..3 {
                y[j + c] += w[c];
                y[i + c] -= w[c];
            }
        }
    }

    /// Number of contact blocks.
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }
}

/// Inner CG statistics.
#[derive(Debug, Clone, Copy, Default)]
pub struct CgStats {
    pub products: usize,
    pub negative_curvature: usize,
    pub capped: usize,
}

/// Preconditioned CG on H p = −g, stopped at ‖r‖ ≤ eta‖g‖, at negative curvature or after
/// `max_cg` products (Nocedal & Wright Alg. 7.1). Returns the step.
fn truncated_cg(
    h: &Hessian,
    pre: &[[f64; 6]],
    g: &[f64],
    eta: f64,
    max_cg: usize,
    stats: &mut CgStats,
) -> Vec<f64> {
    let m = g.len();
    let mut z = vec![0.0; m];
    let mut r = g.to_vec();
    let mut y = vec![0.0; m];
    apply_blocks(pre, &r, &mut y);
    let mut d: Vec<f64> = y.iter().map(|v| -v).collect();
    let mut hd = vec![0.0; m];
    let mut ry = dot(&r, &y);
    let tol = eta * dot(g, g).sqrt();
    for it in 0..max_cg {
        h.apply(&d, &mut hd);
        stats.products += 1;
        let dhd = dot(&d, &hd);
        if dhd <= 1e-14 * dot(&d, &d) {
            stats.negative_curvature += 1;
            if it == 0 {
                return d;
            }
            return z;
        }
        let alpha = ry / dhd;
        for k in 0..m {
            z[k] += alpha * d[k];
            r[k] += alpha * hd[k];
        }
        if dot(&r, &r).sqrt() <= tol {
            return z;
        }
        apply_blocks(pre, &r, &mut y);
        let ry_new = dot(&r, &y);
        let beta = ry_new / ry;
        ry = ry_new;
        for k in 0..m {
            d[k] = -y[k] + beta * d[k];
        }
    }
    stats.capped += 1;
    z
}

/// Newton–CG with an Armijo backtracking line search and the per-bubble step cap of `o`.
pub fn newton_cg(sys: &mut System, o: &MinOptions, stats: &mut CgStats) -> MinResult {
    let n = sys.pos.len();
    sys.want_blocks = true;
    let mut g = vec![[0.0; 3]; n];
    let mut gn = vec![[0.0; 3]; n];
    let mut x0 = vec![[0.0; 3]; n];
    let mut ev = sys.evaluate(&mut g);
    let mut it = 0;
    while it < o.max_iter {
        if ev.max_net_force <= o.abs_tol || (ev.contacts > 0 && ev.max_net_force <= o.rel_tol * ev.mean_force)
        {
            return MinResult {
                iterations: it,
                converged: true,
                stalled: false,
                last: ev,
            };
        }
        it += 1;
        let mut h = Hessian::assemble(sys);
        let rel = if ev.mean_force > 0.0 {
            ev.max_net_force / ev.mean_force
        } else {
            1.0
        };
        // A small Levenberg–Marquardt shift away from equilibrium (measured: 0.05 k̄ cut the
        // Newton iterations of a tight relaxation by ~20 % against none; it vanishes with
        // the unbalanced force, so the final steps are pure Newton).
        h.shift = LM_SHIFT * h.mean_stiffness * rel.min(1.0);
        let eta = rel.sqrt().clamp(1e-3, 0.5);
        let step = truncated_cg(&h, &sys.blocks, g.as_flattened(), eta, MAX_CG, stats);
        let mut step = step;
        let mut gd = dot(g.as_flattened(), &step);
        if gd >= 0.0 {
            // Not a descent direction (roundoff at negative curvature): steepest descent.
            for (sk, gk) in step.iter_mut().zip(g.as_flattened()) {
                *sk = -gk;
            }
            gd = dot(g.as_flattened(), &step);
        }
        let accepted = line_search(sys, &mut x0, &step, gd, ev.energy, o.max_step, &mut gn);
        match accepted {
            Some(e1) => {
                std::mem::swap(&mut g, &mut gn);
                ev = e1;
            }
            None => {
                sys.pos.clone_from(&x0);
                let last = sys.evaluate(&mut g);
                return MinResult {
                    iterations: it,
                    converged: false,
                    stalled: true,
                    last,
                };
            }
        }
    }
    MinResult {
        iterations: it,
        converged: false,
        stalled: false,
        last: ev,
    }
}

/// Unbalanced-force ratio below which a tight relaxation hands over from L-BFGS to Newton–CG.
///
/// Measured (N = 4 000, seeds 1–3, a 2 % compression of a loosely relaxed packing): handing
/// over at 1e-2 left Newton 30–410 steps through saddles of a packing still rearranging; at
/// 1e-3 Newton finishes in 2–6 steps (~250 CG products) from any start.
pub const NEWTON_SWITCH: f64 = 1e-3;

/// Newton steps before falling back to L-BFGS for the rest of the iteration budget.
pub const NEWTON_MAX_STEPS: usize = 60;

/// L-BFGS until the unbalanced force is below [`NEWTON_SWITCH`], then Newton–CG to the
/// tolerance of `o`, then (should Newton stall or exceed [`NEWTON_MAX_STEPS`]) L-BFGS again.
/// Iterations are summed over the phases and bounded by `o.max_iter` in total.
pub fn hybrid(sys: &mut System, o: &MinOptions, stats: &mut CgStats) -> MinResult {
    let mut used = 0;
    if o.rel_tol < NEWTON_SWITCH {
        let o1 = MinOptions {
            rel_tol: NEWTON_SWITCH,
            ..*o
        };
        let r = super::local::lbfgs_local(sys, &o1, &mut super::local::LocalStats::default());
        used += r.iterations;
        if !r.converged && r.iterations >= o.max_iter {
            return r;
        }
    }
    let o2 = MinOptions {
        max_iter: NEWTON_MAX_STEPS.min(o.max_iter.saturating_sub(used)),
        ..*o
    };
    let r = newton_cg(sys, &o2, stats);
    used += r.iterations;
    if r.converged {
        return MinResult {
            iterations: used,
            ..r
        };
    }
    let o3 = MinOptions {
        max_iter: o.max_iter.saturating_sub(used),
        ..*o
    };
    let r = super::minimise::lbfgs(sys, &o3);
    MinResult {
        iterations: used + r.iterations,
        ..r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactSolver;
    use rand::{Rng, SeedableRng};

    use crate::generator::tests::packed;

    /// Cost of one list rebuild and one evaluation (min over repetitions, robust to a shared
    /// machine): `EVAL_N=100000 cargo test --release --lib eval_and_rebuild_cost -- --ignored
    /// --nocapture`. Radii ~ the paper's recipe (normal, σ/μ = 0.3, truncated to 0.1–1.9).
    #[test]
    #[ignore]
    fn eval_and_rebuild_cost() {
        let n: usize = std::env::var("EVAL_N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(20_000);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let radii: Vec<f64> = (0..n)
            .map(|_| {
                let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
                let z = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
                (1.0 + 0.3 * z).clamp(0.1, 1.9)
            })
            .collect();
        let vsum: f64 = radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .sum();
        let edge = (vsum / 0.82).cbrt();
        let pos: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                [
                    rng.random_range(0.0..edge),
                    rng.random_range(0.0..edge),
                    rng.random_range(0.0..edge),
                ]
            })
            .collect();
        let order = super::super::order::z_order(&pos, edge);
        let pos = super::super::order::permute(&pos, &order);
        let radii = super::super::order::permute(&radii, &order);
        let mut sys = System::new(pos, radii, edge, ContactSolver::ClosedForm);
        let mut g = vec![[0.0; 3]; n];
        let time = |f: &mut dyn FnMut()| {
            (0..15)
                .map(|_| {
                    let t = std::time::Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let rb = time(&mut || sys.rebuild());
        let (pp, rr) = (sys.pos.clone(), sys.radii.clone());
        let grid = time(&mut || {
            crate::contact::cells::periodic_pairs_parts(&pp, &rr, [edge; 3], 0.5);
        });
        println!("grid scan alone {:.2} ms", grid * 1e3);
        sys.want_blocks = false;
        let ev = time(&mut || {
            sys.evaluate(&mut g);
        });
        sys.want_blocks = true;
        let evb = time(&mut || {
            sys.evaluate(&mut g);
        });
        println!(
            "N {n}: pairs {} ({:.1}/bubble), rebuild {:.2} ms, evaluate {:.2} ms, with blocks {:.2} ms",
            sys.pairs.len(),
            sys.pairs.len() as f64 / n as f64,
            rb * 1e3,
            ev * 1e3,
            evb * 1e3
        );
    }

    #[test]
    fn hessian_product_matches_finite_differences_of_the_gradient() {
        let mut sys = packed(40, 3);
        sys.want_blocks = true;
        let n = sys.pos.len();
        let mut g = vec![[0.0; 3]; n];
        sys.evaluate(&mut g);
        let h = Hessian::assemble(&sys);
        assert!(h.len() > 40, "too few contacts: {}", h.len());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let v: Vec<f64> = (0..3 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut hv = vec![0.0; 3 * n];
        h.apply(&v, &mut hv);
        // Central difference of the gradient along v; no contact opens or closes for eps.
        let eps = 1e-6;
        let x0 = sys.pos.clone();
        let mut gp = vec![[0.0; 3]; n];
        let mut gm = vec![[0.0; 3]; n];
        for (s, out) in [(1.0, &mut gp), (-1.0, &mut gm)] {
            for (k, p) in sys.pos.iter_mut().enumerate() {
                for c in 0..3 {
                    p[c] = x0[k][c] + s * eps * v[3 * k + c];
                }
            }
            sys.evaluate(out);
        }
        let fd: Vec<f64> = gp
            .as_flattened()
            .iter()
            .zip(gm.as_flattened())
            .map(|(a, b)| (a - b) / (2.0 * eps))
            .collect();
        let scale = fd.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let err = fd.iter().zip(&hv).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(
            err <= 1e-6 * scale,
            "H v differs from the finite difference: {err:e} of {scale:e}"
        );
    }

    #[test]
    fn hybrid_reaches_a_tight_equilibrium_and_lbfgs_agrees() {
        let o = MinOptions {
            rel_tol: 1e-9,
            abs_tol: 1e-14,
            max_iter: 20_000,
            ..MinOptions::default()
        };
        let mut a = packed(60, 5);
        let mut st = CgStats::default();
        let r = hybrid(&mut a, &o, &mut st);
        assert!(r.converged, "{r:?}");
        assert!(r.last.unbalanced() <= 1e-9, "{}", r.last.unbalanced());
        assert!(st.products > 0, "Newton never ran");
        // Newton's last steps start at 1e-3 and must end well within the bound.
        assert!(r.iterations < 20_000);
        // Restarting L-BFGS from the Newton minimum stays there (a true minimum, not a
        // saddle where the forces vanish).
        let x = a.pos.clone();
        let r2 = super::super::minimise::lbfgs(&mut a, &o);
        assert!(r2.converged);
        let moved = a
            .pos
            .iter()
            .zip(&x)
            .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        assert!(moved < 1e-6, "L-BFGS left the Newton minimum by {moved}");
    }

    #[test]
    fn hybrid_respects_its_iteration_bound() {
        let o = MinOptions {
            rel_tol: 1e-12,
            abs_tol: 0.0,
            max_iter: 5,
            ..MinOptions::default()
        };
        let mut a = packed(60, 7);
        let r = hybrid(&mut a, &o, &mut CgStats::default());
        assert!(!r.converged);
        assert!(r.iterations <= 5, "{}", r.iterations);
    }
}
