//! The `.geo` text: geometry (merged STEP or OCC primitives), physical groups, periodicity,
//! mesh sizes.
//!
//! The model is built in millimetres (`Geometry.OCCTargetUnit = "MM"`: OpenCASCADE's
//! tolerances assume mm; in metres gmsh dropped two solids of the SVPGen fixture on import),
//! and `Mesh.ScalingFactor` writes the mesh in metres (or mm with `units=mm`).

use crate::occ_frames::SphereTurn;
use crate::options::{GeoMode, GeoOptions, MeshUnit};
use crate::refine::balls;
use foamexport_api::Scene;
use foamexport_step::primitives::images;
use std::fmt::Write;

/// Metres → model unit (mm).
pub const MODEL_SCALE: f64 = 1e3;

/// Physical group names, in the order of their tags 1, 2, 3, …
pub const GROUPS: [&str; 9] = [
    "fluid",
    "solid",
    "interface",
    "xmin",
    "xmax",
    "ymin",
    "ymax",
    "zmin",
    "zmax",
];

/// What the step-mode script needs to know about the merged STEP surface model.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSource {
    /// File name, relative to the script.
    pub file: String,
    /// Its faces, numbered as gmsh numbers the surfaces it imports, and every component's
    /// shells.
    pub faces: foamexport_step::writer::FaceSet,
}

fn num(x: f64) -> String {
    // Shortest round trip; gmsh parses C floats.
    let s = format!("{x:e}");
    s.replace("e0", "")
}

/// Where the script's geometry comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Step mode: the STEP surface model to merge.
    Step(StepSource),
    /// Occ mode: OCC primitives fragmented by gmsh, each sphere turned about its centre
    /// (one turn per scene sphere, see [`crate::occ_frames`]).
    Occ(Vec<SphereTurn>),
}

/// The script for `scene` with the geometry `geometry` (its mode decides the periodicity
/// statements too).
pub fn geo_text(scene: &Scene, o: &GeoOptions, geometry: &Geometry) -> String {
    let b = &scene.periodic_box;
    let s = MODEL_SCALE;
    let lo: [f64; 3] = std::array::from_fn(|k| b.origin[k] * s);
    let hi: [f64; 3] = std::array::from_fn(|k| (b.origin[k] + b.edges[k]) * s);
    let e = 1e-6 * b.min_edge() * s;
    let mut g = String::new();
    let p = &scene.provenance;
    let _ = writeln!(
        g,
        "// foamexport {}: periodic foam REV, {} spheres, box {} x {} x {} m ({} mode)",
        env!("CARGO_PKG_VERSION"),
        scene.spheres.len(),
        num(b.edges[0]),
        num(b.edges[1]),
        num(b.edges[2]),
        match o.mode {
            GeoMode::Step => "step",
            GeoMode::Occ => "occ",
        }
    );
    if let Some(seed) = p.seed {
        let _ = writeln!(g, "// source: {} {} seed {seed}", p.tool, p.tool_version);
    }
    let _ = writeln!(g, "// Mesh it with: gmsh THIS.geo -3 -o THIS.msh");
    let _ = writeln!(
        g,
        "// Physical groups: volumes fluid (1), solid (2); surfaces interface (3), xmin (4), xmax (5), ymin (6), ymax (7), zmin (8), zmax (9)."
    );
    let _ = writeln!(
        g,
        "// The model is in mm; the mesh is written in {}.",
        match o.unit {
            MeshUnit::Metre => "metres",
            MeshUnit::Millimetre => "millimetres",
        }
    );
    g.push_str("SetFactory(\"OpenCASCADE\");\nGeometry.OCCTargetUnit = \"MM\";\n");
    let _ = writeln!(g, "e = {};", num(e));
    let _ = writeln!(
        g,
        "x0 = {}; y0 = {}; z0 = {}; x1 = {}; y1 = {}; z1 = {};",
        num(lo[0]),
        num(lo[1]),
        num(lo[2]),
        num(hi[0]),
        num(hi[1]),
        num(hi[2])
    );
    match geometry {
        Geometry::Step(src) => step_geometry(&mut g, src),
        Geometry::Occ(turns) => occ_geometry(&mut g, scene, turns),
    }
    sides(&mut g);
    interface(&mut g);
    match geometry {
        Geometry::Step(src) => exact_periodicity(&mut g, src, scene),
        Geometry::Occ(_) => periodicity(&mut g),
    }
    groups(&mut g);
    sizes(&mut g, scene, o);
    g
}

