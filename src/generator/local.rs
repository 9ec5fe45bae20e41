//! Local relaxation rounds: L-BFGS on the few regions that are still rearranging.
//!
//! Why: after the jump a packing relaxes through local rearrangements (avalanches). Measured
//! at N = 20 000 (seed 1, per-bubble net forces traced every 50 L-BFGS iterations): after the
//! first ~1 000 of the 4 900 iterations fewer than 10 % of the bubbles carry a net force
//! above the tolerance (mostly < 2 %), the median bubble moves 1e-4 R per iteration, and the
//! largest move is 100× that — yet every iteration evaluates all N bubbles. Here, once the
//! unbalanced bubbles are few, each round relaxes only them and their neighbourhood
//! ([`HOPS`] contact-list hops), with one more shell held fixed, in a sub-system of their
//! own; a full evaluation between rounds finds the next unbalanced set (the shell bubbles
//! the region pushed on among them). While the unbalanced set is large, rounds are
//! ordinary global L-BFGS runs of [`GLOBAL_CHUNK`] iterations: when more than
//! [`MAX_SEED_FRACTION`] of the bubbles are unbalanced, when the region would hold more than
//! [`MAX_REGION_FRACTION`] of them, or after a local round that stalled.
//!
//! Tried and dropped (N = 40 000, seed 1, one thread): a loose relaxation by domain sweeps
//! (2×2×2 cubic domains relaxed on their own with a fixed shell, twice, the second time
//! shifted by half a domain, then this on the whole system) took 131 s against 115 s: the
//! whole system still needed 2 362 iterations after the sweeps.
//!
//! The sub-systems are built in bubble order (the Morton order of the caller), every choice
//! depends only on the state: results are the same at any thread count.

use super::minimise::{converged, lbfgs, MinOptions, MinResult};
use super::system::System;

/// Below this many bubbles [`lbfgs_local`] is plain L-BFGS. Measured (whole process, A/B,
/// 3 runs each): N = 4 000 seeds 1–3 took 1.53 / 0.73 / 1.26 × the time of plain L-BFGS (a
/// round's full evaluation, region and sub-system list cost as much as the iterations it
/// saves), N = 20 000 seeds 1–3 0.41 / 0.82 / 0.62 ×.
pub const LOCAL_MIN_BUBBLES: usize = 10_000;
/// Above this fraction of unbalanced bubbles a round is a global L-BFGS run.
pub const MAX_SEED_FRACTION: f64 = 0.1;
/// Above this fraction of the bubbles in the region (free and frozen) a round is global:
/// a local round costs in proportion to its region.
pub const MAX_REGION_FRACTION: f64 = 0.5;
/// Iterations of a global round.
pub const GLOBAL_CHUNK: usize = 100;
/// Contact-list hops from an unbalanced bubble that are free to move.
pub const HOPS: usize = 3;
/// A bubble seeds a region when its net force exceeds this fraction of the tolerance.
pub const SEED_LEVEL: f64 = 0.5;
/// The sub-system is relaxed to this fraction of the tolerance (its shell then carries
/// less than a full tolerance of the region's push in the next round).
pub const LOCAL_TIGHTEN: f64 = 0.25;
/// Rounds at most (each either a bounded global run or a bounded local one).
pub const MAX_ROUNDS: usize = 10_000;

/// Statistics of [`lbfgs_local`].
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalStats {
    pub global_rounds: usize,
    pub local_rounds: usize,
    /// Σ over local rounds of (moving bubbles × iterations): the work of the local rounds
    /// in bubble-iterations.
    pub local_bubble_iterations: usize,
}

/// L-BFGS to the tolerance of `o` through global and local rounds. `iterations` counts the
/// global iterations plus the local ones weighted by their share of the bubbles (rounded up),
/// so that it stays a measure of work in full-system iterations.
///
/// Without `o.local`, or below [`LOCAL_MIN_BUBBLES`] bubbles, this is plain L-BFGS (the
/// same bits as before the rounds existed).
pub fn lbfgs_local(sys: &mut System, o: &MinOptions, stats: &mut LocalStats) -> MinResult {
    if !o.local || sys.pos.len() < LOCAL_MIN_BUBBLES {
        return lbfgs(sys, o);
    }
    rounds(sys, o, stats)
}

