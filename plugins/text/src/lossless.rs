//! Exporter and reader for our own lossless formats (text and JSON).
//!
//! Both formats share one flow, described by a [`Format`]: refuse scenes that cannot be
//! written faithfully, write to a pending temporary file, re-read that file and compare it
//! with the scene bit for bit, and only then hand it to the [`OutputSet`]. A failed check
//! returns [`PluginError::CheckFailed`] and the temporary file is dropped (deleted).

use crate::check::{canonical_roundtrip, scene_roundtrip};
use crate::input::read_bytes;
use crate::{json_format, text_format};
use foamexport_api::plugin::output_path;
use foamexport_api::{
    CheckOutcome, ExportOptions, Exporter, OutputSet, PendingFile, PluginError, ReadOptions, ReadOutcome,
    Reader, Scene,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// One lossless format: its names and its writer and parser.
pub struct Format {
    /// Exporter and reader name (`txt`, `json`).
    pub name: &'static str,
    /// Suffixes written after the output prefix.
    pub suffixes: &'static [&'static str],
    /// Name of the round-trip check.
    pub check_name: &'static str,
    /// Refuse a scene the format cannot write so that it reads back unchanged.
    pub check_writable: fn(&Scene) -> Result<(), PluginError>,
    /// Serialise.
    pub write: fn(&Scene, &mut dyn Write) -> std::io::Result<()>,
    /// Parse bytes (the path is for messages only).
    pub parse: fn(&Path, &[u8], &ReadOptions) -> Result<Scene, PluginError>,
    /// Whether a file (name and first bytes) is in this format.
    pub accepts: fn(&Path, &[u8]) -> bool,
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// The text sphere list.
pub static TXT: Format = Format {
    name: "txt",
    suffixes: &[".txt"],
    check_name: "txt-roundtrip",
    check_writable: text_format::check_writable,
    write: text_format::write_text,
    parse: text_format::parse_text,
    accepts: |_, head| text_format::has_magic(head),
};

/// The JSON scene.
pub static JSON: Format = Format {
    name: "json",
    suffixes: &[".json"],
    check_name: "json-roundtrip",
    check_writable: json_format::check_writable,
    write: json_format::write_json,
    parse: json_format::parse_json,
    accepts: |path, _| has_extension(path, "json"),
};

/// Exporter for a lossless [`Format`].
pub struct FormatExporter(pub &'static Format);

/// Reader for a lossless [`Format`].
pub struct FormatReader(pub &'static Format);

impl Exporter for FormatExporter {
    fn name(&self) -> &'static str {
        self.0.name
    }

    fn suffixes(&self) -> &'static [&'static str] {
        self.0.suffixes
    }

    fn export(
        &self,
        scene: &Scene,
        _options: &ExportOptions,
        prefix: &Path,
        out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError> {
        let f = self.0;
        (f.check_writable)(scene)?;
        let target = output_path(prefix, f.suffixes[0]);
        let pending = PendingFile::write_with(&target, |w| (f.write)(scene, w))?;
        let bytes = read_bytes(pending.temp_path())?;
        let reread = (f.parse)(&target, &bytes, &ReadOptions::default()).map_err(|e| {
            PluginError::CheckFailed(format!(
                "{}: {}: the file just written does not read back: {e}",
                f.check_name,
                target.display()
            ))
        })?;
        let outcome = scene_roundtrip(f.check_name, &target, scene, &reread);
        if !outcome.passed {
            return Err(PluginError::CheckFailed(format!(
                "{}: {}",
                f.check_name, outcome.message
            )));
        }
        out.push(pending);
        Ok(vec![outcome])
    }

    /// Canonical-form check of existing files: re-read, re-serialise, compare bytes. A file
    /// that reads but differs gives an outcome with `passed == false`; one that does not read
    /// is an error.
    fn check(&self, files: &[PathBuf], _options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError> {
        let f = self.0;
        files
            .iter()
            .map(|file| {
                let bytes = read_bytes(file)?;
                let scene = (f.parse)(file, &bytes, &ReadOptions::default())?;
                let mut rewritten = Vec::with_capacity(bytes.len());
                (f.write)(&scene, &mut rewritten).map_err(|e| PluginError::io(file, e))?;
                Ok(canonical_roundtrip(
                    f.check_name,
                    file,
                    scene.spheres.len(),
                    &bytes,
                    &rewritten,
                ))
            })
            .collect()
    }
}

impl Reader for FormatReader {
    fn name(&self) -> &'static str {
        self.0.name
    }

    fn accepts(&self, path: &Path, head: &[u8]) -> bool {
        (self.0.accepts)(path, head)
    }

    fn read(&self, path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
        let bytes = read_bytes(path)?;
        let scene = (self.0.parse)(path, &bytes, options)?;
        Ok(ReadOutcome {
            scene,
            folded_images: 0,
            notes: Vec::new(),
        })
    }
}
