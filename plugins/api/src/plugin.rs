//! The exporter, reader and check interface (meshio-style: one registry by name and file
//! extension, implemented by one crate per format).

use crate::{OutputSet, PluginError, Scene};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options every exporter may read. Lengths in metres.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ExportOptions {
    /// Maximum distance of a tessellation from the exact surface, metres; `None` = the
    /// plugin's documented default (a fraction of the mean radius).
    pub tolerance: Option<f64>,
    /// Format-specific options by name (`stl-engine` → `manifold`, …), as given on the CLI.
    pub extra: BTreeMap<String, String>,
}

/// Options for readers.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Box edges (metres) for formats that carry none (a plain `x y z r` list); overrides
    /// nothing in formats that do.
    pub box_edges: Option<[f64; 3]>,
    /// Distance (metres) below which two spheres are the same bubble when periodic images
    /// are folded back. `None` = the reader's default (1 µm for SVPGen's 6-digit files).
    pub fold_tolerance: Option<f64>,
}

/// What a reader returns: the scene and what it had to do to get it.
#[derive(Debug, Clone)]
pub struct ReadOutcome {
    /// The primitives, one per bubble, centres wrapped into the box.
    pub scene: Scene,
    /// Periodic images folded back onto a primitive (0 for formats without images).
    pub folded_images: usize,
    /// Human-readable notes (e.g. "box centred on the origin: shifted by L/2").
    pub notes: Vec<String>,
}

/// The result of one check: a named property, pass/fail, and the figures behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckOutcome {
    /// Short name, e.g. `text-roundtrip`.
    pub name: String,
    /// The file checked.
    pub file: PathBuf,
    /// Whether the property holds.
    pub passed: bool,
    /// Figures behind the verdict (counts, errors), by name.
    pub figures: BTreeMap<String, f64>,
    /// One line saying what was checked and, on failure, what differed.
    pub message: String,
}

/// A built-in exporter: one format, one crate.
pub trait Exporter: Send + Sync {
    /// Name used with `--format` (e.g. `txt`).
    fn name(&self) -> &'static str;
    /// File-name suffixes this exporter writes after the prefix (e.g. `[".txt"]`,
    /// `["_fluid.stl", "_solid.stl"]`); also used by `foamexport check` to find the plugin.
    fn suffixes(&self) -> &'static [&'static str];
    /// Write the files for `scene` under `prefix` into `out` (pending, not yet renamed), and
    /// check them there; a failed check is an error, and then nothing is committed.
    fn export(
        &self,
        scene: &Scene,
        options: &ExportOptions,
        prefix: &Path,
        out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError>;
    /// Check existing files written by this exporter.
    fn check(&self, files: &[PathBuf], options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError>;
}

/// A built-in reader of sphere lists.
pub trait Reader: Send + Sync {
    /// Name (e.g. `svpgen`).
    fn name(&self) -> &'static str;
    /// Whether this reader takes `path` (by its name, and if needed its first bytes).
    fn accepts(&self, path: &Path, head: &[u8]) -> bool;
    /// Read the file.
    fn read(&self, path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError>;
}

/// Path `prefix` + `suffix` (`out` + `.txt` → `out.txt`), keeping the prefix's directory.
pub fn output_path(prefix: &Path, suffix: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}
