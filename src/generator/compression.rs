//! Compression of the periodic cube to the target porosity with quasi-static equilibrium.
//!
//! Protocol (scaled units, sum-volume fraction φ = Σ(4/3)πr³ / L³):
//! 0. Below jamming (φ = `pre_fraction`), the overlaps of the affinely shrunk placement are
//!    removed with harmonic soft spheres.
//! 1. One affine jump to φ = min(`jump_fraction`, target) (default: straight to φ = target +
//!    [`FIRST_OVERSHOOT`], where the relaxed union is expected to reach the target), then
//!    steps of `step` up to φ = target if the jump stopped short, each relaxed loosely (max|ΣF| ≤
//!    `step_rel_tol`·mean contact force). A loose state above the force cap is an error (the
//!    cap would be exceeded at the target as well). At φ = target the union porosity is still
//!    below the target, since overlaps only remove volume.
//! 2. [`search_edge`]: secant steps in φ with continuation: each trial rescales the last
//!    relaxed state and relaxes it tightly (≤ `final_rel_tol`, L-BFGS then Newton–CG), until
//!    |porosity − target| ≤ tol. The first trial finishes the rearrangement that the loose
//!    relaxation left (it moves φ by ~1e-4 after the default jump; by ~2 % if the jump
//!    stopped at φ = target); the later ones are elastic responses that Newton settles in a
//!    few steps.
//!    Measured against the former protocol (one more loose step to bracket the target, then
//!    false position with each trial restarted from the larger box's state; N = 4 000, seeds
//!    1–3): 4.4 / 9.0 / 15.1 s → 3.5 / 5.9 / 6.6 s. Restarted trials fell into different
//!    minima, so porosity(φ) jumped by ~1e-4 between neighbouring trials and the bracket
//!    shrank by bisection only (9 trials for seed 3).

use super::minimise::{minimise, MinOptions, MinResult, Minimiser, Potential, System};
use super::newton_cg::{hybrid, CgStats};
use super::{GenerateError, Progress, Stage};
use std::time::Instant;

/// Below this sum fraction a packing is never jammed: relax only the overlaps away.
pub const JAMMING_GUARD: f64 = 0.6;

/// φ − target of the relaxed packing whose union porosity is the target, measured for the
/// paper's recipe at porosity 0.80 (N = 400–4 000, seeds 1–6: 0.0162–0.0170). The first
/// jump goes there. Measured against jumping to φ = target (loose relaxation there, then the
/// search's first trial 2 % denser; N = 4 000, seeds 1–6): 3 099 → 1 941 force evaluations
/// on average, 2.5 s instead of 4.0 s; the loose state at φ = target rearranged once and
/// then again after the 2 % compression of the first trial.
pub const FIRST_OVERSHOOT: f64 = 0.0167;

/// Knobs of the compression (defaults chosen by measurement; see the module docs).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct CompressionOptions {
    /// Sum fraction of the overlap-removal stage (harmonic soft spheres, below jamming)
    /// before the jump with the true law; 0 disables it.
    pub pre_fraction: f64,
    pub jump_fraction: f64,

    pub step: f64,
    pub step_rel_tol: f64,
    pub final_rel_tol: f64,
    pub max_steps: usize,
    pub max_bisections: usize,
    pub max_iter_per_relax: usize,
    pub minimiser: Minimiser,
    /// Minimiser of the tight relaxations (rel_tol ≤ 1e-4).
    pub tight_minimiser: Minimiser,
    /// Block-Jacobi preconditioning of L-BFGS.
    pub precondition: bool,
    /// L-BFGS in local rounds once few bubbles are unbalanced ([`super::local`]).
    pub local_rounds: bool,
    /// When the jump goes straight to the target above jamming: jump to φ = target + this
    /// instead, where the relaxed union porosity is expected to reach the target, so that
    /// the rearrangement after the jump happens once, at the size the search starts from
    /// (0: jump to φ = target, as the stepped protocol does).
    pub first_overshoot: f64,
}

impl Default for CompressionOptions {
    fn default() -> Self {
        Self {
            pre_fraction: 0.6,
            jump_fraction: 1.0,

            step: 0.01,
            // Intermediate states only feed the porosity extrapolation and the start of the
            // tight trials: 1e-2 moves their porosity by ~1e-6 and saves ~15 % of iterations.
            step_rel_tol: 1e-2,
            final_rel_tol: 5e-7,
            max_steps: 10_000,
            max_bisections: 60,
            max_iter_per_relax: 200_000,
            minimiser: Minimiser::Lbfgs,
            // Measured (N = 4 000, seeds 1–3): the search trials took 470–2 400 L-BFGS
            // iterations each, the L-BFGS → Newton–CG hybrid 2–6 Newton steps after L-BFGS
            // reached 1e-3 (bisection stage 1.0–10.8 s → 0.8–4.1 s).
            tight_minimiser: Minimiser::NewtonCg,
            precondition: true,
            local_rounds: true,
            first_overshoot: FIRST_OVERSHOOT,
        }
    }
}

