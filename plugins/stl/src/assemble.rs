//! Assembly: discretise the edges, mesh every face (spheres and min-side planes in
//! parallel, results gathered in face order so the output does not depend on the number of
//! threads), copy min-side planes to the max sides, and collect the triangles of a region
//! (F uses spherical patches as stored, S reversed: the interface triangles of the pair are
//! the same triangles with opposite orientation).

use crate::discretise::{discretise, Discretised};
use crate::face_mesh::{face_loops, FaceFail, FaceMesh};
use crate::periodic::{copy_face, node_map};
use crate::plane_face::mesh_plane;
use crate::sphere_patch::mesh_sphere;
use crate::StlError;
use foamexport_brep::{Brep, Surface};
use rayon::prelude::*;
use std::collections::HashSet;

/// Patch of a triangle: 0 = interface, `1 + 2·axis + max` = a box side.
pub type Patch = u8;

/// Patch names, indexed by [`Patch`].
pub const PATCH_NAMES: [&str; 7] = ["interface", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];

/// The tessellated B-rep: global nodes (metres) and per face its triangles (global ids, in
/// the face's stored orientation).
#[derive(Debug, Clone)]
pub struct Tessellation {
    /// Node positions, metres.
    pub nodes: Vec<[f64; 3]>,
    /// Per B-rep face: triangles.
    pub face_tris: Vec<Vec<[u32; 3]>>,
    /// Per B-rep face: its patch.
    pub face_patch: Vec<Patch>,
}

/// A region's triangle soup by patch (global node ids).
#[derive(Debug, Clone, Default)]
pub struct RegionMesh {
    /// `(patch, triangle)`, sorted by patch (stable within a patch).
    pub tris: Vec<(Patch, [u32; 3])>,
}

/// Tessellate every face of `brep`.
pub fn tessellate(
    brep: &Brep,
    tol: f64,
    max_edge: Option<f64>,
    parallel: bool,
) -> Result<Tessellation, StlError> {
    Ok(tessellate_rounds(brep, tol, max_edge, parallel, true)?.0)
}

/// [`tessellate`], also returning the number of boundary-refinement rounds; with
/// `keep_unaffected = false` every face is meshed again each round (the reference that
/// the tests compare the default with).
fn tessellate_rounds(
    brep: &Brep,
    tol: f64,
    max_edge: Option<f64>,
    parallel: bool,
    keep_unaffected: bool,
) -> Result<(Tessellation, usize), StlError> {
    // Discretise and mesh; faces whose boundary chords cross (nearly tangent arcs, thin
    // walls) name their edges, which get twice the points, and the faces on those edges are
    // meshed again (the edges are shared, so both faces of an edge must see the same
    // points). Bounded. A face's mesh depends only on the points of its own edges (its
    // boundary's positions and order), so a face none of whose edges changed keeps its mesh
    // from the last round, with its boundary renumbered to the new global node ids: the
    // same result as meshing every face again, without redoing them all each round.
    let mut extra = vec![0u32; brep.edges.len()];
    let max_points = 50_000_000;
    let n = brep.faces.len();
    let mut round = 0;
    let mut fm: Vec<Option<FaceMesh>> = vec![None; n];
    let mut redo = vec![true; n];
    // The round whose discretisation each face was last meshed with.
    let mut meshed_in = vec![0usize; n];
    let d = loop {
        let d: Discretised = discretise(brep, tol, max_edge, &extra)?;
        let direct = |f: usize| -> Option<Result<FaceMesh, FaceFail>> {
            let face = &brep.faces[f];
            Some(match face.surface {
                Surface::Sphere { centre, radius, .. } => {
                    mesh_sphere(brep, f, centre, radius, &d, tol, max_edge, max_points)
                }
                Surface::Plane { axis, max: false } => {
                    mesh_plane(brep, f, axis, false, &d, max_edge, max_points)
                }
                Surface::Plane { max: true, .. } => return None,
            })
        };
        let todo: Vec<usize> = (0..n).filter(|&f| redo[f]).collect();
        let meshes: Vec<Option<Result<FaceMesh, FaceFail>>> = if parallel {
            todo.par_iter().map(|&f| direct(f)).collect()
        } else {
            todo.iter().map(|&f| direct(f)).collect()
        };
        for &f in &todo {
            meshed_in[f] = round;
        }
        let mut refine = Vec::new();
        let mut failed = Vec::new();
        let mut first_fail = None;
        for (&f, m) in todo.iter().zip(meshes) {
            match m {
                None => fm[f] = None,
                Some(Ok(m)) => fm[f] = Some(m),
                Some(Err(e)) => {
                    fm[f] = None;
                    if e.edges.is_empty() || round >= 8 {
                        return Err(StlError::Face {
                            face: f,
                            surface: describe(brep, f),
                            message: if round >= 8 {
                                format!("{} (after {round} boundary refinements)", e.message)
                            } else {
                                e.message
                            },
                        });
                    }
                    first_fail.get_or_insert(f);
                    failed.push(f);
                    refine.extend(e.edges);
                }
            }
        }
        if refine.is_empty() {
            break d;
        }
        refine.sort_unstable();
        refine.dedup();
        // Refine the periodic partners too, so that min and max sides stay copies.
        let mut partners = Vec::new();
        for map in &brep.periodic {
            for &(a, b) in &map.edges {
                if refine.binary_search(&a).is_ok() || refine.binary_search(&b).is_ok() {
                    partners.push(a);
                    partners.push(b);
                }
            }
        }
        refine.extend(partners);
        refine.sort_unstable();
        refine.dedup();
        let mut changed = vec![false; brep.edges.len()];
        for e in refine {
            extra[e] += 1;
            changed[e] = true;
        }
        for (f, face) in brep.faces.iter().enumerate() {
            redo[f] = !keep_unaffected || face.loops.iter().flatten().any(|&(e, _)| changed[e]);
        }
        for f in failed {
            redo[f] = true;
        }
        if std::env::var_os("STL_DEBUG").is_some() {
            let again = redo.iter().filter(|&&r| r).count();
            eprintln!(
                "stl: boundary refinement round {round}, first failing face {first_fail:?}, {again} of {n} faces meshed again"
            );
        }
        round += 1;
    };
    // The faces kept from an earlier round get their boundary in the final global node ids.
    let stale: Vec<usize> = (0..n)
        .filter(|&f| meshed_in[f] != round && fm[f].is_some())
        .collect();
    let boundary = |f: &usize| face_loops(&brep.faces[*f], &d).0;
    let renumbered: Vec<Vec<u32>> = if parallel {
        stale.par_iter().map(boundary).collect()
    } else {
        stale.iter().map(boundary).collect()
    };
    for (&f, b) in stale.iter().zip(renumbered) {
        if let Some(m) = fm[f].as_mut() {
            m.boundary = b;
        }
    }
    for map in &brep.periodic {
        let nmap = node_map(brep, map, &d);
        for &(a, b) in &map.faces {
            let src = fm[a].as_ref().ok_or_else(|| StlError::Face {
                face: b,
                surface: describe(brep, b),
                message: format!("its min-side face {a} was not meshed"),
            })?;
            let copy = copy_face(brep, map.axis, src, &nmap).map_err(|message| StlError::Face {
                face: b,
                surface: describe(brep, b),
                message,
            })?;
            fm[b] = Some(copy);
        }
    }
    let mut nodes = d.nodes;
    let mut face_tris = Vec::with_capacity(n);
    let mut face_patch = Vec::with_capacity(n);
    for (f, m) in fm.into_iter().enumerate() {
        let m = m.ok_or_else(|| StlError::Face {
            face: f,
            surface: describe(brep, f),
            message: "max-side face without a periodic source".into(),
        })?;
        let base = nodes.len() as u32;
        let nb = m.boundary.len() as u32;
        nodes.extend_from_slice(&m.interior);
        let g = |l: u32| {
            if l < nb {
                m.boundary[l as usize]
            } else {
                base + (l - nb)
            }
        };
        face_tris.push(m.tris.iter().map(|t| [g(t[0]), g(t[1]), g(t[2])]).collect());
        face_patch.push(match brep.faces[f].surface {
            Surface::Sphere { .. } => 0,
            Surface::Plane { axis, max } => 1 + 2 * axis as u8 + u8::from(max),
        });
    }
    if nodes.len() > u32::MAX as usize / 2 {
        return Err(StlError::TooLarge(nodes.len()));
    }
    Ok((
        Tessellation {
            nodes,
            face_tris,
            face_patch,
        },
        round,
    ))
}

