//! # foamexport-stl
//!
//! STL exporter (`--format stl`): writes `PREFIX_fluid.stl` and `PREFIX_solid.stl`, the fluid
//! F = union ∩ box and the solid S = box \ F, as two closed, consistently oriented
//! 2-manifolds, by tessellating the exact B-rep of `foamexport-brep` (see `docs/stl.md`).
//!
//! **Units.** Inside the crate everything is in metres (the scene's unit). `units` only
//! scales the written coordinates.
//!
//! **Options** (`ExportOptions`):
//! * `tolerance` (metres): largest distance of any triangle from the exact surface;
//!   default `1e-2 × mean radius` ([`default_tolerance`]).
//! * `extra["max-edge"]` (metres): also cap every edge length.
//! * `extra["stl-binary"]` = `true`: binary STL (f32, via `stl_io`) instead of ASCII.
//! * `extra["units"]` = `m` (default) | `mm` | `um`.
//! * `extra["closed-pores"]` = `keep` (default) | `drop`: drop the fluid shells that touch no
//!   box side (isolated closed pores; the solid is then solid there too).
//! * `extra["stl-engine"]` = `exact` (default) | `manifold`: polyhedral spheres (volume-corrected
//!   radii) unioned with `manifold-rust` (see [`manifold_engine`]); `tolerance`, `max-edge` and
//!   `closed-pores = drop` do not apply to it. `manifold-cpp`: the same with the C++ Manifold
//!   library (cargo feature `manifold-ffi`, see `manifold_cpp.rs`); a build without the
//!   feature refuses it with a clear error.
//! * `extra["stl-segments"]` (manifold engine): circular segments of each polyhedral sphere, a
//!   multiple of 4 in 8..=1024; default 32.
//! * `extra["stl-clip"]` = `box` (default) | `none`: `none` writes only `PREFIX_fluid.stl`,
//!   the union of the spheres and their images that reach the box, *not* clipped by it (for
//!   snappyHexMesh; see [`unclipped`]); it implies the manifold engine.
//!
//! Every export is checked before it is committed (see [`check`]): on the in-memory mesh,
//! built exactly as a reader decodes the written files, and the written bytes are verified
//! to decode to it bit for bit (ASCII: as they are written; binary: read back).

pub mod assemble;
mod cdt;
pub mod check;
mod discretise;
mod face_mesh;
mod geom;
#[cfg(feature = "manifold-ffi")]
pub mod manifold_cpp;
pub mod manifold_engine;
mod manifold_export;
pub mod manifold_solid;
pub mod manifold_weld;
mod periodic;
mod plane_face;
mod sphere_patch;
pub mod unclipped;
pub mod write;

use assemble::{region_mesh, tessellate, RegionMesh, Tessellation};
use foamexport_api::plugin::output_path;
use foamexport_api::{
    CheckOutcome, ExportOptions, Exporter, OutputSet, PendingFile, PluginError, Reader, Scene,
};
use foamexport_brep::{Brep, BrepOptions, FaceKind};
use manifold_export::{export_manifold, export_unclipped};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// Errors of the STL exporter.
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    /// A bad option value.
    #[error("stl: option {name} = {value:?}: {message}")]
    BadOption {
        /// Option name.
        name: String,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// The scene cannot be exported.
    #[error("stl: {0}")]
    BadScene(String),
    /// An edge could not be discretised.
    #[error("stl: edge {edge}: {message}")]
    Edge {
        /// Edge id.
        edge: usize,
        /// What went wrong.
        message: String,
    },
    /// A face could not be triangulated.
    #[error("stl: face {face} ({surface}) cannot be triangulated: {message}")]
    Face {
        /// Face id in the B-rep.
        face: usize,
        /// Its surface, described.
        surface: String,
        /// What went wrong.
        message: String,
    },
    /// More nodes than 32-bit ids allow.
    #[error("stl: {0} nodes: too many for this exporter (lower the tolerance demand)")]
    TooLarge(usize),
}

impl From<StlError> for PluginError {
    fn from(e: StlError) -> Self {
        PluginError::BadInput(e.to_string())
    }
}

/// Length unit of the written files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Units {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
    /// Micrometres.
    Um,
}