/// What the compression did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct CompressionReport {
    pub compression_steps: usize,
    pub bisection_iterations: usize,
    pub minimiser_iterations: usize,
    pub evaluations: usize,
    pub list_rebuilds: usize,
    /// Hessian–vector products of the Newton–CG relaxations.
    pub cg_products: usize,
    /// Newton steps whose CG stopped at negative curvature.
    pub cg_negative_curvature: usize,
    pub measure_calls: usize,
    pub measure_seconds: f64,
    pub relax_seconds: f64,
    pub bisection_seconds: f64,
    /// Relaxations that hit their iteration bound or stalled before their tolerance.
    pub unconverged_relaxations: usize,
    pub final_unbalanced: f64,
    pub final_max_ratio: f64,
    pub final_porosity: f64,
}

/// The caller's exact porosity of a state (builds the metre scene and measures it).
pub type PorosityFn<'a> = dyn FnMut(&System) -> Result<f64, GenerateError> + 'a;

fn relax(
    sys: &mut System,
    opts: &CompressionOptions,
    rel_tol: f64,
    abs_tol: f64,
    rep: &mut CompressionReport,
) -> MinResult {
    // Measured: the preconditioner speeds up the tight final relaxations (3× fewer
    // iterations) but slows the large rearrangements after a jump; use it for the former.
    relax_with(
        sys,
        opts,
        rel_tol,
        abs_tol,
        opts.precondition && rel_tol <= 1e-4,
        rep,
    )
}

fn relax_with(
    sys: &mut System,
    opts: &CompressionOptions,
    rel_tol: f64,
    abs_tol: f64,
    precondition: bool,
    rep: &mut CompressionReport,
) -> MinResult {
    let t = Instant::now();
    let o = MinOptions {
        rel_tol,
        abs_tol,
        max_iter: opts.max_iter_per_relax,
        precondition,
        local: opts.local_rounds,
        memory: super::minimise::memory_for(sys.pos.len()),
        ..MinOptions::default()
    };
    let method = if rel_tol <= 1e-4 && rel_tol > 0.0 {
        opts.tight_minimiser
    } else {
        opts.minimiser
    };
    let r = if method == Minimiser::NewtonCg {
        let mut st = CgStats::default();
        let r = hybrid(sys, &o, &mut st);
        rep.cg_products += st.products;
        rep.cg_negative_curvature += st.negative_curvature;
        r
    } else {
        minimise(sys, method, &o)
    };
    rep.minimiser_iterations += r.iterations;
    if !r.converged {
        rep.unconverged_relaxations += 1;
    }
    rep.relax_seconds += t.elapsed().as_secs_f64();
    r
}

/// Σ (4/3)πr³ over the bubbles (scaled units): the sum-volume fraction φ is this over L³.
fn sphere_volume_sum(radii: &[f64]) -> f64 {
    radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum()
}

