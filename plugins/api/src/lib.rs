//! # foamexport-api
//!
//! The scene model and the plugin interface that every foamexport exporter and reader
//! implements. Plugins depend on this crate only, never on the `foamexport` binary, so a format
//! can be added as one crate under `plugins/` plus one registry line.
//!
//! **Units.** Every length in this crate is in SI metres; volumes in m³, areas in m².
//!
//! Current status: scene model, error type, atomic output writing and the
//! exporter/reader/check traits are stable enough for the text plugin; the geometric plugins
//! (STL, STEP, .geo) will add fields to [`ExportOptions`] as they land.

pub mod atomic;
pub mod error;
pub mod plugin;
pub mod scene;

pub use atomic::{OutputSet, PendingFile};
pub use error::{PluginError, SourceLocation};
pub use plugin::{CheckOutcome, ExportOptions, Exporter, ReadOptions, ReadOutcome, Reader};
pub use scene::{PeriodicBox, Provenance, Scene, Sphere};
