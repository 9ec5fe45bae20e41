//! # foamexport-openfoam
//!
//! `--format openfoam` writes `PREFIX_openfoam/`, a periodic OpenFOAM case (Debian's v1912
//! and newer): the fluid surface for snappyHexMesh, a cyclic background mesh on `[0, L]³`,
//! simpleFoam (laminar) driven by a uniform body force, and `Allrun`/`Allclean`
//! (`docs/openfoam.md`). [`permeability`] reads the finished case back (`foamexport
//! permeability CASE`).
//!
//! **Units.** Inside this crate and in `foamexport.json`, SI metres (m/s², m²/s, m²). *In the
//! case* every length is in **millimetres** (the STL, blockMeshDict, locationInMesh), so
//! velocities are mm/s, ν is mm²/s and the body force mm/s²: snappyHexMesh's absolute
//! tolerances (`minVol`) assume mm-sized cells.
//!
//! **Options** (`ExportOptions::extra`):
//! * `cfd-cells-per-diameter`: background cells across the mean bubble diameter (default 16, the
//!   coarsest measured to mesh the porosity within 2 %: −3.5 % at 10, −2.1 % at 14, −1.7 % at 16);
//! * `cfd-body-force`: body force per unit mass along the flow direction, m/s² (default 0.05);
//! * `cfd-direction`: `x` (default), `y` or `z`, the scene axis the flow is driven along. The
//!   case is always driven along its own x: for `y` and `z` it is written in the frame whose
//!   axes (x, y, z) are the scene's (y, z, x) or (z, x, y) — a cyclic permutation, a rotation,
//!   so the surface keeps its orientation — and `foamexport.json` records the direction, which
//!   `foamexport permeability` reports;
//! * `cfd-nu`: kinematic viscosity, m²/s (default 1e-6, water); `cfd-rho`: density, kg/m³
//!   (default 1000; only used to report μ);
//! * `cfd-iterations`: SIMPLE iterations at most (default 3000);
//! * `stl-segments`: circular segments of each polyhedral sphere of the surface (default 32).

pub mod dicts;
pub mod location;
pub mod percolation;
pub mod permeability;

