//! Primitives mode: every image ball that meets the box as a full sphere solid, plus the box
//! as a six-plane solid, for users whose CAD does the Boolean itself.
//!
//! A sphere is two hemispherical `ADVANCED_FACE`s on one `SPHERICAL_SURFACE`, split by its
//! equator (two arcs, because readers reject a closed circle edge); this avoids a seam edge
//! used twice by one face, which some readers and our own checker handle poorly.

use crate::entities::{string, Data};
use crate::geom::{v3, V3};
use foamexport_api::Scene;
use std::fmt::Write;

/// An image ball: primitive index, shift in box edges, centre (m), radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Image {
    /// Index into `Scene::spheres`.
    pub sphere: usize,
    /// Shift in box edges per axis.
    pub shift: [i32; 3],
    /// Centre, metres.
    pub centre: [f64; 3],
    /// Radius, metres.
    pub radius: f64,
}

/// Every image (shifts in {−1, 0, 1}³) of every sphere whose open ball meets the box, ordered
/// by (sphere, shift).
pub fn images(scene: &Scene) -> Vec<Image> {
    let b = &scene.periodic_box;
    let mut out = Vec::new();
    for (i, s) in scene.spheres.iter().enumerate() {
        for sx in -1..=1 {
            for sy in -1..=1 {
                for sz in -1..=1 {
                    let shift = [sx, sy, sz];
                    let c: [f64; 3] = std::array::from_fn(|k| s.centre[k] + f64::from(shift[k]) * b.edges[k]);
                    let d2: f64 = (0..3)
                        .map(|k| {
                            let lo = b.origin[k];
                            let hi = b.origin[k] + b.edges[k];
                            let q = c[k].clamp(lo, hi);
                            (c[k] - q) * (c[k] - q)
                        })
                        .sum();
                    if d2 < s.radius * s.radius {
                        out.push(Image {
                            sphere: i,
                            shift,
                            centre: c,
                            radius: s.radius,
                        });
                    }
                }
            }
        }
    }
    out
}

/// Name of an image solid: `sphere.3` or `sphere.3.image(1,0,-1)`.
pub fn image_name(im: &Image) -> String {
    if im.shift == [0, 0, 0] {
        format!("sphere.{}", im.sphere)
    } else {
        format!(
            "sphere.{}.image({},{},{})",
            im.sphere, im.shift[0], im.shift[1], im.shift[2]
        )
    }
}

fn sphere_solid(d: &mut Data, im: &Image) -> usize {
    let c = v3(im.centre);
    let r = im.radius;
    let pl = d.placement(&c, &V3::z(), &V3::x());
    let rs = d.length(r);
    let surf = d.add(&format!("SPHERICAL_SURFACE('',#{pl},{rs})"));
    let circ = d.add(&format!("CIRCLE('',#{pl},{rs})"));
    let pa = d.point(&(c + V3::x() * r));
    let pb = d.point(&(c - V3::x() * r));
    let va = d.add(&format!("VERTEX_POINT('',#{pa})"));
    let vb = d.add(&format!("VERTEX_POINT('',#{pb})"));
    let e1 = d.add(&format!("EDGE_CURVE('',#{va},#{vb},#{circ},.T.)"));
    let e2 = d.add(&format!("EDGE_CURVE('',#{vb},#{va},#{circ},.T.)"));
    let o1 = d.add(&format!("ORIENTED_EDGE('',*,*,#{e1},.T.)"));
    let o2 = d.add(&format!("ORIENTED_EDGE('',*,*,#{e2},.T.)"));
    let lp = d.add(&format!("EDGE_LOOP('',(#{o1},#{o2}))"));
    // North face: the equator runs counter-clockwise about +z, the cap on its left from
    // outside. South face: the same loop reversed.
    let bn = d.add(&format!("FACE_BOUND('',#{lp},.T.)"));
    let bs = d.add(&format!("FACE_BOUND('',#{lp},.F.)"));
    let fnorth = d.add(&format!("ADVANCED_FACE('',(#{bn}),#{surf},.T.)"));
    let fsouth = d.add(&format!("ADVANCED_FACE('',(#{bs}),#{surf},.T.)"));
    let cs = d.add(&format!("CLOSED_SHELL('',(#{fnorth},#{fsouth}))"));
    d.add(&format!("MANIFOLD_SOLID_BREP({},#{cs})", string(&image_name(im))))
}

