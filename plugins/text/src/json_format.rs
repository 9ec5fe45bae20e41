//! The JSON scene (`.json`): the [`Scene`] as pretty-printed JSON with a `format` tag and a
//! `version`, for tools that would rather not parse our text format.
//!
//! It carries exactly what the text format carries (box, spheres, all provenance), and
//! serde_json's `float_roundtrip` makes numbers exact, so json → scene → txt reproduces the
//! original txt byte for byte.
//!
//! The on-disk layout is a mirror struct rather than `#[serde(flatten)]` over `Scene`:
//! flatten buffers the whole object before the inner fields are decoded, which makes
//! serde_json report every type error at the end of the file instead of at the bad value.
//! The conversions destructure `Scene` exhaustively, so a field added to `Scene` is a compile
//! error here rather than silently dropped.

use crate::input::{centre_problem, edge_problem, radius_problem, validated};
use foamexport_api::{PeriodicBox, PluginError, Provenance, ReadOptions, Scene, Sphere};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// Value of the top-level `"format"` field.
pub const FORMAT_TAG: &str = "foamexport-scene";
/// Value of the top-level `"version"` field.
pub const VERSION: u64 = 1;

#[derive(Serialize)]
struct JsonOut<'a> {
    format: &'static str,
    version: u64,
    #[serde(rename = "box")]
    periodic_box: &'a PeriodicBox,
    spheres: &'a [Sphere],
    provenance: &'a Provenance,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonIn {
    format: String,
    version: u64,
    #[serde(rename = "box")]
    periodic_box: PeriodicBox,
    spheres: Vec<Sphere>,
    #[serde(default)]
    provenance: Provenance,
}

/// Refuse scenes that would not read back (JSON has no NaN or infinity).
pub fn check_writable(scene: &Scene) -> Result<(), PluginError> {
    scene
        .validate()
        .map_err(|m| PluginError::BadInput(format!("cannot write JSON scene: {m}")))
}

/// Write `scene` as pretty JSON with a final newline.
pub fn write_json(scene: &Scene, w: &mut dyn Write) -> std::io::Result<()> {
    let Scene {
        periodic_box,
        spheres,
        provenance,
    } = scene;
    let out = JsonOut {
        format: FORMAT_TAG,
        version: VERSION,
        periodic_box,
        spheres,
        provenance,
    };
    let s = serde_json::to_string_pretty(&out).map_err(std::io::Error::other)?;
    w.write_all(s.as_bytes())?;
    w.write_all(b"\n")
}

/// 1-based line of the first occurrence of `needle` in `text` (1 if absent).
fn line_of(text: &str, needle: &str) -> usize {
    text.find(needle)
        .map_or(1, |i| 1 + text[..i].matches('\n').count())
}

/// A serde_json error located at its line, with the text of that line as the value.
fn serde_error(path: &Path, text: &str, e: &serde_json::Error) -> PluginError {
    let line = e.line();
    if line == 0 {
        return PluginError::in_file(path, "", format!("invalid JSON scene: {e}"));
    }
    let snippet: String = text
        .lines()
        .nth(line - 1)
        .unwrap_or("")
        .trim()
        .chars()
        .take(60)
        .collect();
    PluginError::at(
        path,
        line,
        snippet,
        format!("invalid JSON scene (column {}): {e}", e.column()),
    )
}

/// Parse a JSON scene already read into `bytes`; `path` is only used in messages.
pub fn parse_json(path: &Path, bytes: &[u8], _options: &ReadOptions) -> Result<Scene, PluginError> {
    let text = crate::input::decode(path, bytes)?;
    if text.trim().is_empty() {
        return Err(PluginError::at(path, 1, "", "empty file: expected a JSON scene"));
    }
    let JsonIn {
        format,
        version,
        periodic_box,
        spheres,
        provenance,
    } = serde_json::from_str(text).map_err(|e| serde_error(path, text, &e))?;
    if format != FORMAT_TAG {
        return Err(PluginError::at(
            path,
            line_of(text, "\"format\""),
            format,
            format!("not a foamexport JSON scene: \"format\" must be {FORMAT_TAG:?}"),
        ));
    }
    if version != VERSION {
        return Err(PluginError::at(
            path,
            line_of(text, "\"version\""),
            version.to_string(),
            format!("unsupported JSON scene version (this build reads {VERSION})"),
        ));
    }
    for k in 0..3 {
        if let Some(m) = edge_problem(periodic_box.edges[k]) {
            return Err(PluginError::in_file(
                path,
                format!("{:e}", periodic_box.edges[k]),
                format!("box.edges[{k}]: {m}"),
            ));
        }
    }
    if spheres.is_empty() {
        return Err(PluginError::in_file(path, "", "no spheres: \"spheres\" is empty"));
    }
    for (i, s) in spheres.iter().enumerate() {
        for (k, &c) in s.centre.iter().enumerate() {
            if let Some(m) = centre_problem(c, k, &periodic_box) {
                return Err(PluginError::in_file(
                    path,
                    format!("{c:e}"),
                    format!("spheres[{i}].centre: {m}"),
                ));
            }
        }
        if let Some(m) = radius_problem(s.radius, &periodic_box) {
            return Err(PluginError::in_file(
                path,
                format!("{:e}", s.radius),
                format!("spheres[{i}].radius: {m}"),
            ));
        }
    }
    validated(
        path,
        Scene {
            periodic_box,
            spheres,
            provenance,
        },
    )
}

/// The scene as JSON bytes.
pub fn to_json_bytes(scene: &Scene) -> Vec<u8> {
    let mut v = Vec::new();
    // Writing to a Vec cannot fail, and a Scene always serialises.
    let _ = write_json(scene, &mut v);
    v
}
