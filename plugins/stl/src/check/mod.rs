//! Checks of STL meshes. After an export they run on the in-memory mesh, built exactly as a
//! reader decodes the written files, and the written bytes are verified to decode to it
//! bit for bit ([`memory`]); `foamexport check` reads the files ([`read`]). Vertices are
//! merged by exact equality of their coordinates, as STL readers do.
//!
//! * `stl-manifold` (per file, [`manifold`], [`intersect`]): every edge in exactly two
//!   triangles with opposite directions, every vertex fan a single disk (no bow-tie
//!   vertices), no degenerate (repeated vertex or |cross| ≤ 1e-14·l²) or duplicate
//!   triangles, no proper crossing of a triangle edge through another triangle (uniform
//!   grid + Shewchuk's exact `orient3d`; pairs that share an edge are not tested, pairs that
//!   share one vertex only with the edges away from it). Figures: triangles, vertices,
//!   shells, Euler characteristic, genus, minimum angle, volume.
//! * `stl-periodic` (per file, [`periodic`]): for each axis, the nodes on the min and max
//!   box planes (the bounding box of all files checked together) have the same two other
//!   coordinates to the last bit, and so do the side triangles.
//! * `stl-volume` / `stl-interface` (pair, [`pair`]): fluid + solid = box volume to 1e-9
//!   relative; the interface triangles (not lying in one box plane) of the two files are
//!   the same with opposite orientation.

pub mod intersect;
pub mod manifold;
pub mod memory;
pub mod pair;
pub mod periodic;
pub mod read;

pub use intersect::self_intersections;
pub use manifold::{figures, manifold_outcome, Figures};
pub use pair::pair_outcomes;
pub use periodic::periodic_outcome;
pub use read::{parse_stl, read_stl, StlMesh};

use crate::geom::P;
use foamexport_api::CheckOutcome;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The box corners as the written files give them: scaled by the unit factor `k`, rounded to
/// f32 for binary STL (the periodic and side checks compare file coordinates with these).
pub fn box_in_file(b: &foamexport_api::PeriodicBox, k: f64, binary: bool) -> (P, P) {
    let f = |x: f64| if binary { (x * k) as f32 as f64 } else { x * k };
    let lo = [0, 1, 2].map(|a| f(b.origin[a]));
    let hi = [0, 1, 2].map(|a| f(b.origin[a] + b.edges[a]));
    (lo, hi)
}

/// Bounding box of points.
pub fn bbox(v: &[P]) -> (P, P) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

pub(crate) fn outcome(
    name: &str,
    file: &Path,
    passed: bool,
    figures: BTreeMap<String, f64>,
    message: String,
) -> CheckOutcome {
    CheckOutcome {
        name: name.into(),
        file: file.to_path_buf(),
        passed,
        figures,
        message,
    }
}

/// Check a pair of files written by this exporter (or any pair of STLs).
pub fn check_pair(fluid: &Path, solid: &Path) -> Result<Vec<CheckOutcome>, String> {
    let (mf, ms) = rayon::join(|| read_stl(fluid), || read_stl(solid));
    let (mf, ms) = (mf?, ms?);
    let (ff, fs) = rayon::join(|| figures(&mf, true), || figures(&ms, true));
    let mut all = mf.verts.clone();
    all.extend_from_slice(&ms.verts);
    let (lo, hi) = bbox(&all);
    let mut out = vec![
        manifold_outcome(fluid, &ff),
        manifold_outcome(solid, &fs),
        periodic_outcome(fluid, &mf, lo, hi),
        periodic_outcome(solid, &ms, lo, hi),
    ];
    out.extend(pair_outcomes((fluid, &mf, &ff), (solid, &ms, &fs)));
    Ok(out)
}

/// Paths `files` as (fluid, solid) by suffix.
pub fn split_pair(files: &[PathBuf]) -> Option<(PathBuf, PathBuf)> {
    let f = files
        .iter()
        .find(|p| p.to_string_lossy().ends_with("_fluid.stl"))?;
    let s = files
        .iter()
        .find(|p| p.to_string_lossy().ends_with("_solid.stl"))?;
    Some((f.clone(), s.clone()))
}
