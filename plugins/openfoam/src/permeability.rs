//! `foamexport permeability CASE`: read a finished case and report the permeability.
//!
//! **Definitions** (SI in the report; the case itself is in mm):
//! * Darcy (superficial) velocity `U_darcy = (1/L³) ∫_fluid u_x dV` from the `volIntegrateU`
//!   monitor, i.e. the meshed porosity × the intrinsic (fluid) average velocity;
//! * a second estimate `U_flux = Q / (Ly·Lz)`, `Q` the flow rate through the cross-section
//!   x = 0 (the `xmin` cyclic patch, monitor `fluxXmin`); for steady periodic flow the two
//!   agree (continuity), their relative difference is reported;
//! * Darcy's law with a body force f per unit mass: `U_darcy = (K/μ)·ρ·f`, so
//!   `K = μ·U_darcy/(ρ·f) = ν·U_darcy/f` (m²);
//! * `Re = U_darcy · d_mean / ν` (superficial velocity, mean bubble diameter);
//! * meshed porosity = the total cell volume (checkMesh's `Total volume`) / (Lx·Ly·Lz);
//! * converged: simpleFoam finished, and over the last `window` iterations (10 % of them, at
//!   least 20) the largest relative change of `U_darcy` from its final value is below
//!   `rel_change` (default 1e-4).

#[path = "forchheimer.rs"]
pub mod forchheimer;

use crate::{CaseInfo, FoamError};
use foamexport_api::CheckOutcome;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Thresholds of the convergence verdict.
#[derive(Debug, Clone, Copy)]
pub struct Criteria {
    /// Largest relative change of U_darcy over the last window.
    pub rel_change: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria { rel_change: 1e-4 }
    }
}

/// What `foamexport permeability` reports (SI).
#[derive(Debug, Clone, Serialize)]
pub struct PermeabilityReport {
    /// The case directory.
    pub case: PathBuf,
    /// Scene axis of the flow (`x`, `y`, `z`; the case's own x axis).
    pub direction: String,
    /// K = ν·U_darcy/f, m².
    pub permeability_m2: f64,
    /// K from the cross-section flux instead, m².
    pub permeability_flux_m2: Option<f64>,
    /// Meshed porosity (cell volumes / box volume).
    pub porosity_mesh: f64,
    /// Exact porosity (written by the exporter).
    pub porosity_exact: f64,
    /// (mesh − exact) / exact.
    pub porosity_rel_error: f64,
    /// Re = U_darcy·d_mean/ν.
    pub reynolds: f64,
    /// Whether the flow rate converged (see the module doc).
    pub converged: bool,
    /// Largest relative change of U_darcy over the last window.
    pub last_rel_change: f64,
    /// Iterations in the window.
    pub window: usize,
    /// SIMPLE iterations run.
    pub iterations: usize,
    /// simpleFoam reported that its residual controls were met.
    pub residuals_converged: bool,
    /// Darcy velocity, m/s.
    pub darcy_velocity_m_s: f64,
    /// Intrinsic (fluid-averaged) velocity, m/s.
    pub intrinsic_velocity_m_s: f64,
    /// Body force per unit mass, m/s².
    pub body_force_m_s2: f64,
    /// Cells of the final mesh (checkMesh).
    pub cells: Option<u64>,
    /// checkMesh found the coupled points of the cyclic patches matching.
    pub coupled_points_match: bool,
    /// checkMesh's number of failed mesh checks (0 = "Mesh OK.").
    pub failed_mesh_checks: Option<u64>,
    /// The Darcy–Forchheimer fit over several body forces (`--forchheimer`, see
    /// [`forchheimer`]); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forchheimer: Option<forchheimer::ForchheimerFit>,
}

fn case_err(case: &Path, message: impl Into<String>) -> FoamError {
    FoamError::Case {
        case: case.to_path_buf(),
        message: message.into(),
    }
}

fn read(case: &Path, rel: &str) -> Result<String, FoamError> {
    let p = case.join(rel);
    std::fs::read_to_string(&p)
        .map_err(|e| case_err(case, format!("cannot read {rel}: {e} (did ./Allrun finish?)")))
}

