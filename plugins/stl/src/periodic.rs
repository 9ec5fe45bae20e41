//! Max-side planar faces as translated copies of the min-side ones: the node map min → max
//! comes from the B-rep's periodic maps (vertices, and edge points index by index), Steiner
//! points are copied with the axis coordinate replaced by the max plane value, and the
//! triangle orientation is reversed (the outward normal flips from −axis to +axis). The
//! two sides are therefore congruent to the last bit.

use crate::discretise::{plane_value, Discretised};
use crate::face_mesh::FaceMesh;
use foamexport_brep::{Brep, PeriodicMap};
use std::collections::HashMap;

/// Node map min side → max side for one axis.
pub(crate) fn node_map(brep: &Brep, map: &PeriodicMap, d: &Discretised) -> HashMap<u32, u32> {
    let mut m: HashMap<u32, u32> = map.vertices.iter().map(|&(a, b)| (a as u32, b as u32)).collect();
    for &(ea, eb) in &map.edges {
        let (na, nb) = (&d.edge_nodes[ea], &d.edge_nodes[eb]);
        let same = m.get(&na[0]) == Some(&nb[0]);
        let n = na.len().min(nb.len());
        #[allow(clippy::needless_range_loop)]
        for k in 0..n {
            let kb = if same { k } else { nb.len() - 1 - k };
            m.insert(na[k], nb[kb]);
        }
        let _ = brep;
    }
    m
}

/// Copy the mesh of min face `src` (global ids in `boundary`) to the max side.
pub(crate) fn copy_face(
    brep: &Brep,
    axis: usize,
    src: &FaceMesh,
    nmap: &HashMap<u32, u32>,
) -> Result<FaceMesh, String> {
    let hi = plane_value(brep, axis, true);
    let boundary = src
        .boundary
        .iter()
        .map(|g| {
            nmap.get(g)
                .copied()
                .ok_or_else(|| format!("node {g} of the min-side face has no periodic image"))
        })
        .collect::<Result<Vec<u32>, String>>()?;
    let interior = src
        .interior
        .iter()
        .map(|p| {
            let mut q = *p;
            q[axis] = hi;
            q
        })
        .collect();
    let tris = src.tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
    Ok(FaceMesh {
        boundary,
        interior,
        tris,
    })
}
