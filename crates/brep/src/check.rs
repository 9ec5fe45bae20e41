//! `Brep::check`: topology, Euler–Poincaré, volumes and periodicity, computed from the
//! B-rep alone (positions, arcs, loops), so it is an independent check of the builder.

use crate::fxhash::FxHashMap;
use crate::geom::{unit, v3, V3};
use crate::measure::geo;
use crate::{Brep, FaceKind, Region, Surface, VertexKind};
use rayon::prelude::*;
use serde::Serialize;

/// Euler–Poincaré figures of one region.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RegionFigures {
    /// Vertices, edges, faces, inner loops (R), shells (S) used by the region.
    pub vertices: usize,
    /// Edges.
    pub edges: usize,
    /// Faces.
    pub faces: usize,
    /// Inner loops: Σ (loops − 1) over faces.
    pub inner_loops: usize,
    /// Shells.
    pub shells: usize,
    /// V − E + F − R.
    pub euler: i64,
    /// Total genus G from V − E + F − R = 2(S − G).
    pub genus: i64,
}

/// Result of [`Brep::check`]. Volumes m³, areas m², deviations metres.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BrepCheck {
    /// No problem found.
    pub ok: bool,
    /// Human-readable problems (empty when `ok`).
    pub problems: Vec<String>,
    /// Volume of F by the divergence theorem, m³.
    pub fluid_volume: f64,
    /// Volume of S, m³.
    pub solid_volume: f64,
    /// Box volume, m³.
    pub box_volume: f64,
    /// |vol F + vol S − box| / box.
    pub volume_sum_rel_error: f64,
    /// Sum of spherical patch areas, m².
    pub interface_area: f64,
    /// Figures of F.
    pub fluid: RegionFigures,
    /// Figures of S.
    pub solid: RegionFigures,
    /// Largest distance of a vertex or arc end from the spheres / circles / sides it is
    /// supposed to lie on, metres.
    pub max_incidence_deviation: f64,
    /// Largest deviation of a periodic pair from exact translation, metres.
    pub periodic_max_deviation: f64,
}

fn region_checks(b: &Brep, r: &Region, name: &str, problems: &mut Vec<String>) -> RegionFigures {
    let g = geo(b);
    // Uses per edge and how many of them run along the edge's direction (as used by the
    // region); an edge is fine when used exactly twice, once each way.
    let mut uses = vec![0u32; b.edges.len()];
    let mut along = vec![0u32; b.edges.len()];
    for &(f, fwd) in &r.faces {
        for (li, lp) in b.faces[f].loops.iter().enumerate() {
            for (i, &h) in lp.iter().enumerate() {
                let nx = lp[(i + 1) % lp.len()];
                if g.end(h) != g.start(nx) {
                    problems.push(format!("{name}: face {f} loop {li} is not closed at {i}"));
                }
                uses[h.0] += 1;
                along[h.0] += u32::from(h.1 == fwd);
            }
        }
    }
    let bad = |e: usize| uses[e] != 0 && (uses[e] != 2 || along[e] != 1);
    if (0..b.edges.len()).any(bad) {
        // Rare: list the directions of every use of the offending edges, in edge order.
        let mut dirs: FxHashMap<usize, Vec<bool>> = FxHashMap::default();
        for &(f, fwd) in &r.faces {
            for lp in &b.faces[f].loops {
                for &h in lp {
                    if bad(h.0) {
                        dirs.entry(h.0).or_default().push(h.1 == fwd);
                    }
                }
            }
        }
        for e in (0..b.edges.len()).filter(|&e| bad(e)) {
            let u = &dirs[&e];
            problems.push(format!(
                "{name}: edge {e} is used {} times (directions {u:?})",
                u.len()
            ));
        }
    }
    let shells = crate::shells::shells(&b.faces, &b.edges, &r.faces);
    let mut fig = RegionFigures {
        shells: shells.len(),
        ..Default::default()
    };
    for s in &shells {
        fig.vertices += s.counts[0];
        fig.edges += s.counts[1];
        fig.faces += s.counts[2];
        fig.inner_loops += s.counts[3];
        fig.euler += s.euler;
        if s.euler % 2 != 0 || s.euler > 2 {
            problems.push(format!(
                "{name}: shell of {} faces has Euler characteristic {}",
                s.faces.len(),
                s.euler
            ));
        }
    }
    let twice_g = 2 * fig.shells as i64 - fig.euler;
    fig.genus = twice_g / 2;
    if twice_g % 2 != 0 || fig.genus < 0 {
        problems.push(format!("{name}: genus {twice_g}/2 is not a non-negative integer"));
    }
    fig
}