fn step_geometry(g: &mut String, src: &StepSource) {
    let fs = &src.faces;
    let _ = writeln!(
        g,
        "// The exact B-rep as one surface model: every face once, surfaces 1 … {n} in file order.\n\
         Merge \"{f}\";\n\
         surfaces() = Surface{{:}};\n\
         If (#surfaces() != {n})\n\
         \x20 Error(\"foamexport: OpenCASCADE made %g surfaces of the {n} faces of {f}: the volumes below would be wrong\", #surfaces());\n\
         EndIf\n\
         // Volumes from the shared faces, as they are (no sewing, no orientation fix), so the\n\
         // fluid and the solid share their interface.\n\
         Geometry.OCCAutoFix = 0;",
        n = fs.faces,
        f = src.file
    );
    let mut loop_tag = 0;
    let mut volume_tag = 0;
    for comp in fs.fluid.iter().chain(&fs.solid) {
        let mut loops = Vec::new();
        for shell in comp {
            loop_tag += 1;
            let list = shell.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", ");
            let _ = writeln!(g, "Surface Loop({loop_tag}) = {{{list}}};");
            loops.push(loop_tag.to_string());
        }
        volume_tag += 1;
        let _ = writeln!(g, "Volume({volume_tag}) = {{{}}};", loops.join(", "));
    }
    let (nf, ns) = (fs.fluid.len(), fs.solid.len());
    let _ = writeln!(g, "fluid() = {{1:{nf}}};");
    let _ = writeln!(g, "solid() = {{{}:{}}};", nf + 1, nf + ns);
}

fn occ_geometry(g: &mut String, scene: &Scene, turns: &[SphereTurn]) {
    let s = MODEL_SCALE;
    let ims = images(scene);
    g.push_str(
        "// Bounding boxes from a triangulation: OpenCASCADE's own are loose (a piece of a sphere\n\
         // or a side face bounded by arcs gets its whole circle's or sphere's), and both the\n\
         // fragments' classification and the side pairs below go by bounding boxes.\n\
         Geometry.OCCBoundsUseStl = 1;\n",
    );
    g.push_str("// The box and every sphere image that meets it, fragmented (never fuse-then-cut).\n");
    g.push_str("Box(1) = {x0, y0, z0, x1 - x0, y1 - y0, z1 - z0};\n");
    let mut cx = Vec::new();
    g.push_str(
        "// Each sphere is turned about its centre (same ball, other parametrisation): gmsh's\n\
         // Sphere has its poles on the z axis and its seam in the x-z plane, which for a sphere\n\
         // centred on a box edge or corner (SVPGen fixture) lie on the box's edges and sides;\n\
         // OpenCASCADE's fragments then fail to orient and the side faces are not periodic.\n\
         // The turn puts the poles as far as possible from the sphere's windows and side\n\
         // circles (gmsh meshes in longitude and latitude, where chords near a pole bend).\n",
    );
    for (k, im) in ims.iter().enumerate() {
        let SphereTurn { axis, angle, .. } = turns[im.sphere];
        let (x, y, z) = (
            num(im.centre[0] * s),
            num(im.centre[1] * s),
            num(im.centre[2] * s),
        );
        let _ = writeln!(
            g,
            "Sphere({}) = {{{x}, {y}, {z}, {}}};",
            k + 2,
            num(im.radius * s)
        );
        let _ = writeln!(
            g,
            "Rotate {{{{{}, {}, {}}}, {{{x}, {y}, {z}}}, {}}} {{ Volume{{{}}}; }}",
            num(axis[0]),
            num(axis[1]),
            num(axis[2]),
            num(angle),
            k + 2
        );
        cx.push([
            im.centre[0] * s,
            im.centre[1] * s,
            im.centre[2] * s,
            im.radius * s,
        ]);
    }
    let n = ims.len();
    let _ = writeln!(
        g,
        "BooleanFragments{{ Volume{{1}}; Delete; }}{{ Volume{{2:{}}}; Delete; }}",
        n + 1
    );
    let list = |i: usize| cx.iter().map(|c| num(c[i])).collect::<Vec<_>>().join(", ");
    let _ = writeln!(
        g,
        "cx() = {{{}}};\ncy() = {{{}}};\ncz() = {{{}}};\ncr() = {{{}}};",
        list(0),
        list(1),
        list(2),
        list(3)
    );
    g.push_str(
        "// A fragment is fluid when it lies in a sphere: its bounding box inside the sphere's\n\
         // and its bounding-box centre inside the ball.\n\
         // Fragments outside the box (bounding box not inside it) are deleted.\n\
         fluid() = {};\nsolid() = {};\noutside() = {};\nall() = Volume{:};\n\
         For i In {0:#all()-1}\n\
         \x20 bb() = BoundingBox Volume{all(i)};\n\
         \x20 mx = (bb(0) + bb(3)) / 2; my = (bb(1) + bb(4)) / 2; mz = (bb(2) + bb(5)) / 2;\n\
         \x20 isf = 0;\n\
         \x20 If (bb(0) < x0 - e || bb(3) > x1 + e || bb(1) < y0 - e || bb(4) > y1 + e || bb(2) < z0 - e || bb(5) > z1 + e)\n    isf = -1;\n  EndIf\n\
         \x20 For k In {0:#cr()-1}\n\
         \x20   If (isf == 0 && bb(0) > cx(k) - cr(k) - e && bb(3) < cx(k) + cr(k) + e && bb(1) > cy(k) - cr(k) - e && bb(4) < cy(k) + cr(k) + e && bb(2) > cz(k) - cr(k) - e && bb(5) < cz(k) + cr(k) + e && (mx - cx(k))^2 + (my - cy(k))^2 + (mz - cz(k))^2 < cr(k)^2)\n\
         \x20     isf = 1;\n\
         \x20   EndIf\n\
         \x20 EndFor\n\
         \x20 If (isf == 1)\n    fluid() += all(i);\n  ElseIf (isf == 0)\n    solid() += all(i);\n  Else\n    outside() += all(i);\n  EndIf\n\
         EndFor\n\
         If (#outside() > 0)\n  Recursive Delete{ Volume{outside()}; }\nEndIf\n",
    );
}

