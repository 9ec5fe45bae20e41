//! The foamexport text sphere list (`.txt`): a magic line, `# key value` header lines and one
//! `x y z r` line per sphere.
//!
//! It is the lossless, human-readable exchange format: floats are written with Rust's `{:e}`
//! (the shortest spelling that parses back to the same bits), so writing a scene and reading
//! it back gives the same scene bit for bit, and reading one of our files and writing it again
//! gives the same bytes. See `docs/formats.md`.

use crate::input::{
    decode, edge_problem, numbered_lines, parse_finite, parse_sphere_tokens, validated, AXES,
};
use foamexport_api::{PeriodicBox, PluginError, Provenance, ReadOptions, Scene, Sphere};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// First line of every file in this format.
pub const MAGIC: &str = "# foamexport spheres v1";

/// Header keys with a meaning of their own; they cannot be provenance parameter names.
pub const RESERVED_KEYS: [&str; 5] = ["box", "origin", "tool", "tool_version", "seed"];

/// Whether `head` (the first bytes of a file) starts with our magic line.
pub fn has_magic(head: &[u8]) -> bool {
    match head.strip_prefix(MAGIC.as_bytes()) {
        Some(rest) => rest.is_empty() || matches!(rest[0], b'\n' | b'\r' | b' ' | b'\t'),
        None => false,
    }
}

/// Refuse scenes this format cannot write so that they read back unchanged: invalid
/// geometry, or provenance strings that would break the line structure.
pub fn check_writable(scene: &Scene) -> Result<(), PluginError> {
    scene
        .validate()
        .map_err(|m| PluginError::BadInput(format!("cannot write text sphere list: {m}")))?;
    let p = &scene.provenance;
    let one_line = |what: &str, v: &str| {
        if v.contains(['\n', '\r']) {
            Err(PluginError::BadInput(format!(
                "cannot write text sphere list: {what} {v:?} contains a line break"
            )))
        } else {
            Ok(())
        }
    };
    one_line("tool", &p.tool)?;
    one_line("tool_version", &p.tool_version)?;
    for (k, v) in &p.parameters {
        if k.is_empty() || k.chars().any(char::is_whitespace) {
            return Err(PluginError::BadInput(format!(
                "cannot write text sphere list: parameter name {k:?} is empty or contains whitespace"
            )));
        }
        if RESERVED_KEYS.contains(&k.as_str()) {
            return Err(PluginError::BadInput(format!(
                "cannot write text sphere list: parameter name {k:?} is reserved for the header"
            )));
        }
        one_line(&format!("parameter {k}"), v)?;
    }
    Ok(())
}

/// Write `scene` in the text format (call [`check_writable`] first).
pub fn write_text(scene: &Scene, w: &mut dyn Write) -> std::io::Result<()> {
    let b = &scene.periodic_box;
    let p = &scene.provenance;
    writeln!(w, "{MAGIC}")?;
    writeln!(w, "# box {:e} {:e} {:e}", b.edges[0], b.edges[1], b.edges[2])?;
    // Bit test rather than `!= 0.0`, so that a -0 origin is written and reads back as -0.
    if b.origin.iter().any(|o| o.to_bits() != 0) {
        writeln!(
            w,
            "# origin {:e} {:e} {:e}",
            b.origin[0], b.origin[1], b.origin[2]
        )?;
    }
    if !p.tool.is_empty() {
        writeln!(w, "# tool {}", p.tool)?;
    }
    if !p.tool_version.is_empty() {
        writeln!(w, "# tool_version {}", p.tool_version)?;
    }
    if let Some(seed) = p.seed {
        writeln!(w, "# seed {seed}")?;
    }
    for (k, v) in &p.parameters {
        writeln!(w, "# {k} {v}")?;
    }
    for s in &scene.spheres {
        writeln!(
            w,
            "{:e} {:e} {:e} {:e}",
            s.centre[0], s.centre[1], s.centre[2], s.radius
        )?;
    }
    Ok(())
}

/// The scene as text bytes.
pub fn to_text_bytes(scene: &Scene) -> Vec<u8> {
    let mut v = Vec::new();
    // Writing to a Vec cannot fail.
    let _ = write_text(scene, &mut v);
    v
}

/// Split a `#` line into key and value: the key runs to the first whitespace, the value is
/// everything after that one whitespace character (spaces inside and at the end are kept).
fn split_header(line: &str) -> (&str, &str) {
    let rest = line[1..].trim_start();
    match rest.find(char::is_whitespace) {
        Some(i) => {
            let ws = rest[i..].chars().next().map_or(1, char::len_utf8);
            (&rest[..i], &rest[i + ws..])
        }
        None => (rest, ""),
    }
}

