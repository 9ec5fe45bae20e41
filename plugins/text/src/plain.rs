//! Reader for a plain `x y z r` list (any text file that is not one of our own formats).
//!
//! Such a list carries no box, so the user must give one (`--box`); centres are wrapped into
//! `[0, L)` and periodic duplicates are folded with the same routine as SVPGen
//! ([`crate::fold`]), keeping the copy that was already inside the box.

use crate::fold::{fold, resolve_tolerance, Candidate};
use crate::input::{decode, numbered_lines, option_box, parse_sphere_tokens, read_bytes, validated};
use crate::text_format::{has_magic, MAGIC};
use foamexport_api::{PluginError, Provenance, ReadOptions, ReadOutcome, Reader, Scene, Sphere};
use std::path::Path;

/// Reader `plain`: the fallback, accepting any text file (no NUL byte in its head) that is
/// not JSON, not our text format and not an SVPGen `_sphin.txt`.
pub struct PlainReader;

/// The message when no `--box` was given.
pub const NO_BOX: &str = "a plain x y z r list carries no box: give --box L or Lx,Ly,Lz";

/// Read a plain list; see the module docs.
pub fn read_plain(path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
    let b = match options.box_edges {
        Some(e) => option_box(e)?,
        None => return Err(PluginError::in_file(path, "", NO_BOX)),
    };
    let tolerance = resolve_tolerance(options.fold_tolerance)?;
    let bytes = read_bytes(path)?;
    let text = decode(path, &bytes)?;

    let mut candidates = Vec::new();
    let mut wrapped = 0usize;
    for (n, line) in numbered_lines(text) {
        if n == 1 && line.starts_with("# foamexport spheres") && line.trim_end() != MAGIC {
            return Err(PluginError::at(
                path,
                n,
                line,
                format!("unsupported foamexport text version (this build reads {MAGIC:?})"),
            ));
        }
        let data = line.split('#').next().unwrap_or("");
        let toks: Vec<&str> = data
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .collect();
        if toks.is_empty() {
            continue;
        }
        let (c, r) = parse_sphere_tokens(path, n, line, &toks, &b, false)?;
        let inside = b.contains(c);
        if !inside {
            wrapped += 1;
        }
        candidates.push(Candidate {
            sphere: Sphere {
                centre: b.wrap(c),
                radius: r,
            },
            preferred: inside,
        });
    }
    if candidates.is_empty() {
        return Err(PluginError::in_file(path, "", "no spheres"));
    }

    let kept = fold(&b, &candidates, tolerance);
    let folded = candidates.len() - kept.len();
    let scene = validated(
        path,
        Scene {
            periodic_box: b,
            spheres: kept.iter().map(|&i| candidates[i].sphere).collect(),
            provenance: Provenance::default(),
        },
    )?;
    let mut notes = Vec::new();
    if wrapped > 0 {
        notes.push(format!("wrapped {wrapped} centres into the box [0, L)"));
    }
    if folded > 0 {
        notes.push(format!(
            "folded {folded} periodic duplicates (tolerance {tolerance:e} m)"
        ));
    }
    Ok(ReadOutcome {
        scene,
        folded_images: folded,
        notes,
    })
}

impl Reader for PlainReader {
    fn name(&self) -> &'static str {
        "plain"
    }

    fn accepts(&self, path: &Path, head: &[u8]) -> bool {
        let json = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        !json && !has_magic(head) && crate::svpgen::comin_path(path).is_none() && !head.contains(&0)
    }

    fn read(&self, path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
        read_plain(path, options)
    }
}
