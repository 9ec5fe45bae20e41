//! The `manifold` engine (`extra["stl-engine"] = "manifold"`): polyhedral spheres unioned
//! with the pure-Rust Manifold port (`manifold-rust`), instead of tessellating the exact
//! B-rep.
//!
//! 1. Every scene sphere and every periodic image of it, shift `s ∈ {−1,0,1}³`, whose ball
//!    properly meets the box `[origin, origin + edges]` (the same instances the exact B-rep
//!    uses) becomes a polyhedral sphere: Manifold's subdivided octahedron with
//!    `stl-segments` circular segments (default 32), its radius scaled by the factor `k`
//!    that makes its volume the exact ball volume (*volume-corrected radii*).
//! 2. All of them are unioned by one n-ary CSG node (`CsgNode::op_n(OpType::Add, …)`,
//!    evaluated as Manifold's bounding-box-partitioned batch union; `Manifold::batch_boolean`
//!    is a plain fold, several times slower).
//! 3. F = union ∩ box, S = box − union.
//! 4. Vertices within `1e-9 × edge` of a box plane are snapped onto it; a triangle whose three
//!    vertices lie on one box plane belongs to that side's patch, every other triangle to
//!    `interface`.
//! 5. The exporter then welds the pair ([`crate::manifold_weld`]): opposite sides congruent to
//!    the last bit and S's interface made F's, so that the periodic and interface checks hold
//!    as for the exact engine; where the weld cannot (see there) the unwelded pair is written
//!    and those two checks are reported as not applicable.
//!
//! **Volume bound.** Every vertex of the unit polyhedral sphere lies on the unit sphere and
//! every face plane is at distance ≥ `d_min` from the centre, so the scaled polyhedron lies in
//! the shell `k·d_min·r ≤ |x − c| ≤ k·r`: its surface deviates radially from the exact sphere
//! by at most `δ = r · max(k − 1, 1 − k·d_min)`. With volume-corrected radii a whole sphere has
//! the exact volume; the error left is the signed radial deviation integrated over the parts
//! of the spheres that are cut away (by the box sides and by the other balls, the
//! intersection lenses), bounded to first order by `δ · A_interface`. The check allows
//! `Σ` over spheres of `δ_i · A_i` (`A_i` the exact exposed area of sphere `i`) × 1.1 (10 %
//! for the second-order terms along the intersection circles and the area of the mesh vs the
//! exact one); at 32 segments `k = 1.00756`, `δ/r = 0.0076`.

use crate::assemble::{Patch, RegionMesh};
use crate::geom::{cross, dot, norm, sub, P};
use crate::StlError;
use foamexport_api::Scene;
use manifold_rust::csg_tree::CsgNode;
use manifold_rust::linalg::Vec3;
use manifold_rust::manifold::Manifold;
use manifold_rust::types::{Error as MfError, OpType};

/// Default `stl-segments`.
pub const DEFAULT_SEGMENTS: u32 = 32;

/// One region's mesh from the manifold engine: its own nodes (metres) and triangles by patch.
#[derive(Debug, Clone, Default)]
pub struct RegionNodes {
    /// Node positions, metres (box-plane coordinates snapped exactly onto the plane).
    pub nodes: Vec<P>,
    /// Triangles by patch, sorted by patch (stable).
    pub mesh: RegionMesh,
}

/// What the manifold engine produced.
#[derive(Debug, Clone)]
pub struct ManifoldPair {
    /// F = union ∩ box.
    pub fluid: RegionNodes,
    /// S = box − union.
    pub solid: RegionNodes,
    /// Polyhedral spheres unioned (scene spheres + images meeting the box).
    pub instances: usize,
    /// Circular segments.
    pub segments: u32,
    /// Volume-correction factor `k` of the radii.
    pub radius_scale: f64,
    /// Largest radial deviation of the corrected polyhedron from its sphere, relative to r.
    pub max_deviation_rel: f64,
    /// Seconds in the union and the two box booleans.
    pub boolean_seconds: f64,
    /// The engine's `stl-engine` name (`manifold`, `manifold-cpp`), for the check messages.
    pub engine: &'static str,
    /// Relative rounding of the engine's output coordinates before the box-plane snap: 0 for
    /// f64 output (`manifold-rust`), `2⁻²⁴` (half an f32 ulp) for the C++ library's f32 mesh;
    /// the volume check adds the volume it can move (see `check_manifold` in lib.rs).
    pub coord_rounding_rel: f64,
}

