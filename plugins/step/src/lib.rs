//! # foamexport-step
//!
//! STEP (ISO 10303-21, AP214 `automotive_design`) export of a periodic foam REV from the exact
//! B-rep of `foamexport-brep`: the fluid F (union of balls ∩ box) and the solid S (box \ F)
//! as named `MANIFOLD_SOLID_BREP`s (`BREP_WITH_VOIDS` when a component encloses voids) of
//! `ADVANCED_FACE`s on `SPHERICAL_SURFACE` and `PLANE`, edges on `CIRCLE` and `LINE`. A
//! primitives mode writes the image spheres and the box as separate solids instead.
//!
//! Every export is re-read by our own Part 21 parser and checked (structure, closed shells,
//! exact volumes against `foamexport-measure`) before it is committed. See `docs/step.md`.
//!
//! **Units.** The scene is in metres; the file is in metres (default) or millimetres
//! (`units=mm`), declared in the file. Volumes in the check figures are always m³.
//!
//! Modules: [`entities`] (Part 21 text and reals), [`writer`] (header, product chain, B-rep
//! bodies), [`primitives`], [`nesting`] (voids to solids), [`parser`], [`check`] (structure
//! and model), [`volume`], [`geom`] (exact loop integrals shared by writer and check).

pub mod check;
pub mod entities;
mod frames;
pub mod geom;
pub mod nesting;
pub mod parser;
pub mod primitives;
pub mod volume;
pub mod windows;
pub mod writer;

use foamexport_api::plugin::output_path;
use foamexport_api::{
    CheckOutcome, ExportOptions, Exporter, OutputSet, PendingFile, PluginError, Reader, Scene,
};
use foamexport_brep::{choose_origin_shift, shifted_scene, Brep, BrepOptions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Relative tolerance of the volume checks.
pub const VOLUME_REL_TOL: f64 = 1e-9;

/// Length unit of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Metres (default): the scene's own unit, no conversion.
    Metre,
    /// Millimetres, for CAD systems that assume mm.
    Millimetre,
}

impl Units {
    /// Metres → file unit.
    pub fn scale(self) -> f64 {
        match self {
            Units::Metre => 1.0,
            Units::Millimetre => 1e3,
        }
    }
}

/// Which regions the B-rep mode writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// F only.
    Fluid,
    /// S only.
    Solid,
    /// Both (default).
    Both,
}

/// Exact B-rep of F and S, or primitives for a CAD-side Boolean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// F and S from the exact B-rep (default).
    Brep,
    /// Image spheres and the box as separate solids.
    Primitives,
}

/// Origin shift policy (`shift-origin`): see `crates/brep/DEGENERACIES.md` §3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shift {
    /// `choose_origin_shift` (default).
    Auto,
    /// Keep the scene's origin.
    None,
    /// This shift, metres.
    Given([f64; 3]),
}

/// Options of the STEP exporter, from `ExportOptions::extra`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// `units` = `m` | `mm`.
    pub units: Units,
    /// `step-body` = `fluid` | `solid` | `both`.
    pub body: Body,
    /// `step-mode` = `brep` | `primitives`.
    pub mode: Mode,
    /// `shift-origin` = `auto` | `none` | `dx,dy,dz` (metres).
    pub shift: Shift,
    /// `step-min-window` (metres, ≥ 0): windows of smaller radius are opened to it before the
    /// file is written ([`windows`]); `None` = [`windows::MIN_WINDOW_OF_MEAN_RADIUS`] × the
    /// scene's mean radius, `Some(0.0)` = the exact B-rep of the scene as given.
    pub min_window: Option<f64>,
}

