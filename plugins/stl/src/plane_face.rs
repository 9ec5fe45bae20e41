//! Planar box-side faces (min sides only; max sides are copies, see `periodic.rs`): a CDT of
//! the loops (outer + holes) in the side's own two coordinates. No Steiner points are
//! needed for accuracy (the face is exactly flat); with `max_edge` any triangle with a longer
//! edge is split (`FaceCdt::refine`: the midpoint of its longest edge, or its centroid).

use crate::cdt::FaceCdt;
use crate::discretise::{plane_value, Discretised};
use crate::face_mesh::{face_loops, fail, FaceFail, FaceMesh};
use crate::geom::{longest_edge, P};
use foamexport_brep::Brep;

/// Mesh one planar face lying on side (`axis`, `max`).
pub(crate) fn mesh_plane(
    brep: &Brep,
    face_id: usize,
    axis: usize,
    max: bool,
    d: &Discretised,
    max_edge: Option<f64>,
    max_points: usize,
) -> Result<FaceMesh, FaceFail> {
    let face = &brep.faces[face_id];
    let (boundary, loops, chord_edges) = face_loops(face, d);
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let pos: Vec<P> = boundary.iter().map(|&g| d.nodes[g as usize]).collect();
    let sides = vec![0u8; pos.len()];
    let chart: Vec<[f64; 2]> = pos.iter().map(|p| [p[i], p[j]]).collect();
    let mut cdt = FaceCdt::new(&chart, pos, sides, &loops).map_err(|f| fail(f, &loops, &chord_edges))?;
    let plane = plane_value(brep, axis, max);
    if let Some(me) = max_edge {
        cdt.refine(
            |t, _, _| longest_edge(t) > me,
            |z| {
                let mut p = [0.0; 3];
                p[axis] = plane;
                p[i] = z[0];
                p[j] = z[1];
                p
            },
            60,
            max_points,
        )?;
    }
    // Chart CCW = normal +axis; the stored normal is the box's outward one.
    let tris: Vec<[u32; 3]> = cdt
        .inner()
        .into_iter()
        .map(|(v, _)| {
            if max {
                [v[0] as u32, v[1] as u32, v[2] as u32]
            } else {
                [v[0] as u32, v[2] as u32, v[1] as u32]
            }
        })
        .collect();
    if tris.is_empty() {
        return Err(String::from("no triangle inside the face").into());
    }
    let nb = cdt.n_boundary;
    Ok(FaceMesh {
        boundary,
        interior: cdt.pos[nb..].to_vec(),
        tris,
    })
}
