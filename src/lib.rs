//! foamexport: periodic spherical-void-phase foam REVs from statistics.
//!
//! The pipeline, one module per stage: scene model (`foamexport-api`) → [`generator`]
//! (distribution, placement, contact law, compression) → exact measures
//! (`foamexport-measure`) → exporters (one plugin crate each) → checks. The CLI side:
//! [`cli`] (arguments) → [`app`] (the job) → [`registry`] / [`external`] (plugins) →
//! [`report`] and [`summary`]. Sweeps: [`sweep`] (the plan, for Snakemake or Slurm) and
//! [`summarize`] (statistics of the runs' reports).

pub mod app;
pub mod bench;
pub mod brep_stage;
pub mod cli;
pub mod contact;
pub mod external;
pub mod generate;
pub mod generator;
pub mod measures;
pub mod pairwise;
pub mod plots;
pub mod preview;
pub mod registry;
pub mod report;
pub mod summarize;
pub mod summary;
pub mod sweep;

use foamexport_api::PluginError;

/// The process exit code for an error: 2 for bad input, 1 for anything else, or an external
/// plugin's own code.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    for cause in e.chain() {
        if let Some(p) = cause.downcast_ref::<PluginError>() {
            return p.exit_code();
        }
        if cause.downcast_ref::<foamexport_measure::MeasureError>().is_some() {
            return 2;
        }
        if let Some(g) = cause.downcast_ref::<generator::GenerateError>() {
            return generate_exit_code(g);
        }
        if let Some(e) = cause.downcast_ref::<sweep::SweepError>() {
            return e.exit_code();
        }
        if let Some(e) = cause.downcast_ref::<summarize::SummarizeError>() {
            return e.exit_code();
        }
    }
    1
}

/// Parameters that cannot be met (bad values, a target the force cap forbids, no room to place
/// a bubble) are bad input (2); a solver that fails on good input is a failure (1).
fn generate_exit_code(e: &generator::GenerateError) -> i32 {
    use generator::GenerateError as G;
    match e {
        G::InvalidParameter { .. }
        | G::DistributionFile { .. }
        | G::Io { .. }
        | G::Placement { .. }
        | G::ForceRatioExceeded { .. } => 2,
        _ => 1,
    }
}