impl StepOptions {
    /// Parse the `extra` options; unknown values are bad input naming the key.
    pub fn from_extra(extra: &BTreeMap<String, String>) -> Result<Self, PluginError> {
        let get = |k: &str| extra.get(k).map(|s| s.trim().to_ascii_lowercase());
        let bad = |k: &str, v: &str, allowed: &str| {
            PluginError::BadInput(format!("option {k}={v:?}: expected {allowed}"))
        };
        let units = match get("units").as_deref() {
            None | Some("m") => Units::Metre,
            Some("mm") => Units::Millimetre,
            Some(v) => return Err(bad("units", v, "m or mm")),
        };
        let body = match get("step-body").as_deref() {
            None | Some("both") => Body::Both,
            Some("fluid") => Body::Fluid,
            Some("solid") => Body::Solid,
            Some(v) => return Err(bad("step-body", v, "fluid, solid or both")),
        };
        let mode = match get("step-mode").as_deref() {
            None | Some("brep") => Mode::Brep,
            Some("primitives") => Mode::Primitives,
            Some(v) => return Err(bad("step-mode", v, "brep or primitives")),
        };
        let shift = match get("shift-origin").as_deref() {
            None | Some("auto") => Shift::Auto,
            Some("none") => Shift::None,
            Some(v) => {
                let p: Vec<f64> = v
                    .split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad("shift-origin", v, "auto, none or dx,dy,dz in metres"))?;
                if p.len() != 3 || !p.iter().all(|x| x.is_finite()) {
                    return Err(bad("shift-origin", v, "auto, none or dx,dy,dz in metres"));
                }
                Shift::Given([p[0], p[1], p[2]])
            }
        };
        let min_window = match get("step-min-window") {
            None => None,
            Some(v) => match v.parse::<f64>() {
                Ok(w) if w.is_finite() && w >= 0.0 => Some(w),
                _ => return Err(bad("step-min-window", &v, "a length in metres, 0 or more")),
            },
        };
        Ok(Self {
            units,
            body,
            mode,
            shift,
            min_window,
        })
    }
}

/// The reference the volume check compares with (m³), when known.
#[derive(Debug, Clone, Default)]
pub struct Expected {
    /// Exact fluid volume (union ∩ box).
    pub fluid: Option<f64>,
    /// Exact solid volume (box − union).
    pub solid: Option<f64>,
    /// Sum of image sphere volumes (primitives mode).
    pub spheres: Option<f64>,
    /// Box volume.
    pub box_volume: Option<f64>,
    /// Absolute slack added to the tolerance (the B-rep's `volume_change_bound`), m³.
    pub slack: f64,
}

/// The STEP exporter.
pub struct StepExporter;

fn description(scene: &Scene, o: &StepOptions) -> Vec<String> {
    let p = &scene.provenance;
    let mut src = format!(
        "source: {} {}",
        if p.tool.is_empty() { "unknown" } else { &p.tool },
        p.tool_version
    );
    if let Some(s) = p.seed {
        src.push_str(&format!(" seed {s}"));
    }
    vec![
        match o.mode {
            Mode::Brep => "foamexport periodic foam REV: exact B-rep of fluid and solid".into(),
            Mode::Primitives => "foamexport periodic foam REV: image spheres and box".into(),
        },
        format!(
            "{} spheres, lengths in {}",
            scene.spheres.len(),
            match o.units {
                Units::Metre => "m",
                Units::Millimetre => "mm",
            }
        ),
        src.trim().to_string(),
    ]
}

/// Write the file text for `scene` (already validated); returns the text and the reference
/// volumes.
pub fn step_text(scene: &Scene, o: &StepOptions, file_name: &str) -> Result<(String, Expected), PluginError> {
    let header = writer::HeaderInfo {
        file_name: file_name.to_string(),
        description: description(scene, o),
    };
    let min_edge = scene.periodic_box.min_edge();
    let mut d = entities::Data::new(o.units.scale());
    match o.mode {
        Mode::Primitives => {
            let ims = primitives::images(scene);
            let solids = primitives::write_primitives(scene, &mut d);
            let spheres = ims
                .iter()
                .map(|im| 4.0 / 3.0 * std::f64::consts::PI * im.radius.powi(3))
                .sum();
            Ok((
                writer::finish(d, &solids, o.units, min_edge, &header),
                Expected {
                    spheres: Some(spheres),
                    box_volume: Some(scene.periodic_box.volume()),
                    ..Expected::default()
                },
            ))
        }
        Mode::Brep => {
            let shift = match o.shift {
                Shift::Auto => auto_origin_shift(scene, AUTO_SHIFT_CLEARANCE_PER_RADIUS),
                Shift::None => [0.0; 3],
                Shift::Given(s) => s,
            };
            let sc = if shift == [0.0; 3] {
                scene.clone()
            } else {
                shifted_scene(scene, shift)
            };
            let t0 = std::time::Instant::now();
            let b = Brep::build(&sc, &BrepOptions::default())
                .map_err(|e| PluginError::BadInput(format!("step: cannot build the exact B-rep: {e}")))?;
            let t1 = std::time::Instant::now();
            let m =
                foamexport_measure::measure(&sc).map_err(|e| PluginError::BadInput(format!("step: {e}")))?;
            let t2 = std::time::Instant::now();
            let solids = writer::write_brep(&b, o.body, &mut d)
                .map_err(|e| PluginError::CheckFailed(format!("step: {e}")))?;
            if std::env::var_os("STEP_TIMING").is_some() {
                eprintln!(
                    "step timing: brep {:.2} s, measure {:.2} s, write {:.2} s",
                    (t1 - t0).as_secs_f64(),
                    (t2 - t1).as_secs_f64(),
                    t2.elapsed().as_secs_f64()
                );
            }
            Ok((
                writer::finish(d, &solids, o.units, min_edge, &header),
                Expected {
                    fluid: (o.body != Body::Solid).then_some(m.union_volume),
                    solid: (o.body != Body::Fluid).then_some(m.box_volume - m.union_volume),
                    box_volume: Some(m.box_volume),
                    slack: b.stats.volume_change_bound,
                    ..Expected::default()
                },
            ))
        }
    }
}

