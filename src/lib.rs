//! foamexport: periodic spherical-void-phase foam REVs from statistics.
//!
//! The pipeline, one module per stage: scene model (`foamexport-api`) → [`generator`]
//! (distribution, placement, contact law, compression) → exact measures
//! (`foamexport-measure`) → exporters (one plugin crate each) → checks. The CLI side:
//! [`cli`] (arguments) → [`app`] (the job) → [`registry`] / [`external`] (plugins) →
//! [`report`] and [`summary`].

pub mod app;
pub mod bench;
pub mod cli;
pub mod contact;
pub mod external;
pub mod generate;
pub mod generator;
pub mod measures;
pub mod registry;
pub mod report;
pub mod summary;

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
    }
    1
}
