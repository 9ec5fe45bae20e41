//! The generator: bubble sizes → random placement → compression to the target porosity with
//! every contact in equilibrium under the Chan et al. bubble law (Dyck & Straatman 2015, with
//! the explicit DEM replaced by a quasi-static energy minimisation at each box size).
//!
//! Stages: [`distribution`] (sizes, ChaCha8 seeded), [`placement`] (random sequential addition
//! in the initial volume IV = iv_factor·N·(4/3)πR_avg³, largest first), [`compression`]
//! (affine shrink + [`minimise`] at each size, then false position/bisection on the edge until
//! the exact union porosity from `foamexport_measure::measure` is within tolerance).
//!
//! Same seed → bit-identical scene for any number of rayon threads.

pub mod compression;
pub mod distribution;
pub mod local;
pub mod minimise;
pub mod newton_cg;
pub mod order;
pub mod params;
pub mod placement;
pub mod system;
#[cfg(test)]
mod tests;

pub use compression::{CompressionOptions, CompressionReport};
pub use minimise::Minimiser;
pub use params::{GeneratorParams, SizeDistribution};

use crate::contact::{contact_statistics, ContactStats};
use foamexport_api::{PeriodicBox, Provenance, Scene, Sphere};
use minimise::System;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::time::Instant;

/// Errors of the generator. Lengths in metres.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        reason: String,
    },
    #[error("{}:{line}: `{value}`: {reason}", path.display())]
    DistributionFile {
        path: PathBuf,
        line: usize,
        value: String,
        reason: String,
    },
    #[error("cannot read {}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("placement failed: bubble {index} (radius {radius_m:e} m) found no free spot in {trials} trials; volume fraction reached {volume_fraction:.4} (raise iv_factor)")]
    Placement {
        index: usize,
        radius_m: f64,
        volume_fraction: f64,
        trials: usize,
    },
    #[error("a contact reached F/(2πσR̄) = {ratio:.5} > cap {cap} at porosity {porosity:.5} (sum fraction {sum_fraction:.5}, box edge {box_edge_m:e} m){}", if *final_state { " in the final state" } else { " before the target porosity" })]
    ForceRatioExceeded {
        ratio: f64,
        cap: f64,
        porosity: f64,
        sum_fraction: f64,
        box_edge_m: f64,
        final_state: bool,
    },
    #[error("final equilibrium not reached: unbalanced force {unbalanced:e} > {bound:e}")]
    NotInEquilibrium { unbalanced: f64, bound: f64 },
    #[error("{stage} hit its bound of {bound} iterations: {detail}")]
    IterationBound {
        stage: &'static str,
        bound: usize,
        detail: String,
    },
    #[error("compression: {0}")]
    Compression(String),
    #[error("measure: {0}")]
    Measure(String),
}

/// Stage of a progress report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Stage {
    Sizes,
    Placement,
    Compression,
    Bisection,
    Done,
}

/// A progress report (sent at each stage, compression step and bisection trial).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Progress {
    pub stage: Stage,
    pub step: usize,
    pub box_edge_m: f64,
    /// Σ ball volumes / box.
    pub sum_fraction: f64,
    /// Exact union porosity, when measured.
    pub porosity: Option<f64>,
    pub max_force_ratio: f64,
    pub unbalanced_force: f64,
    /// Minimiser iterations so far (cumulative).
    pub minimiser_iterations: usize,
}

/// Wall-clock seconds per stage.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct StageTimings {
    pub sizes: f64,
    pub placement: f64,
    /// Compression steps and bisection, including relaxations and measures.
    pub compression: f64,
    /// Of which: relaxations (minimiser).
    pub relaxation: f64,
    /// Of which: exact porosity measures.
    pub measure: f64,
    /// Of which: the bisection on the edge.
    pub bisection: f64,
    /// Final contact statistics.
    pub statistics: f64,
    pub total: f64,
}

