//! Pair checks: `stl-volume` (fluid + solid = box volume to 1e-9 relative) and
//! `stl-interface` (the interface triangles, not lying in one box plane, of the two files
//! are the same with opposite orientation).

use super::{bbox, outcome, Figures, StlMesh};
use crate::geom::P;
use foamexport_api::CheckOutcome;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Whether triangle `t` of `m` is an interface triangle: not lying in one plane of the box
/// `lo`–`hi`.
fn is_interface(m: &StlMesh, t: [u32; 3], lo: P, hi: P) -> bool {
    let p = t.map(|i| m.verts[i as usize]);
    !(0..3).any(|k| p.iter().all(|q| q[k] == lo[k]) || p.iter().all(|q| q[k] == hi[k]))
}

/// The interface triangles of `m` (those not lying in one box plane), each as its three
/// vertex keys rotated to start at the smallest (`reverse`: orientation flipped first),
/// sorted: two files have the same interface with opposite orientation exactly when the
/// fluid's set equals the solid's reversed set.
fn interface_set<K: Ord + Copy + Send>(
    m: &StlMesh,
    lo: P,
    hi: P,
    reverse: bool,
    key: impl Fn(u32) -> K + Sync,
) -> Vec<[K; 3]> {
    let mut v: Vec<[K; 3]> = m
        .tris
        .iter()
        .filter(|t| is_interface(m, **t, lo, hi))
        .map(|t| {
            let mut k: [K; 3] = t.map(&key);
            if reverse {
                k.swap(1, 2);
            }
            let r = (0..3).min_by_key(|&s| k[s]).unwrap_or(0);
            k.rotate_left(r);
            k
        })
        .collect();
    v.par_sort_unstable();
    v
}

/// The coordinates of vertex `i` of `m` as bits (a key equal exactly for equal bits).
fn coord_bits(m: &StlMesh, i: u32) -> [u64; 3] {
    m.verts[i as usize].map(f64::to_bits)
}

/// Whether the two interface sets are equal, and their sizes. `classes`: per vertex of each
/// mesh a key equal for two vertices exactly when their coordinates are (the node classes
/// of meshes built in memory, `check::memory::region_stl_with_classes`): 4-byte keys sort
/// faster than the coordinates' 24 bytes.
fn same_interface(
    fluid: &StlMesh,
    solid: &StlMesh,
    lo: P,
    hi: P,
    classes: Option<[&[u32]; 2]>,
) -> (bool, usize, usize) {
    match classes {
        Some([cf, cs]) => {
            let fi = interface_set(fluid, lo, hi, false, |i| cf[i as usize]);
            let si = interface_set(solid, lo, hi, true, |i| cs[i as usize]);
            (fi == si, fi.len(), si.len())
        }
        None => {
            let fi = interface_set(fluid, lo, hi, false, |i| coord_bits(fluid, i));
            let si = interface_set(solid, lo, hi, true, |i| coord_bits(solid, i));
            (fi == si, fi.len(), si.len())
        }
    }
}

/// Pair checks: `stl-volume` (fluid + solid = box) and `stl-interface`.
pub fn pair_outcomes(
    fluid: (&Path, &StlMesh, &Figures),
    solid: (&Path, &StlMesh, &Figures),
) -> Vec<CheckOutcome> {
    pair_outcomes_with_classes(fluid, solid, None)
}

/// [`pair_outcomes`], with the vertices' node classes when the meshes were built in memory
/// (see `same_interface`).
pub fn pair_outcomes_with_classes(
    fluid: (&Path, &StlMesh, &Figures),
    solid: (&Path, &StlMesh, &Figures),
    classes: Option<[&[u32]; 2]>,
) -> Vec<CheckOutcome> {
    let mut all = fluid.1.verts.clone();
    all.extend_from_slice(&solid.1.verts);
    let (lo, hi) = bbox(&all);
    let bv = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    let sum = fluid.2.volume + solid.2.volume;
    let rel = (sum - bv).abs() / bv;
    let mut fig = BTreeMap::new();
    fig.insert("fluid_volume".into(), fluid.2.volume);
    fig.insert("solid_volume".into(), solid.2.volume);
    fig.insert("box_volume".into(), bv);
    fig.insert("sum_rel_error".into(), rel);
    fig.insert("porosity".into(), fluid.2.volume / bv);
    let vol = outcome(
        "stl-volume",
        fluid.0,
        rel <= 1e-9,
        fig,
        format!(
            "fluid {:e} + solid {:e} = {:e} vs box {:e} (relative error {:.2e}, bound 1e-9); porosity {:.6}",
            fluid.2.volume,
            solid.2.volume,
            sum,
            bv,
            rel,
            fluid.2.volume / bv
        ),
    );
    let (same, nf, ns) = same_interface(fluid.1, solid.1, lo, hi, classes);
    let mut fig = BTreeMap::new();
    fig.insert("fluid_interface_triangles".into(), nf as f64);
    fig.insert("solid_interface_triangles".into(), ns as f64);
    let itf = outcome(
        "stl-interface",
        solid.0,
        same,
        fig,
        if same {
            format!("{nf} interface triangles identical with opposite orientation")
        } else {
            format!("interface differs: fluid {nf} triangles, solid {ns}")
        },
    );
    vec![vol, itf]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Node classes stand in for the coordinates: the same verdict on the golden pair and on
    /// the pair with one solid interface triangle flipped or moved to another vertex.
    #[test]
    fn class_keys_give_the_coordinate_verdict() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/stl");
        let f = super::super::read_stl(&dir.join("small_fluid.stl")).unwrap();
        let s0 = super::super::read_stl(&dir.join("small_solid.stl")).unwrap();
        let mut all = f.verts.clone();
        all.extend_from_slice(&s0.verts);
        let (lo, hi) = bbox(&all);
        let iface = (0..s0.tris.len())
            .find(|&t| is_interface(&s0, s0.tris[t], lo, hi))
            .unwrap();
        let mut flipped = s0.clone();
        flipped.tris[iface].swap(1, 2);
        let mut moved = s0.clone();
        moved.tris[iface][0] = (0..s0.verts.len() as u32)
            .find(|v| !s0.tris[iface].contains(v))
            .unwrap();
        for (solid, expect) in [(&s0, true), (&flipped, false), (&moved, false)] {
            let mut coords = f.verts.clone();
            coords.extend_from_slice(&solid.verts);
            let (class, _) = super::super::memory::merge_nodes(&coords);
            let (cf, cs) = class.split_at(f.verts.len());
            let by_coords = same_interface(&f, solid, lo, hi, None);
            let by_class = same_interface(&f, solid, lo, hi, Some([cf, cs]));
            assert_eq!(by_coords, by_class);
            assert_eq!(by_class.0, expect);
        }
    }
}
