//! Compression of the periodic cube to the target porosity with quasi-static equilibrium.
//!
//! Protocol (scaled units, sum-volume fraction φ = Σ(4/3)πr³ / L³):
//! 1. One affine jump from the placement density to φ = min(`jump_fraction`, target)
//!    (default 1.0: straight to φ = target, the first size at which the union can reach the
//!    target), relaxed to equilibrium (max|ΣF| ≤ `step_rel_tol`·mean contact force).
//! 2. If the jump stopped short of the target, steps of `step` in φ up to the target.
//!    The union porosity is never above φ, so it is measured (exactly) only once φ ≥ target;
//!    below the target the next φ is extrapolated from the measured porosities (secant,
//!    15 % beyond) so that one more size normally brackets the target.
//!    A step whose relaxed state has a contact above the force cap while its porosity is
//!    still below the target is an error (the cap would be exceeded at the target as well).
//! 3. Once a step reaches porosity ≥ target, the edge is bracketed by the last two sizes and
//!    found by false position (Illinois) with bisection fallback, each trial rescaled from
//!    the larger box's relaxed state and relaxed tightly (≤ `final_rel_tol`), until
//!    |porosity − target| ≤ tol.

use super::minimise::{minimise, MinOptions, MinResult, Minimiser, Potential, System};
use super::{GenerateError, Progress, Stage};
use std::time::Instant;

/// Below this sum fraction a packing is never jammed: relax only the overlaps away.
pub const JAMMING_GUARD: f64 = 0.6;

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
    /// Block-Jacobi preconditioning of L-BFGS.
    pub precondition: bool,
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
            precondition: true,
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
        ..MinOptions::default()
    };
    let r = minimise(sys, opts.minimiser, &o);
    rep.minimiser_iterations += r.iterations;
    if !r.converged {
        rep.unconverged_relaxations += 1;
    }
    rep.relax_seconds += t.elapsed().as_secs_f64();
    r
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
    let vsum: f64 = sys
        .radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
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
    let mut cur_p: Option<f64> = None;
    let mut prev_measured: Option<(f64, f64)> = None;
    let mut hi_state: Vec<[f64; 3]>;
    let (hi, lo) = loop {
        if rep.compression_steps >= opts.max_steps {
            return Err(GenerateError::IterationBound {
                stage: "compression steps",
                bound: opts.max_steps,
                detail: format!("sum fraction {phi:.5}"),
            });
        }
        hi_state = sys.pos.clone();
        let hi_edge = sys.edge;
        let hi_p = cur_p;
        let first = opts.jump_fraction.min(target);
        let next = if phi < first {
            first
        } else if phi < target {
            (phi + opts.step).min(target)
        } else {
            // Measured below the target at φ ≥ target: extrapolate φ(porosity) with the
            // secant slope of the last two measures (1.3 before that), 15 % beyond, so that
            // the next size brackets the target closely.
            let p = cur_p.unwrap_or(phi);
            let slope = match prev_measured {
                Some((phi0, p0)) if p > p0 => ((phi - phi0) / (p - p0)).clamp(1.0, 3.0),
                _ => 1.3,
            };
            phi + (1.15 * slope * (target - p) + 2.0 * tol).clamp(1e-6, opts.step.max(1e-6) * 5.0)
        };
        if let Some(p) = cur_p {
            prev_measured = Some((phi, p));
        }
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
        cur_p = if phi >= target {
            Some(measure(sys, &mut rep)?)
        } else {
            None
        };
        progress(Progress {
            stage: Stage::Compression,
            step: rep.compression_steps,
            box_edge_m: sys.edge * scale_m,
            sum_fraction: phi,
            porosity: cur_p,
            max_force_ratio: r.last.max_ratio,
            unbalanced_force: r.last.unbalanced(),
            minimiser_iterations: rep.minimiser_iterations,
        });
        match cur_p {
            Some(p) if p >= target => break ((hi_edge, hi_p), (sys.edge, p)),
            _ => {
                if r.last.max_ratio > cap {
                    return Err(GenerateError::ForceRatioExceeded {
                        ratio: r.last.max_ratio,
                        cap,
                        porosity: cur_p.unwrap_or(f64::NAN),
                        sum_fraction: phi,
                        box_edge_m: sys.edge * scale_m,
                        final_state: false,
                    });
                }
            }
        }
    };
    // Bracket: hi = (edge, porosity < target), lo = (edge, porosity ≥ target).
    let t_bis = Instant::now();
    let (mut e_hi, p_hi0) = hi;
    let (mut e_lo, mut p_lo) = lo;
    // Unmeasured (φ < target ⇒ porosity < target): use φ as a bound for interpolation.
    let mut p_hi = p_hi0.unwrap_or_else(|| frac(e_hi).min(target - tol));
    // The last step itself may already be within tol; it still needs the tight relaxation
    // from the larger box's state like every trial, so it is not taken as is.
    let mut side = 0i32;
    let (mut w_hi, mut w_lo) = (1.0f64, 1.0f64);
    for k in 0..opts.max_bisections {
        rep.bisection_iterations = k + 1;
        // Illinois false position on porosity(edge) − target, bisection if degenerate.
        let (fa, fb) = ((p_hi - target) * w_hi, (p_lo - target) * w_lo);
        let mut e = if fb != fa {
            e_hi + (e_lo - e_hi) * (0.0 - fa) / (fb - fa)
        } else {
            0.5 * (e_hi + e_lo)
        };
        let (a, b) = (e_lo.min(e_hi), e_lo.max(e_hi));
        let margin = 0.02 * (b - a);
        if !(e > a + margin && e < b - margin) {
            e = 0.5 * (a + b);
        }
        if k == 0 && (p_lo - target).abs() <= tol {
            // Try the lower end first: it is within tolerance already.
            e = e_lo;
        }
        sys.pos.clone_from(&hi_state);
        sys.edge = e_hi;
        sys.rescale(e);
        let r = relax(sys, opts, opts.final_rel_tol, abs_tight, &mut rep);
        let p = measure(sys, &mut rep)?;
        progress(Progress {
            stage: Stage::Bisection,
            step: k + 1,
            box_edge_m: e * scale_m,
            sum_fraction: frac(e),
            porosity: Some(p),
            max_force_ratio: r.last.max_ratio,
            unbalanced_force: r.last.unbalanced(),
            minimiser_iterations: rep.minimiser_iterations,
        });
        if (p - target).abs() <= tol {
            rep.final_unbalanced = r.last.unbalanced();
            rep.final_max_ratio = r.last.max_ratio;
            rep.final_porosity = p;
            rep.bisection_seconds = t_bis.elapsed().as_secs_f64();
            rep.evaluations = sys.evaluations;
            rep.list_rebuilds = sys.rebuilds;
            return Ok(rep);
        }
        if p < target {
            e_hi = e;
            p_hi = p;
            hi_state = sys.pos.clone();
            if side == -1 {
                w_lo *= 0.5;
            }
            side = -1;
            w_hi = 1.0;
        } else {
            e_lo = e;
            p_lo = p;
            if side == 1 {
                w_hi *= 0.5;
            }
            side = 1;
            w_lo = 1.0;
        }
        if (e_lo - e_hi).abs() <= 1e-15 * e_hi {
            break;
        }
    }
    Err(GenerateError::IterationBound {
        stage: "porosity bisection",
        bound: opts.max_bisections,
        detail: format!(
            "bracket porosity [{p_hi}, {p_lo}] at edges [{:e}, {:e}] m",
            e_hi * scale_m,
            e_lo * scale_m
        ),
    })
}