/// The box `[o, o + L]` as a solid named `box`.
fn box_solid(d: &mut Data, o: V3, l: V3) -> usize {
    let corner = |c: usize| -> V3 {
        V3::new(
            o.x + if c & 1 != 0 { l.x } else { 0.0 },
            o.y + if c & 2 != 0 { l.y } else { 0.0 },
            o.z + if c & 4 != 0 { l.z } else { 0.0 },
        )
    };
    let mut vid = [0usize; 8];
    for (c, v) in vid.iter_mut().enumerate() {
        let p = d.point(&corner(c));
        *v = d.add(&format!("VERTEX_POINT('',#{p})"));
    }
    // Edges between corners differing in one bit, from the lower to the higher corner.
    let mut edge = std::collections::BTreeMap::new();
    for a in 0..8usize {
        for k in 0..3 {
            let bit = 1 << k;
            if a & bit == 0 {
                let bc = a | bit;
                let (pa, pb) = (corner(a), corner(bc));
                let p = d.point(&pa);
                let dir = d.direction(&(pb - pa).normalize());
                let len = d.length((pb - pa).norm());
                let vec = d.add(&format!("VECTOR('',#{dir},{len})"));
                let line = d.add(&format!("LINE('',#{p},#{vec})"));
                let e = d.add(&format!("EDGE_CURVE('',#{},#{},#{line},.T.)", vid[a], vid[bc]));
                edge.insert((a, bc), e);
            }
        }
    }
    let mut faces = String::new();
    for axis in 0..3 {
        for max in [false, true] {
            let (j, m) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = if max { 1 << axis } else { 0 };
            // Corners in counter-clockwise order about +axis: (0,0), (1,0), (1,1), (0,1) in
            // (j, m); reversed for the min side so the loop is CCW about the outward normal.
            let mut cyc = [base, base | (1 << j), base | (1 << j) | (1 << m), base | (1 << m)];
            if !max {
                cyc.reverse();
            }
            let mut list = String::new();
            for i in 0..4 {
                let (a, bc) = (cyc[i], cyc[(i + 1) % 4]);
                let (key, fwd) = if a < bc { ((a, bc), true) } else { ((bc, a), false) };
                let oe = d.add(&format!(
                    "ORIENTED_EDGE('',*,*,#{},{})",
                    edge[&key],
                    if fwd { ".T." } else { ".F." }
                ));
                let _ = write!(list, "{}#{oe}", if i == 0 { "" } else { "," });
            }
            let lp = d.add(&format!("EDGE_LOOP('',({list}))"));
            let bd = d.add(&format!("FACE_OUTER_BOUND('',#{lp},.T.)"));
            let mut n = V3::zeros();
            n[axis] = if max { 1.0 } else { -1.0 };
            let mut x = V3::zeros();
            x[j] = 1.0;
            let p = corner(base);
            let pl = d.placement(&p, &n, &x);
            let plane = d.add(&format!("PLANE('',#{pl})"));
            let f = d.add(&format!("ADVANCED_FACE('',(#{bd}),#{plane},.T.)"));
            let _ = write!(faces, "{}#{f}", if faces.is_empty() { "" } else { "," });
        }
    }
    let cs = d.add(&format!("CLOSED_SHELL('',({faces}))"));
    d.add(&format!("MANIFOLD_SOLID_BREP('box',#{cs})"))
}

/// Write every image sphere and the box; returns the solid ids.
pub fn write_primitives(scene: &Scene, d: &mut Data) -> Vec<usize> {
    let mut out: Vec<usize> = images(scene).iter().map(|im| sphere_solid(d, im)).collect();
    let b = &scene.periodic_box;
    out.push(box_solid(d, v3(b.origin), v3(b.edges)));
    out
}
