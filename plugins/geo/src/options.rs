//! Options of the `.geo` exporter, from `ExportOptions::extra`.

use foamexport_api::{PluginError, Scene};
use std::collections::BTreeMap;

/// How the script gets its geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeoMode {
    /// `Merge` the exact STEP written alongside (default): gmsh computes no Boolean.
    Step,
    /// Spheres, their images that meet the box, and the box as OpenCASCADE primitives joined by
    /// `BooleanFragments` (gmsh owns the geometry; slow for large N).
    Occ,
}

/// Length unit of the mesh gmsh writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshUnit {
    /// Metres (default).
    Metre,
    /// Millimetres (`units=mm`).
    Millimetre,
}

/// Options of the `.geo` exporter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoOptions {
    /// `geo-mode` = `step` | `occ`.
    pub mode: GeoMode,
    /// `mesh-size`: largest element size, metres (default [`DEFAULT_SIZE_PER_RADIUS`] × mean
    /// radius).
    pub mesh_size: f64,
    /// `units` = `m` | `mm`: unit of the mesh gmsh writes (the model is built in mm).
    pub unit: MeshUnit,
    /// `check-mesh` = `true`: also mesh with gmsh (on PATH) and compare the meshed volumes.
    pub check_mesh: bool,
    /// `mesh-order` = `2` | `1`: curved 10-node tetrahedra whose mid-edge nodes lie on the
    /// spheres (default: meshed volumes within ~1e-4 of exact; Elmer, FEniCS, code_aster) or
    /// straight 4-node ones (what OpenFOAM's `gmshToFoam` reads; they inscribe the spheres, and
    /// the interface's sag takes ~2–3 % from the solid at the default size). Why 2 is the
    /// default: straight tetrahedra within 1 % on the solid need ~5× the elements (measured in
    /// `docs/geo.md`), curved ones cost ~1.8× the meshing time of the same mesh.
    pub order: u8,
    /// `geo-min-window`: windows (contact circles) of smaller radius, metres, are opened to it
    /// before the geometry is written ([`crate::windows`]); default
    /// [`MIN_WINDOW_FRACTION`] × `mesh_size`, `0` turns it off.
    pub min_window: f64,
}

/// Default largest element size as a fraction of the mean radius.
pub const DEFAULT_SIZE_PER_RADIUS: f64 = 0.3;

/// Default smallest window radius (`geo-min-window`), as a fraction of the mesh size: 2 µm at
/// the default size of the paper's foam (h = 0.3 × 200 µm), the STEP exporter's default too.
pub const MIN_WINDOW_FRACTION: f64 = 1.0 / 30.0;

impl GeoOptions {
    /// Parse the options for `scene`; bad values are bad input naming the key.
    pub fn from_extra(extra: &BTreeMap<String, String>, scene: &Scene) -> Result<Self, PluginError> {
        let get = |k: &str| extra.get(k).map(|s| s.trim().to_ascii_lowercase());
        let bad = |k: &str, v: &str, allowed: &str| {
            PluginError::BadInput(format!("geo: option {k}={v:?}: expected {allowed}"))
        };
        let mode = match get("geo-mode").as_deref() {
            None | Some("step") => GeoMode::Step,
            Some("occ") => GeoMode::Occ,
            Some(v) => return Err(bad("geo-mode", v, "step or occ")),
        };
        let unit = match get("units").as_deref() {
            None | Some("m") => MeshUnit::Metre,
            Some("mm") => MeshUnit::Millimetre,
            Some(v) => return Err(bad("units", v, "m or mm")),
        };
        let mesh_size = match get("mesh-size") {
            None => DEFAULT_SIZE_PER_RADIUS * scene.mean_radius(),
            Some(v) => match v.parse::<f64>() {
                Ok(h) if h.is_finite() && h > 0.0 => h,
                _ => return Err(bad("mesh-size", &v, "a positive length in metres")),
            },
        };
        let check_mesh = match get("check-mesh").as_deref() {
            None | Some("false") => false,
            Some("true") => true,
            Some(v) => return Err(bad("check-mesh", v, "true or false")),
        };
        let order = match get("mesh-order").as_deref() {
            None | Some("2") => 2,
            Some("1") => 1,
            Some(v) => return Err(bad("mesh-order", v, "1 or 2")),
        };
        let min_window = match get("geo-min-window") {
            None => MIN_WINDOW_FRACTION * mesh_size,
            Some(v) => match v.parse::<f64>() {
                Ok(w) if w.is_finite() && w >= 0.0 => w,
                _ => return Err(bad("geo-min-window", &v, "a length in metres, 0 or more")),
            },
        };
        Ok(Self {
            mode,
            mesh_size,
            unit,
            check_mesh,
            order,
            min_window,
        })
    }
}