/// The rounds of [`lbfgs_local`], at any size.
fn rounds(sys: &mut System, o: &MinOptions, stats: &mut LocalStats) -> MinResult {
    let n = sys.pos.len();
    let mut g = vec![[0.0; 3]; n];
    let mut used = 0usize;
    let mut last = MinResult::default();
    // After a local round that stalled (no step lowered the region's energy), the next
    // round is global: a stalled region would otherwise be retried unchanged.
    let mut force_global = false;
    for _ in 0..MAX_ROUNDS {
        if used >= o.max_iter {
            break;
        }
        sys.want_blocks = o.precondition;
        let ev = sys.evaluate(&mut g);
        if converged(&ev, o) {
            return MinResult {
                iterations: used,
                converged: true,
                stalled: false,
                last: ev,
            };
        }
        // The force level `converged` tests against (with no contacts the mean force is 0).
        let target = o.abs_tol.max(o.rel_tol * ev.mean_force);
        let level = SEED_LEVEL * target;
        let seeds: Vec<usize> = (0..n)
            .filter(|&i| {
                let v = g[i];
                v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > level * level
            })
            .collect();
        let chosen = if force_global || seeds.len() as f64 > MAX_SEED_FRACTION * n as f64 || ev.contacts == 0
        {
            None
        } else {
            Some(region(sys, &seeds, n)).filter(|(m, _)| m.len() as f64 <= MAX_REGION_FRACTION * n as f64)
        };
        let Some((members, frozen)) = chosen else {
            let og = MinOptions {
                max_iter: GLOBAL_CHUNK.min(o.max_iter - used),
                ..*o
            };
            let r = lbfgs(sys, &og);
            used += r.iterations;
            stats.global_rounds += 1;
            force_global = false;
            if r.converged || r.stalled {
                return MinResult {
                    iterations: used,
                    ..r
                };
            }
            last = r;
            continue;
        };
        let moving = frozen.iter().filter(|f| !**f).count();
        let mut sub = System::with_frozen(
            members.iter().map(|&i| sys.pos[i]).collect(),
            members.iter().map(|&i| sys.radii[i]).collect(),
            sys.edge,
            sys.solver,
            frozen,
        );
        sub.potential = sys.potential;
        sub.skin = sys.skin;
        let ol = MinOptions {
            rel_tol: 0.0,
            abs_tol: LOCAL_TIGHTEN * target,
            max_iter: o.max_iter - used,
            ..*o
        };
        let r = lbfgs(&mut sub, &ol);
        stats.local_rounds += 1;
        stats.local_bubble_iterations += moving * r.iterations;
        used += (moving * r.iterations).div_ceil(n.max(1)).max(1);
        sys.evaluations += sub.evaluations;
        sys.rebuilds += sub.rebuilds;
        sys.refreshes += sub.refreshes;
        sys.refreshed_bubbles += sub.refreshed_bubbles;
        for (k, &i) in members.iter().enumerate() {
            sys.pos[i] = sub.pos[k];
        }
        force_global = r.stalled;
        last = r;
    }
    let ev = sys.evaluate(&mut g);
    MinResult {
        iterations: used,
        converged: converged(&ev, o),
        stalled: last.stalled,
        last: ev,
    }
}