impl Units {
    /// Factor from metres to this unit.
    pub fn factor(self) -> f64 {
        match self {
            Units::M => 1.0,
            Units::Mm => 1e3,
            Units::Um => 1e6,
        }
    }
}

/// Resolved export settings.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Tolerance, metres.
    pub tolerance: f64,
    /// Edge cap, metres.
    pub max_edge: Option<f64>,
    /// Binary output.
    pub binary: bool,
    /// Units of the files.
    pub units: Units,
    /// Drop isolated closed pores.
    pub drop_closed_pores: bool,
    /// Run in parallel (rayon's current pool).
    pub parallel: bool,
    /// The engine.
    pub engine: Engine,
    /// Circular segments of a polyhedral sphere (manifold engine).
    pub segments: u32,
    /// Clip the surfaces by the box (`true`, the pair) or write the unclipped fluid surface.
    pub clip_to_box: bool,
}

/// Which engine makes the meshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// Tessellation of the exact B-rep (default).
    Exact,
    /// Polyhedral spheres unioned with `manifold-rust` ([`manifold_engine`]).
    Manifold,
    /// The same with the C++ Manifold library (`manifold_cpp`, feature `manifold-ffi`).
    #[cfg(feature = "manifold-ffi")]
    ManifoldCpp,
}

/// Why `stl-engine = manifold-cpp` is refused by a build without the feature.
pub const NO_CPP_MANIFOLD: &str = "this build has no C++ Manifold: rebuild with --features manifold-ffi";

fn bad(name: &str, value: &str, message: &str) -> StlError {
    StlError::BadOption {
        name: name.into(),
        value: value.into(),
        message: message.into(),
    }
}

/// Default tolerance: `1e-2 × mean radius` (metres), the coarsest round value whose mesh is
/// closer to the exact foam than the 32-segment polyhedral spheres of the Boolean route it
/// replaces: at paper defaults the inscribed surface loses about 1.0 % of the fluid volume,
/// against 1.8 % for C++ Manifold at 32 segments (porosity 0.7859 for 0.80, NOTES.md §5),
/// with fewer triangles (0.27 M per file at N = 400 against 0.32 M). The error falls
/// linearly with the tolerance (~0.5 × tol × interface area, `docs/stl.md`): `--tolerance`
/// at `5e-3 × r` halves it for twice the triangles.
pub fn default_tolerance(scene: &Scene) -> f64 {
    1e-2 * scene.mean_radius()
}

/// Resolve `options` for `scene`.
pub fn settings(scene: &Scene, options: &ExportOptions) -> Result<Settings, StlError> {
    let tolerance = match options.tolerance {
        Some(t) if t.is_finite() && t > 0.0 => t,
        Some(t) => {
            return Err(bad(
                "tolerance",
                &t.to_string(),
                "must be a positive finite length in metres",
            ))
        }
        None => default_tolerance(scene),
    };
    let x = &options.extra;
    let max_edge = match x.get("max-edge") {
        None => None,
        Some(v) => match v.parse::<f64>() {
            Ok(m) if m.is_finite() && m > 0.0 => Some(m),
            _ => return Err(bad("max-edge", v, "must be a positive length in metres")),
        },
    };
    let binary = match x.get("stl-binary").map(|s| s.as_str()) {
        None | Some("false") | Some("0") | Some("no") => false,
        Some("") | Some("true") | Some("1") | Some("yes") => true,
        Some(v) => return Err(bad("stl-binary", v, "use true or false")),
    };
    let units = match x.get("units").map(|s| s.as_str()) {
        None | Some("m") => Units::M,
        Some("mm") => Units::Mm,
        Some("um") | Some("µm") => Units::Um,
        Some(v) => return Err(bad("units", v, "use m, mm or um")),
    };
    let drop_closed_pores = match x.get("closed-pores").map(|s| s.as_str()) {
        None | Some("keep") => false,
        Some("drop") => true,
        Some(v) => return Err(bad("closed-pores", v, "use keep or drop")),
    };
    let clip_to_box = match x.get("stl-clip").map(|s| s.as_str()) {
        None | Some("box") => true,
        Some("none") => false,
        Some(v) => return Err(bad("stl-clip", v, "use box or none")),
    };
    let engine =
        match x.get("stl-engine").map(|s| s.as_str()) {
            None if !clip_to_box => Engine::Manifold,
            Some(v @ ("exact" | "default")) if !clip_to_box => return Err(bad(
                "stl-engine",
                v,
                "stl-clip none needs the manifold engine (the exact B-rep is the box-clipped arrangement)",
            )),
            None | Some("exact") | Some("default") => Engine::Exact,
            Some("manifold") => Engine::Manifold,
            #[cfg(not(feature = "manifold-ffi"))]
            Some(v @ "manifold-cpp") => return Err(bad("stl-engine", v, NO_CPP_MANIFOLD)),
            #[cfg(feature = "manifold-ffi")]
            Some(v @ "manifold-cpp") if !clip_to_box => {
                return Err(bad(
                    "stl-engine",
                    v,
                    "stl-clip none is made by the manifold engine only (use stl-engine manifold)",
                ))
            }
            #[cfg(feature = "manifold-ffi")]
            Some("manifold-cpp") => Engine::ManifoldCpp,
            Some(v) => return Err(bad("stl-engine", v, "use exact, manifold or manifold-cpp")),
        };
    let segments = manifold_engine::parse_segments(x.get("stl-segments").map(|s| s.as_str()))?;
    if engine != Engine::Exact {
        if let Some(v) = x.get("max-edge") {
            return Err(bad(
                "max-edge",
                v,
                "does not apply to the manifold engine (its sphere resolution is stl-segments)",
            ));
        }
        if drop_closed_pores {
            return Err(bad(
                "closed-pores",
                "drop",
                "is not supported by the manifold engine; use the exact engine or keep",
            ));
        }
    }
    Ok(Settings {
        tolerance,
        max_edge,
        binary,
        units,
        drop_closed_pores,
        parallel: true,
        engine,
        segments,
        clip_to_box,
    })
}

