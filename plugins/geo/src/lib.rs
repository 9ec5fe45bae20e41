//! # foamexport-geo
//!
//! A gmsh `.geo` script that meshes the periodic foam REV in one command,
//! `gmsh PREFIX.geo -3`: physical volumes `fluid` and `solid`, physical surfaces `interface`,
//! `xmin` … `zmax`, periodic side pairs, and mesh sizes (global `mesh-size`, curvature, and
//! refinement balls where surfaces nearly touch and at the narrow necks of spherical faces,
//! copied across the periodic sides).
//!
//! * **step mode** (default): the script merges `PREFIX.geo.step`, the exact B-rep from
//!   `foamexport-step` (in mm) as one surface model (every face once, edges shared), and builds
//!   the volumes from those faces: gmsh computes no Boolean and the fluid and solid share their
//!   interface (conformal mesh); side pairs from the B-rep's periodic maps.
//! * **occ mode**: the box and the sphere images that meet it as OpenCASCADE primitives joined
//!   by `BooleanFragments` (never fuse-then-cut); fragments are classified fluid/solid by
//!   bounding box. gmsh owns the geometry; slow for large N.
//!
//! **Current status.** Both modes mesh the golden small scene, the SVPGen fixture and the
//! N = 100 REV in 3D, periodic and conformal. With curved tetrahedra (`mesh-order=2`, the
//! default) the meshed volumes are within 2e-4 of exact; with straight ones (`mesh-order=1`,
//! for OpenFOAM's `gmshToFoam`) the inscribed interface's sag takes 1.9–2.7 % from the solid
//! at the default size. occ mode classifies fragments by triangulated bounding boxes and turns
//! the sphere primitives so no pole lies on a box edge. Fresh paper-default N = 100 REVs
//! (`tests/geo_fresh_revs.rs`): step mode meshes every seed tried (1–6, 14, 25, 35) since
//! windows below `geo-min-window` are opened first ([`foamexport_step::windows`]; seed 5 had one of 40 nm
//! that gmsh could not mesh); occ mode meshes seeds 1, 2 and 6 only (docs/geo.md).
//! See `docs/geo.md`.
//!
//! **Units.** Scene in metres; the model inside gmsh is in mm; the mesh gmsh writes is in
//! metres (`Mesh.ScalingFactor`), or mm with `units=mm`.

pub mod check;
pub mod occ_frames;
pub mod options;
pub mod refine;
pub mod script;

use foamexport_api::plugin::output_path;
use foamexport_api::{
    CheckOutcome, ExportOptions, Exporter, OutputSet, PendingFile, PluginError, Reader, Scene,
};
use foamexport_step::{windows, Body, Mode, Shift, StepOptions, Units};
use options::{GeoMode, GeoOptions, MeshUnit};
use script::{geo_text, Geometry, StepSource};
use std::path::{Path, PathBuf};

/// Suffix of the STEP file the step-mode script merges.
pub const STEP_SUFFIX: &str = ".geo.step";

/// Relative tolerance of `--check-mesh` on the meshed volumes.
pub const MESH_REL_TOL: f64 = 0.01;

/// The `.geo` exporter.
pub struct GeoExporter;

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