use foamexport_api::{CheckOutcome, ExportOptions, Exporter, OutputSet, PluginError, Reader, Scene, Sphere};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Errors of the OpenFOAM exporter and of the permeability reader.
#[derive(Debug, thiserror::Error)]
pub enum FoamError {
    /// A bad option value.
    #[error("openfoam: option {name} = {value:?}: {message}")]
    BadOption {
        /// Option name.
        name: String,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// The scene cannot be exported.
    #[error("openfoam: {0}")]
    BadScene(String),
    /// An I/O error on a path.
    #[error("openfoam: {path}: {error}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error (in the message, so not a `source()`: a `{:#}` chain would repeat it).
        error: std::io::Error,
    },
    /// A finished case could not be read or is incomplete.
    #[error("openfoam case {case}: {message}")]
    Case {
        /// The case directory.
        case: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// A written file failed its check (the case is not committed).
    #[error("openfoam: {0}")]
    CheckFailed(String),
}

impl From<FoamError> for PluginError {
    fn from(e: FoamError) -> Self {
        match e {
            FoamError::Io { path, error } => PluginError::Io { path, error },
            FoamError::CheckFailed(m) => PluginError::CheckFailed(m),
            other => PluginError::BadInput(other.to_string()),
        }
    }
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FoamError + '_ {
    move |error| FoamError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Resolved settings (SI).
#[derive(Debug, Clone)]
pub struct Settings {
    /// Background cells per mean diameter.
    pub cells_per_diameter: f64,
    /// Body force per unit mass along +x, m/s².
    pub body_force: f64,
    /// Kinematic viscosity, m²/s.
    pub nu: f64,
    /// Density, kg/m³.
    pub rho: f64,
    /// Largest number of SIMPLE iterations.
    pub iterations: usize,
    /// Segments of the polyhedral spheres.
    pub segments: u32,
    /// Scene axis of the flow (0 = x, 1 = y, 2 = z).
    pub direction: usize,
}

/// Axis names, by index.
pub const AXES: [&str; 3] = ["x", "y", "z"];

fn positive(
    extra: &BTreeMap<String, String>,
    name: &str,
    default: f64,
    what: &str,
) -> Result<f64, FoamError> {
    match extra.get(name) {
        None => Ok(default),
        Some(v) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
            _ => Err(FoamError::BadOption {
                name: name.into(),
                value: v.clone(),
                message: format!("must be a positive number ({what})"),
            }),
        },
    }
}

/// Resolve the options.
pub fn settings(options: &ExportOptions) -> Result<Settings, FoamError> {
    let x = &options.extra;
    let cells_per_diameter = positive(
        x,
        "cfd-cells-per-diameter",
        16.0,
        "cells across the mean diameter",
    )?;
    if cells_per_diameter < 2.0 {
        return Err(FoamError::BadOption {
            name: "cfd-cells-per-diameter".into(),
            value: cells_per_diameter.to_string(),
            message: "must be at least 2 (a bubble needs cells inside it)".into(),
        });
    }
    let iterations = positive(x, "cfd-iterations", 3000.0, "SIMPLE iterations")?;
    let segments = foamexport_stl::manifold_engine::parse_segments(x.get("stl-segments").map(|s| s.as_str()))
        .map_err(|e| FoamError::BadOption {
            name: "stl-segments".into(),
            value: x.get("stl-segments").cloned().unwrap_or_default(),
            message: e.to_string(),
        })?;
    let direction = match x.get("cfd-direction").map(|s| s.trim()) {
        None | Some("x") => 0,
        Some("y") => 1,
        Some("z") => 2,
        Some(v) => {
            return Err(FoamError::BadOption {
                name: "cfd-direction".into(),
                value: v.into(),
                message: "use x, y or z (the scene axis the flow is driven along)".into(),
            })
        }
    };
    Ok(Settings {
        direction,
        cells_per_diameter,
        body_force: positive(x, "cfd-body-force", 0.05, "m/s²")?,
        nu: positive(x, "cfd-nu", 1e-6, "m²/s")?,
        rho: positive(x, "cfd-rho", 1000.0, "kg/m³")?,
        iterations: iterations.round() as usize,
        segments,
    })
}

/// `foamexport.json` in the case: what the exporter knew (SI metres), read back by
/// [`permeability`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseInfo {
    /// Always `"mm"`: the length unit inside the case.
    pub case_length_unit: String,
    /// Metres per case length unit (1e-3).
    pub case_unit_m: f64,
    /// Box edges, m.
    pub box_edges_m: [f64; 3],
    /// Box origin of the scene, m (the case is translated to start at 0).
    pub scene_origin_m: [f64; 3],
    /// Exact porosity (union of the bubbles / box), from `foamexport-measure`.
    pub porosity_exact: f64,
    /// Circular segments of each polyhedral sphere of `fluid.stl` (volume-corrected radii:
    /// a whole polyhedral ball has the exact ball volume).
    pub stl_segments: u32,
    /// Bubbles (primitives) and instances (with the periodic images reaching the box).
    pub bubbles: usize,
    /// Spheres in the surface (primitives + images that meet the box).
    pub surface_instances: usize,
    /// Mean bubble diameter, m (the length of the Reynolds number).
    pub mean_diameter_m: f64,
    /// Background cell counts along x, y, z.
    pub background_cells: [usize; 3],
    /// Background cell size along x, y, z, m.
    pub cell_size_m: [f64; 3],
    /// Requested cells per mean diameter.
    pub cells_per_diameter: f64,
    /// locationInMesh, m (in case coordinates: `[0, L]`).
    pub location_in_mesh_m: [f64; 3],
    /// Distance of locationInMesh from the nearest sphere surface, m.
    pub location_clearance_m: f64,
    /// Body force per unit mass along +x, m/s².
    pub body_force_m_s2: f64,
    /// Kinematic viscosity, m²/s.
    pub nu_m2_s: f64,
    /// Density, kg/m³.
    pub rho_kg_m3: f64,
    /// SIMPLE iterations at most.
    pub iterations: usize,
    /// Scene axis the flow is driven along (`x`, `y` or `z`); the case's x axis is that
    /// scene axis (cyclic permutation, see the crate doc). Absent in cases written before
    /// the option existed: `x`.
    #[serde(default = "default_direction")]
    pub flow_direction: String,
}

fn default_direction() -> String {
    "x".into()
}

/// The scene in the frame whose x axis is scene axis `d` (a cyclic permutation of the axes:
/// case (x, y, z) = scene (d, d+1, d+2)), so that a flow along the case's x is a flow along
/// scene axis `d`.
pub fn permuted(scene: &Scene, d: usize) -> Scene {
    let p = |v: [f64; 3]| [v[d % 3], v[(d + 1) % 3], v[(d + 2) % 3]];
    let mut s = scene.clone();
    s.periodic_box.origin = p(scene.periodic_box.origin);
    s.periodic_box.edges = p(scene.periodic_box.edges);
    for sp in &mut s.spheres {
        sp.centre = p(sp.centre);
    }
    s
}