/// Human-readable description of face `f` for error messages.
pub(crate) fn describe(brep: &Brep, f: usize) -> String {
    match brep.faces[f].surface {
        Surface::Sphere {
            instance,
            radius,
            centre,
        } => {
            let i = &brep.instances[instance];
            format!(
                "spherical patch of sphere {} (image shift {:?}, centre {:?} m, radius {} m)",
                i.sphere, i.shift, centre, radius
            )
        }
        Surface::Plane { axis, max } => format!(
            "planar face on side {}",
            crate::assemble::PATCH_NAMES[1 + 2 * axis + usize::from(max)]
        ),
    }
}

/// The triangles of a region (`faces`: `(face, as stored)`), skipping faces in `skip`.
pub fn region_mesh(t: &Tessellation, faces: &[(usize, bool)], skip: &HashSet<usize>) -> RegionMesh {
    let mut tris = Vec::new();
    for &(f, stored) in faces {
        if skip.contains(&f) {
            continue;
        }
        for tr in &t.face_tris[f] {
            let tr = if stored { *tr } else { [tr[0], tr[2], tr[1]] };
            tris.push((t.face_patch[f], tr));
        }
    }
    tris.sort_by_key(|x| x.0);
    RegionMesh { tris }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::ReadOptions;
    use foamexport_brep::BrepOptions;

    /// Keeping the meshes of the faces whose edges did not change gives exactly the
    /// tessellation of meshing every face again, on a paper-default N = 100 REV whose
    /// boundary needs one refinement round (7 of its 336 faces are meshed again).
    #[test]
    fn only_faces_on_refined_edges_are_meshed_again() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/geo/rev100_seed2.txt");
        let bytes = std::fs::read(&path).unwrap();
        let scene = foamexport_text::text_format::parse_text(&path, &bytes, &ReadOptions::default()).unwrap();
        let brep = Brep::build(&scene, &BrepOptions::default()).unwrap();
        let tol = crate::default_tolerance(&scene);
        let (kept, rounds) = tessellate_rounds(&brep, tol, None, true, true).unwrap();
        let (all, rounds_all) = tessellate_rounds(&brep, tol, None, true, false).unwrap();
        assert!(
            rounds >= 1,
            "the scene no longer needs a refinement round: pick another"
        );
        assert_eq!(rounds, rounds_all);
        assert_eq!(kept.face_tris, all.face_tris);
        assert_eq!(kept.face_patch, all.face_patch);
        let bits = |t: &Tessellation| t.nodes.iter().map(|p| p.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&kept), bits(&all));
    }
}