/// Parse a text sphere list already read into `bytes`; `path` is only used in messages.
pub fn parse_text(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Scene, PluginError> {
    let text = decode(path, bytes)?;
    let mut lines = numbered_lines(text);
    match lines.next() {
        None => {
            return Err(PluginError::at(
                path,
                1,
                "",
                format!("empty file: expected the first line {MAGIC:?}"),
            ))
        }
        Some((n, l)) if l.trim_end() != MAGIC => {
            return Err(PluginError::at(
                path,
                n,
                l,
                format!("not a foamexport text sphere list: the first line must be {MAGIC:?}"),
            ))
        }
        Some(_) => {}
    }

    let mut edges: Option<[f64; 3]> = None;
    let mut origin = [0.0f64; 3];
    let mut provenance = Provenance::default();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut bx: Option<PeriodicBox> = None;
    let mut spheres = Vec::new();

    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        if line.starts_with('#') {
            let (key, value) = split_header(line);
            if key.is_empty() {
                continue; // a bare `#`: an empty comment
            }
            if let Some(first) = seen.insert(key.to_string(), n) {
                return Err(PluginError::at(
                    path,
                    n,
                    key,
                    format!("header key repeated (first on line {first})"),
                ));
            }
            let geometric = key == "box" || key == "origin";
            if geometric && bx.is_some() {
                return Err(PluginError::at(
                    path,
                    n,
                    key,
                    "box header after the first sphere line",
                ));
            }
            match key {
                "box" | "origin" => {
                    let toks: Vec<&str> = value.split_whitespace().collect();
                    if toks.len() != 3 {
                        return Err(PluginError::at(
                            path,
                            n,
                            value,
                            format!("'# {key}' needs exactly 3 numbers"),
                        ));
                    }
                    let mut v = [0.0; 3];
                    for k in 0..3 {
                        v[k] = parse_finite(path, n, toks[k], &format!("{key} {}", AXES[k]))?;
                        if key == "box" {
                            if let Some(m) = edge_problem(v[k]) {
                                return Err(PluginError::at(path, n, toks[k], m));
                            }
                        }
                    }
                    if key == "box" {
                        edges = Some(v);
                    } else {
                        origin = v;
                    }
                }
                "tool" => provenance.tool = value.to_string(),
                "tool_version" => provenance.tool_version = value.to_string(),
                "seed" => {
                    let s = value
                        .parse::<u64>()
                        .map_err(|_| PluginError::at(path, n, value, "seed is not an unsigned integer"))?;
                    provenance.seed = Some(s);
                }
                _ => {
                    provenance.parameters.insert(key.to_string(), value.to_string());
                }
            }
            continue;
        }

        // A sphere line: the box must be known by now.
        let b = match bx {
            Some(b) => b,
            None => {
                let e = match edges.or(options.box_edges) {
                    Some(e) => e,
                    None => {
                        return Err(PluginError::at(
                            path,
                            n,
                            line,
                            "missing box: no '# box Lx Ly Lz' line before the first sphere \
                             (add one, or give --box)",
                        ))
                    }
                };
                if edges.is_none() {
                    crate::input::option_box(e)?;
                }
                let b = PeriodicBox { origin, edges: e };
                bx = Some(b);
                b
            }
        };
        let toks: Vec<&str> = line.split_whitespace().collect();
        let (c, r) = parse_sphere_tokens(path, n, line, &toks, &b, true)?;
        spheres.push(Sphere { centre: c, radius: r });
    }

    let periodic_box = match bx {
        Some(b) => b,
        None => {
            if edges.is_none() && options.box_edges.is_none() {
                return Err(PluginError::in_file(
                    path,
                    "",
                    "missing box: no '# box Lx Ly Lz' line",
                ));
            }
            return Err(PluginError::in_file(
                path,
                "",
                "no spheres: the file has no 'x y z r' lines",
            ));
        }
    };
    validated(
        path,
        Scene {
            periodic_box,
            spheres,
            provenance,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_split_keeps_inner_and_trailing_spaces() {
        assert_eq!(split_header("# note a  b "), ("note", "a  b "));
        assert_eq!(split_header("# key"), ("key", ""));
        assert_eq!(split_header("#"), ("", ""));
    }

    #[test]
    fn magic_detection() {
        assert!(has_magic(b"# foamexport spheres v1\n# box"));
        assert!(has_magic(b"# foamexport spheres v1"));
        assert!(!has_magic(b"# foamexport spheres v10\n"));
        assert!(!has_magic(b"1 2 3 4\n"));
    }
}