/// Compress `sys` until its exact porosity is within `tol` of `target`.
#[allow(clippy::too_many_arguments)]
pub fn compress(
    sys: &mut System,
    target: f64,
    tol: f64,
    cap: f64,
    opts: &CompressionOptions,
    scale_m: f64,
    porosity: &mut PorosityFn,
    progress: &mut dyn FnMut(Progress),
) -> Result<CompressionReport, GenerateError> {
    let mut rep = CompressionReport::default();
    let vsum = sphere_volume_sum(&sys.radii);
    let frac = |edge: f64| vsum / edge.powi(3);
    let edge_at = |phi: f64| (vsum / phi).cbrt();
    let mut measure = |sys: &System, rep: &mut CompressionReport| {
        let t = Instant::now();
        let p = porosity(sys);
        rep.measure_calls += 1;
        rep.measure_seconds += t.elapsed().as_secs_f64();
        p
    };
    // Loose absolute tolerance below jamming: overlaps ≲ 1e-6 radius.
    let abs_loose = 1e-7;
    let abs_tight = 1e-13;

    let mut phi = frac(sys.edge);
    if phi >= target {
        // Already at or above the target without overlap: expand to the exact fraction
        // (no overlaps ⇒ union = sum) and check.
        sys.rescale(edge_at(target));
        let r = relax(sys, opts, opts.final_rel_tol, abs_tight, &mut rep);
        let p = measure(sys, &mut rep)?;
        rep.final_porosity = p;
        rep.final_unbalanced = r.last.unbalanced();
        rep.final_max_ratio = r.last.max_ratio;
        if (p - target).abs() <= tol {
            return Ok(rep);
        }
        return Err(GenerateError::Compression(format!(
            "placement density {phi:.4} is above the target {target} and the expanded box has porosity {p}"
        )));
    }
    // The current relaxed state's measured porosity (None: not measured, φ < target).
    if opts.pre_fraction > phi && opts.pre_fraction < target {
        // Stage 0: remove the overlaps of the affinely compressed placement with harmonic
        // soft spheres (cheap, uniformly stiff; below jamming the zero-overlap state is a
        // minimum of any repulsive potential). The jump with the true law then starts from
        // a dense, overlap-free packing instead of a gas.
        sys.rescale(edge_at(opts.pre_fraction));
        phi = opts.pre_fraction;
        rep.compression_steps += 1;
        sys.potential = Potential::Harmonic;
        let r = relax_with(sys, opts, 0.0, abs_loose, false, &mut rep);
        sys.potential = Potential::Chan;
        progress(Progress {
            stage: Stage::Compression,
            step: rep.compression_steps,
            box_edge_m: sys.edge * scale_m,
            sum_fraction: phi,
            porosity: None,
            max_force_ratio: 0.0,
            unbalanced_force: r.last.unbalanced(),
            minimiser_iterations: rep.minimiser_iterations,
        });
    }
    // Stage 1: compress to sum fraction min(jump_fraction, target) in one jump (to target +
    // first_overshoot by default), then in steps of `step` up to φ = target, each relaxed
    // loosely. Up to φ = target the union porosity is still below the target (overlaps only
    // remove volume); the default jump goes past it to where the target is expected.
    let first = if opts.first_overshoot > 0.0 && opts.jump_fraction >= target && target > JAMMING_GUARD {
        target + opts.first_overshoot
    } else {
        opts.jump_fraction.min(target)
    };
    let mut relaxed_at_target = false;
    while phi < target {
        if rep.compression_steps >= opts.max_steps {
            return Err(GenerateError::IterationBound {
                stage: "compression steps",
                bound: opts.max_steps,
                detail: format!("sum fraction {phi:.5}"),
            });
        }
        let next = if phi < first {
            first
        } else {
            (phi + opts.step).min(target)
        };
        sys.rescale(edge_at(next));
        phi = next;
        rep.compression_steps += 1;
        let below_jamming = phi < JAMMING_GUARD;
        let r = relax(
            sys,
            opts,
            if below_jamming { 0.0 } else { opts.step_rel_tol },
            abs_loose,
            &mut rep,
        );
        progress(Progress {
            stage: Stage::Compression,
            step: rep.compression_steps,
            box_edge_m: sys.edge * scale_m,
            sum_fraction: phi,
            porosity: None,
            max_force_ratio: r.last.max_ratio,
            unbalanced_force: r.last.unbalanced(),
            minimiser_iterations: rep.minimiser_iterations,
        });
        if phi < target && r.last.max_ratio > cap {
            return Err(GenerateError::ForceRatioExceeded {
                ratio: r.last.max_ratio,
                cap,
                porosity: f64::NAN,
                sum_fraction: phi,
                box_edge_m: sys.edge * scale_m,
                final_state: false,
            });
        }
        relaxed_at_target = true;
    }
    if !relaxed_at_target {
        // The pre-stage (or the placement) ended exactly at φ = target: relax it loosely.
        relax(sys, opts, opts.step_rel_tol, abs_loose, &mut rep);
    }
    // At φ ≤ target the loose state's porosity is a valid lower bracket (union ≤ sum); past
    // the target it is not (its porosity is below that of the relaxed state at the same
    // size, measured: by up to 3e-3 at N = 50), so the search starts by relaxing it there.
    let start = if phi <= target {
        Some(measure(sys, &mut rep)?)
    } else {
        None
    };
    search_edge(
        sys,
        target,
        tol,
        cap,
        opts,
        scale_m,
        phi,
        start,
        &mut measure,
        &mut rep,
        progress,
    )?;
    Ok(rep)
}

/// dp/dφ of a relaxed packing above jamming before a second point is measured (measured:
/// 0.78 for the paper's recipe at porosity 0.80, N = 400–4 000, seeds 1–3).
const INITIAL_SLOPE: f64 = 0.78;