/// The meshed pair, before writing.
#[derive(Debug, Clone)]
pub struct MeshedPair {
    /// The B-rep it came from.
    pub brep: Brep,
    /// Nodes and per-face triangles.
    pub tess: Tessellation,
    /// Fluid triangles.
    pub fluid: RegionMesh,
    /// Solid triangles.
    pub solid: RegionMesh,
    /// Closed-pore shells dropped, and their faces.
    pub dropped_shells: usize,
    /// Faces dropped.
    pub dropped_faces: HashSet<usize>,
}

/// Build the B-rep and tessellate both regions.
pub fn mesh_pair(scene: &Scene, s: &Settings) -> Result<MeshedPair, StlError> {
    scene.validate_for_export().map_err(StlError::BadScene)?;
    let lap = stage_clock();
    let brep = Brep::build(
        scene,
        &BrepOptions {
            parallel: s.parallel,
            ..Default::default()
        },
    )
    .map_err(|e| StlError::BadScene(format!("exact B-rep: {e}")))?;
    lap("b-rep");
    let tess = tessellate(&brep, s.tolerance, s.max_edge, s.parallel)?;
    lap("tessellation");
    let mut dropped_faces = HashSet::new();
    let mut dropped_shells = 0;
    if s.drop_closed_pores {
        for sh in &brep.fluid.shells {
            let faces: Vec<usize> = sh.faces.iter().map(|&k| brep.fluid.faces[k].0).collect();
            if faces.iter().all(|&f| brep.faces[f].kind == FaceKind::Interface) {
                dropped_shells += 1;
                dropped_faces.extend(faces);
            }
        }
    }
    let fluid = region_mesh(&tess, &brep.fluid.faces, &dropped_faces);
    let solid = region_mesh(&tess, &brep.solid.faces, &dropped_faces);
    Ok(MeshedPair {
        brep,
        tess,
        fluid,
        solid,
        dropped_shells,
        dropped_faces,
    })
}

/// Write region `m`: ASCII with `text`, the node text that both files of the pair share, or
/// binary (`None`).
fn write_region(
    w: &mut dyn std::io::Write,
    p: &MeshedPair,
    m: &RegionMesh,
    s: &Settings,
    text: Option<&write::NodeText>,
) -> std::io::Result<()> {
    let f = s.units.factor();
    match text {
        Some(t) => write::write_ascii_with(w, &p.tess.nodes, t, m, f),
        None => write::write_binary(w, &p.tess.nodes, m, f),
    }
}