/// The scene translated to the case box `[0, L]³` (metres).
fn shifted(scene: &Scene) -> Scene {
    let o = scene.periodic_box.origin;
    let mut s = scene.clone();
    s.periodic_box.origin = [0.0; 3];
    s.spheres = scene
        .spheres
        .iter()
        .map(|sp| Sphere {
            centre: s
                .periodic_box
                .wrap([sp.centre[0] - o[0], sp.centre[1] - o[1], sp.centre[2] - o[2]]),
            radius: sp.radius,
        })
        .collect();
    s
}

/// Write the whole case into `dir` (which must exist and be empty). Returns what went into
/// `foamexport.json`.
pub fn write_case(scene: &Scene, s: &Settings, dir: &Path) -> Result<CaseInfo, FoamError> {
    scene.validate_for_export().map_err(FoamError::BadScene)?;
    let origin = scene.periodic_box.origin;
    let scene = shifted(&permuted(scene, s.direction));
    let axis = AXES[s.direction];
    let exact = foamexport_measure::measure(&scene)
        .map_err(|e| FoamError::BadScene(format!("exact measures: {e}")))?;
    // Before anything is meshed: the flow along x (of the case frame: scene axis `axis`)
    // needs a chain of windows around the box.
    if !percolation::percolates(scene.spheres.len(), &exact.windows, 0) {
        return Err(FoamError::BadScene(format!(
            "the fluid of the {} spheres does not percolate along {axis}: no chain of spheres joined by windows wraps around the box in {axis} ({} windows, {} clusters, {} of them open in some direction); the case would have no through-flow",
            scene.spheres.len(),
            exact.windows.len(),
            exact.clusters.count,
            exact.clusters.open_components
        )));
    }
    let edges = scene.periodic_box.edges;
    let d_mean = 2.0 * scene.mean_radius();
    let h_target = d_mean / s.cells_per_diameter;
    let cells = edges.map(|l| ((l / h_target).round() as usize).max(2));
    let h = [0, 1, 2].map(|a| edges[a] / cells[a] as f64);
    let loc = location::choose(&scene, h).ok_or_else(|| {
        FoamError::BadScene(format!(
            "no point inside a bubble lies more than one background cell ({:.3e} m) from every sphere surface: raise cfd-cells-per-diameter",
            h.iter().cloned().fold(0.0, f64::max)
        ))
    })?;
    let stl = dir.join("constant/triSurface/fluid.stl");
    let (surface, checks) = foamexport_stl::unclipped::mesh_checked(&scene, s.segments, &stl)
        .map_err(|e| FoamError::BadScene(format!("fluid surface: {e}")))?;
    if let Some(bad) = checks.iter().find(|o| !o.passed) {
        return Err(FoamError::CheckFailed(format!(
            "fluid surface failed {}: {}",
            bad.name, bad.message
        )));
    }
    let instances = checks
        .iter()
        .find_map(|o| o.figures.get("instances"))
        .map_or(0, |&n| n as usize);

    let mm = 1e3;
    let g = dicts::CaseGeometry {
        edges_mm: edges.map(|l| l * mm),
        cells,
        location_mm: loc.point.map(|x| x * mm),
        nu_mm2_s: s.nu * mm * mm,
        force_mm_s2: s.body_force * mm,
        iterations: s.iterations,
    };
    for sub in ["0", "constant/triSurface", "system"] {
        std::fs::create_dir_all(dir.join(sub)).map_err(io(&dir.join(sub)))?;
    }
    {
        let f = std::fs::File::create(&stl).map_err(io(&stl))?;
        let mut w = std::io::BufWriter::new(f);
        foamexport_stl::write::write_ascii(&mut w, &surface.nodes, &surface.mesh, mm).map_err(io(&stl))?;
        use std::io::Write;
        w.flush().map_err(io(&stl))?;
    }
    let files: Vec<(&str, String)> = vec![
        ("system/blockMeshDict", dicts::block_mesh_dict(&g)),
        (
            "system/surfaceFeatureExtractDict",
            dicts::surface_feature_extract_dict(),
        ),
        ("system/snappyHexMeshDict", dicts::snappy_hex_mesh_dict(&g)),
        ("system/meshQualityDict", dicts::mesh_quality_dict()),
        ("system/controlDict", dicts::control_dict(&g)),
        ("system/fvSchemes", dicts::fv_schemes()),
        ("system/fvSolution", dicts::fv_solution()),
        ("system/decomposeParDict", dicts::decompose_par_dict(2)),
        ("constant/transportProperties", dicts::transport_properties(&g)),
        ("constant/turbulenceProperties", dicts::turbulence_properties()),
        ("constant/fvOptions", dicts::fv_options(&g)),
        ("0/U", dicts::field_u()),
        ("0/p", dicts::field_p()),
        ("Allrun", dicts::allrun()),
        ("Allclean", dicts::allclean()),
    ];
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(io(&p))?;
    }
    #[cfg(unix)]
    for name in ["Allrun", "Allclean"] {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.join(name);
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).map_err(io(&p))?;
    }
    let info = CaseInfo {
        case_length_unit: "mm".into(),
        case_unit_m: 1e-3,
        box_edges_m: edges,
        scene_origin_m: origin,
        porosity_exact: exact.porosity,
        stl_segments: s.segments,
        bubbles: scene.spheres.len(),
        surface_instances: instances,
        mean_diameter_m: d_mean,
        background_cells: cells,
        cell_size_m: h,
        cells_per_diameter: s.cells_per_diameter,
        location_in_mesh_m: loc.point,
        location_clearance_m: loc.clearance,
        body_force_m_s2: s.body_force,
        nu_m2_s: s.nu,
        rho_kg_m3: s.rho,
        iterations: s.iterations,
        flow_direction: axis.into(),
    };
    let p = dir.join("foamexport.json");
    let text = serde_json::to_string_pretty(&info).expect("serialisable");
    std::fs::write(&p, text + "\n").map_err(io(&p))?;
    Ok(info)
}