/// A STEP surface model of the exact B-rep for gmsh ([`writer::FaceSet`]): every face once,
/// edges shared, in the unit of `o` (B-rep mode, both bodies; `o.shift` applied like
/// [`step_text`]). Returns the text and the face numbers of every component. The geometry is
/// written by the same code as [`step_text`]'s, whose check covers it.
pub fn faceset_text(
    scene: &Scene,
    o: &StepOptions,
    file_name: &str,
) -> Result<(String, writer::FaceSet), PluginError> {
    let header = writer::HeaderInfo {
        file_name: file_name.to_string(),
        description: vec![
            "foamexport periodic foam REV: exact B-rep faces as one surface model (for gmsh)".into(),
            description(scene, o)[1].clone(),
        ],
    };
    let b = Brep::build(scene, &BrepOptions::default())
        .map_err(|e| PluginError::BadInput(format!("step: cannot build the exact B-rep: {e}")))?;
    let mut d = entities::Data::new(o.units.scale());
    let (model, set) =
        writer::write_faceset(&b, &mut d).map_err(|e| PluginError::CheckFailed(format!("step: {e}")))?;
    let text = writer::finish_as(
        d,
        "MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
        &[model],
        o.units,
        scene.periodic_box.min_edge(),
        &header,
    );
    Ok((text, set))
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        ((a - b) / b).abs()
    }
}

/// Check a file's bytes: structure, then volumes against `exp` (or, without references,
/// fluid + solid against the box of the file's planes).
pub fn check_bytes(file: &Path, bytes: &[u8], exp: Option<&Expected>) -> Vec<CheckOutcome> {
    let mut fig = BTreeMap::new();
    let outcome = |name: &str, passed: bool, figures: BTreeMap<String, f64>, message: String| CheckOutcome {
        name: name.into(),
        file: file.to_path_buf(),
        passed,
        figures,
        message,
    };
    let t0 = std::time::Instant::now();
    let parsed = match parser::parse(bytes) {
        Ok(p) => p,
        Err(e) => {
            return vec![outcome(
                "step-structure",
                false,
                fig,
                format!("not a valid Part 21 file: {e}"),
            )]
        }
    };
    fig.insert("entities".into(), parsed.order.len() as f64);
    let t1 = std::time::Instant::now();
    let m = match check::model(&parsed) {
        Ok(m) => m,
        Err(e) => return vec![outcome("step-structure", false, fig, e)],
    };
    if std::env::var_os("STEP_TIMING").is_some() {
        eprintln!(
            "step timing: parse {:.2} s, model {:.2} s",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64()
        );
    }
    let shells: usize = m.solids.iter().map(|s| s.shells.len()).sum();
    fig.insert("solids".into(), m.solids.len() as f64);
    fig.insert("shells".into(), shells as f64);
    fig.insert("faces".into(), m.faces as f64);
    fig.insert("edges".into(), m.edges as f64);
    fig.insert("length_unit_m".into(), m.unit);
    fig.insert("max_vertex_deviation_m".into(), m.max_vertex_deviation);
    if let Some(u) = m.uncertainty {
        fig.insert("uncertainty_m".into(), u);
    }
    let dev_ok = m.max_vertex_deviation <= m.uncertainty.unwrap_or(f64::INFINITY);
    let structure = outcome(
        "step-structure",
        dev_ok,
        fig,
        if dev_ok {
            format!(
                "{} entities, {} solids, {} closed shells, {} faces, {} edges: references resolve, loops close, every edge used twice with opposite senses",
                parsed.order.len(),
                m.solids.len(),
                shells,
                m.faces,
                m.edges
            )
        } else {
            format!(
                "a vertex lies {:e} m off its curve, more than the declared uncertainty",
                m.max_vertex_deviation
            )
        },
    );
    vec![structure, volume_outcome(file, &m, exp)]
}

