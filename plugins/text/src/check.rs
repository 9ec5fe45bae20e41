//! Round-trip checks for the lossless formats.
//!
//! Two kinds: after `export`, the written file is re-read and compared with the scene in
//! memory, value by value and bit for bit (`f64::to_bits`), so a formatting bug cannot pass
//! as "close enough"; for `foamexport check FILE` there is no scene in memory, so the file is
//! re-read, re-serialised and compared byte for byte with itself (the file is in canonical
//! form exactly when that holds).

use foamexport_api::{CheckOutcome, Scene};
use std::collections::BTreeMap;
use std::path::Path;

/// Number of values that differ between `a` and `b`: box origin and edges, every sphere value
/// (a missing or extra sphere counts once), and the provenance as one value.
pub fn count_mismatches(a: &Scene, b: &Scene) -> usize {
    let bits = |x: f64, y: f64| usize::from(x.to_bits() != y.to_bits());
    let (ba, bb) = (&a.periodic_box, &b.periodic_box);
    let mut n = 0;
    for k in 0..3 {
        n += bits(ba.origin[k], bb.origin[k]) + bits(ba.edges[k], bb.edges[k]);
    }
    for (s, t) in a.spheres.iter().zip(&b.spheres) {
        n += (0..3).map(|k| bits(s.centre[k], t.centre[k])).sum::<usize>();
        n += bits(s.radius, t.radius);
    }
    n += a.spheres.len().abs_diff(b.spheres.len());
    n += usize::from(a.provenance != b.provenance);
    n
}

fn figures(spheres: usize, mismatches: usize) -> BTreeMap<String, f64> {
    BTreeMap::from([
        ("spheres".to_string(), spheres as f64),
        ("mismatches".to_string(), mismatches as f64),
    ])
}

/// Compare the scene that was written (`expected`) with the one read back from `file`.
pub fn scene_roundtrip(name: &str, file: &Path, expected: &Scene, reread: &Scene) -> CheckOutcome {
    let mismatches = count_mismatches(expected, reread);
    let passed = mismatches == 0 && expected.spheres.len() == reread.spheres.len();
    let message = if passed {
        format!(
            "{}: re-read {} spheres, every value bit-identical to the scene written",
            file.display(),
            reread.spheres.len()
        )
    } else {
        format!(
            "{}: re-read {} spheres (wrote {}), {} values differ from the scene written",
            file.display(),
            reread.spheres.len(),
            expected.spheres.len(),
            mismatches
        )
    };
    CheckOutcome {
        name: name.to_string(),
        file: file.to_path_buf(),
        passed,
        figures: figures(reread.spheres.len(), mismatches),
        message,
    }
}

/// Compare a file's bytes (`original`) with what re-serialising its scene gives
/// (`rewritten`); `mismatches` counts differing lines.
pub fn canonical_roundtrip(
    name: &str,
    file: &Path,
    spheres: usize,
    original: &[u8],
    rewritten: &[u8],
) -> CheckOutcome {
    let a: Vec<&[u8]> = original.split(|&b| b == b'\n').collect();
    let b: Vec<&[u8]> = rewritten.split(|&b| b == b'\n').collect();
    let mut first = None;
    let mut mismatches = a.len().abs_diff(b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if x != y {
            mismatches += 1;
            first.get_or_insert(i + 1);
        }
    }
    if first.is_none() && mismatches > 0 {
        first = Some(a.len().min(b.len()));
    }
    let passed = original == rewritten;
    let message = match (passed, first) {
        (true, _) => format!(
            "{}: {spheres} spheres; re-read and re-written byte-identical (canonical form)",
            file.display()
        ),
        (false, Some(line)) => format!(
            "{}: re-writing the file does not reproduce it: {mismatches} lines differ, first at \
             line {line} (not in canonical form, or written by another tool)",
            file.display()
        ),
        (false, None) => format!("{}: re-writing the file does not reproduce it", file.display()),
    };
    CheckOutcome {
        name: name.to_string(),
        file: file.to_path_buf(),
        passed,
        figures: figures(spheres, mismatches),
        message,
    }
}
