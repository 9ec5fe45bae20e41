//! `foamexport permeability CASE --forchheimer`: the Darcy–Forchheimer fit over several
//! driving forces.
//!
//! **Definition** (Dyck & Straatman 2015, eq. 9, with the body force in place of the pressure
//! drop): `ρ·f = (μ/K)·U + (c_F·ρ/√K)·U²`, `f` the body force per unit mass (m/s², so `ρ·f`
//! is the equivalent pressure gradient Δp/L, Pa/m), `U` the Darcy (superficial, "extrinsic")
//! velocity, `K` the permeability, `c_F` the dimensionless Forchheimer coefficient.
//!
//! **Runs.** Factor 1 is the finished case itself. Every other factor F gets a sibling
//! directory `CASE_xF` (next to `CASE`): a copy of its `constant/` (the mesh), `system/`,
//! `log.checkMesh`, and `foamexport.json` with the body force × F; `constant/fvOptions` with
//! the body force × F; `system/fvSolution` with the U under-relaxation lowered (default 0.7,
//! SIMPLEC keeps p at 1) for stability at Re_d of O(10); `0/U`, `0/p` the latest fields of the
//! next lower factor, scaled (U by the force ratio if that run was in the Stokes regime,
//! Re < 1, else by its square root; p by the force ratio) as the initial guess. Then only
//! simpleFoam runs (`Allrun.simpleFoam`, serial or `-np N`). A sibling whose simpleFoam has
//! finished (`End` in `log.simpleFoam`) is read, not re-run.
//!
//! **Fit.** Least squares on the *relative* residuals, i.e. minimise
//! Σ ((ρf_i − a·U_i − b·U_i²)/(ρf_i))² over a, b (the forces span three decades: an unweighted
//! fit would ignore the Darcy points); `K = μ/a`, `c_F = b·√K/ρ`.

use super::{read_case, Criteria, PermeabilityReport};
use crate::{io, CaseInfo, FoamError};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Default body-force multipliers (×1 is the case itself; with the default 0.05 m/s² and an
/// N = 100 REV they reach Re_d ≈ 0.02 … 30).
pub const DEFAULT_FACTORS: [f64; 4] = [1.0, 100.0, 1000.0, 3000.0];

/// Options of the Forchheimer study.
#[derive(Debug, Clone)]
pub struct Options {
    /// Body-force multipliers (1 = the case itself; must contain at least 2 distinct values).
    pub factors: Vec<f64>,
    /// Processes for simpleFoam (`simple` decomposition along z).
    pub np: usize,
    /// Run the siblings that have not been run (false: read only, fail if one is missing).
    pub run: bool,
    /// Under-relaxation factor of U in the siblings.
    pub relax_u: f64,
    /// SIMPLE iterations at most in the siblings (None: as in the case).
    pub iterations: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            factors: DEFAULT_FACTORS.to_vec(),
            np: 1,
            run: true,
            relax_u: 0.7,
            iterations: None,
        }
    }
}

/// One driving force of the study.
#[derive(Debug, Clone, Serialize)]
pub struct ForchheimerPoint {
    /// Multiplier of the case's body force.
    pub factor: f64,
    /// The case directory of this force.
    pub case: PathBuf,
    /// Body force per unit mass, m/s².
    pub body_force_m_s2: f64,
    /// ρ·f, Pa/m (the equivalent Δp/L).
    pub pressure_gradient_pa_m: f64,
    /// Darcy velocity, m/s.
    pub darcy_velocity_m_s: f64,
    /// Re_d = U·d_mean/ν.
    pub reynolds: f64,
    /// Apparent permeability μ·U/(ρ·f), m².
    pub apparent_permeability_m2: f64,
    /// The flow rate converged (`permeability` criterion).
    pub converged: bool,
    /// Largest relative change of U over the last window.
    pub last_rel_change: f64,
    /// SIMPLE iterations of this run.
    pub iterations: usize,
    /// simpleFoam was run now (false: read from an earlier run).
    pub ran_now: bool,
    /// Wall time of simpleFoam when run now, s.
    pub wall_s: Option<f64>,
    /// (fit − ρf)/ρf at this point.
    pub fit_rel_residual: f64,
}

