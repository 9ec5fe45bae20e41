//! Generator parameters (SI units) and their validation.

use crate::contact::{ContactSolver, FORCE_RATIO_MAX};
use std::collections::BTreeMap;
use std::path::PathBuf;

use super::GenerateError;

/// The bubble-size law.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum SizeDistribution {
    /// Normal(mean, std) truncated to [max(mean − 3 std, 0.05 mean), mean + 3 std] by
    /// resampling.
    Normal,
    /// Lognormal with the given mean and std of the diameter, truncated to
    /// [0.05 mean, mean + 5 std] by resampling.
    LogNormal,
    /// A plain-text file (see [`super::distribution::parse_size_file`]); `mean_diameter` and
    /// `std_diameter` are then ignored.
    File(PathBuf),
}

/// Everything the generator needs. Lengths in metres, σ in N/m. `Default` is the paper's
/// recipe (Dyck & Straatman 2015): 100 bubbles, 400 ± 120 µm, porosity 0.80, σ = 0.035 N/m.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GeneratorParams {
    /// Number of bubbles, ≥ 1.
    pub count: usize,
    /// Mean bubble diameter, m.
    pub mean_diameter: f64,
    /// Standard deviation of the diameter, m (0 = monodisperse).
    pub std_diameter: f64,
    /// Size law.
    pub distribution: SizeDistribution,
    /// Target porosity = union of bubbles / cube, in (0, 1).
    pub porosity: f64,
    /// Tolerance on the porosity.
    pub porosity_tol: f64,
    /// Surface tension σ, N/m (does not change the geometry; scales the forces).
    pub surface_tension: f64,
    /// Cap on every contact's F/(2πσR̄), in (0, 4/e].
    pub max_force_ratio: f64,
    /// Initial volume = iv_factor · N · (4/3)π R_avg³.
    pub iv_factor: f64,
    /// Random seed (ChaCha8).
    pub seed: u64,
    /// How the contact law is solved in the minimiser.
    pub contact_solver: ContactSolver,
}

impl Default for GeneratorParams {
    fn default() -> Self {
        Self {
            count: 100,
            mean_diameter: 400e-6,
            std_diameter: 120e-6,
            distribution: SizeDistribution::Normal,
            porosity: 0.80,
            porosity_tol: 1e-4,
            surface_tension: 0.035,
            max_force_ratio: 0.1,
            iv_factor: 5.0,
            seed: 1,
            contact_solver: ContactSolver::ClosedForm,
        }
    }
}

fn bad(name: &'static str, value: impl ToString, reason: &str) -> GenerateError {
    GenerateError::InvalidParameter {
        name,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

impl GeneratorParams {
    /// Check every parameter; the first offending one is named.
    pub fn validate(&self) -> Result<(), GenerateError> {
        if self.count == 0 {
            return Err(bad("count", self.count, "must be ≥ 1"));
        }
        if self.count > u32::MAX as usize / 2 {
            return Err(bad("count", self.count, "too large"));
        }
        if !matches!(self.distribution, SizeDistribution::File(_)) {
            if !(self.mean_diameter.is_finite() && self.mean_diameter > 0.0) {
                return Err(bad("mean_diameter", self.mean_diameter, "must be finite and > 0"));
            }
            if !(self.std_diameter.is_finite() && self.std_diameter >= 0.0) {
                return Err(bad("std_diameter", self.std_diameter, "must be finite and ≥ 0"));
            }
        }
        if !(self.porosity.is_finite() && self.porosity > 0.0 && self.porosity < 1.0) {
            return Err(bad("porosity", self.porosity, "must be in (0, 1)"));
        }
        if !(self.porosity_tol.is_finite() && self.porosity_tol > 0.0 && self.porosity_tol < 0.1) {
            return Err(bad("porosity_tol", self.porosity_tol, "must be in (0, 0.1)"));
        }
        if !(self.surface_tension.is_finite() && self.surface_tension > 0.0) {
            return Err(bad(
                "surface_tension",
                self.surface_tension,
                "must be finite and > 0",
            ));
        }
        if !(self.max_force_ratio.is_finite()
            && self.max_force_ratio > 0.0
            && self.max_force_ratio <= FORCE_RATIO_MAX)
        {
            return Err(bad(
                "max_force_ratio",
                self.max_force_ratio,
                "must be in (0, 4/e ≈ 1.4715] (the end of the bubble law)",
            ));
        }
        if !(self.iv_factor.is_finite() && self.iv_factor > 0.0) {
            return Err(bad("iv_factor", self.iv_factor, "must be finite and > 0"));
        }
        if let Err(e) = self.contact_solver.validate() {
            return Err(bad("contact_solver", format!("{:?}", self.contact_solver), &e));
        }
        Ok(())
    }

    /// The parameters as provenance strings (keys documented in `docs/formats.md`).
    pub fn provenance_parameters(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        let mut put = |k: &str, v: String| {
            m.insert(k.to_string(), v);
        };
        put("count", self.count.to_string());
        put("mean_diameter_m", format!("{:e}", self.mean_diameter));
        put("std_diameter_m", format!("{:e}", self.std_diameter));
        put(
            "distribution",
            match &self.distribution {
                SizeDistribution::Normal => "normal".to_string(),
                SizeDistribution::LogNormal => "lognormal".to_string(),
                SizeDistribution::File(p) => format!("file:{}", p.display()),
            },
        );
        put("porosity_target", self.porosity.to_string());
        put("porosity_tol", self.porosity_tol.to_string());
        put("surface_tension_n_per_m", self.surface_tension.to_string());
        put("max_force_ratio", self.max_force_ratio.to_string());
        put("iv_factor", self.iv_factor.to_string());
        put(
            "contact_solver",
            match self.contact_solver {
                ContactSolver::ClosedForm => "closed_form".to_string(),
                ContactSolver::Newton { rel_tol, max_iter } => {
                    format!("newton(rel_tol={rel_tol:e},max_iter={max_iter})")
                }
            },
        );
        m
    }
}