fn sides(g: &mut String) {
    g.push_str(
        "// Box sides, by bounding box (as in gmsh's tutorial t18).\n\
         xmin() = Surface In BoundingBox{x0 - e, y0 - e, z0 - e, x0 + e, y1 + e, z1 + e};\n\
         xmax() = Surface In BoundingBox{x1 - e, y0 - e, z0 - e, x1 + e, y1 + e, z1 + e};\n\
         ymin() = Surface In BoundingBox{x0 - e, y0 - e, z0 - e, x1 + e, y0 + e, z1 + e};\n\
         ymax() = Surface In BoundingBox{x0 - e, y1 - e, z0 - e, x1 + e, y1 + e, z1 + e};\n\
         zmin() = Surface In BoundingBox{x0 - e, y0 - e, z0 - e, x1 + e, y1 + e, z0 + e};\n\
         zmax() = Surface In BoundingBox{x0 - e, y0 - e, z1 - e, x1 + e, y1 + e, z1 + e};\n\
         sides() = {xmin(), xmax(), ymin(), ymax(), zmin(), zmax()};\n",
    );
}

fn interface(g: &mut String) {
    g.push_str(
        "// Interface: the faces bounding both a fluid and a solid volume.\n\
         ff() = Abs(Boundary{ Volume{fluid()}; });\nff() -= sides();\n\
         sf() = Abs(Boundary{ Volume{solid()}; });\nsf() -= sides();\n\
         only() = ff();\nonly() -= sf();\niface() = ff();\niface() -= only();\n",
    );
}

/// Step mode: the side pairs are known exactly from the B-rep's periodic maps (matching by
/// bounding box is ambiguous when a side holds several solid faces spanning it edge to edge).
fn exact_periodicity(g: &mut String, src: &StepSource, scene: &Scene) {
    g.push_str(
        "// Periodic side pairs from the B-rep: each max-side surface gets the mesh of its translate.\n",
    );
    for &(axis, lo, hi) in &src.faces.periodic {
        let mut t = ["0".to_string(), "0".to_string(), "0".to_string()];
        t[axis] = num(scene.periodic_box.edges[axis] * MODEL_SCALE);
        let _ = writeln!(
            g,
            "Periodic Surface{{{hi}}} = {{{lo}}} Translate{{{}, {}, {}}};",
            t[0], t[1], t[2]
        );
    }
}