/// What the generator did and what it reached.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GenerationReport {
    pub count: usize,
    pub realised_mean_diameter_m: f64,
    pub realised_std_diameter_m: f64,
    pub min_diameter_m: f64,
    pub max_diameter_m: f64,
    /// Draws rejected by the truncation and resampled.
    pub rejected_draws: usize,
    pub truncation_bounds_m: Option<(f64, f64)>,
    pub placement_trials: usize,
    pub initial_box_edge_m: f64,
    pub compression_steps: usize,
    pub bisection_iterations: usize,
    pub minimiser: Minimiser,
    pub minimiser_iterations: usize,
    pub force_evaluations: usize,
    pub list_rebuilds: usize,
    /// Partial repairs of the Verlet list (scenes of ≥ 10 000 bubbles), and the bubbles
    /// they re-listed in all.
    pub list_refreshes: usize,
    pub refreshed_bubbles: usize,
    pub measure_calls: usize,
    /// Relaxations of intermediate states that stopped at their iteration bound or stalled.
    pub unconverged_relaxations: usize,
    pub final_porosity: f64,
    pub final_sum_fraction: f64,
    pub final_box_edge_m: f64,
    /// max |ΣF_i| / mean contact force of the returned scene.
    pub final_unbalanced_force: f64,
    pub contacts: ContactStats,
    pub timings: StageTimings,
}

/// A generated scene with its report.
#[derive(Debug, Clone)]
pub struct Generated {
    pub scene: Scene,
    pub report: GenerationReport,
}

/// Unbalanced force bound of the returned scene: max |ΣF| / mean contact force.
pub const FINAL_UNBALANCED_MAX: f64 = 1e-6;

/// A returned scene whose largest net force on a bubble is below this fraction of 2πσ·R_mean
/// is in equilibrium whatever its relative unbalance (an unjammed packing whose few contacts
/// carry forces at the rounding level of the positions).
pub const FINAL_NET_FORCE_FLOOR: f64 = 1e-9;

/// The scene of `sys` in metres, bubbles back in the order before the internal Z-order
/// (`order[k]` = original index of internal bubble k).
fn to_scene(sys: &System, order: &[u32], scale: f64, provenance: &Provenance) -> Scene {
    let b = PeriodicBox::cube(sys.edge * scale);
    let internal: Vec<Sphere> = sys
        .pos
        .iter()
        .zip(&sys.radii)
        .map(|(p, r)| Sphere {
            centre: b.wrap([p[0] * scale, p[1] * scale, p[2] * scale]),
            radius: r * scale,
        })
        .collect();
    Scene {
        periodic_box: b,
        spheres: order::unpermute(&internal, order),
        provenance: provenance.clone(),
    }
}

/// Generate a periodic packing of bubbles (module docs). Deterministic in `params.seed`.
pub fn generate(
    params: &GeneratorParams,
    progress: &mut dyn FnMut(Progress),
) -> Result<Generated, GenerateError> {
    generate_with(params, &CompressionOptions::default(), progress)
}