/// The case directory of an output prefix: `PREFIX_openfoam`.
pub fn case_dir(prefix: &Path) -> PathBuf {
    foamexport_api::plugin::output_path(prefix, "_openfoam")
}

/// Stage the case in a temporary directory beside `target`, then rename it into place
/// (replacing a previous case only after the new one is complete).
pub fn write_case_atomically(scene: &Scene, s: &Settings, target: &Path) -> Result<CaseInfo, FoamError> {
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".foamexport-case-")
        .suffix(".part")
        .tempdir_in(&parent)
        .map_err(io(&parent))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755))
            .map_err(io(tmp.path()))?;
    }
    let info = write_case(scene, s, tmp.path())?;
    let staged = tmp.keep();
    if target.exists() {
        let old = parent.join(format!(
            ".foamexport-old-{}-{}",
            std::process::id(),
            target
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default()
        ));
        std::fs::rename(target, &old).map_err(io(target))?;
        if let Err(e) = std::fs::rename(&staged, target) {
            let _ = std::fs::rename(&old, target);
            let _ = std::fs::remove_dir_all(&staged);
            return Err(FoamError::Io {
                path: target.to_path_buf(),
                error: e,
            });
        }
        let _ = std::fs::remove_dir_all(&old);
    } else if let Err(e) = std::fs::rename(&staged, target) {
        let _ = std::fs::remove_dir_all(&staged);
        return Err(FoamError::Io {
            path: target.to_path_buf(),
            error: e,
        });
    }
    Ok(info)
}

/// The OpenFOAM exporter.
pub struct OpenFoamExporter;