fn periodicity(g: &mut String) {
    g.push_str(
        "// Periodic side pairs: each max-side surface gets the mesh of its translate on the min side.\n\
         For ax In {0:2}\n\
         \x20 If (ax == 0)\n    smax() = xmax(); t() = {x1 - x0, 0, 0};\n\
         \x20 ElseIf (ax == 1)\n    smax() = ymax(); t() = {0, y1 - y0, 0};\n\
         \x20 Else\n    smax() = zmax(); t() = {0, 0, z1 - z0};\n  EndIf\n\
         \x20 For i In {0:#smax()-1}\n\
         \x20   bb() = BoundingBox Surface{smax(i)};\n\
         \x20   cand() = Surface In BoundingBox{bb(0) - t(0) - e, bb(1) - t(1) - e, bb(2) - t(2) - e, bb(3) - t(0) + e, bb(4) - t(1) + e, bb(5) - t(2) + e};\n\
         \x20   For j In {0:#cand()-1}\n\
         \x20     bb2() = BoundingBox Surface{cand(j)};\n\
         \x20     If (Fabs(bb2(0) + t(0) - bb(0)) < e && Fabs(bb2(1) + t(1) - bb(1)) < e && Fabs(bb2(2) + t(2) - bb(2)) < e && Fabs(bb2(3) + t(0) - bb(3)) < e && Fabs(bb2(4) + t(1) - bb(4)) < e && Fabs(bb2(5) + t(2) - bb(5)) < e)\n\
         \x20       Periodic Surface{smax(i)} = {cand(j)} Translate{t(0), t(1), t(2)};\n\
         \x20     EndIf\n\
         \x20   EndFor\n\
         \x20 EndFor\n\
         EndFor\n",
    );
}

fn groups(g: &mut String) {
    g.push_str(
        "Physical Volume(\"fluid\", 1) = {fluid()};\n\
         Physical Volume(\"solid\", 2) = {solid()};\n\
         Physical Surface(\"interface\", 3) = {iface()};\n\
         Physical Surface(\"xmin\", 4) = {xmin()};\n\
         Physical Surface(\"xmax\", 5) = {xmax()};\n\
         Physical Surface(\"ymin\", 6) = {ymin()};\n\
         Physical Surface(\"ymax\", 7) = {ymax()};\n\
         Physical Surface(\"zmin\", 8) = {zmin()};\n\
         Physical Surface(\"zmax\", 9) = {zmax()};\n",
    );
}

fn sizes(g: &mut String, scene: &Scene, o: &GeoOptions) {
    let s = MODEL_SCALE;
    let h = o.mesh_size;
    let _ = writeln!(
        g,
        "// Sizes: at most {} m, 16 elements per 2π of curvature, finer where surfaces nearly touch.",
        num(h)
    );
    let bs = balls(scene, h);
    // The floor keeps curvature sizes sane; it must not cut a neck's size.
    let smallest_ball = bs.iter().map(|b| b.size).fold(f64::INFINITY, f64::min);
    let floor = if smallest_ball < h * crate::refine::MIN_SIZE_FRACTION {
        smallest_ball * s
    } else {
        h * s * crate::refine::MIN_SIZE_FRACTION
    };
    let _ = writeln!(g, "Mesh.MeshSizeMax = {};", num(h * s));
    let _ = writeln!(g, "Mesh.MeshSizeMin = {};", num(floor));
    g.push_str("Mesh.MeshSizeFromCurvature = 16;\n");
    // Written either way, so a user's gmsh defaults cannot change the elements.
    g.push_str(if o.order == 2 {
        "// Curved 10-node tetrahedra: mid-edge nodes on the exact surfaces.\nMesh.ElementOrder = 2;\n"
    } else {
        "// Straight 4-node tetrahedra (OpenFOAM's gmshToFoam): they inscribe the spheres.\nMesh.ElementOrder = 1;\n"
    });
    let _ = writeln!(
        g,
        "Mesh.ScalingFactor = {};",
        match o.unit {
            MeshUnit::Metre => "1e-3",
            MeshUnit::Millimetre => "1",
        }
    );
    if !bs.is_empty() {
        for (k, b) in bs.iter().enumerate() {
            let _ = writeln!(
                g,
                "Field[{}] = Ball; Field[{0}].XCenter = {}; Field[{0}].YCenter = {}; Field[{0}].ZCenter = {}; Field[{0}].Radius = {}; Field[{0}].Thickness = {}; Field[{0}].VIn = {}; Field[{0}].VOut = {};",
                k + 1,
                num(b.centre[0] * s),
                num(b.centre[1] * s),
                num(b.centre[2] * s),
                num(b.core * s),
                num(b.thickness * s),
                num(b.size * s),
                num(h * s)
            );
        }
        let n = bs.len() + 1;
        let _ = writeln!(g, "Field[{n}] = Min; Field[{n}].FieldsList = {{1:{}}};", n - 1);
        let _ = writeln!(g, "Background Field = {n};");
    }
}