/// Parse checkMesh's log: total volume (case units³), cells, coupled-point verdict, failed
/// checks.
pub fn parse_check_mesh(log: &str) -> (Option<f64>, Option<u64>, bool, Option<u64>) {
    let mut vol = None;
    let mut cells = None;
    let mut failed = None;
    for l in log.lines() {
        let t = l.trim();
        if let Some(i) = t.find("Total volume =") {
            let rest = &t[i + "Total volume =".len()..];
            vol = rest
                .split_whitespace()
                .next()
                .and_then(|x| x.trim_end_matches('.').parse().ok());
        }
        if let Some(rest) = t.strip_prefix("cells:") {
            cells = rest.trim().parse().ok();
        }
        if t == "Mesh OK." {
            failed = Some(0);
        }
        if let Some(rest) = t.strip_prefix("Failed ") {
            if let Some(n) = rest.split_whitespace().next().and_then(|x| x.parse().ok()) {
                failed = Some(n);
            }
        }
    }
    let coupled = log.contains("Coupled point location match") && !log.contains("Error in coupled point");
    (vol, cells, coupled, failed)
}

/// Parse a function-object `.dat` (`# comment` lines, then `time value…`), taking the
/// first vector `(x y z)` or scalar after the time; returns (time, x-component or scalar).
pub fn parse_dat(text: &str) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for l in text.lines() {
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let cleaned = t.replace(['(', ')'], " ");
        let mut it = cleaned.split_whitespace();
        let (Some(time), Some(v)) = (it.next(), it.next()) else {
            continue;
        };
        if let (Ok(time), Ok(v)) = (time.parse::<f64>(), v.parse::<f64>()) {
            out.push((time, v));
        }
    }
    out
}

/// Every `postProcessing/NAME/<time>/FILE` of a monitor, concatenated in time order (a
/// restarted run writes a new time directory).
fn monitor(case: &Path, name: &str, file: &str) -> Result<Vec<(f64, f64)>, FoamError> {
    let dir = case.join("postProcessing").join(name);
    let rd = std::fs::read_dir(&dir).map_err(|e| {
        case_err(
            case,
            format!("no postProcessing/{name}: {e} (did simpleFoam run?)"),
        )
    })?;
    let mut times: Vec<(f64, PathBuf)> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let t: f64 = e.file_name().to_string_lossy().parse().ok()?;
            Some((t, e.path().join(file)))
        })
        .filter(|(_, p)| p.is_file())
        .collect();
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (_, p) in times {
        let text =
            std::fs::read_to_string(&p).map_err(|e| case_err(case, format!("{}: {e}", p.display())))?;
        for (t, v) in parse_dat(&text) {
            out.retain(|&(u, _)| u < t);
            out.push((t, v));
        }
    }
    Ok(out)
}

/// Relative change test over the last window: (window, largest |v_i − v_last| / |v_last|).
pub fn last_change(series: &[f64]) -> (usize, f64) {
    let n = series.len();
    if n < 2 {
        return (n, f64::INFINITY);
    }
    let w = (n / 10).max(20).min(n - 1);
    let last = series[n - 1];
    let worst = series[n - 1 - w..]
        .iter()
        .map(|v| (v - last).abs())
        .fold(0.0, f64::max);
    (
        w,
        if last == 0.0 {
            f64::INFINITY
        } else {
            worst / last.abs()
        },
    )
}

/// Read the finished case.
pub fn read_case(case: &Path, c: &Criteria) -> Result<PermeabilityReport, FoamError> {
    let info: CaseInfo = serde_json::from_str(&read(case, "foamexport.json")?)
        .map_err(|e| case_err(case, format!("foamexport.json: {e}")))?;
    let u = info.case_unit_m;
    let box_volume_case = info.box_edges_m.iter().map(|l| l / u).product::<f64>();
    let (vol, cells, coupled, failed) = parse_check_mesh(&read(case, "log.checkMesh")?);
    let vol = vol.ok_or_else(|| case_err(case, "log.checkMesh has no 'Total volume'"))?;
    let porosity_mesh = vol / box_volume_case;
    let sf_log = read(case, "log.simpleFoam")?;
    let finished = sf_log.lines().any(|l| l.trim() == "End");
    let residuals_converged = sf_log.contains("SIMPLE solution converged");
    let vi = monitor(case, "volIntegrateU", "volFieldValue.dat")?;
    if vi.is_empty() {
        return Err(case_err(case, "postProcessing/volIntegrateU has no data"));
    }
    let series: Vec<f64> = vi.iter().map(|&(_, v)| v / box_volume_case).collect();
    let ud_case = *series.last().expect("non-empty");
    let (window, change) = last_change(&series);
    // SI: U [mm/s] → m/s; f [m/s²]; ν [m²/s].
    let ud = ud_case * u;
    let k = info.nu_m2_s * ud / info.body_force_m_s2;
    let flux = monitor(case, "fluxXmin", "surfaceFieldValue.dat")
        .ok()
        .and_then(|f| f.last().copied());
    let area_case = info.box_edges_m[1] / u * info.box_edges_m[2] / u;
    let permeability_flux_m2 = flux.map(|(_, q)| info.nu_m2_s * (-q / area_case * u) / info.body_force_m_s2);
    Ok(PermeabilityReport {
        case: case.to_path_buf(),
        direction: info.flow_direction.clone(),
        permeability_m2: k,
        permeability_flux_m2,
        porosity_mesh,
        porosity_exact: info.porosity_exact,
        porosity_rel_error: (porosity_mesh - info.porosity_exact) / info.porosity_exact,
        reynolds: ud * info.mean_diameter_m / info.nu_m2_s,
        converged: finished && change < c.rel_change && k > 0.0,
        last_rel_change: change,
        window,
        iterations: vi.len(),
        residuals_converged,
        darcy_velocity_m_s: ud,
        intrinsic_velocity_m_s: ud / porosity_mesh,
        body_force_m_s2: info.body_force_m_s2,
        cells,
        coupled_points_match: coupled,
        failed_mesh_checks: failed,
        forchheimer: None,
    })
}

