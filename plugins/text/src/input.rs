//! Shared helpers for every reader in this crate: decoding a file as UTF-8, splitting it into
//! numbered lines, parsing one number, and the range checks a sphere must pass.
//!
//! Keeping these in one place means the text, SVPGen and plain readers reject the same bad
//! values with the same wording, and every error names the file, the 1-based line and the
//! offending token.

use foamexport_api::{PeriodicBox, PluginError, Scene};
use std::path::Path;

/// Read a whole file; an OS error names the path.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, PluginError> {
    std::fs::read(path).map_err(|e| PluginError::io(path, e))
}

/// The file as UTF-8 text; an invalid byte is reported at its line.
pub(crate) fn decode<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str, PluginError> {
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.strip_prefix('\u{feff}').unwrap_or(s)),
        Err(e) => {
            let good = &bytes[..e.valid_up_to()];
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            let bad = bytes
                .get(e.valid_up_to())
                .map(|b| format!("0x{b:02x}"))
                .unwrap_or_default();
            Err(PluginError::at(
                path,
                line,
                bad,
                "not UTF-8 text (is this a binary file?)",
            ))
        }
    }
}

/// `(1-based line number, line)` pairs; `\n` line ends, one trailing `\r` stripped, no empty
/// piece after a final newline.
pub(crate) fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let body = text.strip_suffix('\n').unwrap_or(text);
    let pieces = if text.is_empty() {
        None
    } else {
        Some(body.split('\n'))
    };
    pieces
        .into_iter()
        .flatten()
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
}

/// Parse one finite number; `what` names the field in the error ("radius", "x", …).
pub(crate) fn parse_finite(path: &Path, line: usize, token: &str, what: &str) -> Result<f64, PluginError> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(PluginError::at(
            path,
            line,
            token,
            format!("{what} is not a finite number"),
        )),
        Err(_) => Err(PluginError::at(
            path,
            line,
            token,
            format!("{what} is not a number"),
        )),
    }
}

/// Why a box edge is unusable, if it is.
pub(crate) fn edge_problem(edge: f64) -> Option<String> {
    if edge.is_finite() && edge > 0.0 {
        None
    } else {
        Some(format!("box edge {edge:e} is not a positive finite length"))
    }
}

/// Why `r` cannot be a sphere radius in `b`, if it cannot.
pub(crate) fn radius_problem(r: f64, b: &PeriodicBox) -> Option<String> {
    if !(r.is_finite() && r > 0.0) {
        Some("radius must be a finite length > 0".to_string())
    } else if r >= b.min_edge() {
        Some(format!(
            "radius {r:e} is not smaller than the smallest box edge {:e}",
            b.min_edge()
        ))
    } else {
        None
    }
}

/// Why coordinate `c` on `axis` is outside `[origin, origin + edge)` of `b`, if it is.
pub(crate) fn centre_problem(c: f64, axis: usize, b: &PeriodicBox) -> Option<String> {
    let lo = b.origin[axis];
    let hi = lo + b.edges[axis];
    if c.is_finite() && c >= lo && c < hi {
        None
    } else {
        Some(format!(
            "{} coordinate outside the box [{lo:e}, {hi:e})",
            AXES[axis]
        ))
    }
}

/// Axis names for messages.
pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];

/// One `x y z r` sphere line, already split into tokens: exactly four finite numbers with the
/// radius in range for `b`, and, if `centres_inside`, each centre coordinate inside `b`
/// (checked axis by axis as it is parsed). Errors name the file, the line and the token.
pub(crate) fn parse_sphere_tokens(
    path: &Path,
    n: usize,
    line: &str,
    toks: &[&str],
    b: &PeriodicBox,
    centres_inside: bool,
) -> Result<([f64; 3], f64), PluginError> {
    if toks.len() != 4 {
        return Err(PluginError::at(
            path,
            n,
            line,
            format!("expected 4 fields 'x y z r', found {}", toks.len()),
        ));
    }
    let mut c = [0.0; 3];
    for k in 0..3 {
        c[k] = parse_finite(path, n, toks[k], AXES[k])?;
        if centres_inside {
            if let Some(m) = centre_problem(c[k], k, b) {
                return Err(PluginError::at(path, n, toks[k], m));
            }
        }
    }
    let r = parse_finite(path, n, toks[3], "radius")?;
    if let Some(m) = radius_problem(r, b) {
        return Err(PluginError::at(path, n, toks[3], m));
    }
    Ok((c, r))
}

/// Box edges given by the user (`--box`), checked.
pub(crate) fn option_box(edges: [f64; 3]) -> Result<PeriodicBox, PluginError> {
    for e in edges {
        if let Some(m) = edge_problem(e) {
            return Err(PluginError::BadInput(format!("--box: {m}")));
        }
    }
    Ok(PeriodicBox {
        origin: [0.0; 3],
        edges,
    })
}

/// Run the scene's own invariant check and report a failure against the file.
pub(crate) fn validated(path: &Path, scene: Scene) -> Result<Scene, PluginError> {
    match scene.validate() {
        Ok(()) => Ok(scene),
        Err(m) => Err(PluginError::in_file(path, "", m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_numbered_from_one_without_trailing_piece() {
        let v: Vec<_> = numbered_lines("a\r\nb\n").collect();
        assert_eq!(v, vec![(1, "a"), (2, "b")]);
        assert_eq!(numbered_lines("").count(), 0);
        assert_eq!(numbered_lines("\n").collect::<Vec<_>>(), vec![(1, "")]);
    }

    #[test]
    fn invalid_utf8_names_the_line() {
        let e = decode(Path::new("f.txt"), b"a\nb\xff\n").unwrap_err();
        assert!(e.to_string().contains("f.txt:2"), "{e}");
    }
}