impl Exporter for OpenFoamExporter {
    fn name(&self) -> &'static str {
        "openfoam"
    }

    fn suffixes(&self) -> &'static [&'static str] {
        &["_openfoam"]
    }

    /// Note: a case is a directory, which `OutputSet` (files only) cannot stage; it is staged
    /// in a temporary directory beside the target and renamed into place here, i.e. before
    /// the other outputs of the run are committed (`docs/openfoam.md`).
    fn export(
        &self,
        scene: &Scene,
        options: &ExportOptions,
        prefix: &Path,
        _out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError> {
        let s = settings(options)?;
        let target = case_dir(prefix);
        let info = write_case_atomically(scene, &s, &target)?;
        let mut figures = BTreeMap::new();
        figures.insert("porosity_exact".into(), info.porosity_exact);
        figures.insert(
            "background_cells".into(),
            info.background_cells.iter().product::<usize>() as f64,
        );
        figures.insert("location_clearance_m".into(), info.location_clearance_m);
        figures.insert("surface_instances".into(), info.surface_instances as f64);
        Ok(vec![CheckOutcome {
            name: "openfoam-case".into(),
            file: target.clone(),
            passed: true,
            figures,
            message: format!(
                "case written (unit mm): background {}×{}×{} cells, locationInMesh {:.3} cells from the nearest sphere surface; run {}/Allrun then foamexport permeability {}",
                info.background_cells[0],
                info.background_cells[1],
                info.background_cells[2],
                info.location_clearance_m / info.cell_size_m.iter().cloned().fold(0.0, f64::max),
                target.display(),
                target.display()
            ),
        }])
    }

    fn check(&self, files: &[PathBuf], _options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError> {
        let mut out = Vec::new();
        for f in files {
            let r = permeability::read_case(f, &permeability::Criteria::default())?;
            out.push(r.check_outcome(f));
        }
        Ok(out)
    }
}

/// The exporters this crate provides.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    vec![Box::new(OpenFoamExporter)]
}

/// The readers this crate provides.
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Provenance, Sphere};

    #[test]
    fn a_fluid_that_does_not_percolate_in_x_is_refused_before_meshing() {
        // A chain of overlapping bubbles along y only: windows, but no path around x.
        let scene = Scene {
            periodic_box: PeriodicBox::cube(1e-3),
            spheres: (0..4)
                .map(|k| Sphere {
                    centre: [0.5e-3, 0.125e-3 + 0.25e-3 * k as f64, 0.5e-3],
                    radius: 0.15e-3,
                })
                .collect(),
            provenance: Provenance::default(),
        };
        let s = settings(&ExportOptions::default()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("case");
        let e = write_case_atomically(&scene, &s, &target)
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not percolate along x"), "{e}");
        assert!(!target.exists());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "nothing left behind"
        );
        // The same chain percolates along y: the y case is written.
        let mut o = ExportOptions::default();
        o.extra.insert("cfd-direction".into(), "y".into());
        let sy = settings(&o).unwrap();
        let info = write_case_atomically(&scene, &sy, &target).unwrap();
        assert_eq!(info.flow_direction, "y");
        o.extra.insert("cfd-direction".into(), "z".into());
        let e = write_case_atomically(&scene, &settings(&o).unwrap(), &dir.path().join("z"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not percolate along z"), "{e}");
    }

    /// A case along y is the case along x of the scene whose axes are cyclically permuted
    /// (y, z, x): the same files, byte for byte, but for the recorded direction.
    #[test]
    fn a_case_along_y_is_the_x_case_of_the_permuted_scene() {
        let spheres = [
            ([0.1e-3, 0.2e-3, 0.3e-3], 0.32e-3),
            ([0.55e-3, 0.45e-3, 0.62e-3], 0.3e-3),
            ([0.9e-3, 0.8e-3, 0.15e-3], 0.28e-3),
            ([0.3e-3, 0.85e-3, 0.75e-3], 0.3e-3),
        ];
        let scene = Scene {
            periodic_box: PeriodicBox {
                origin: [0.0; 3],
                edges: [1.0e-3, 1.1e-3, 0.9e-3],
            },
            spheres: spheres
                .iter()
                .map(|&(centre, radius)| Sphere { centre, radius })
                .collect(),
            provenance: Provenance::default(),
        };
        let mut o = ExportOptions::default();
        o.extra.insert("cfd-cells-per-diameter".into(), "8".into());
        let sx = settings(&o).unwrap();
        o.extra.insert("cfd-direction".into(), "y".into());
        let sy = settings(&o).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("y"), dir.path().join("x"));
        let iy = write_case_atomically(&scene, &sy, &a).unwrap();
        let ix = write_case_atomically(&permuted(&scene, 1), &sx, &b).unwrap();
        assert_eq!(
            (iy.flow_direction.as_str(), ix.flow_direction.as_str()),
            ("y", "x")
        );
        assert_eq!(iy.box_edges_m, [1.1e-3, 0.9e-3, 1.0e-3]);
        for f in [
            "constant/triSurface/fluid.stl",
            "system/blockMeshDict",
            "system/snappyHexMeshDict",
            "constant/fvOptions",
            "system/controlDict",
        ] {
            let (ta, tb) = (
                std::fs::read(a.join(f)).unwrap(),
                std::fs::read(b.join(f)).unwrap(),
            );
            assert!(ta == tb, "{f} differs");
        }
    }
}