fn volume_outcome(file: &Path, m: &check::Model, exp: Option<&Expected>) -> CheckOutcome {
    let o = volume::origin(m);
    let mut fv = 0.0;
    let mut sv = 0.0;
    let mut spheres = 0.0;
    let mut boxv = None;
    let (mut has_f, mut has_s) = (false, false);
    let mut sphere_err: f64 = 0.0;
    let mut negative = Vec::new();
    for s in &m.solids {
        let v = volume::solid_volume(s, &o);
        if v <= 0.0 {
            negative.push(s.name.clone());
        }
        let n = s.name.as_str();
        if n == "fluid" || n.starts_with("fluid.") {
            fv += v;
            has_f = true;
        } else if n == "solid" || n.starts_with("solid.") {
            sv += v;
            has_s = true;
        } else if n.starts_with("sphere.") {
            spheres += v;
            if let Some(check::SurfaceM::Sphere(_, r)) = s.shells[0].first().map(|f| f.surface) {
                sphere_err = sphere_err.max(rel(v, 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)));
            }
        } else if n == "box" {
            boxv = Some(v);
        }
    }
    let planes_box = volume::box_from_planes(m).map(|(lo, hi)| (hi - lo).product());
    let mut v = Verdict::default();
    if !negative.is_empty() {
        v.problems
            .push(format!("non-positive volume: {}", negative.join(", ")));
    }
    if has_f {
        v.fig.insert("fluid_volume".into(), fv);
    }
    if has_s {
        v.fig.insert("solid_volume".into(), sv);
    }
    if let Some(pb) = planes_box {
        v.fig.insert("box_volume".into(), pb);
    }
    match exp {
        Some(e) => {
            if let (true, Some(x)) = (has_f, e.fluid) {
                v.fig.insert("exact_fluid_volume".into(), x);
                v.cmp("fluid", fv, x, e.slack);
            }
            if let (true, Some(x)) = (has_s, e.solid) {
                v.fig.insert("exact_solid_volume".into(), x);
                v.cmp("solid", sv, x, e.slack);
            }
            if e.fluid.is_some() != has_f || e.solid.is_some() != has_s {
                v.problems
                    .push("the file does not hold the bodies that were written".into());
            }
            if let Some(x) = e.spheres {
                v.fig.insert("spheres_volume".into(), spheres);
                v.cmp("spheres", spheres, x, 0.0);
            }
            if let (Some(x), Some(b)) = (e.box_volume, boxv) {
                v.cmp("box", b, x, 0.0);
            }
        }
        None => {
            if let (true, true, Some(pb)) = (has_f, has_s, planes_box) {
                v.cmp("fluid+solid", fv + sv, pb, 0.0);
            }
            if let (Some(b), Some(pb)) = (boxv, planes_box) {
                v.cmp("box", b, pb, 0.0);
            }
            if spheres > 0.0 {
                v.fig.insert("spheres_volume".into(), spheres);
                v.fig.insert("sphere_rel_error".into(), sphere_err);
                if sphere_err > VOLUME_REL_TOL {
                    v.problems
                        .push(format!("a sphere solid's volume is off by {sphere_err:.2e}"));
                }
            }
            if has_f != has_s {
                v.msg
                    .push("one body only: no fluid + solid = box comparison".into());
            }
        }
    }
    let passed = v.problems.is_empty();
    CheckOutcome {
        name: "step-volume".into(),
        file: file.to_path_buf(),
        passed,
        figures: v.fig,
        message: if passed {
            format!(
                "divergence-theorem volumes from the file's exact faces: {}",
                v.msg.join(", ")
            )
        } else {
            v.problems.join("; ")
        },
    }
}

/// Figures, problems and notes of the volume check.
#[derive(Default)]
struct Verdict {
    fig: BTreeMap<String, f64>,
    problems: Vec<String>,
    msg: Vec<String>,
}

