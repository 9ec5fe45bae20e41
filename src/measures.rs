//! The exact measures of a scene, added to the report.

use crate::cli::RunArgs;
use crate::report::Report;
use foamexport_api::Scene;

/// Measure `scene` and store the figures in `report`.
pub fn add_to_report(scene: &Scene, _args: &RunArgs, report: &mut Report) -> anyhow::Result<()> {
    let m = report.time("measure", || foamexport_measure::measure(scene))?;
    report.set("porosity", m.porosity);
    Ok(())
}
