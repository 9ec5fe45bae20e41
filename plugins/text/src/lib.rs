//! # foamexport-text
//!
//! The lossless sphere lists (text `.txt` and JSON `.json`: writers, readers, round-trip
//! checks) and the bridge readers for SVPGen output and plain `x y z r` lists. Formats are
//! described in `docs/formats.md`.
//!
//! Modules, one job each:
//! - [`text_format`], [`json_format`]: serialise and parse our two formats;
//! - [`lossless`]: the exporter/reader pair for those, with the export-then-check flow;
//! - [`check`]: the bit-exact and byte-exact round-trip comparisons;
//! - [`svpgen`], [`plain`]: readers for foreign sphere lists;
//! - [`fold`]: folding periodic images onto one primitive per bubble (shared by both);
//! - `input`: decoding, line numbering, number parsing and range checks (crate-private).

pub mod check;
pub mod fold;
mod input;
pub mod json_format;
pub mod lossless;
pub mod plain;
pub mod svpgen;
pub mod text_format;

use foamexport_api::{Exporter, Reader};

/// The exporters this crate provides: `txt`, then `json`.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    vec![
        Box::new(lossless::FormatExporter(&lossless::TXT)),
        Box::new(lossless::FormatExporter(&lossless::JSON)),
    ]
}

/// The readers this crate provides, **in dispatch order**: the caller asks each in turn
/// whether it `accepts(path, head)` and uses the first that does.
///
/// 1. `json`: the extension is `.json`;
/// 2. `txt`: the first line is our magic `# foamexport spheres v1` (whatever the extension);
/// 3. `svpgen`: the file name ends in `_sphin.txt`;
/// 4. `plain`: anything else that looks like text (the fallback).
///
/// The order matters: `txt` and `svpgen` do not exclude each other, so a `_sphin.txt` that
/// starts with our magic is read as `txt` only because `txt` comes first. (`plain` does
/// exclude the other three, so it is safe as the fallback in any order.)
pub fn readers() -> Vec<Box<dyn Reader>> {
    vec![
        Box::new(lossless::FormatReader(&lossless::JSON)),
        Box::new(lossless::FormatReader(&lossless::TXT)),
        Box::new(svpgen::SvpgenReader),
        Box::new(plain::PlainReader),
    ]
}
