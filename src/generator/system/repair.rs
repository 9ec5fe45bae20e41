//! Partial repairs of the Verlet list of a [`System`]: from [`PARTIAL_MIN_BUBBLES`] bubbles
//! on, only the pairs of the bubbles that moved more than a third of the skin since they
//! were last listed are listed afresh, from the grid of the last rebuild (in a
//! rearrangement the fast bubbles are few, and a whole rebuild cost ~7 evaluations).

use super::{listed, wrap_point, Pair, System, BUBBLE_CHUNK, PAR_MIN_BUBBLES};
use crate::contact::cells::{lex_positive, Grid};
use rayon::prelude::*;

/// From this many bubbles on the Verlet list is repaired in part ([`System::refresh`]).
pub(in crate::generator) const PARTIAL_MIN_BUBBLES: usize = 10_000;
/// Above this fraction of moved bubbles the list is rebuilt whole instead of repaired.
const PARTIAL_MAX_FRACTION: f64 = 0.05;
/// A refreshed bubble farther than this from its centre at the last rebuild forces a
/// rebuild, so that the rebuild's grid still finds it ([`near_reach`]).
const PARTIAL_DRIFT: f64 = 1.0;

/// How far beyond r_i + r_j the rebuild's grid is searched for the partners of a refreshed
/// bubble: the skin, plus how far any bubble can be from its grid centre — less than
/// [`PARTIAL_DRIFT`] at its last refresh (or 0 at the rebuild), and at most a third of the
/// skin since (else it would be refreshed now).
pub(super) fn near_reach(skin: f64) -> f64 {
    skin + PARTIAL_DRIFT + skin / 3.0
}

/// Above this fraction of dead and appended pairs (of the rebuilt list) the list is
/// rebuilt: the repaired list keeps Morton order only in its rebuilt part.
const PARTIAL_MAX_CHURN: f64 = 0.15;

/// The state of the partial repairs ([`System::refresh`]) since the last rebuild.
pub(super) struct Repair {
    /// The grid of the wrapped centres at the rebuild, and the box lengths taken off them.
    grid: Grid,
    img: Vec<[i32; 3]>,
    /// The centres at the rebuild (unwrapped).
    at_rebuild: Vec<[f64; 3]>,
    /// The rebuilt list's pairs of each bubble (compressed rows over `pairs[..rebuilt]`).
    start: Vec<u32>,
    index: Vec<u32>,
    /// Length of the rebuilt list; the repairs append after it.
    rebuilt: usize,
    /// Pairs of the rebuilt list dropped by repairs (marked with `rsum` = 0).
    dead: usize,
}

impl Repair {
    /// The repair state right after a rebuild that listed `pairs` from the wrapped centres
    /// of `grid` (`img`: the box lengths taken off `pos`).
    pub(super) fn after_rebuild(grid: Grid, img: Vec<[i32; 3]>, pos: &[[f64; 3]], pairs: &[Pair]) -> Self {
        let (start, index) = pairs_by_bubble(pairs, pos.len());
        Repair {
            grid,
            img,
            at_rebuild: pos.to_vec(),
            start,
            index,
            rebuilt: pairs.len(),
            dead: 0,
        }
    }
}

