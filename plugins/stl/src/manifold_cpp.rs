//! The `manifold-cpp` engine (`extra["stl-engine"] = "manifold-cpp"`, cargo feature
//! `manifold-ffi`): the manifold engine's construction ([`crate::manifold_engine`]) done by the
//! C++ Manifold library 3.0.0, which the `manifold-rs` 0.7 crate vendors, builds (cmake, ninja,
//! a C++17 compiler) and binds with `cxx`.
//!
//! * **Same instances**: [`instance_balls`].
//! * **Same spheres, the library's own**: each leaf is C++ `Manifold::Sphere(1, segments)` (the
//!   subdivided octahedron that `manifold-rust` ports) scaled by `r·k` and translated inside
//!   the library, in f64. `k` (volume correction) and `δ/r` (radial deviation bound) are
//!   computed as in [`crate::manifold_engine::unit_sphere`], from the library's unit-sphere mesh
//!   rather than borrowed from the port, so that they describe the polyhedron actually unioned.
//!   `manifold-rs` hands meshes out in f32 only: the unit mesh's coordinates are rounded by at
//!   most 2⁻²⁴, which moves the computed `k` and `δ/r` by less than 2·10⁻⁷; `δ/r` is raised by
//!   [`UNIT_MESH_MARGIN`] to cover it (a radius scaled by `1 + ε` moves the exposed surface by
//!   `ε·r`, so this keeps the bound `Σ δ_i·A_i` valid).
//! * **Union**: a left fold of pairwise unions. `manifold-rs` has no n-ary or batch Boolean,
//!   but Manifold's Booleans are lazy: the fold only builds a CSG tree, which the library
//!   flattens and evaluates as one batched union when the result is first needed (forcing
//!   each step instead is about 7× slower, project notes; a balanced tree of pairwise unions
//!   measured the same as the fold, N = 400). F = union ∩ box and S = box − union follow, one
//!   after the other (the bound C++ objects are not `Send`, so no `rayon::join`).
//! * **Output**: the library's f32 mesh (the only one `manifold-rs` gives), in a frame centred
//!   on the box (so the rounding is at most half an ulp of edge/2), rebuilt once into a
//!   Manifold so that the library's cleanup repairs what the rounding broke (see `mesh_of`),
//!   then converted to f64 and shifted back. Box-plane nodes are snapped within
//!   `1e-9 × edge + f32::EPSILON × edge` of the plane (instead of `1e-9 × edge`), by the same
//!   `manifold_engine::region` code as the pure-Rust engine. The pair then goes through the
//!   same weld, writers and checks; the volume check adds the f32 rounding and the cleanup's
//!   edge swaps (`coord_rounding_rel`, see `check_manifold` in lib.rs).
//!
//! `manifold-rs` exposes no status: a failed Boolean shows as an empty result, reported as an
//! error here.

use crate::geom::{cross, dot, norm, sub, P};
use crate::manifold_engine::{instance_balls, region, ManifoldPair};
use crate::StlError;
use foamexport_api::Scene;
use manifold_rs::Manifold;

/// Added to `δ/r` for the f32 rounding of the unit-sphere mesh the factors are computed from
/// (its effect is below 2·10⁻⁷; see the module doc).
pub const UNIT_MESH_MARGIN: f64 = 1e-6;

/// Relative rounding of the library's f32 output coordinates: half an f32 ulp, 2⁻²⁴.
pub const F32_ROUNDING_REL: f64 = f32::EPSILON as f64 / 2.0;

fn failed(what: &str) -> StlError {
    StlError::BadScene(format!(
        "manifold-cpp engine: {what} is empty (the C++ Manifold Boolean failed or the region vanished)"
    ))
}

/// The mesh of `m` as f64 nodes and triangles (`what` names it in errors).
fn mesh_of(m: &Manifold, o: P, what: &str) -> Result<(Vec<P>, Vec<[u64; 3]>), StlError> {
    let f32_mesh = m.to_mesh();
    let np = f32_mesh.num_props();
    if np != 3 {
        return Err(StlError::BadScene(format!(
            "manifold-cpp engine: {what}: mesh with {np} properties per vertex (expected 3)"
        )));
    }
    let (verts, indices) = (f32_mesh.vertices(), f32_mesh.indices());
    if indices.is_empty() {
        return Err(failed(what));
    }
    // The f32 rounding can make distinct nodes coincide and flip slivers (measured, N = 400
    // seeds 1–5: bow-ties, open edges or self-intersections in 2); the library's own cleanup
    // of the rounded mesh, on building a Manifold from it, repairs that: it collapses the
    // zero-length edges and swaps the triangles flatter than the f32 tolerance, keeping the
    // f32 node positions (so the second f32 output is exact).
    let clock = std::time::Instant::now();
    let mesh = manifold_rs::Mesh::new(&verts, &indices).to_manifold();
    if mesh.is_empty() {
        return Err(failed(&format!("{what} (rebuilt from its f32 mesh)")));
    }
    let mesh = mesh.to_mesh();
    if std::env::var_os("STL_TIMING").is_some() {
        eprintln!(
            "stl timing: manifold-cpp: {what}: cleanup of the f32 mesh {:.3} s",
            clock.elapsed().as_secs_f64()
        );
    }
    let np = (mesh.num_props() as usize).max(3);
    let nodes: Vec<P> = mesh
        .vertices()
        .chunks_exact(np)
        .map(|v| [v[0] as f64 + o[0], v[1] as f64 + o[1], v[2] as f64 + o[2]])
        .collect();
    let tris: Vec<[u64; 3]> = mesh
        .indices()
        .chunks_exact(3)
        .map(|t| [t[0] as u64, t[1] as u64, t[2] as u64])
        .collect();
    if tris.is_empty() {
        return Err(failed(what));
    }
    Ok((nodes, tris))
}