/// The Darcy–Forchheimer fit.
#[derive(Debug, Clone, Serialize)]
pub struct ForchheimerFit {
    /// The law fitted.
    pub definition: String,
    /// Forchheimer coefficient c_F (dimensionless).
    pub c_f: f64,
    /// K of the fit, m².
    pub permeability_m2: f64,
    /// a = μ/K, Pa·s/m².
    pub darcy_coefficient: f64,
    /// b = c_F·ρ/√K, kg/m⁴.
    pub inertial_coefficient: f64,
    /// Largest Re_d of the points.
    pub max_reynolds: f64,
    /// Every point converged.
    pub all_converged: bool,
    /// RMS of the relative residuals.
    pub rms_rel_residual: f64,
    /// The points, by increasing force.
    pub points: Vec<ForchheimerPoint>,
}

fn case_err(case: &Path, message: impl Into<String>) -> FoamError {
    FoamError::Case {
        case: case.to_path_buf(),
        message: message.into(),
    }
}

/// Fit `y = a·x + b·x²` minimising Σ ((y − a·x − b·x²)/y)²; `None` if singular.
pub fn fit_relative(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let (mut suu, mut suv, mut svv, mut su, mut sv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y) in points {
        let (u, v) = (x / y, x * x / y);
        suu += u * u;
        suv += u * v;
        svv += v * v;
        su += u;
        sv += v;
    }
    let det = suu * svv - suv * suv;
    if det.is_nan() || det.abs() <= 1e-12 * suu * svv {
        return None;
    }
    Some(((su * svv - sv * suv) / det, (suu * sv - suv * su) / det))
}

/// The sibling directory of `case` for `factor`: `CASE_x<factor>`.
pub fn sibling(case: &Path, factor: f64) -> PathBuf {
    let name = case
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "case".into());
    case.with_file_name(format!("{name}_x{factor}"))
}

const MARKER: &str = "foamexport.forchheimer";

fn copy_dir(from: &Path, to: &Path) -> Result<(), FoamError> {
    std::fs::create_dir_all(to).map_err(io(to))?;
    for e in std::fs::read_dir(from).map_err(io(from))? {
        let e = e.map_err(io(from))?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if e.file_type().map_err(io(&src))?.is_dir() {
            copy_dir(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(io(&src))?;
        }
    }
    Ok(())
}

/// The latest time directory (> 0) holding `U`, if any.
fn latest_time(case: &Path) -> Option<PathBuf> {
    std::fs::read_dir(case)
        .ok()?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let t: f64 = e.file_name().to_string_lossy().parse().ok()?;
            (t > 0.0 && e.path().join("U").is_file()).then(|| (t, e.path()))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, p)| p)
}

/// Scale every number of the `internalField` of an ascii OpenFOAM field by `s` (the
/// boundary entries are left alone: the case's are cyclic, noSlip and zeroGradient).
pub fn scale_internal_field(text: &str, s: f64) -> String {
    fn scale_line(l: &str, s: f64) -> String {
        let mut out = String::with_capacity(l.len());
        let mut tok = String::new();
        let flush = |tok: &mut String, out: &mut String| {
            if !tok.is_empty() {
                match tok.parse::<f64>() {
                    Ok(v) => out.push_str(&format!("{:e}", v * s)),
                    Err(_) => out.push_str(tok),
                }
                tok.clear();
            }
        };
        for c in l.chars() {
            if c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+') {
                tok.push(c);
            } else {
                flush(&mut tok, &mut out);
                out.push(c);
            }
        }
        flush(&mut tok, &mut out);
        out
    }
    let mut out = String::with_capacity(text.len());
    let mut state = 0; // 0 before, 1 in the nonuniform list (after its count), 2 after
    let mut depth = 0i32;
    for l in text.lines() {
        let t = l.trim();
        match state {
            0 if t.starts_with("internalField") => {
                if t.contains("nonuniform") {
                    state = 1;
                    out.push_str(l);
                } else {
                    // `internalField   uniform (a b c);`: scale after the keyword.
                    let (k, v) = l.split_at(l.find("uniform").map(|i| i + 7).unwrap_or(l.len()));
                    out.push_str(k);
                    out.push_str(&scale_line(v, s));
                    state = 2;
                }
            }
            1 => {
                // The count line, "(", the values, ")" then ";".
                depth += t.matches('(').count() as i32 - t.matches(')').count() as i32;
                // A value line: `(a b c)` (vectors) or `a` (scalars) inside the list.
                let vector = t.starts_with('(') && t.ends_with(')');
                let scalar = !t.starts_with('(') && !t.is_empty();
                if depth == 1 && (vector || scalar) {
                    out.push_str(&scale_line(l, s));
                } else {
                    out.push_str(l);
                }
                if depth == 0 && t.starts_with(')') {
                    state = 2;
                }
            }
            _ => out.push_str(l),
        }
        out.push('\n');
    }
    out
}