/// Stage 2: the box edge whose relaxed state has porosity within `tol` of `target`, by a
/// secant search in φ with continuation: each trial rescales the *last* relaxed state (a
/// change of ~1e-4 in φ from the second trial on, an elastic response without
/// rearrangements) and relaxes it tightly, so porosity(φ) is smooth along the search and
/// Newton converges in a few steps. Once the target is bracketed a secant point outside the
/// bracket is replaced by its midpoint. `start`: the porosity of the starting state if it is
/// a valid bracket end (φ ≤ target); `None` makes the first trial relax it where it is. A
/// bracket narrower than 0.1·tol without a hit means porosity jumped across the target (a
/// rearrangement): its stale end is dropped and the search follows the current branch.
#[allow(clippy::too_many_arguments)]
fn search_edge(
    sys: &mut System,
    target: f64,
    tol: f64,
    cap: f64,
    opts: &CompressionOptions,
    scale_m: f64,
    mut phi: f64,
    start: Option<f64>,
    measure: &mut dyn FnMut(&System, &mut CompressionReport) -> Result<f64, GenerateError>,
    rep: &mut CompressionReport,
    progress: &mut dyn FnMut(Progress),
) -> Result<(), GenerateError> {
    let t_bis = Instant::now();
    let vsum = sphere_volume_sum(&sys.radii);
    let edge_at = |phi: f64| (vsum / phi).cbrt();
    let mut prev: Option<(f64, f64)> = None;
    // Bracket: largest φ measured below the target, smallest above it.
    let mut below: Option<f64> = start.filter(|&p| p < target).map(|_| phi);
    let mut above: Option<f64> = start.filter(|&p| p > target).map(|_| phi);
    // Porosity of the last relaxed trial (NaN: the start was not measured).
    let mut p_last = start.unwrap_or(f64::NAN);
    let p = &mut p_last;
    for k in 0..opts.max_bisections {
        rep.bisection_iterations = k + 1;
        let slope = match prev {
            Some((phi0, p0)) if (phi - phi0).abs() > 1e-12 => ((*p - p0) / (phi - phi0)).clamp(0.3, 1.5),
            _ => INITIAL_SLOPE,
        };
        let mut next = if p.is_nan() {
            phi // first relax the unmeasured start where it is
        } else {
            phi + ((target - *p) / slope).clamp(-0.05, 0.05)
        };
        if let (Some(a), Some(b)) = (below, above) {
            let (lo, hi) = (a.min(b), a.max(b));
            if hi - lo <= 0.1 * tol {
                // The bracket is too narrow for the relaxed porosity to cross the target
                // smoothly (slope ~0.8): it jumps, a rearrangement moved the search to another
                // branch of states (measured: N = 200, 2 seeds in 600; the branch after the
                // jump crosses the target a little lower). Keep the latest end, drop the
                // stale one, and follow the secant on the current branch.
                if below == Some(phi) {
                    above = None;
                } else {
                    below = None;
                }
            } else if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
        }
        prev = (!p.is_nan()).then_some((phi, *p));
        sys.rescale(edge_at(next));
        phi = next;
        let r = relax(sys, opts, opts.final_rel_tol, 1e-13, rep);
        *p = measure(sys, rep)?;
        progress(Progress {
            stage: Stage::Bisection,
            step: k + 1,
            box_edge_m: sys.edge * scale_m,
            sum_fraction: phi,
            porosity: Some(*p),
            max_force_ratio: r.last.max_ratio,
            unbalanced_force: r.last.unbalanced(),
            minimiser_iterations: rep.minimiser_iterations,
        });
        if (*p - target).abs() <= tol {
            rep.final_unbalanced = r.last.unbalanced();
            rep.final_max_ratio = r.last.max_ratio;
            rep.final_porosity = *p;
            rep.bisection_seconds = t_bis.elapsed().as_secs_f64();
            rep.evaluations = sys.evaluations;
            rep.list_rebuilds = sys.rebuilds;
            return Ok(());
        }
        if *p < target {
            if r.last.max_ratio > cap {
                return Err(GenerateError::ForceRatioExceeded {
                    ratio: r.last.max_ratio,
                    cap,
                    porosity: *p,
                    sum_fraction: phi,
                    box_edge_m: sys.edge * scale_m,
                    final_state: false,
                });
            }
            below = Some(below.map_or(phi, |b: f64| b.max(phi)));
        } else {
            above = Some(above.map_or(phi, |a: f64| a.min(phi)));
        }
    }
    Err(GenerateError::IterationBound {
        stage: "porosity search",
        bound: opts.max_bisections,
        detail: format!("last trial: sum fraction {phi:.6}, porosity {p:.6}, target {target}"),
    })
}