/// Signed volume (m³) of the triangles of faces `faces` (stored orientation).
fn faces_volume(t: &Tessellation, faces: &HashSet<usize>) -> f64 {
    let mut v = 0.0;
    let mut ids: Vec<usize> = faces.iter().copied().collect();
    ids.sort_unstable();
    for f in ids {
        for tr in &t.face_tris[f] {
            let (a, b, c) = (
                t.nodes[tr[0] as usize],
                t.nodes[tr[1] as usize],
                t.nodes[tr[2] as usize],
            );
            v += geom::dot(a, geom::cross(b, c)) / 6.0;
        }
    }
    v
}

/// The STL exporter.
pub struct StlExporter;

impl Exporter for StlExporter {
    fn name(&self) -> &'static str {
        "stl"
    }

    fn suffixes(&self) -> &'static [&'static str] {
        &["_fluid.stl", "_solid.stl"]
    }

    fn export(
        &self,
        scene: &Scene,
        options: &ExportOptions,
        prefix: &Path,
        out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError> {
        let s = settings(scene, options)?;
        scene
            .validate_for_export()
            .map_err(|e| PluginError::BadInput(format!("stl: {e}")))?;
        if !s.clip_to_box {
            return export_unclipped(scene, &s, prefix, out);
        }
        let lap = stage_clock();
        let exact = foamexport_measure::measure(scene)
            .map_err(|e| PluginError::BadInput(format!("stl: exact measures: {e}")))?;
        lap("exact measures");
        if s.engine != Engine::Exact {
            return export_manifold(scene, &s, &exact, prefix, out);
        }
        let p = mesh_pair(scene, &s)?;
        lap("b-rep and tessellation");
        let ft = output_path(prefix, "_fluid.stl");
        let st = output_path(prefix, "_solid.stl");
        // The checks of the in-memory meshes need no file: they run while the files are
        // written (the writing is partly single-threaded kernel copies), both files at once.
        // The node text, and the meshes the files decode to, built in memory (see
        // `check::memory`): the checks run on them, and the bytes written are verified to
        // decode to them. Both at once (the node merge is serial).
        let (text, mm) = rayon::join(
            || (!s.binary).then(|| write::NodeText::new(&p.tess.nodes, s.units.factor())),
            || memory_meshes(&s, &p),
        );
        let (mf, ms) = (&mm.fluid, &mm.solid);
        let (written, outcomes) = rayon::join(
            || {
                let text = text.as_ref();
                rayon::join(
                    || write_verified(&ft, &p, &p.fluid, &s, text, mf),
                    || write_verified(&st, &p, &p.solid, &s, text, ms),
                )
            },
            || check_meshes(&s, &p, &exact, &mm, &ft, &st),
        );
        let ((fp, f_ok), (sp, s_ok)) = (written.0?, written.1?);
        lap("files written, meshes checked");
        // A file whose stream did not pass the linear check (binary files, which it does not
        // cover) is read back and decoded in full.
        verify_unproven([(&ft, fp.temp_path(), mf, f_ok), (&st, sp.temp_path(), ms, s_ok)])?;
        lap("bytes verified");
        refuse_failed(&outcomes)?;
        out.push(fp);
        out.push(sp);
        Ok(outcomes)
    }

    fn check(&self, files: &[PathBuf], _options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError> {
        let (f, s) = check::split_pair(files).ok_or_else(|| {
            PluginError::BadInput("stl check needs the pair PREFIX_fluid.stl and PREFIX_solid.stl".into())
        })?;
        check::check_pair(&f, &s).map_err(PluginError::BadInput)
    }
}

/// A lap printer for `STL_TIMING=1`: each call prints the seconds since the clock started.
fn stage_clock() -> impl Fn(&str) {
    let timing = std::env::var_os("STL_TIMING").is_some();
    let clock = std::time::Instant::now();
    move |what: &str| {
        if timing {
            eprintln!("stl timing: {what}: {:.3} s", clock.elapsed().as_secs_f64());
        }
    }
}

/// The meshes the pair's two files decode to, built in memory (see `check::memory`), and
/// the node classes (nodes with equal file coordinates) they were built with.
struct MemoryMeshes {
    fluid: check::StlMesh,
    solid: check::StlMesh,
    /// Node class of each vertex of `fluid` / `solid`.
    fluid_class: Vec<u32>,
    solid_class: Vec<u32>,
    class: Vec<u32>,
    class_pos: Vec<geom::P>,
}

fn memory_meshes(s: &Settings, p: &MeshedPair) -> MemoryMeshes {
    let coords = check::memory::file_coords(&p.tess.nodes, s.units.factor(), s.binary);
    let (class, class_pos) = check::memory::merge_nodes(&coords);
    drop(coords);
    let ((fluid, fluid_class), (solid, solid_class)) = rayon::join(
        || check::memory::region_stl_with_classes(&class, &class_pos, &p.fluid, s.binary),
        || check::memory::region_stl_with_classes(&class, &class_pos, &p.solid, s.binary),
    );
    MemoryMeshes {
        fluid,
        solid,
        fluid_class,
        solid_class,
        class,
        class_pos,
    }
}

/// Stage region `m` of `p` at `target` (ASCII with the node text `text`, or binary), feeding
/// the ASCII bytes, as they are written, to the linear check that they decode to `mesh`.
/// Returns the staged file and whether that check passed (`false` for binary: not covered).
fn write_verified(
    target: &Path,
    p: &MeshedPair,
    m: &RegionMesh,
    s: &Settings,
    text: Option<&write::NodeText>,
    mesh: &check::StlMesh,
) -> Result<(PendingFile, bool), PluginError> {
    if text.is_none() {
        let file = PendingFile::write_with(target, |w| write_region(w, p, m, s, None))?;
        return Ok((file, false));
    }
    let mut ok = false;
    let file = PendingFile::write_with(target, |w| {
        let mut v = write::Verified::new(w, mesh);
        write_region(&mut v, p, m, s, text)?;
        ok = v.finish();
        Ok(())
    })?;
    Ok((file, ok))
}

/// Check `meshes` (fluid, solid), what the pair's files `fluid`, `solid` (target paths, for
/// the report) decode to, against the exact measures.
fn check_meshes(
    s: &Settings,
    p: &MeshedPair,
    exact: &foamexport_measure::UnionMeasures,
    mm: &MemoryMeshes,
    fluid: &Path,
    solid: &Path,
) -> Vec<CheckOutcome> {
    let lap = stage_clock();
    let (mf, ms) = (&mm.fluid, &mm.solid);
    let (mut ff, mut fs) = rayon::join(|| check::figures(mf, false), || check::figures(ms, false));
    lap("topology");
    // The serial checks first, while the files are still being written on the other core;
    // the self-intersection test is parallel and takes up the cores the writing frees.
    let b = p.brep.periodic_box;
    let k = s.units.factor();
    let (lo, hi) = check::box_in_file(&b, k, s.binary);
    let classes = [&mm.fluid_class[..], &mm.solid_class[..]];
    let (periodic, pair) = rayon::join(
        || {
            let (a, b) = rayon::join(
                || check::periodic_outcome(fluid, mf, lo, hi),
                || check::periodic_outcome(solid, ms, lo, hi),
            );
            [a, b]
        },
        || check::pair::pair_outcomes_with_classes((fluid, mf, &ff), (solid, ms, &fs), Some(classes)),
    );
    lap("periodic, interface");
    let regions = [&p.brep.fluid.faces[..], &p.brep.solid.faces[..]];
    let [xf, xs] =
        check::memory::union_crossings(&p.tess, regions, &p.dropped_faces, &mm.class, &mm.class_pos)
            .unwrap_or_else(|| {
                let (a, b) = rayon::join(|| check::self_intersections(mf), || check::self_intersections(ms));
                [a, b]
            });
    ff.self_intersections = xf;
    fs.self_intersections = xs;
    lap("self-intersections");
    let mut out = vec![
        check::manifold_outcome(fluid, &ff),
        check::manifold_outcome(solid, &fs),
    ];
    out.extend(periodic);
    out.extend(pair);
    if s.binary {
        // The exact tessellation is a manifold in f64 (the ASCII files keep every bit);
        // binary STL rounds to f32, which can merge nodes of sub-nanometre edges at
        // near-tangent contacts. Say so where that is what broke.
        for o in out.iter_mut().filter(|o| !o.passed && o.name == "stl-manifold") {
            o.message.push_str(
                " — binary STL stores f32 coordinates (~1e-7 relative), and nodes of this mesh \
                 closer than that merged; the ASCII default writes every f64 bit (docs/stl.md, \
                 Known issues)",
            );
        }
    }
    // Exact volumes: the mesh is inscribed, every point within `tol` of the exact surface,
    // so |V_mesh − V_exact| ≤ tol · A_interface (5 % margin for the area of the mesh vs the
    // exact one), plus the B-rep's tangency-policy bound, plus f32 rounding for binary.
    let k3 = k * k * k;
    let dropped = faces_volume(&p.tess, &p.dropped_faces);
    let vf_exact = exact.union_volume;
    let vs_exact = exact.box_volume - exact.union_volume;
    let f32_term = if s.binary {
        4.0 * f32::EPSILON as f64 * exact.interface_area * b.min_edge()
    } else {
        0.0
    };
    let bound = s.tolerance * exact.interface_area * 1.05
        + p.brep.stats.volume_change_bound
        + 1e-12 * exact.box_volume
        + f32_term;
    for (path, fig, vx, extra, name) in [
        (fluid, &ff, vf_exact, dropped, "fluid"),
        (solid, &fs, vs_exact, -dropped, "solid"),
    ] {
        let vm = fig.volume / k3 + extra;
        let err = vm - vx;
        let mut f = BTreeMap::new();
        f.insert("mesh_volume_m3".into(), fig.volume / k3);
        f.insert("exact_volume_m3".into(), vx);
        f.insert("error_m3".into(), err);
        f.insert("relative_error".into(), err / vx);
        f.insert("bound_m3".into(), bound);
        f.insert("tolerance_m".into(), s.tolerance);
        f.insert("interface_area_exact_m2".into(), exact.interface_area);
        f.insert("dropped_closed_pores".into(), p.dropped_shells as f64);
        f.insert("dropped_volume_m3".into(), dropped);
        let passed = err.abs() <= bound;
        out.push(CheckOutcome {
            name: "stl-volume".into(),
            file: path.to_path_buf(),
            passed,
            figures: f,
            message: format!(
                "{name}: mesh {:e} m³ vs exact {:e} m³: error {:+.3e} m³ ({:+.2e} relative), bound tol·A·1.05 + policy = {:.3e} m³{}",
                fig.volume / k3,
                vx,
                err,
                err / vx,
                bound,
                if p.dropped_shells > 0 {
                    format!("; {} closed pore shell(s) of {:e} m³ dropped", p.dropped_shells, dropped)
                } else {
                    String::new()
                }
            ),
        });
    }
    out
}

/// The staged file `temp` (to be committed as `target`, named in errors), read back, must
/// decode to exactly the in-memory mesh `m`.
pub(crate) fn verify_written(target: &Path, temp: &Path, m: &check::StlMesh) -> Result<(), PluginError> {
    std::fs::read(temp)
        .map_err(|e| e.to_string())
        .and_then(|b| check::memory::verify_bytes(&b, m))
        .map_err(|e| PluginError::CheckFailed(format!("{}: does not read back: {e}", target.display())))
}

/// [`verify_written`] for the two files of a pair `(target, temp, mesh, proven)`, in
/// parallel, skipping those whose bytes were already proven as they were written.
pub(crate) fn verify_unproven(files: [(&Path, &Path, &check::StlMesh, bool); 2]) -> Result<(), PluginError> {
    let verify = |(target, temp, m, proven): (&Path, &Path, &check::StlMesh, bool)| {
        if proven {
            Ok(())
        } else {
            verify_written(target, temp, m)
        }
    };
    let (a, b) = rayon::join(|| verify(files[0]), || verify(files[1]));
    a?;
    b
}

/// The export is refused (nothing committed) if any check failed: the first failure, named.
pub(crate) fn refuse_failed(outcomes: &[CheckOutcome]) -> Result<(), PluginError> {
    match outcomes.iter().find(|o| !o.passed) {
        Some(bad) => Err(PluginError::CheckFailed(format!(
            "{}: {}: {}",
            bad.name,
            bad.file.display(),
            bad.message
        ))),
        None => Ok(()),
    }
}

/// The exporters this crate provides.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    vec![Box::new(StlExporter)]
}

/// The readers this crate provides.
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}
