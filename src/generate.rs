//! From CLI arguments to a generated scene (the generator lives in [`crate::generator`]).

use crate::cli::RunArgs;
use crate::report::Report;
use foamexport_api::{PluginError, Scene};

/// Generate the scene the arguments ask for and record the generator's report.
pub fn from_args(_args: &RunArgs, _report: &mut Report) -> anyhow::Result<Scene> {
    Err(PluginError::NotAvailable("generator (use --input FILE)".into()).into())
}