/// Parse `stl-segments`: a multiple of 4 in 8..=1024 (Manifold's sphere subdivides each
/// octahedron edge into `segments / 4` parts, so other counts would be rounded silently).
pub fn parse_segments(v: Option<&str>) -> Result<u32, StlError> {
    let Some(v) = v else {
        return Ok(DEFAULT_SEGMENTS);
    };
    let bad = |m: &str| StlError::BadOption {
        name: "stl-segments".into(),
        value: v.into(),
        message: m.into(),
    };
    let n: u32 = v
        .trim()
        .parse()
        .map_err(|_| bad("must be a whole number of circular segments (e.g. 32)"))?;
    if !(8..=1024).contains(&n) || !n.is_multiple_of(4) {
        return Err(bad(
            "must be a multiple of 4 between 8 and 1024 (circular segments of a polyhedral sphere)",
        ));
    }
    Ok(n)
}

/// Centres and radii (metres) of the scene spheres and their periodic images that properly
/// meet the closed box when their radius is scaled by `reach` (≥ 1): for each shift in
/// {−1,0,1}³, the shifted centre's distance from the box is below `reach × radius`. The
/// radii returned are the scene's.
///
/// Why `reach`: a polyhedral sphere reaches out to its circumradius, `k·r_out·r` > r. With
/// `reach = 1` an image whose exact ball stays just outside the box was left out while its
/// partner's polyhedron poked through the opposite side, so that side had nodes with no
/// periodic partner (measured: 5 of 8 paper-default N = 100 REVs, caps of 0.1–4 % of the box
/// edge on one side only). The engines pass `1 + δ`, δ ≥ k·r_out − 1 their deviation bound.
pub fn instance_balls(scene: &Scene, reach: f64) -> Vec<(P, f64)> {
    let b = &scene.periodic_box;
    let mut out = Vec::new();
    for s in &scene.spheres {
        for sx in -1i32..=1 {
            for sy in -1i32..=1 {
                for sz in -1i32..=1 {
                    let sh = [sx, sy, sz];
                    let mut c = [0.0; 3];
                    let mut d2 = 0.0;
                    for a in 0..3 {
                        c[a] = s.centre[a] + sh[a] as f64 * b.edges[a];
                        let (lo, hi) = (b.origin[a], b.origin[a] + b.edges[a]);
                        let d = if c[a] < lo {
                            lo - c[a]
                        } else if c[a] > hi {
                            c[a] - hi
                        } else {
                            0.0
                        };
                        d2 += d * d;
                    }
                    let r = reach * s.radius;
                    if d2 < r * r {
                        out.push((c, s.radius));
                    }
                }
            }
        }
    }
    out
}

/// The unit polyhedral sphere with `segments`, the volume-correction factor `k` and the
/// relative radial deviation bound `max(k − 1, 1 − k·d_min)` (see the module doc).
pub fn unit_sphere(segments: u32) -> (Manifold, f64, f64) {
    let unit = Manifold::sphere(1.0, segments as i32);
    let v1 = unit.volume();
    let k = (4.0 / 3.0 * std::f64::consts::PI / v1).cbrt();
    let m = unit.get_mesh_gl64(-1);
    let np = (m.num_prop as usize).max(3);
    let vert = |i: u64| {
        let o = i as usize * np;
        [
            m.vert_properties[o],
            m.vert_properties[o + 1],
            m.vert_properties[o + 2],
        ]
    };
    let mut r_out: f64 = 0.0;
    for i in 0..(m.vert_properties.len() / np) as u64 {
        r_out = r_out.max(norm(vert(i)));
    }
    let mut d_min = f64::INFINITY;
    for t in m.tri_verts.chunks_exact(3) {
        let (a, b, c) = (vert(t[0]), vert(t[1]), vert(t[2]));
        let n = cross(sub(b, a), sub(c, a));
        let l = norm(n);
        if l > 0.0 {
            d_min = d_min.min(dot(n, a).abs() / l);
        }
    }
    let dev = (k * r_out - 1.0).max(1.0 - k * d_min);
    (unit, k, dev)
}