/// The library's unit sphere with `segments`, its volume-correction factor `k` and the
/// relative radial deviation bound `max(k·r_out − 1, 1 − k·d_min) + UNIT_MESH_MARGIN`, from
/// its (f32) mesh.
pub fn unit_sphere_cpp(segments: u32) -> Result<(Manifold, f64, f64), StlError> {
    let unit = Manifold::sphere(1.0, segments);
    let (v, t) = mesh_of(&unit, [0.0; 3], "unit sphere")?;
    let mut vol = 0.0;
    let mut d_min = f64::INFINITY;
    for tri in &t {
        let mut abc = [[0.0; 3]; 3];
        for (c, &i) in abc.iter_mut().zip(tri) {
            *c = *v
                .get(i as usize)
                .ok_or_else(|| failed("unit sphere (bad index)"))?;
        }
        let [a, b, c] = abc;
        vol += dot(a, cross(b, c)) / 6.0;
        let n = cross(sub(b, a), sub(c, a));
        let l = norm(n);
        if l > 0.0 {
            d_min = d_min.min(dot(n, a).abs() / l);
        }
    }
    let r_out = v.iter().map(|&p| norm(p)).fold(0.0, f64::max);
    if vol.is_nan() || vol <= 0.0 || !d_min.is_finite() {
        return Err(failed("unit sphere (no volume)"));
    }
    let k = (4.0 / 3.0 * std::f64::consts::PI / vol).cbrt();
    let dev = (k * r_out - 1.0).max(1.0 - k * d_min) + UNIT_MESH_MARGIN;
    Ok((unit, k, dev))
}

/// Build F and S with the C++ library: the same [`ManifoldPair`] as
/// [`crate::manifold_engine::mesh_pair_manifold`] (module doc for what differs).
pub fn mesh_pair_cpp(scene: &Scene, segments: u32) -> Result<ManifoldPair, StlError> {
    scene.validate_for_export().map_err(StlError::BadScene)?;
    let (unit, k, dev) = unit_sphere_cpp(segments)?;
    let balls = instance_balls(scene, 1.0 + dev);
    let b = &scene.periodic_box;
    // The library works in a frame centred on the box: its f32 output then rounds at most
    // half an ulp of edge/2 (not of the largest box coordinate).
    let o = [0, 1, 2].map(|a| b.origin[a] + 0.5 * b.edges[a]);
    let clock = std::time::Instant::now();
    let timing = std::env::var_os("STL_TIMING").is_some();
    let lap = |what: &str| {
        if timing {
            eprintln!(
                "stl timing: manifold-cpp: {what}: {:.3} s",
                clock.elapsed().as_secs_f64()
            );
        }
    };
    let mut leaves = balls.iter().map(|&(c, r)| {
        unit.scale(r * k, r * k, r * k)
            .translate(c[0] - o[0], c[1] - o[1], c[2] - o[2])
    });
    let first = leaves
        .next()
        .ok_or_else(|| failed("the set of spheres meeting the box"))?;
    let union = leaves.fold(first, |acc, s| acc.union(&s));
    // Forces the batched evaluation of the lazy fold.
    if union.is_empty() {
        return Err(failed(&format!("the union of {} spheres", balls.len())));
    }
    lap("union");
    let cube = Manifold::cube(b.edges[0], b.edges[1], b.edges[2]).translate(
        -0.5 * b.edges[0],
        -0.5 * b.edges[1],
        -0.5 * b.edges[2],
    );
    let (fnodes, ftris) = mesh_of(&union.intersection(&cube), o, "fluid (union ∩ box)")?;
    lap("fluid");
    let (snodes, stris) = mesh_of(&cube.difference(&union), o, "solid (box − union)")?;
    lap("solid");
    let boolean_seconds = clock.elapsed().as_secs_f64();
    // Box-plane nodes: f32(±edge/2) + centre, within half an ulp of edge/2 of the plane.
    let snap = [0, 1, 2].map(|a| 1e-9 * b.edges[a] + f32::EPSILON as f64 * b.edges[a]);
    let fluid = region(fnodes, ftris, scene, snap, "fluid (union ∩ box)")?;
    let solid = region(snodes, stris, scene, snap, "solid (box − union)")?;
    Ok(ManifoldPair {
        fluid,
        solid,
        instances: balls.len(),
        segments,
        radius_scale: k,
        max_deviation_rel: dev,
        boolean_seconds,
        engine: "manifold-cpp",
        coord_rounding_rel: F32_ROUNDING_REL,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's sphere is the port's: same factors within the f32 rounding.
    #[test]
    fn unit_sphere_matches_the_port() {
        for seg in [16, 32, 64] {
            let (_, k, dev) = unit_sphere_cpp(seg).unwrap();
            let (_, kr, devr) = crate::manifold_engine::unit_sphere(seg);
            assert!((k - kr).abs() < 1e-6, "{seg}: k {k} vs {kr}");
            assert!(dev >= devr && dev - devr < 2e-6, "{seg}: δ {dev} vs {devr}");
        }
    }
}