impl Exporter for GeoExporter {
    fn name(&self) -> &'static str {
        "geo"
    }

    fn suffixes(&self) -> &'static [&'static str] {
        &[".geo"]
    }

    fn export(
        &self,
        scene: &Scene,
        options: &ExportOptions,
        prefix: &Path,
        out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError> {
        scene
            .validate_for_export()
            .map_err(|e| PluginError::BadInput(format!("geo: {e}")))?;
        let o = GeoOptions::from_extra(&options.extra, scene)?;
        // Windows too small to mesh are opened first (both modes): the script describes
        // that scene, and every check compares with its exact volumes.
        let (opened_scene, opened) = windows::open_small_windows(scene, o.min_window)?;
        let windows_outcome = (!opened.is_empty())
            .then(|| {
                windows::windows_report(
                    "geo-windows",
                    "the .geo",
                    scene,
                    &opened_scene,
                    &opened,
                    o.min_window,
                    &output_path(prefix, ".geo"),
                )
            })
            .transpose()?;
        let scene = &opened_scene;
        // Both modes move the cell origin away from near-degeneracies (`shift-origin`; step
        // mode by the STEP exporter's rule, occ mode by [`OCC_SHIFT_CLEARANCE_PER_RADIUS`]);
        // the script then describes the shifted, periodically equal cell.
        let shifted;
        let clearance = match o.mode {
            GeoMode::Step => foamexport_step::AUTO_SHIFT_CLEARANCE_PER_RADIUS,
            GeoMode::Occ => OCC_SHIFT_CLEARANCE_PER_RADIUS,
        };
        let scene = match shift_of(&options.extra, scene, clearance)? {
            s if s != [0.0; 3] => {
                shifted = foamexport_brep::shifted_scene(scene, s);
                &shifted
            }
            _ => scene,
        };
        let target = output_path(prefix, ".geo");
        let mut outcomes: Vec<CheckOutcome> = windows_outcome.into_iter().collect();
        let mut pending = Vec::new();
        let geometry = match o.mode {
            GeoMode::Occ => Geometry::Occ(occ_frames::sphere_turns(scene)?),
            GeoMode::Step => {
                let step_path = output_path(prefix, STEP_SUFFIX);
                let so = StepOptions {
                    units: Units::Millimetre,
                    body: Body::Both,
                    mode: Mode::Brep,
                    shift: Shift::None,
                    // Already opened above, to the script's own minimum.
                    min_window: Some(0.0),
                };
                // The geometry of the surface model is written by the STEP writer's code; its
                // solid form is checked here (structure, exact volumes) before the model is used.
                let (solid_text, exp) = foamexport_step::step_text(scene, &so, &file_name(&step_path))?;
                let checks = foamexport_step::check_bytes(&step_path, solid_text.as_bytes(), Some(&exp));
                if let Some(bad) = checks.iter().find(|c| !c.passed) {
                    return Err(PluginError::CheckFailed(format!(
                        "geo: {}: {}: {}",
                        bad.name,
                        step_path.display(),
                        bad.message
                    )));
                }
                outcomes.extend(checks);
                let (text, faces) = foamexport_step::faceset_text(scene, &so, &file_name(&step_path))?;
                let p = PendingFile::write_with(&step_path, |w| w.write_all(text.as_bytes()))?;
                pending.push(p);
                Geometry::Step(StepSource {
                    file: file_name(&step_path),
                    faces,
                })
            }
        };
        let text = geo_text(scene, &o, &geometry);
        let p = PendingFile::write_with(&target, |w| w.write_all(text.as_bytes()))?;
        // The script check resolves merged files next to the script: check against the
        // temporary names, then report the final names.
        let check_dir = p.temp_path().parent().map(Path::to_path_buf).unwrap_or_default();
        let staged = stage_for_check(&check_dir, &text, &pending)?;
        let mut sc = check::script_check(&staged.script, &text);
        sc.file = target.clone();
        let mesh = if o.check_mesh && sc.passed {
            let m =
                foamexport_measure::measure(scene).map_err(|e| PluginError::BadInput(format!("geo: {e}")))?;
            let unit = match o.unit {
                MeshUnit::Metre => 1.0,
                MeshUnit::Millimetre => 1e-3,
            };
            let mut r = check::mesh_check(
                &staged.script,
                (m.union_volume, m.box_volume - m.union_volume),
                unit,
                MESH_REL_TOL,
            )?;
            r.file = target.clone();
            Some(r)
        } else {
            None
        };
        drop(staged);
        if !sc.passed {
            return Err(PluginError::CheckFailed(format!(
                "geo-script: {}: {}",
                target.display(),
                sc.message
            )));
        }
        outcomes.push(sc);
        if let Some(m) = mesh {
            if !m.passed {
                return Err(PluginError::CheckFailed(format!(
                    "geo-mesh: {}: {}",
                    target.display(),
                    m.message
                )));
            }
            outcomes.push(m);
        }
        for q in pending {
            out.push(q);
        }
        out.push(p);
        Ok(outcomes)
    }

    fn check(&self, files: &[PathBuf], _options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError> {
        let mut all = Vec::new();
        for f in files {
            let text = std::fs::read_to_string(f).map_err(|e| PluginError::io(f, e))?;
            let sc = check::script_check(f, &text);
            let dir = f.parent().unwrap_or(Path::new("."));
            for s in check::statements(&text).unwrap_or_default() {
                if s.text.starts_with("Merge") {
                    if let Some(name) = s.text.split('"').nth(1) {
                        let p = dir.join(name);
                        if let Ok(bytes) = std::fs::read(&p) {
                            // The merged file is a surface model (no solids): it must parse;
                            // the script check compares its faces with the script.
                            let parsed = foamexport_step::parser::parse(&bytes);
                            all.push(CheckOutcome {
                                name: "geo-step-parse".into(),
                                file: p.clone(),
                                passed: parsed.is_ok(),
                                figures: Default::default(),
                                message: match parsed {
                                    Ok(m) => format!("Part 21 file with {} entities", m.order.len()),
                                    Err(e) => format!("not a valid Part 21 file: {e}"),
                                },
                            });
                        }
                    }
                }
            }
            all.push(sc);
        }
        Ok(all)
    }
}

/// The script and the files it merges, copied under their final names into a private
/// directory so the check (and gmsh) can resolve `Merge` before anything is committed. The
/// directory goes when this is dropped, on every path out of the export.
struct Staged {
    _dir: tempfile::TempDir,
    script: PathBuf,
}

fn stage_for_check(near: &Path, text: &str, merged: &[PendingFile]) -> Result<Staged, PluginError> {
    let dir = tempfile::Builder::new()
        .prefix(".foamexport-geo-check-")
        .tempdir_in(near)
        .map_err(|e| PluginError::io(near, e))?;
    for m in merged {
        let to = dir.path().join(file_name(m.target()));
        std::fs::copy(m.temp_path(), &to).map_err(|e| PluginError::io(&to, e))?;
    }
    let script = dir.path().join("check.geo");
    std::fs::write(&script, text).map_err(|e| PluginError::io(&script, e))?;
    Ok(Staged { _dir: dir, script })
}

/// Clearance between the box sides and the arrangement's critical points, as a fraction of
/// the mean radius, that occ mode's `shift-origin = auto` wants
/// ([`foamexport_step::auto_origin_shift`]).
///
/// Why more than step mode's 1e-6: gmsh meshes an edge of 14 nm between two crossing points on
/// a box side with one segment beside segments of the local size h/40, and the 1D mesh of the
/// sphere face there intersected itself (fresh N = 100 REV, seed 8: a triple point of three
/// spheres 14 nm from the side z = L; gmsh split the edge on one side only and the periodic
/// copy stopped the 2D mesh). Not in step mode: with this rule its seed 4, which meshed with
/// the STEP rule, stopped at "Can't find periodic counterpart of mesh edge".
pub const OCC_SHIFT_CLEARANCE_PER_RADIUS: f64 = 1e-3;

/// The origin shift for `shift-origin` (as the STEP exporter reads it; `auto` with the wanted
/// clearance `clearance_per_radius`), metres.
fn shift_of(
    extra: &std::collections::BTreeMap<String, String>,
    scene: &Scene,
    clearance_per_radius: f64,
) -> Result<[f64; 3], PluginError> {
    let o = StepOptions::from_extra(extra)?;
    Ok(match o.shift {
        Shift::Auto => foamexport_step::auto_origin_shift(scene, clearance_per_radius),
        Shift::None => [0.0; 3],
        Shift::Given(s) => s,
    })
}

/// The exporters this crate provides: `geo`.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    vec![Box::new(GeoExporter)]
}

/// The readers this crate provides (none).
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}
