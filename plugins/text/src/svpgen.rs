//! Reader for SVPGen output (`X_sphin.txt` with its companion `X_comin.txt`).
//!
//! SVPGen writes a box centred on the origin (`[-L/2, L/2)`) and lists every bubble that
//! crosses the boundary once per periodic image. We shift centres by `+L/2`, wrap them into
//! `[0, L)` and fold the images back (see [`crate::fold`]), keeping the copy that was inside
//! the centred box. The primitive count in `_comin.txt` is then a free consistency check: if
//! folding does not give exactly that many bubbles, the tolerance or the files are wrong, and
//! we say so rather than export a wrong foam.

use crate::fold::{fold, resolve_tolerance, Candidate};
use crate::input::{decode, edge_problem, numbered_lines, parse_finite, parse_sphere_tokens, read_bytes};
use foamexport_api::{PeriodicBox, PluginError, Provenance, ReadOptions, ReadOutcome, Reader, Scene, Sphere};
use std::path::{Path, PathBuf};

/// File-name ending of the sphere list.
pub const SPHIN_SUFFIX: &str = "_sphin.txt";
/// File-name ending of the companion parameter file.
pub const COMIN_SUFFIX: &str = "_comin.txt";

/// Reader `svpgen`: accepts paths ending in `_sphin.txt`.
pub struct SvpgenReader;

/// `X_comin.txt` beside `X_sphin.txt` (`None` if `sphin` does not end in `_sphin.txt`).
pub fn comin_path(sphin: &Path) -> Option<PathBuf> {
    let name = sphin.file_name()?.to_str()?;
    let stem = name.strip_suffix(SPHIN_SUFFIX)?;
    Some(sphin.with_file_name(format!("{stem}{COMIN_SUFFIX}")))
}

/// The numbers of `_comin.txt`, each with its line and original spelling.
struct Comin {
    edges: [f64; 3],
    porosity: String,
    mean_radius: String,
    count: usize,
    count_token: String,
    count_line: usize,
    count_with_images: usize,
    count_with_images_token: String,
}

fn parse_comin(path: &Path) -> Result<Comin, PluginError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(PluginError::in_file(
                path,
                "",
                "missing SVPGen companion file: the box and counts of an X_sphin.txt are in \
                 X_comin.txt beside it",
            ))
        }
        Err(e) => return Err(PluginError::io(path, e)),
    };
    let text = decode(path, &bytes)?;
    let tokens: Vec<(usize, &str)> = numbered_lines(text)
        .flat_map(|(n, l)| l.split_whitespace().map(move |t| (n, t)))
        .collect();
    if tokens.len() != 7 {
        // Point at the first extra number, or after the last one if some are missing.
        let (n, t) = match tokens.get(7) {
            Some(&(n, t)) => (n, t),
            None => (tokens.last().map_or(1, |&(n, _)| n), ""),
        };
        return Err(PluginError::at(
            path,
            n,
            t,
            format!(
                "expected 7 numbers (Lx, Ly, Lz, porosity, mean radius, primitive count, count \
                 with images), found {}",
                tokens.len()
            ),
        ));
    }
    let names = ["Lx", "Ly", "Lz", "porosity", "mean radius"];
    let mut v = [0.0; 5];
    for k in 0..5 {
        let (n, t) = tokens[k];
        v[k] = parse_finite(path, n, t, names[k])?;
        if k < 3 {
            if let Some(m) = edge_problem(v[k]) {
                return Err(PluginError::at(path, n, t, m));
            }
        }
    }
    let count = |i: usize, what: &str| -> Result<usize, PluginError> {
        let (n, t) = tokens[i];
        t.parse::<usize>()
            .map_err(|_| PluginError::at(path, n, t, format!("{what} is not a whole number")))
    };
    Ok(Comin {
        edges: [v[0], v[1], v[2]],
        porosity: tokens[3].1.to_string(),
        mean_radius: tokens[4].1.to_string(),
        count: count(5, "primitive count")?,
        count_token: tokens[5].1.to_string(),
        count_line: tokens[5].0,
        count_with_images: count(6, "count with images")?,
        count_with_images_token: tokens[6].1.to_string(),
    })
}

/// Read an SVPGen pair; see the module docs.
pub fn read_svpgen(path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
    let tolerance = resolve_tolerance(options.fold_tolerance)?;
    let comin_file = comin_path(path).ok_or_else(|| {
        PluginError::in_file(path, "", format!("an SVPGen file name ends in {SPHIN_SUFFIX}"))
    })?;
    let comin = parse_comin(&comin_file)?;
    let b = PeriodicBox {
        origin: [0.0; 3],
        edges: comin.edges,
    };

    let bytes = read_bytes(path)?;
    let text = decode(path, &bytes)?;
    let mut candidates = Vec::new();
    for (n, line) in numbered_lines(text) {
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.is_empty() {
            continue;
        }
        let (raw, r) = parse_sphere_tokens(path, n, line, &toks, &b, false)?;
        let shifted = [
            raw[0] + 0.5 * b.edges[0],
            raw[1] + 0.5 * b.edges[1],
            raw[2] + 0.5 * b.edges[2],
        ];
        candidates.push(Candidate {
            sphere: Sphere {
                centre: b.wrap(shifted),
                radius: r,
            },
            preferred: (0..3).all(|k| raw[k].abs() <= 0.5 * b.edges[k]),
        });
    }
    if candidates.is_empty() {
        return Err(PluginError::in_file(path, "", "no spheres"));
    }

    let kept = fold(&b, &candidates, tolerance);
    let folded = candidates.len() - kept.len();
    if kept.len() != comin.count {
        return Err(PluginError::at(
            &comin_file,
            comin.count_line,
            comin.count_token.clone(),
            format!(
                "{} folds to {} primitives ({} lines, {} images folded at tolerance {:e} m) but \
                 the primitive count here is {}",
                path.display(),
                kept.len(),
                candidates.len(),
                folded,
                tolerance,
                comin.count
            ),
        ));
    }

    let mut provenance = Provenance {
        tool: "svpgen".to_string(),
        ..Provenance::default()
    };
    let p = &mut provenance.parameters;
    p.insert("svpgen_porosity".into(), comin.porosity);
    p.insert("svpgen_mean_radius".into(), comin.mean_radius);
    p.insert("svpgen_count".into(), comin.count_token.clone());
    p.insert(
        "svpgen_count_with_images".into(),
        comin.count_with_images_token.clone(),
    );
    let scene = crate::input::validated(
        path,
        Scene {
            periodic_box: b,
            spheres: kept.iter().map(|&i| candidates[i].sphere).collect(),
            provenance,
        },
    )?;

    let mut notes = vec![
        "SVPGen box is centred on the origin: centres shifted by L/2 and wrapped into [0, L)".to_string(),
        format!(
            "folded {folded} periodic images onto {} primitives (tolerance {tolerance:e} m)",
            kept.len()
        ),
    ];
    if candidates.len() != comin.count_with_images {
        notes.push(format!(
            "{} lists {} spheres but {} gives {} with images",
            path.display(),
            candidates.len(),
            comin_file.display(),
            comin.count_with_images
        ));
    }
    Ok(ReadOutcome {
        scene,
        folded_images: folded,
        notes,
    })
}

impl Reader for SvpgenReader {
    fn name(&self) -> &'static str {
        "svpgen"
    }

    fn accepts(&self, path: &Path, _head: &[u8]) -> bool {
        comin_path(path).is_some()
    }

    fn read(&self, path: &Path, options: &ReadOptions) -> Result<ReadOutcome, PluginError> {
        read_svpgen(path, options)
    }
}