/// [`generate`] with explicit compression knobs (for experiments and benches).
pub fn generate_with(
    params: &GeneratorParams,
    copts: &CompressionOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<Generated, GenerateError> {
    let t_total = Instant::now();
    params.validate()?;
    let mut timings = StageTimings::default();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);

    let t = Instant::now();
    let drawn = distribution::draw_diameters(params, &mut rng)?;
    let (mean_d, std_d) = distribution::mean_std(&drawn.diameters);
    let r_mean = 0.5 * mean_d;
    let mut radii: Vec<f64> = drawn.diameters.iter().map(|d| 0.5 * d / r_mean).collect();
    radii.sort_by(|a, b| b.total_cmp(a));
    timings.sizes = t.elapsed().as_secs_f64();
    progress(Progress {
        stage: Stage::Sizes,
        step: 0,
        box_edge_m: 0.0,
        sum_fraction: 0.0,
        porosity: None,
        max_force_ratio: 0.0,
        unbalanced_force: 0.0,
        minimiser_iterations: 0,
    });

    let t = Instant::now();
    let n = params.count;
    let iv = params.iv_factor * n as f64 * 4.0 / 3.0 * std::f64::consts::PI; // R_avg = 1
    let edge0 = iv.cbrt();
    let placed = placement::place(&radii, edge0, &mut rng, r_mean)?;
    timings.placement = t.elapsed().as_secs_f64();
    let vsum: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    progress(Progress {
        stage: Stage::Placement,
        step: placed.trials,
        box_edge_m: edge0 * r_mean,
        sum_fraction: vsum / iv,
        porosity: None,
        max_force_ratio: 0.0,
        unbalanced_force: 0.0,
        minimiser_iterations: 0,
    });

    let provenance = Provenance {
        tool: "foamexport".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        seed: Some(params.seed),
        parameters: params.provenance_parameters(),
    };

    let t = Instant::now();
    let z = order::z_order(&placed.centres, edge0);
    let mut sys = System::new(
        order::permute(&placed.centres, &z),
        order::permute(&radii, &z),
        edge0,
        params.contact_solver,
    );
    let mut porosity = |s: &System| -> Result<f64, GenerateError> {
        let scene = to_scene(s, &z, r_mean, &provenance);
        foamexport_measure::measure(&scene)
            .map(|m| m.porosity)
            .map_err(|e| GenerateError::Measure(e.to_string()))
    };
    let crep = compression::compress(
        &mut sys,
        params.porosity,
        params.porosity_tol,
        params.max_force_ratio,
        copts,
        r_mean,
        &mut porosity,
        progress,
    )?;
    timings.compression = t.elapsed().as_secs_f64();
    timings.relaxation = crep.relax_seconds;
    timings.measure = crep.measure_seconds;
    timings.bisection = crep.bisection_seconds;

    let t = Instant::now();
    let scene = to_scene(&sys, &z, r_mean, &provenance);
    let stats = contact_statistics(&scene, params.surface_tension);
    timings.statistics = t.elapsed().as_secs_f64();
    let edge_m = scene.periodic_box.edges[0];
    if stats.contacts_beyond_law > 0 || stats.force_ratio_max >= params.max_force_ratio {
        return Err(GenerateError::ForceRatioExceeded {
            ratio: stats.force_ratio_max,
            cap: params.max_force_ratio,
            porosity: crep.final_porosity,
            sum_fraction: scene.sum_sphere_volume() / scene.periodic_box.volume(),
            box_edge_m: edge_m,
            final_state: true,
        });
    }
    // Below jamming the equilibrium has (next to) no load: contacts left at the rounding
    // level of the positions (measured at porosity 0.65: one contact with δ/R̄ ~ 4e-13) make
    // the relative figure 1 while every net force is ~1e-14 of the force unit.
    let net_force_max = stats.unbalanced_force * stats.mean_force_n;
    let force_unit = 2.0 * std::f64::consts::PI * params.surface_tension * r_mean;
    if stats.unbalanced_force > FINAL_UNBALANCED_MAX && net_force_max > FINAL_NET_FORCE_FLOOR * force_unit {
        return Err(GenerateError::NotInEquilibrium {
            unbalanced: stats.unbalanced_force,
            bound: FINAL_UNBALANCED_MAX,
        });
    }
    timings.total = t_total.elapsed().as_secs_f64();
    progress(Progress {
        stage: Stage::Done,
        step: crep.compression_steps + crep.bisection_iterations,
        box_edge_m: edge_m,
        sum_fraction: scene.sum_sphere_volume() / scene.periodic_box.volume(),
        porosity: Some(crep.final_porosity),
        max_force_ratio: stats.force_ratio_max,
        unbalanced_force: stats.unbalanced_force,
        minimiser_iterations: crep.minimiser_iterations,
    });
    let (dmin, dmax) = drawn
        .diameters
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
    let report = GenerationReport {
        count: n,
        realised_mean_diameter_m: mean_d,
        realised_std_diameter_m: std_d,
        min_diameter_m: dmin,
        max_diameter_m: dmax,
        rejected_draws: drawn.rejected,
        truncation_bounds_m: drawn.bounds,
        placement_trials: placed.trials,
        initial_box_edge_m: edge0 * r_mean,
        compression_steps: crep.compression_steps,
        bisection_iterations: crep.bisection_iterations,
        minimiser: copts.minimiser,
        minimiser_iterations: crep.minimiser_iterations,
        force_evaluations: sys.evaluations,
        list_rebuilds: sys.rebuilds,
        list_refreshes: sys.refreshes,
        refreshed_bubbles: sys.refreshed_bubbles,
        measure_calls: crep.measure_calls,
        unconverged_relaxations: crep.unconverged_relaxations,
        final_porosity: crep.final_porosity,
        final_sum_fraction: scene.sum_sphere_volume() / scene.periodic_box.volume(),
        final_box_edge_m: edge_m,
        final_unbalanced_force: stats.unbalanced_force,
        contacts: stats,
        timings,
    };
    Ok(Generated { scene, report })
}