/// Replace the body force in `constant/fvOptions` (`U ((f 0 0) 0);`), case units.
fn set_force(fv_options: &str, force_case: f64) -> Option<String> {
    let mut done = false;
    let out: Vec<String> = fv_options
        .lines()
        .map(|l| {
            let t = l.trim_start();
            if !done && t.starts_with('U') && t.contains("((") {
                done = true;
                let indent = &l[..l.len() - t.len()];
                format!("{indent}U           (({force_case:e} 0 0) 0);")
            } else {
                l.to_string()
            }
        })
        .collect();
    done.then(|| out.join("\n") + "\n")
}

/// Set the U under-relaxation in `system/fvSolution` (the `U` entry of `equations`).
fn set_relax_u(fv_solution: &str, relax: f64) -> Option<String> {
    let mut in_equations = false;
    let mut done = false;
    let out: Vec<String> = fv_solution
        .lines()
        .map(|l| {
            let t = l.trim();
            if t == "equations" {
                in_equations = true;
            }
            if in_equations && !done && (t.starts_with("U ") || t.starts_with("U\t")) && t.ends_with(';') {
                done = true;
                let indent = &l[..l.len() - l.trim_start().len()];
                format!("{indent}U               {relax};")
            } else {
                l.to_string()
            }
        })
        .collect();
    done.then(|| out.join("\n") + "\n")
}