impl Verdict {
    /// Compare `got` with `exact` (m³) to [`VOLUME_REL_TOL`] plus `slack` (m³).
    fn cmp(&mut self, name: &str, got: f64, exact: f64, slack: f64) {
        let e = rel(got, exact);
        self.fig.insert(format!("{name}_rel_error"), e);
        let tol = VOLUME_REL_TOL + if exact > 0.0 { slack / exact } else { 0.0 };
        if e > tol {
            self.problems
                .push(format!("{name}: {got:e} m³ vs exact {exact:e} m³ (rel {e:.2e})"));
        } else {
            self.msg.push(format!("{name} {got:.6e} m³ (rel err {e:.1e})"));
        }
    }
}

impl Exporter for StepExporter {
    fn name(&self) -> &'static str {
        "step"
    }

    fn suffixes(&self) -> &'static [&'static str] {
        &[".step"]
    }

    fn export(
        &self,
        scene: &Scene,
        options: &ExportOptions,
        prefix: &Path,
        out: &mut OutputSet,
    ) -> Result<Vec<CheckOutcome>, PluginError> {
        let o = StepOptions::from_extra(&options.extra)?;
        scene
            .validate_for_export()
            .map_err(|e| PluginError::BadInput(format!("step: {e}")))?;
        let target = output_path(prefix, ".step");
        let name = target
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // Windows too small to mesh (or for a CAD kernel's tolerance) are opened first; the
        // file and every check then describe that scene, and the report says so.
        let min_window = o
            .min_window
            .unwrap_or_else(|| windows::MIN_WINDOW_OF_MEAN_RADIUS * scene.mean_radius());
        let (opened_scene, opened) = windows::open_small_windows(scene, min_window)?;
        let mut outcomes = Vec::new();
        if !opened.is_empty() {
            outcomes.push(windows::windows_report(
                "step-windows",
                "the STEP file",
                scene,
                &opened_scene,
                &opened,
                min_window,
                &target,
            )?);
        }
        let scene = &opened_scene;
        let (text, exp) = step_text(scene, &o, &name)?;
        let pending = PendingFile::write_with(&target, |w| w.write_all(text.as_bytes()))?;
        drop(text);
        let bytes = std::fs::read(pending.temp_path()).map_err(|e| PluginError::io(&target, e))?;
        let t = std::time::Instant::now();
        outcomes.extend(check_bytes(&target, &bytes, Some(&exp)));
        if std::env::var_os("STEP_TIMING").is_some() {
            eprintln!("step timing: check {:.2} s", t.elapsed().as_secs_f64());
        }
        if let Some(bad) = outcomes.iter().find(|c| !c.passed) {
            return Err(PluginError::CheckFailed(format!(
                "{}: {}: {}",
                bad.name,
                target.display(),
                bad.message
            )));
        }
        out.push(pending);
        Ok(outcomes)
    }

    fn check(&self, files: &[PathBuf], _options: &ExportOptions) -> Result<Vec<CheckOutcome>, PluginError> {
        let mut all = Vec::new();
        for f in files {
            let bytes = std::fs::read(f).map_err(|e| PluginError::io(f, e))?;
            all.extend(check_bytes(f, &bytes, None));
        }
        Ok(all)
    }
}

/// Clearance, as a fraction of the mean radius, that `shift-origin = auto` wants between the
/// box sides and the arrangement's critical points (sphere tangencies, triple points, circle
/// tangencies; [`choose_origin_shift`]) in PREFIX.step and the `.geo` step mode: with less, the
/// cell origin is moved. (The `.geo` occ mode asks for more, see `foamexport_geo`.)
pub const AUTO_SHIFT_CLEARANCE_PER_RADIUS: f64 = 1e-6;

/// The cell-origin shift (metres) of `shift-origin = auto` for a wanted clearance of
/// `clearance_per_radius` × the mean radius: zero when every box side keeps it from the
/// critical points, else the best of [`choose_origin_shift`]'s candidates.
pub fn auto_origin_shift(scene: &Scene, clearance_per_radius: f64) -> [f64; 3] {
    // `choose_origin_shift` keeps the origin when its clearance is ≥ 1e3 · eps.
    choose_origin_shift(scene, 1e-3 * clearance_per_radius * scene.mean_radius())
}

/// The exporters this crate provides: `step`.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    vec![Box::new(StepExporter)]
}

/// The readers this crate provides (none: STEP is an output format here).
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}