/// See [`BrepCheck`].
pub(crate) fn check(b: &Brep) -> BrepCheck {
    let mut problems = Vec::new();
    let fluid = region_checks(b, &b.fluid, "fluid", &mut problems);
    let solid = region_checks(b, &b.solid, "solid", &mut problems);
    let box_volume = b.periodic_box.volume();
    // Area and flux of every face, computed once (the same figures `measure` gives).
    let g = geo(b);
    let af: Vec<(f64, f64)> = b.faces.par_iter().map(|f| g.face_area_flux(f)).collect();
    let volume_of = |region: &Region| {
        let mut flux = 0.0;
        for &(f, fwd) in &region.faces {
            let x = af[f].1;
            flux += if fwd { x } else { -x };
        }
        flux / 3.0
    };
    let fluid_volume = volume_of(&b.fluid);
    let solid_volume = volume_of(&b.solid);
    let volume_sum_rel_error = ((fluid_volume + solid_volume - box_volume) / box_volume).abs();
    if volume_sum_rel_error > 1e-12 {
        problems.push(format!(
            "vol F + vol S differs from the box by {volume_sum_rel_error:e} (relative)"
        ));
    }
    if fluid_volume < -1e-12 * box_volume || solid_volume < -1e-12 * box_volume {
        problems.push("negative region volume".into());
    }
    let interface_area: f64 = b
        .faces
        .iter()
        .zip(&af)
        .filter(|(f, _)| f.kind == FaceKind::Interface)
        .map(|(_, x)| x.0)
        .sum();
    let o = v3(b.periodic_box.origin);
    let l = v3(b.periodic_box.edges);
    // Incidence: vertices on their spheres / sides, arc ends on their circles.
    let mut dev: f64 = 0.0;
    let on_sphere = |x: &V3, a: usize| {
        let i = &b.instances[a];
        ((x - (v3(i.centre) - o)).norm() - i.radius).abs()
    };
    for v in 0..b.vertices.len() {
        let x = g.p(v);
        let d = match b.vertices[v].kind {
            VertexKind::Triple { instances } => {
                instances.iter().map(|&a| on_sphere(&x, a)).fold(0.0, f64::max)
            }
            VertexKind::SphereSpherePlane { instances, side } => {
                let pl = if side.max { l[side.axis] } else { 0.0 };
                instances
                    .iter()
                    .map(|&a| on_sphere(&x, a))
                    .fold((x[side.axis] - pl).abs(), f64::max)
            }
            VertexKind::SphereBoxEdge { instance, .. } => on_sphere(&x, instance),
            VertexKind::BoxCorner { .. } => 0.0,
            VertexKind::CircleSplit { instances } => {
                on_sphere(&x, instances[0]).max(on_sphere(&x, instances[1]))
            }
        };
        dev = dev.max(d);
    }
    for e in 0..b.edges.len() {
        if let Some(a) = g.arc(e) {
            for v in [b.edges[e].start, b.edges[e].end] {
                let x = g.p(v) - a.q;
                dev = dev.max(x.dot(&a.n).abs()).max((x.norm() - a.rho).abs());
            }
            let ed = &b.edges[e];
            let x0 = g.p(ed.start) - a.q;
            let x1 = crate::geom::rotate(&x0, &a.n, a.sweep);
            dev = dev.max((x1 - (g.p(ed.end) - a.q)).norm());
        }
    }
    let tol = b.stats.eps;
    if dev > tol {
        problems.push(format!("incidence deviation {dev:e} m exceeds eps {tol:e} m"));
    }
    // Periodicity: translation of vertices and arcs, loops of paired faces.
    let mut pdev: f64 = 0.0;
    for m in &b.periodic {
        let off = unit(m.axis) * l[m.axis];
        for &(a, c) in &m.vertices {
            pdev = pdev.max((g.p(c) - g.p(a) - off).norm());
        }
        let emap: FxHashMap<usize, usize> = m.edges.iter().copied().collect();
        for &(a, c) in &m.edges {
            if let (Some(x), Some(y)) = (g.arc(a), g.arc(c)) {
                pdev = pdev.max((y.q - x.q - off).norm());
            }
        }
        for &(f, h) in &m.faces {
            let (ff, hh) = (&b.faces[f], &b.faces[h]);
            let ok = ff.kind == hh.kind
                && ff.loops.len() == hh.loops.len()
                && ff.loops.iter().zip(&hh.loops).all(|(x, y)| {
                    x.len() == y.len()
                        && x.iter()
                            .rev()
                            .zip(y)
                            .all(|(&(e1, f1), &(e2, f2))| emap.get(&e1) == Some(&e2) && f1 != f2)
                });
            if !ok {
                problems.push(format!("faces {f} and {h} are not periodic copies"));
            }
            let (a1, a2) = (af[f].0, af[h].0);
            if (a1 - a2).abs() > 1e-9 * (a1.abs() + l.norm_squared() * 1e-6) {
                problems.push(format!("faces {f} and {h} differ in area: {a1:e} vs {a2:e}"));
            }
        }
    }
    if pdev > tol {
        problems.push(format!("periodic deviation {pdev:e} m exceeds eps"));
    }
    // Planar faces of F and S on each side must tile the side.
    for axis in 0..3 {
        for max in [false, true] {
            let mut a = 0.0;
            for (f, face) in b.faces.iter().enumerate() {
                if face.kind != FaceKind::Interface && face.surface == (Surface::Plane { axis, max }) {
                    a += af[f].0;
                }
            }
            let want = box_volume / l[axis];
            if ((a - want) / want).abs() > 1e-12 {
                problems.push(format!("side {axis}/{max}: F + S area {a:e} != {want:e}"));
            }
        }
    }
    BrepCheck {
        ok: problems.is_empty(),
        problems,
        fluid_volume,
        solid_volume,
        box_volume,
        volume_sum_rel_error,
        interface_area,
        fluid,
        solid,
        max_incidence_deviation: dev,
        periodic_max_deviation: pdev,
    }
}