impl PermeabilityReport {
    /// A short human summary.
    pub fn summary(&self) -> String {
        let flux = match self.permeability_flux_m2 {
            Some(kf) => format!(
                " (from the flux through the inlet side: {kf:.4e} m², {:+.2e} relative)",
                (kf - self.permeability_m2) / self.permeability_m2
            ),
            None => String::new(),
        };
        format!(
            "permeability K along {} = {:.4e} m²{flux}\n\
             porosity: meshed {:.5} vs exact {:.5} ({:+.2} %)\n\
             Re = {:.3e} (Darcy velocity {:.4e} m/s, mean diameter; body force {} m/s²)\n\
             flow rate {}: largest relative change {:.2e} over the last {} of {} iterations; residual controls {}\n\
             mesh: {} cells, coupled points {}, failed checks {}",
            self.direction,
            self.permeability_m2,
            self.porosity_mesh,
            self.porosity_exact,
            100.0 * self.porosity_rel_error,
            self.reynolds,
            self.darcy_velocity_m_s,
            self.body_force_m_s2,
            if self.converged { "converged" } else { "NOT converged" },
            self.last_rel_change,
            self.window,
            self.iterations,
            if self.residuals_converged { "met" } else { "not met" },
            self.cells.map(|c| c.to_string()).unwrap_or_else(|| "?".into()),
            if self.coupled_points_match { "match" } else { "DO NOT match" },
            self.failed_mesh_checks.map(|c| c.to_string()).unwrap_or_else(|| "?".into()),
        )
    }

    /// As a check outcome (`foamexport check CASE`).
    pub fn check_outcome(&self, file: &Path) -> CheckOutcome {
        let mut f = BTreeMap::new();
        f.insert("permeability_m2".into(), self.permeability_m2);
        f.insert("porosity_mesh".into(), self.porosity_mesh);
        f.insert("porosity_exact".into(), self.porosity_exact);
        f.insert("reynolds".into(), self.reynolds);
        f.insert("last_rel_change".into(), self.last_rel_change);
        CheckOutcome {
            name: "openfoam-permeability".into(),
            file: file.to_path_buf(),
            passed: self.converged && self.coupled_points_match && self.permeability_m2 > 0.0,
            figures: f,
            message: self.summary().replace('\n', "; "),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_mesh_log_is_parsed() {
        let log = "Mesh stats\n    points:           1000\n    cells:            729\n\
                   Checking geometry...\n    Coupled point location match (average 0) OK.\n\
                   Min volume = 1e-05. Max volume = 2e-05.  Total volume = 0.6543.  Cell volumes OK.\n\nMesh OK.\n\nEnd\n";
        let (v, c, coupled, failed) = parse_check_mesh(log);
        assert_eq!(v, Some(0.6543));
        assert_eq!(c, Some(729));
        assert!(coupled);
        assert_eq!(failed, Some(0));
        let (_, _, _, failed) = parse_check_mesh("Failed 2 mesh checks.\n");
        assert_eq!(failed, Some(2));
    }

    #[test]
    fn dat_files_are_parsed() {
        let t = "# Time volIntegrate(U)\n1 (1.5e-3 2 3)\n2\t(1.6e-3 0 0)\n# x\n3 -4.5\n";
        assert_eq!(parse_dat(t), vec![(1.0, 1.5e-3), (2.0, 1.6e-3), (3.0, -4.5)]);
    }

    #[test]
    fn convergence_window() {
        let mut s: Vec<f64> = (0..100).map(|i| 1.0 - (-(i as f64) / 5.0).exp()).collect();
        let (w, c) = last_change(&s);
        assert_eq!(w, 20);
        assert!(c < 1e-4, "{c}");
        s.push(1.1);
        assert!(last_change(&s).1 > 0.05);
    }
}
