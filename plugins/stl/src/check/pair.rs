//! Pair checks: `stl-volume` (fluid + solid = box volume to 1e-9 relative) and
//! `stl-interface` (the interface triangles, not lying in one box plane, of the two files
//! are the same with opposite orientation).

use super::{bbox, outcome, Figures, StlMesh};
use crate::geom::P;
use foamexport_api::CheckOutcome;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

fn interface_set(m: &StlMesh, lo: P, hi: P, reverse: bool) -> Vec<[[u64; 3]; 3]> {
    let mut v: Vec<[[u64; 3]; 3]> = m
        .tris
        .iter()
        .filter(|t| {
            let p = [
                m.verts[t[0] as usize],
                m.verts[t[1] as usize],
                m.verts[t[2] as usize],
            ];
            !(0..3).any(|k| p.iter().all(|q| q[k] == lo[k]) || p.iter().all(|q| q[k] == hi[k]))
        })
        .map(|t| {
            let mut k: [[u64; 3]; 3] = t.map(|i| {
                let p = m.verts[i as usize];
                [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()]
            });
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

/// Pair checks: `stl-volume` (fluid + solid = box) and `stl-interface`.
pub fn pair_outcomes(
    fluid: (&Path, &StlMesh, &Figures),
    solid: (&Path, &StlMesh, &Figures),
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
    let fi = interface_set(fluid.1, lo, hi, false);
    let si = interface_set(solid.1, lo, hi, true);
    let same = fi == si;
    let mut fig = BTreeMap::new();
    fig.insert("fluid_interface_triangles".into(), fi.len() as f64);
    fig.insert("solid_interface_triangles".into(), si.len() as f64);
    let itf = outcome(
        "stl-interface",
        solid.0,
        same,
        fig,
        if same {
            format!(
                "{} interface triangles identical with opposite orientation",
                fi.len()
            )
        } else {
            format!(
                "interface differs: fluid {} triangles, solid {}",
                fi.len(),
                si.len()
            )
        },
    );
    vec![vol, itf]
}