/// Run the paper's recipe for each `count` and `seed` and print one line of timings and
/// statistics each (for benches: `cargo test --release --lib -- --ignored bench --nocapture`).
pub fn bench_print(counts: &[usize], seeds: &[u64], copts: &CompressionOptions) {
    for &n in counts {
        for &seed in seeds {
            let p = GeneratorParams {
                count: n,
                seed,
                ..Default::default()
            };
            let t = Instant::now();
            let verbose = std::env::var("BENCH_VERBOSE").is_ok();
            let t0 = Instant::now();
            let mut last_it = 0usize;
            let mut cb = |pr: Progress| {
                if verbose {
                    println!(
                        "  {:?} {:3} t {:.3} φ {:.4} por {:?} Fr {:.4} unbal {:.1e} iters +{}",
                        pr.stage,
                        pr.step,
                        t0.elapsed().as_secs_f64(),
                        pr.sum_fraction,
                        pr.porosity,
                        pr.max_force_ratio,
                        pr.unbalanced_force,
                        pr.minimiser_iterations.saturating_sub(last_it)
                    );
                    last_it = pr.minimiser_iterations;
                }
            };
            match generate_with(&p, copts, &mut cb) {
                Ok(g) => {
                    let r = &g.report;
                    let ssa_ratio = foamexport_measure::measure(&g.scene)
                        .map(|m| {
                            let free: f64 = g
                                .scene
                                .spheres
                                .iter()
                                .map(|s| 4.0 * std::f64::consts::PI * s.radius * s.radius)
                                .sum();
                            m.interface_area / free
                        })
                        .unwrap_or(f64::NAN);
                    let c = &r.contacts;
                    println!(
                        "N {n:6} seed {seed}: {:7.3} s (place {:.3}, relax {:.3}, measure {:.3}, bisect {:.3}) steps {} bis {} iters {} evals {} rebuilds {} | por {:.6} sum {:.4} SSA/free {:.4} z {:.3} rattlers {} δ/R̄ mean {:.4} p95 {:.4} max {:.4} Fr max {:.4} unbal {:.1e}",
                        t.elapsed().as_secs_f64(),
                        r.timings.placement,
                        r.timings.relaxation,
                        r.timings.measure,
                        r.timings.bisection,
                        r.compression_steps,
                        r.bisection_iterations,
                        r.minimiser_iterations,
                        r.force_evaluations,
                        r.list_rebuilds,
                        r.final_porosity,
                        r.final_sum_fraction,
                        ssa_ratio,
                        c.mean_coordination,
                        c.bubbles_without_contact,
                        c.overlap_ratio_mean,
                        c.overlap_ratio_p95,
                        c.overlap_ratio_max,
                        c.force_ratio_max,
                        r.final_unbalanced_force
                    );
                }
                Err(e) => println!("N {n:6} seed {seed}: error {e}"),
            }
        }
    }
}