/// One region from an engine's output mesh: `nodes` in metres as the engine produced them,
/// `tris` its triangles. Coordinates within `snap[a]` of box plane `a` are moved exactly onto
/// it; a triangle whose three nodes lie on one box plane belongs to that side's patch, every
/// other one to `interface`; the triangles are sorted by patch (stable). An empty region or a
/// triangle naming a node that does not exist is an error (`what` names the region).
pub(crate) fn region(
    mut nodes: Vec<P>,
    tris: impl IntoIterator<Item = [u64; 3]>,
    scene: &Scene,
    snap: [f64; 3],
    what: &str,
) -> Result<RegionNodes, StlError> {
    let b = &scene.periodic_box;
    let lo = b.origin;
    let hi = [
        b.origin[0] + b.edges[0],
        b.origin[1] + b.edges[1],
        b.origin[2] + b.edges[2],
    ];
    for p in nodes.iter_mut() {
        for a in 0..3 {
            if (p[a] - lo[a]).abs() <= snap[a] {
                p[a] = lo[a];
            } else if (p[a] - hi[a]).abs() <= snap[a] {
                p[a] = hi[a];
            }
        }
    }
    if nodes.len() > u32::MAX as usize {
        return Err(StlError::TooLarge(nodes.len()));
    }
    let n = nodes.len() as u64;
    let mut out: Vec<(Patch, [u32; 3])> = Vec::new();
    for t in tris {
        if t.iter().any(|&i| i >= n) {
            return Err(StlError::BadScene(format!(
                "manifold engine: {what}: a triangle names node {} of {n}",
                t.iter().max().copied().unwrap_or(0)
            )));
        }
        let tr = t.map(|i| i as u32);
        let v = tr.map(|i| nodes[i as usize]);
        let mut patch: Patch = 0;
        for a in 0..3 {
            if v.iter().all(|p| p[a] == lo[a]) {
                patch = 1 + 2 * a as u8;
            } else if v.iter().all(|p| p[a] == hi[a]) {
                patch = 2 + 2 * a as u8;
            }
        }
        out.push((patch, tr));
    }
    out.sort_by_key(|t| t.0);
    if out.is_empty() {
        return Err(StlError::BadScene(format!("manifold engine: {what} is empty")));
    }
    Ok(RegionNodes {
        nodes,
        mesh: RegionMesh { tris: out },
    })
}

/// `region` of a `manifold-rust` Boolean result (f64 output: snapping within 1e-9 × edge).
fn region_rust(m: &Manifold, scene: &Scene, what: &str) -> Result<RegionNodes, StlError> {
    if m.status() != MfError::NoError {
        return Err(StlError::BadScene(format!(
            "manifold engine: {what}: boolean failed ({:?})",
            m.status()
        )));
    }
    let g = m.get_mesh_gl64(-1);
    let nodes = mesh_nodes(&g);
    let tris = g.tri_verts.chunks_exact(3).map(|t| [t[0], t[1], t[2]]);
    region(nodes, tris, scene, snap_f64(scene), what)
}

/// The vertex positions (metres) of a `manifold-rust` f64 mesh (the first three properties).
fn mesh_nodes(g: &manifold_rust::types::MeshGL64) -> Vec<P> {
    let np = (g.num_prop as usize).max(3);
    g.vert_properties
        .chunks_exact(np)
        .map(|v| [v[0], v[1], v[2]])
        .collect()
}

/// Box-plane snapping distance of an engine with f64 output: `1e-9 × edge` per axis.
pub(crate) fn snap_f64(scene: &Scene) -> [f64; 3] {
    scene.periodic_box.edges.map(|e| 1e-9 * e)
}

/// The union of every scene sphere and every periodic image meeting the box
/// ([`instance_balls`]) as volume-corrected polyhedral spheres with `segments`, by one n-ary
/// CSG node. Returns the union, the number of balls, the radius factor k, the largest radial
/// deviation (relative) and the union's own wall time, s.
fn polyhedral_union(scene: &Scene, segments: u32) -> Result<(Manifold, usize, f64, f64, f64), StlError> {
    scene.validate_for_export().map_err(StlError::BadScene)?;
    let (unit, k, dev) = unit_sphere(segments);
    let balls = instance_balls(scene, 1.0 + dev);
    let leaves: Vec<CsgNode> = balls
        .iter()
        .map(|&(c, r)| {
            let s = unit
                .scale(Vec3::new(r * k, r * k, r * k))
                .translate(Vec3::new(c[0], c[1], c[2]));
            CsgNode::leaf(s.into_impl())
        })
        .collect();
    let clock = std::time::Instant::now();
    let union = Manifold::from_impl(CsgNode::op_n(OpType::Add, leaves).evaluate());
    if union.status() != MfError::NoError {
        return Err(StlError::BadScene(format!(
            "manifold engine: union of {} spheres failed ({:?})",
            balls.len(),
            union.status()
        )));
    }
    Ok((union, balls.len(), k, dev, clock.elapsed().as_secs_f64()))
}