fn set_end_time(control: &str, it: usize) -> String {
    control
        .lines()
        .map(|l| {
            let t = l.trim_start();
            if t.starts_with("endTime") {
                format!("endTime         {it};")
            } else if t.starts_with("writeInterval") && !l.starts_with(' ') {
                format!("writeInterval   {it};")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// `Allrun.simpleFoam` of a sibling: only simpleFoam (the mesh is copied).
pub fn allrun_simple_foam() -> String {
    [
        r#"#!/usr/bin/env bash
# Written by foamexport permeability --forchheimer: simpleFoam only (the mesh is a copy).
# Usage: ./Allrun.simpleFoam [-np N]
cd "${0%/*}" || exit 1
np=1
if [ "${1:-}" = "-np" ]; then np="${2:-1}"; fi
case "$np" in ''|*[!0-9]*|0) echo "Allrun.simpleFoam: -np needs a positive integer" >&2; exit 2 ;; esac
"#,
        crate::dicts::OPENFOAM_ENV,
        r#"if [ "$np" -gt 1 ]; then
    sed -i "s/^numberOfSubdomains.*/numberOfSubdomains $np;/; s/n       (1 1 [0-9]*);/n       (1 1 $np);/" system/decomposeParDict
    decomposePar -force > log.decomposePar 2>&1 || { echo "decomposePar failed, see log.decomposePar" >&2; exit 1; }
    mpirun -np "$np" simpleFoam -parallel > log.simpleFoam 2>&1 || { echo "simpleFoam failed, see log.simpleFoam" >&2; exit 1; }
    reconstructPar -latestTime > log.reconstructPar 2>&1 || { echo "reconstructPar failed" >&2; exit 1; }
    rm -rf processor*
else
    simpleFoam > log.simpleFoam 2>&1 || { echo "simpleFoam failed, see log.simpleFoam" >&2; exit 1; }
fi
"#,
    ]
    .concat()
}

fn finished(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("log.simpleFoam"))
        .map(|l| l.lines().any(|l| l.trim() == "End"))
        .unwrap_or(false)
        && dir.join("postProcessing/volIntegrateU").is_dir()
}

/// Write the sibling of `base` for `factor`, initialised from the finished case `from`.
fn prepare(
    base: &Path,
    info: &CaseInfo,
    dir: &Path,
    factor: f64,
    from: &Path,
    o: &Options,
) -> Result<(), FoamError> {
    if dir.exists() {
        if !dir.join(MARKER).is_file() {
            return Err(case_err(
                dir,
                format!("exists and was not made by --forchheimer (no {MARKER}); remove it or move it"),
            ));
        }
        std::fs::remove_dir_all(dir).map_err(io(dir))?;
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let w = |rel: &str, text: &str| -> Result<(), FoamError> {
        let p = dir.join(rel);
        std::fs::write(&p, text).map_err(io(&p))
    };
    w(
        MARKER,
        &format!("base case: {}\nfactor: {factor}\n", base.display()),
    )?;
    copy_dir(&base.join("constant"), &dir.join("constant"))?;
    copy_dir(&base.join("system"), &dir.join("system"))?;
    std::fs::copy(base.join("log.checkMesh"), dir.join("log.checkMesh"))
        .map_err(io(&base.join("log.checkMesh")))?;
    let f = info.body_force_m_s2 * factor;
    let mut ni = info.clone();
    ni.body_force_m_s2 = f;
    if let Some(it) = o.iterations {
        ni.iterations = it;
    }
    w(
        "foamexport.json",
        &(serde_json::to_string_pretty(&ni).map_err(|e| case_err(dir, e.to_string()))? + "\n"),
    )?;
    let read = |rel: &str| -> Result<String, FoamError> {
        let p = dir.join(rel);
        std::fs::read_to_string(&p).map_err(io(&p))
    };
    let fvo = set_force(&read("constant/fvOptions")?, f / info.case_unit_m)
        .ok_or_else(|| case_err(dir, "constant/fvOptions has no `U ((f 0 0) 0);` entry"))?;
    w("constant/fvOptions", &fvo)?;
    let fvs = set_relax_u(&read("system/fvSolution")?, o.relax_u)
        .ok_or_else(|| case_err(dir, "system/fvSolution has no U relaxation factor"))?;
    w("system/fvSolution", &fvs)?;
    if let Some(it) = o.iterations {
        w(
            "system/controlDict",
            &set_end_time(&read("system/controlDict")?, it),
        )?;
    }
    // Initial fields: the latest of `from`, scaled; else the base's 0/.
    let from_info: CaseInfo = serde_json::from_str(
        &std::fs::read_to_string(from.join("foamexport.json")).map_err(io(&from.join("foamexport.json")))?,
    )
    .map_err(|e| case_err(from, format!("foamexport.json: {e}")))?;
    let ratio = f / from_info.body_force_m_s2;
    let from_re = read_case(from, &Criteria::default())
        .map(|r| r.reynolds)
        .unwrap_or(0.0);
    let su = if from_re < 1.0 { ratio } else { ratio.sqrt() };
    std::fs::create_dir_all(dir.join("0")).map_err(io(dir))?;
    match latest_time(from) {
        Some(t) => {
            for (field, s) in [("U", su), ("p", ratio)] {
                let p = t.join(field);
                let text = std::fs::read_to_string(&p).map_err(io(&p))?;
                w(&format!("0/{field}"), &scale_internal_field(&text, s))?;
            }
        }
        None => copy_dir(&base.join("0"), &dir.join("0"))?,
    }
    w("Allrun.simpleFoam", &allrun_simple_foam())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.join("Allrun.simpleFoam");
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).map_err(io(&p))?;
    }
    Ok(())
}

fn point(
    factor: f64,
    r: &PermeabilityReport,
    rho: f64,
    nu: f64,
    ran_now: bool,
    wall_s: Option<f64>,
) -> ForchheimerPoint {
    ForchheimerPoint {
        factor,
        case: r.case.clone(),
        body_force_m_s2: r.body_force_m_s2,
        pressure_gradient_pa_m: rho * r.body_force_m_s2,
        darcy_velocity_m_s: r.darcy_velocity_m_s,
        reynolds: r.reynolds,
        apparent_permeability_m2: nu * r.darcy_velocity_m_s / r.body_force_m_s2,
        converged: r.converged,
        last_rel_change: r.last_rel_change,
        iterations: r.iterations,
        ran_now,
        wall_s,
        fit_rel_residual: f64::NAN,
    }
}

/// Run (or read) the case at every factor and fit the Darcy–Forchheimer law. `base` must be
/// a finished case (factor 1).
pub fn study(base: &Path, o: &Options, c: &Criteria) -> Result<ForchheimerFit, FoamError> {
    let base = std::fs::canonicalize(base).map_err(io(base))?;
    let info: CaseInfo = serde_json::from_str(
        &std::fs::read_to_string(base.join("foamexport.json")).map_err(io(&base.join("foamexport.json")))?,
    )
    .map_err(|e| case_err(&base, format!("foamexport.json: {e}")))?;
    let mut factors: Vec<f64> = o
        .factors
        .iter()
        .copied()
        .filter(|f| f.is_finite() && *f > 0.0)
        .collect();
    factors.sort_by(f64::total_cmp);
    factors.dedup();
    if factors.len() < 2 || factors.len() != o.factors.len() {
        return Err(case_err(
            &base,
            format!(
                "--forchheimer needs at least 2 distinct positive force factors, got {:?}",
                o.factors
            ),
        ));
    }
    let (rho, nu) = (info.rho_kg_m3, info.nu_m2_s);
    let mut points = Vec::new();
    let mut prev = base.clone();
    for &factor in &factors {
        let dir = if factor == 1.0 {
            base.clone()
        } else {
            sibling(&base, factor)
        };
        let (mut ran_now, mut wall) = (false, None);
        if factor != 1.0 && !finished(&dir) {
            if !o.run {
                return Err(case_err(&dir, "not run yet (drop --no-run to run it)"));
            }
            prepare(&base, &info, &dir, factor, &prev, o)?;
            let t0 = Instant::now();
            let out = Command::new("bash")
                .arg(dir.join("Allrun.simpleFoam"))
                .args(["-np", &o.np.to_string()])
                .current_dir(&dir)
                .output()
                .map_err(io(&dir))?;
            wall = Some(t0.elapsed().as_secs_f64());
            ran_now = true;
            if !out.status.success() {
                return Err(case_err(
                    &dir,
                    format!(
                        "simpleFoam at {factor} × the body force failed: {}",
                        String::from_utf8_lossy(&out.stderr).trim()
                    ),
                ));
            }
        }
        let r = read_case(&dir, c)?;
        points.push(point(factor, &r, rho, nu, ran_now, wall));
        prev = dir;
    }
    let xy: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.darcy_velocity_m_s, p.pressure_gradient_pa_m))
        .collect();
    let (a, b) = fit_relative(&xy)
        .ok_or_else(|| case_err(&base, "Forchheimer fit singular (the velocities do not differ)"))?;
    let mu = rho * nu;
    let k = mu / a;
    let mut ss = 0.0;
    for p in &mut points {
        let u = p.darcy_velocity_m_s;
        p.fit_rel_residual = (a * u + b * u * u - p.pressure_gradient_pa_m) / p.pressure_gradient_pa_m;
        ss += p.fit_rel_residual * p.fit_rel_residual;
    }
    Ok(ForchheimerFit {
        definition: "rho*f = (mu/K)*U + (c_F*rho/sqrt(K))*U^2 (Dyck & Straatman 2015 eq. 9; rho*f = dp/L, U Darcy velocity), least squares on relative residuals".into(),
        c_f: b * k.sqrt() / rho,
        permeability_m2: k,
        darcy_coefficient: a,
        inertial_coefficient: b,
        max_reynolds: points.iter().map(|p| p.reynolds).fold(0.0, f64::max),
        all_converged: points.iter().all(|p| p.converged),
        rms_rel_residual: (ss / points.len() as f64).sqrt(),
        points,
    })
}