/// The pairs of each bubble as compressed rows: bubble b's pair indices are
/// `index[start[b]..start[b + 1]]` (a bubble paired with its own image once).
fn pairs_by_bubble(pairs: &[Pair], n: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for p in pairs {
        start[p.i as usize + 1] += 1;
        if p.j != p.i {
            start[p.j as usize + 1] += 1;
        }
    }
    for b in 0..n {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut index = vec![0u32; start[n] as usize];
    for (k, p) in pairs.iter().enumerate() {
        index[fill[p.i as usize] as usize] = k as u32;
        fill[p.i as usize] += 1;
        if p.j != p.i {
            index[fill[p.j as usize] as usize] = k as u32;
            fill[p.j as usize] += 1;
        }
    }
    (start, index)
}

impl System {
    #[cfg(test)]
    /// Turn the partial list repairs on or off (by default on from
    /// [`PARTIAL_MIN_BUBBLES`] bubbles); rebuilds the list.
    pub(in crate::generator) fn set_partial_repairs(&mut self, on: bool) {
        self.partial = on;
        self.rebuild();
    }

    /// The Verlet test of the partial mode: the bubbles farther than a third of the skin
    /// from their reference centres are refreshed ([`System::refresh`]), or, when they are
    /// more than [`PARTIAL_MAX_FRACTION`] of all, the list is rebuilt.
    pub(super) fn maybe_refresh(&mut self) {
        // A hair under skin/3, so that rounding cannot take 3θ past the skin.
        let th = self.skin / 3.0 * (1.0 - 1e-9);
        let th2 = th * th;
        let Some(rep) = self.repair.as_ref() else {
            return self.rebuild();
        };
        // Bubbles past θ from their reference, and whether any is past the grid's drift.
        let far = |c0: usize, p: &[[f64; 3]], q: &[[f64; 3]], z: &[[f64; 3]]| -> (Vec<u32>, bool) {
            let mut out = Vec::new();
            let mut drift = false;
            for (k, ((a, b), c)) in p.iter().zip(q).zip(z).enumerate() {
                let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > th2 {
                    out.push((c0 + k) as u32);
                    let e = [a[0] - c[0], a[1] - c[1], a[2] - c[2]];
                    drift |= e[0] * e[0] + e[1] * e[1] + e[2] * e[2] >= PARTIAL_DRIFT * PARTIAL_DRIFT;
                }
            }
            (out, drift)
        };
        let (moved, drift): (Vec<u32>, bool) = if self.pos.len() >= PAR_MIN_BUBBLES {
            let parts: Vec<(Vec<u32>, bool)> = self
                .pos
                .par_chunks(BUBBLE_CHUNK)
                .zip(self.ref_pos.par_chunks(BUBBLE_CHUNK))
                .zip(rep.at_rebuild.par_chunks(BUBBLE_CHUNK))
                .enumerate()
                .map(|(c, ((p, q), z))| far(c * BUBBLE_CHUNK, p, q, z))
                .collect();
            let drift = parts.iter().any(|p| p.1);
            (parts.into_iter().flat_map(|p| p.0).collect(), drift)
        } else {
            far(0, &self.pos, &self.ref_pos, &rep.at_rebuild)
        };
        if moved.is_empty() {
            return;
        }
        let churn = rep.dead + (self.pairs.len() - rep.rebuilt);
        if drift
            || moved.len() as f64 > PARTIAL_MAX_FRACTION * self.pos.len() as f64
            || churn as f64 > PARTIAL_MAX_CHURN * rep.rebuilt as f64
        {
            self.rebuild();
        } else {
            self.refresh(&moved);
        }
    }

    /// Repair the list after the bubbles `moved` (sorted) moved more than a third of the
    /// skin from their reference centres: their pairs are dropped and listed afresh from the
    /// current centres, and their reference centres reset; every other pair and reference
    /// stays.
    ///
    /// Why it is exact: say every bubble i has a reference centre c_i, set when its pairs
    /// were last listed (at a rebuild or a refresh), and no bubble is farther than θ = skin/3
    /// from it at any evaluation (else it is refreshed first). A pair (i, j) missing from
    /// the list was at least r_i + r_j + skin apart when the later of the two, say i, was
    /// listed; since then i moved at most θ, and j at most 2θ (θ from c_j to its centre
    /// then, θ to its centre now). So it is still at least r_i + r_j + skin − 3θ = r_i + r_j
    /// apart: it does not overlap. The partners are found in the rebuild's grid, searched
    /// far enough for the bubbles' moves since the rebuild ([`near_reach`]). The fast
    /// bubbles of a rearrangement are few: this scans a few balls where a rebuild scans all.
    pub(super) fn refresh(&mut self, moved: &[u32]) {
        let n = self.pos.len();
        let Some(rep) = self.repair.as_mut() else {
            return self.rebuild();
        };
        let mut in_moved = vec![false; n];
        for &m in moved {
            in_moved[m as usize] = true;
        }
        // Drop the moved bubbles' pairs: in the rebuilt part by marking, in the appended
        // part by compaction.
        for &m in moved {
            let m = m as usize;
            for &k in &rep.index[rep.start[m] as usize..rep.start[m + 1] as usize] {
                let p = &mut self.pairs[k as usize];
                if p.rsum != 0.0 {
                    p.rsum = 0.0;
                    rep.dead += 1;
                }
            }
        }
        let mut kept = rep.rebuilt;
        for k in rep.rebuilt..self.pairs.len() {
            let p = self.pairs[k];
            if !(in_moved[p.i as usize] || in_moved[p.j as usize]) {
                self.pairs[kept] = p;
                kept += 1;
            }
        }
        self.pairs.truncate(kept);
        let (l, skin) = (self.edge, self.skin);
        let (pos, radii, rep) = (&self.pos, &self.radii, &*rep);
        let list = |m: usize, out: &mut Vec<Pair>| {
            let pm = pos[m];
            let (q, nm) = wrap_point(pm, l);
            rep.grid.near(q, radii[m], near_reach(skin), |j, s| {
                let ju = j as usize;
                if ju < m && in_moved[ju] {
                    return; // listed by ju's own scan
                }
                let sh = [
                    s[0] - rep.img[ju][0] + nm[0],
                    s[1] - rep.img[ju][1] + nm[1],
                    s[2] - rep.img[ju][2] + nm[2],
                ];
                if ju == m && !lex_positive(sh) {
                    return; // a bubble and its own image: once, and never itself
                }
                let pj = pos[ju];
                let d = [
                    pj[0] + sh[0] as f64 * l - pm[0],
                    pj[1] + sh[1] as f64 * l - pm[1],
                    pj[2] + sh[2] as f64 * l - pm[2],
                ];
                let rc = radii[m] + radii[ju] + skin;
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rc * rc {
                    out.push(if ju >= m {
                        listed(m as u32, j, sh, radii)
                    } else {
                        listed(j, m as u32, sh.map(|v| -v), radii)
                    });
                }
            });
        };
        let found: Vec<Pair> = if moved.len() >= 64 {
            let parts: Vec<Vec<Pair>> = moved
                .par_chunks(32)
                .map(|c| {
                    let mut out = Vec::with_capacity(24 * c.len());
                    for &m in c {
                        list(m as usize, &mut out);
                    }
                    out
                })
                .collect();
            parts.concat()
        } else {
            let mut out = Vec::with_capacity(24 * moved.len());
            for &m in moved {
                list(m as usize, &mut out);
            }
            out
        };
        // A moved bubble is never frozen (frozen ones have no gradient), so every new pair
        // has a free member.
        self.pairs.extend_from_slice(&found);
        for &m in moved {
            self.ref_pos[m as usize] = self.pos[m as usize];
        }
        self.refreshes += 1;
        self.refreshed_bubbles += moved.len();
    }
}

#[cfg(test)]
mod tests {
    use super::super::pair_of;
    use super::*;
    use rand::{Rng, SeedableRng};

    fn key(p: &Pair) -> (u32, u32, [i16; 3]) {
        (p.i, p.j, p.shift)
    }

    /// A random packing of `n` bubbles (`packed`) with list repairs on.
    fn repairing(n: usize, seed: u64) -> System {
        let mut sys = crate::generator::tests::packed(n, seed);
        sys.set_partial_repairs(true);
        sys
    }

    /// Under random motions — a few fast bubbles, drifts of all, one jump past the grid's
    /// drift — the repaired list holds every overlapping pair exactly once, and the energy
    /// and forces equal those of a freshly built list.
    #[test]
    fn repaired_list_holds_every_overlap_once() {
        let n = 3000;
        let mut sys = repairing(n, 5);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut g = vec![[0.0; 3]; n];
        let mut g_ref = vec![[0.0; 3]; n];
        for step in 0..120 {
            let fast = if step == 60 { 400 } else { rng.random_range(0..40) };
            for _ in 0..fast {
                let b = rng.random_range(0..n);
                let size = if step == 60 { 1.5 } else { 0.3 };
                for c in 0..3 {
                    sys.pos[b][c] += rng.random_range(-size..size);
                }
            }
            if step % 10 == 0 {
                for p in &mut sys.pos {
                    for c in p.iter_mut() {
                        *c += rng.random_range(-0.02..0.02);
                    }
                }
            }
            let e = sys.evaluate(&mut g);
            assert_list_holds_every_overlap(&sys, &format!("step {step}"));
            let mut fresh = System::new(sys.pos.clone(), sys.radii.clone(), sys.edge, sys.solver);
            fresh.set_partial_repairs(false);
            let e_ref = fresh.evaluate(&mut g_ref);
            assert_eq!(e.contacts, e_ref.contacts, "step {step}");
            assert!(
                (e.energy - e_ref.energy).abs() <= 1e-12 * e_ref.energy.abs(),
                "step {step}"
            );
            for (a, b) in g.iter().zip(&g_ref) {
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() <= 1e-9 * (1.0 + b[c].abs()), "step {step}");
                }
            }
        }
        assert!(sys.refreshes > 50, "refreshes {}", sys.refreshes);
        assert!(
            sys.rebuilds >= 2 && sys.rebuilds < 40,
            "rebuilds {}",
            sys.rebuilds
        );
    }
    /// Every overlapping pair is listed exactly once: the live pairs are distinct (a pair
    /// listed twice counts its force twice) and hold every overlap found from scratch.
    fn assert_list_holds_every_overlap(sys: &System, what: &str) {
        let (wrapped, img) = sys.wrapped_images();
        let mut live: Vec<(u32, u32, [i16; 3])> =
            sys.pairs.iter().filter(|p| p.rsum > 0.0).map(key).collect();
        live.sort_unstable();
        let before = live.len();
        live.dedup();
        assert_eq!(before, live.len(), "{what}: a pair listed twice");
        for p in crate::contact::cells::periodic_pairs(&wrapped, &sys.radii, [sys.edge; 3], 0.0) {
            let t = key(&pair_of(&p, &img, &sys.radii));
            assert!(live.binary_search(&t).is_ok(), "{what}: overlap {t:?} missing");
        }
    }

    /// Bubbles that crept away from their centres at the last rebuild — refreshed just short
    /// of the grid's drift, then moved on by less than a third of the skin — are still
    /// found as partners of the bubbles that move next to them.
    #[test]
    fn repairs_find_partners_that_crept_past_the_drift() {
        let n = 3000;
        let mut sys = repairing(n, 7);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut g = vec![[0.0; 3]; n];
        let th = sys.skin / 3.0;
        for round in 0..30 {
            sys.rebuild();
            // Creepers: 0.97 of the drift in one step (refreshed), then 0.9 θ further (not
            // refreshed): 0.97 D + 0.9 θ from their centres at the rebuild.
            let creepers: Vec<usize> = (0..60).map(|_| rng.random_range(0..n)).collect();
            let dirs: Vec<[f64; 3]> = creepers
                .iter()
                .map(|_| {
                    let v: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
                    v.map(|c| c / l)
                })
                .collect();
            for (step, len) in [0.97 * PARTIAL_DRIFT, 0.9 * th].into_iter().enumerate() {
                for (&b, d) in creepers.iter().zip(&dirs) {
                    for (x, dc) in sys.pos[b].iter_mut().zip(d) {
                        *x += len * dc;
                    }
                }
                sys.evaluate(&mut g);
                assert_list_holds_every_overlap(&sys, &format!("round {round} creep {step}"));
            }
            // Movers: a bubble not yet listed with a creeper (centres r + skin to r + 0.9
            // apart) moves straight at it until they overlap — less than the drift, more
            // than θ, so it is refreshed and must find the creeper in the grid.
            let l = sys.edge;
            let image = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|c| {
                    let d = b[c] - a[c];
                    d - (d / l).round() * l
                })
            };
            let mut moved = 0;
            for &b in &creepers {
                let pb = sys.pos[b];
                let found = (0..n).find(|&m| {
                    let d = image(sys.pos[m], pb);
                    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    let rsum = sys.radii[m] + sys.radii[b];
                    m != b && dist > rsum + sys.skin && dist < rsum + 0.9
                });
                if let Some(m) = found {
                    let d = image(sys.pos[m], pb);
                    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    let go = dist - (sys.radii[m] + sys.radii[b]) + 0.02;
                    for (x, dc) in sys.pos[m].iter_mut().zip(&d) {
                        *x += go * dc / dist;
                    }
                    moved += 1;
                }
            }
            assert!(moved > 20, "round {round}: {moved} movers");
            sys.evaluate(&mut g);
            assert_list_holds_every_overlap(&sys, &format!("round {round} movers"));
        }
    }

    /// A relaxation with list repairs gives the same bits at 1 and 2 threads.
    #[test]
    fn repaired_relaxation_does_not_depend_on_threads() {
        let run = |threads: usize| {
            crate::generator::tests::with_threads(threads, || {
                let mut sys = repairing(3000, 12);
                let o = crate::generator::minimise::MinOptions {
                    rel_tol: 1e-12,
                    abs_tol: 0.0,
                    max_iter: 150,
                    precondition: false,
                    memory: 3,
                    ..Default::default()
                };
                crate::generator::minimise::lbfgs(&mut sys, &o);
                (sys.pos.clone(), sys.refreshes, sys.refreshed_bubbles)
            })
        };
        let (a, refreshes, refreshed) = run(1);
        let (b, ..) = run(2);
        assert!(
            refreshes > 10 && refreshed > 64 * 3,
            "{refreshes} refreshes of {refreshed} bubbles"
        );
        for (x, y) in a.iter().zip(&b) {
            for c in 0..3 {
                assert_eq!(x[c].to_bits(), y[c].to_bits());
            }
        }
    }
}