/// Build F and S with the manifold engine.
pub fn mesh_pair_manifold(scene: &Scene, segments: u32) -> Result<ManifoldPair, StlError> {
    let (union, instances, k, dev, union_seconds) = polyhedral_union(scene, segments)?;
    let clock = std::time::Instant::now();
    let b = &scene.periodic_box;
    let cube = Manifold::cube(Vec3::new(b.edges[0], b.edges[1], b.edges[2]), false).translate(Vec3::new(
        b.origin[0],
        b.origin[1],
        b.origin[2],
    ));
    let (f, s) = rayon::join(|| union.intersection(&cube), || cube.difference(&union));
    let boolean_seconds = union_seconds + clock.elapsed().as_secs_f64();
    let fluid = region_rust(&f, scene, "fluid (union ∩ box)")?;
    let solid = region_rust(&s, scene, "solid (box − union)")?;
    Ok(ManifoldPair {
        fluid,
        solid,
        instances,
        segments,
        radius_scale: k,
        max_deviation_rel: dev,
        boolean_seconds,
        engine: "manifold",
        coord_rounding_rel: 0.0,
    })
}

/// The fluid surface *not* clipped by the box (for snappyHexMesh, `foamexport-openfoam`): the
/// boundary of the union of every scene sphere and every periodic image whose ball properly
/// meets the box ([`instance_balls`]), as volume-corrected polyhedral spheres with `segments`
/// (see the module doc). Nodes in metres; every triangle is in patch 0 (`interface`),
/// oriented outwards from the bubbles. Returns the mesh and the number of balls unioned.
pub fn unclipped_union(scene: &Scene, segments: u32) -> Result<(RegionNodes, usize), StlError> {
    let (union, instances, _, _, _) = polyhedral_union(scene, segments)?;
    let g = union.get_mesh_gl64(-1);
    let nodes = mesh_nodes(&g);
    if nodes.len() > u32::MAX as usize {
        return Err(StlError::TooLarge(nodes.len()));
    }
    let tris: Vec<(Patch, [u32; 3])> = g
        .tri_verts
        .chunks_exact(3)
        .map(|t| (0, [t[0] as u32, t[1] as u32, t[2] as u32]))
        .collect();
    if tris.is_empty() {
        return Err(StlError::BadScene("manifold engine: the union is empty".into()));
    }
    Ok((
        RegionNodes {
            nodes,
            mesh: RegionMesh { tris },
        },
        instances,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_parse() {
        assert_eq!(parse_segments(None).unwrap(), 32);
        assert_eq!(parse_segments(Some("64")).unwrap(), 64);
        for v in ["0", "2", "30", "abc", "", "-32", "2048", "3.5"] {
            let e = parse_segments(Some(v)).unwrap_err().to_string();
            assert!(e.contains("stl-segments"), "{v}: {e}");
        }
    }

    #[test]
    fn unclipped_union_keeps_the_parts_outside_the_box() {
        use foamexport_api::{PeriodicBox, Provenance, Sphere};
        // One ball at a corner: 8 instances; the unclipped union reaches outside [0, 1]³ and
        // its volume is 8 whole balls (they do not overlap), not one ball.
        let scene = Scene {
            periodic_box: PeriodicBox::cube(1.0),
            spheres: vec![Sphere {
                centre: [0.1, 0.1, 0.1],
                radius: 0.2,
            }],
            provenance: Provenance::default(),
        };
        let (m, n) = unclipped_union(&scene, 32).unwrap();
        assert_eq!(n, 8);
        let lo = m.nodes.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        assert!(lo < -0.09, "{lo}");
        let mut v = 0.0;
        for (_, t) in &m.mesh.tris {
            let [a, b, c] = t.map(|i| m.nodes[i as usize]);
            v += dot(a, cross(b, c)) / 6.0;
        }
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 0.2f64.powi(3);
        assert!((v / (8.0 * ball) - 1.0).abs() < 1e-9, "{v}");
    }

    #[test]
    fn unit_sphere_corrected() {
        let (u, k, dev) = unit_sphere(32);
        assert!(k > 1.0 && k < 1.05, "{k}");
        assert!(dev > 0.0 && dev < 0.05, "{dev}");
        let v = u.scale(Vec3::new(k, k, k)).volume();
        assert!(
            (v / (4.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12,
            "{v}"
        );
    }
}