/// The Verlet-list partners of every bubble as a compressed row list: the partners of
/// bubble i are `list[start[i]..start[i + 1]]` (both directions, list order; a bubble paired
/// with its own image is left out).
fn neighbours(sys: &System) -> (Vec<usize>, Vec<u32>) {
    let n = sys.pos.len();
    let mut start = vec![0usize; n + 1];
    // Pairs dropped by a list repair have rsum = 0 (`System::refresh`).
    for p in &sys.pairs {
        if p.i != p.j && p.rsum > 0.0 {
            start[p.i as usize + 1] += 1;
            start[p.j as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[n]];
    for p in &sys.pairs {
        if p.i != p.j && p.rsum > 0.0 {
            list[fill[p.i as usize]] = p.j;
            fill[p.i as usize] += 1;
            list[fill[p.j as usize]] = p.i;
            fill[p.j as usize] += 1;
        }
    }
    (start, list)
}

/// The bubbles within [`HOPS`] list hops of `seeds` (free) and one hop further (frozen), in
/// bubble order: the members and their frozen flags.
fn region(sys: &System, seeds: &[usize], n: usize) -> (Vec<usize>, Vec<bool>) {
    // 0 = outside, 1..=HOPS+1 = hop distance + 1.
    let mut depth = vec![0u8; n];
    for &i in seeds {
        depth[i] = 1;
    }
    let mut frontier: Vec<usize> = seeds.to_vec();
    let (start, list) = neighbours(sys);
    for d in 1..=HOPS + 1 {
        let mut next = Vec::new();
        for &i in &frontier {
            for &j in &list[start[i]..start[i + 1]] {
                let j = j as usize;
                if depth[j] == 0 {
                    depth[j] = (d + 1) as u8;
                    next.push(j);
                }
            }
        }
        frontier = next;
    }
    let members: Vec<usize> = (0..n).filter(|&i| depth[i] > 0).collect();
    let frozen = members.iter().map(|&i| depth[i] as usize > HOPS + 1).collect();
    (members, frozen)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::generator::tests::packed;

    fn norm(v: [f64; 3]) -> f64 {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }

    /// A free bubble of a region has all its list partners in the region, so its force in
    /// the sub-system is its force in the whole system; frozen ones carry no gradient.
    #[test]
    fn a_region_holds_every_partner_of_its_free_bubbles() {
        let mut sys = packed(400, 3);
        let mut g = vec![[0.0; 3]; 400];
        sys.evaluate(&mut g);
        let seeds = [7, 150, 151, 399];
        let (members, frozen) = region(&sys, &seeds, 400);
        assert!(members.windows(2).all(|w| w[0] < w[1]), "bubble order");
        let (start, list) = neighbours(&sys);
        for (k, &i) in members.iter().enumerate() {
            if frozen[k] {
                continue;
            }
            for &j in &list[start[i]..start[i + 1]] {
                assert!(
                    members.binary_search(&(j as usize)).is_ok(),
                    "{i}'s partner {j} missing"
                );
            }
        }
        for s in seeds {
            let k = members.binary_search(&s).unwrap();
            assert!(!frozen[k], "seed {s} frozen");
        }
        assert!(frozen.iter().any(|f| *f) && frozen.iter().any(|f| !*f));
        let mut sub = System::with_frozen(
            members.iter().map(|&i| sys.pos[i]).collect(),
            members.iter().map(|&i| sys.radii[i]).collect(),
            sys.edge,
            sys.solver,
            frozen.clone(),
        );
        let mut gs = vec![[0.0; 3]; members.len()];
        let e = sub.evaluate(&mut gs);
        let mut max_free = 0.0f64;
        for (k, &i) in members.iter().enumerate() {
            if frozen[k] {
                assert_eq!(gs[k], [0.0; 3]);
            } else {
                let d = [gs[k][0] - g[i][0], gs[k][1] - g[i][1], gs[k][2] - g[i][2]];
                assert!(
                    norm(d) <= 1e-12 * (1.0 + norm(g[i])),
                    "bubble {i}: {:?} vs {:?}",
                    gs[k],
                    g[i]
                );
                max_free = max_free.max(norm(gs[k]));
            }
        }
        assert_eq!(e.max_net_force, max_free);
    }

    /// A relaxed packing disturbed at two places relaxes again in local rounds only, to the
    /// whole system's tolerance (checked by a fresh full evaluation).
    #[test]
    fn a_local_disturbance_relaxes_in_local_rounds() {
        let n = 4000;
        let mut sys = packed(n, 11);
        let o = MinOptions {
            rel_tol: 1e-4,
            abs_tol: 1e-12,
            max_iter: 50_000,
            ..MinOptions::default()
        };
        // Relaxed well below the tolerance, so that only the disturbed places seed regions.
        let tight = MinOptions { rel_tol: 1e-7, ..o };
        assert!(lbfgs(&mut sys, &tight).converged);
        let before = sys.evaluations;
        for (i, dx) in [(10, 0.05), (2900, -0.04)] {
            sys.pos[i][0] += dx;
        }
        let mut st = LocalStats::default();
        let r = rounds(&mut sys, &o, &mut st);
        assert!(r.converged, "{r:?} {st:?}");
        assert!(st.local_rounds > 0 && st.global_rounds == 0, "{st:?}");
        assert!(
            st.local_bubble_iterations < n * r.iterations.max(1) * 50,
            "{st:?}"
        );
        let mut g = vec![[0.0; 3]; n];
        let e = sys.evaluate(&mut g);
        assert!(e.unbalanced() <= 1e-4, "{}", e.unbalanced());
        assert!(sys.evaluations > before);
    }

    /// The iteration bound holds with local rounds too.
    #[test]
    fn local_rounds_respect_the_iteration_bound() {
        let mut sys = packed(500, 5);
        let o = MinOptions {
            rel_tol: 1e-12,
            abs_tol: 0.0,
            max_iter: 30,
            ..MinOptions::default()
        };
        let r = rounds(&mut sys, &o, &mut LocalStats::default());
        assert!(!r.converged);
        assert!(r.iterations <= 30, "{}", r.iterations);
    }
}