impl ForchheimerFit {
    /// A short human summary.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "Forchheimer: c_F = {:.4}, K = {:.4e} m² (rho f = (mu/K) U + (c_F rho/sqrt K) U², {} forces, Re_d up to {:.3}, rms relative residual {:.2e}{})",
            self.c_f,
            self.permeability_m2,
            self.points.len(),
            self.max_reynolds,
            self.rms_rel_residual,
            if self.all_converged { "" } else { "; NOT every run converged" }
        );
        for p in &self.points {
            s.push_str(&format!(
                "\n  ×{:<6} f = {:.3e} m/s², U = {:.4e} m/s, Re_d = {:.3e}, K_app = {:.4e} m², {} iterations{}, residual {:+.1e}",
                p.factor,
                p.body_force_m_s2,
                p.darcy_velocity_m_s,
                p.reynolds,
                p.apparent_permeability_m2,
                p.iterations,
                if p.converged { "" } else { " (NOT converged)" },
                p.fit_rel_residual
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_the_coefficients() {
        let (a, b) = (1.8e6, 4.4e7);
        let pts: Vec<(f64, f64)> = [1e-5, 1e-3, 1e-2, 3e-2]
            .iter()
            .map(|&u| (u, a * u + b * u * u))
            .collect();
        let (fa, fb) = fit_relative(&pts).unwrap();
        assert!(
            (fa / a - 1.0).abs() < 1e-9 && (fb / b - 1.0).abs() < 1e-9,
            "{fa} {fb}"
        );
        assert!(fit_relative(&[(1.0, 2.0), (1.0, 2.0)]).is_none());
    }

    #[test]
    fn fields_and_dicts_are_rewritten() {
        let u = "FoamFile\n{\n    class volVectorField;\n}\ndimensions      [0 1 -1 0 0 0 0];\n\ninternalField   nonuniform List<vector> \n3\n(\n(1 2e-3 -3)\n(0 0 0)\n(4.5 0 1)\n)\n;\n\nboundaryField\n{\n    xmin { type cyclic; }\n    wall { type fixedValue; value uniform (1 0 0); }\n}\n";
        let s = scale_internal_field(u, 2.0);
        assert!(s.contains("(2e0 4e-3 -6e0)"), "{s}");
        assert!(s.contains("(9e0 0e0 2e0)"), "{s}");
        assert!(s.contains("\n3\n"), "{s}");
        assert!(s.contains("dimensions      [0 1 -1 0 0 0 0];"), "{s}");
        assert!(s.contains("value uniform (1 0 0);"), "{s}");
        let p = "internalField   uniform 0.5;\nboundaryField\n{\n}\n";
        assert!(scale_internal_field(p, 4.0).contains("uniform 2e0;"));
        let fvo = "        injectionRateSuSp\n        {\n            U           ((50 0 0) 0);\n        }\n";
        assert!(set_force(fvo, 5e4)
            .unwrap()
            .contains("            U           ((5e4 0 0) 0);"));
        let fvs = "SIMPLE\n{\n    residualControl\n    {\n        U               1e-6;\n    }\n}\nrelaxationFactors\n{\n    equations\n    {\n        U               0.9;\n    }\n}\n";
        let r = set_relax_u(fvs, 0.7).unwrap();
        assert!(
            r.contains("U               1e-6;") && r.contains("U               0.7;"),
            "{r}"
        );
        assert_eq!(
            sibling(Path::new("/tmp/a/rev_openfoam"), 100.0),
            PathBuf::from("/tmp/a/rev_openfoam_x100")
        );
    }
}
