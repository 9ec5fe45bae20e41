//! External exporter plugins: an executable `foamexport-X` on PATH.
//!
//! Protocol (documented in `docs/plugins.md`): the scene is written as foamexport JSON on the
//! plugin's stdin, the output prefix is its only argument, `FOAMEXPORT_PROTOCOL=1` and
//! `FOAMEXPORT_VERSION` are set in its environment; its stderr is passed through and a
//! non-zero exit code becomes foamexport's exit code.

use foamexport_api::{PluginError, Scene};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// Run `program` on `scene` with output prefix `prefix`.
pub fn run_external(name: &str, program: &Path, scene: &Scene, prefix: &Path) -> Result<(), PluginError> {
    let json = foamexport_text::json_format::to_json_bytes(scene);
    let mut child = Command::new(program)
        .arg(prefix)
        .env("FOAMEXPORT_PROTOCOL", "1")
        .env("FOAMEXPORT_VERSION", env!("CARGO_PKG_VERSION"))
        .stdin(Stdio::piped())
        .stdout(Stdio::inherit())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| PluginError::io(program, e))?;
    if let Some(mut stdin) = child.stdin.take() {
        // A plugin that exits without reading its input is not an error of ours: a broken
        // pipe here is reported through its exit status below.
        let _ = stdin.write_all(&json);
    }
    let status = child.wait().map_err(|e| PluginError::io(program, e))?;
    if status.success() {
        Ok(())
    } else {
        let code = status.code().unwrap_or(1);
        Err(PluginError::External {
            message: format!(
                "external plugin '{name}' ({}) failed with exit code {code}",
                program.display()
            ),
            exit_code: if code == 0 { 1 } else { code },
        })
    }
}
