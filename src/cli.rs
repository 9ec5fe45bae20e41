//! Command-line interface (clap). The flag names are fixed: scripts depend on them.
//!
//! Lengths on the command line are metres; a unit suffix (`m`, `mm`, `um`/`µm`) may be
//! appended, e.g. `--mean-diameter 400um`.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Periodic spherical-void-phase foam REVs from statistics, exported to CAD and CFD formats.
#[derive(Debug, Parser)]
#[command(name = "foamexport", version, about, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Subcommands besides the main job.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the matching plugin's check on existing files; exit 0 only if every check passes.
    Check {
        /// Files written by foamexport (`.txt`, `.json`, …), matched to plugins by suffix.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[arg(long, value_parser = parse_length)]
        tolerance: Option<f64>,
        #[arg(short, long)]
        quiet: bool,
    },
    /// Whole-process wall time and peak memory of the main job for several bubble counts.
    Bench {
        /// Bubble counts, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [100usize, 400, 4000])]
        counts: Vec<usize>,
        /// Counted runs per count (after one warm-up).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Also write the figures as JSON to FILE.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Extra arguments for the job (after `--`), e.g. `-- --format stl`.
        #[arg(last = true)]
        job_args: Vec<String>,
    },
    /// Plan a sweep over bubble counts × porosities × seeds: writes DIR/plan.json, plan.tsv,
    /// a Snakefile and a Slurm array script; runs nothing (`docs/sweeps.md`).
    Sweep {
        /// Bubble counts N, comma-separated, e.g. `100,200,400`.
        #[arg(short = 'n', long = "count", value_delimiter = ',', required = true)]
        counts: Vec<usize>,
        /// Target porosities (dimensionless, each in (0, 1)), comma-separated.
        #[arg(long = "porosity", value_delimiter = ',', default_values_t = [0.80])]
        porosities: Vec<f64>,
        /// Replicates per (N, porosity): an inclusive range `1..10`, a list `1,2,5`, or a mix.
        /// Each job's generator seed is derived from (N, porosity, replicate).
        #[arg(long, default_value = "1..10")]
        seeds: String,
        /// Output formats of every job (repeat or comma-separate; default txt).
        #[arg(long = "format", value_delimiter = ',', action = clap::ArgAction::Append)]
        formats: Vec<String>,
        /// The binary the jobs run, as recorded in the plan.
        #[arg(long, default_value = "foamexport")]
        foamexport_bin: String,
        /// The sweep directory (created if missing).
        #[arg(short = 'o', long = "output", value_name = "DIR")]
        dir: PathBuf,
        /// No summary on stderr.
        #[arg(short, long)]
        quiet: bool,
        /// Arguments for every job (after `--`), e.g. `-- --iv-factor 4 --plots`.
        #[arg(last = true)]
        job_args: Vec<String>,
    },
    /// Read a finished OpenFOAM case (`--format openfoam`, then `./Allrun`) and report its
    /// permeability K (m²), meshed vs exact porosity, Re and convergence (`docs/openfoam.md`).
    Permeability {
        /// The case directory (`PREFIX_openfoam`).
        case: PathBuf,
        /// Also write the figures as JSON to FILE.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Largest relative change of the Darcy velocity over the last iterations for
        /// "converged".
        #[arg(long, default_value_t = 1e-4)]
        converged_below: f64,
        /// Also run (or read, if already run) the case at several body forces, in sibling
        /// directories CASE_xF, and fit the Darcy–Forchheimer law ρf = (μ/K)U + (c_F ρ/√K)U²
        /// (`docs/permeability.md`).
        #[arg(long)]
        forchheimer: bool,
        /// Body-force multipliers of --forchheimer (1 = the case itself).
        #[arg(long, value_delimiter = ',', default_values_t = [1.0, 100.0, 1000.0, 3000.0])]
        forchheimer_factors: Vec<f64>,
        /// Under-relaxation of U in the --forchheimer runs (SIMPLEC, p at 1).
        #[arg(long, default_value_t = 0.7)]
        forchheimer_relax_u: f64,
        /// SIMPLE iterations at most in the --forchheimer runs (default: as in the case).
        #[arg(long)]
        forchheimer_iterations: Option<usize>,
        /// Processes for simpleFoam in the --forchheimer runs (`simple` decomposition).
        #[arg(long, default_value_t = 1)]
        np: usize,
        /// With --forchheimer: only read the sibling cases, fail if one has not been run.
        #[arg(long)]
        no_run: bool,
    },
    /// Mean ± standard deviation per (N, porosity target) of every `*.report.json` below the
    /// given paths: PREFIX.csv, PREFIX.md and PREFIX_ssa_vs_n.svg (`docs/sweeps.md`).
    Summarize {
        /// Directories (searched recursively) or report files.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// Output prefix.
        #[arg(short = 'o', long = "output", default_value = "summary")]
        output: PathBuf,
        /// Threshold on the SSA's seed-to-seed spread std/mean (a fraction; 0.02 = 2 %): the
        /// Markdown names the N from which every group stays below it.
        #[arg(long, default_value_t = crate::summarize::DEFAULT_SPREAD_TARGET)]
        spread_target: f64,
        /// No summary or warnings on stderr.
        #[arg(short, long)]
        quiet: bool,
    },
}

/// The main job: make (or read) a scene, measure it, export it, check every output.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Output formats (repeat or comma-separate): txt, json, stl, step, geo, or a name X for
    /// an external plugin `foamexport-X` on PATH.
    #[arg(long = "format", value_delimiter = ',', action = clap::ArgAction::Append)]
    pub formats: Vec<String>,
    /// Number of bubbles to generate.
    #[arg(short = 'n', long = "count")]
    pub count: Option<usize>,
    /// Mean bubble diameter, metres (default 400 µm).
    #[arg(long, value_parser = parse_length)]
    pub mean_diameter: Option<f64>,
    /// Standard deviation of the diameter, metres (default 120 µm); 0 = monodisperse.
    #[arg(long, value_parser = parse_spread)]
    pub std_diameter: Option<f64>,
    /// Diameter law: `normal`, `lognormal`, or a FILE of measured diameters / a histogram.
    #[arg(long)]
    pub distribution: Option<String>,
    /// Target porosity: union of the bubbles / box volume (default 0.80).
    #[arg(long)]
    pub porosity: Option<f64>,
    /// Tolerance on the target porosity (default 1e-4).
    #[arg(long)]
    pub porosity_tol: Option<f64>,
    /// Surface tension σ, N/m (default 0.035); scales forces only, not the geometry.
    #[arg(long)]
    pub surface_tension: Option<f64>,
    /// Largest allowed contact force ratio F/(2πσR̄) (default 0.1).
    #[arg(long)]
    pub max_force_ratio: Option<f64>,
    /// Initial volume factor: IV = F·N·(4/3)πR_avg³ (default 5).
    #[arg(long)]
    pub iv_factor: Option<f64>,
    /// Contact-law solver: `closed-form` (Lambert W, default) or `newton`.
    #[arg(long)]
    pub contact_solver: Option<String>,
    /// Random seed (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Read the scene from FILE instead of generating it (foamexport .txt/.json, SVPGen
    /// `X_sphin.txt`, or a plain `x y z r` list with --box).
    #[arg(short = 'i', long = "input")]
    pub input: Option<PathBuf>,
    /// Box edge(s), metres, for inputs that carry no box: `L` or `Lx,Ly,Lz`.
    #[arg(long = "box", value_parser = parse_box)]
    pub box_edges: Option<[f64; 3]>,
    /// Output prefix (default `foam`): writes PREFIX.txt, PREFIX.report.json, …
    #[arg(short = 'o', long = "output", default_value = "foam")]
    pub output: PathBuf,
    /// Tessellation tolerance, metres (maximum distance from the exact surface).
    #[arg(long, value_parser = parse_length)]
    pub tolerance: Option<f64>,
    /// Also estimate porosity and SSA by Monte Carlo with this many samples and report them
    /// with their standard errors and z-scores against the exact values.
    #[arg(long, value_name = "SAMPLES")]
    pub monte_carlo: Option<usize>,
    /// Build the exact B-rep of the fluid and solid regions and run its checks (the STL, STEP
    /// and .geo exporters do this anyway).
    #[arg(long)]
    pub check_brep: bool,
    /// Cell origin for the B-rep: `auto` (shift away from near-degeneracies when needed),
    /// `none`, or `dx,dy,dz` in metres.
    #[arg(long, default_value = "auto", value_parser = crate::brep_stage::parse_origin_shift)]
    pub shift_origin: crate::brep_stage::OriginShift,
    /// STL: write binary STL (stl_io) instead of ASCII with named patches.
    #[arg(long)]
    pub stl_binary: bool,
    /// STL engine: `default` (tessellate the exact B-rep), `manifold` (Boolean union of
    /// polyhedral spheres and their periodic images with the box, manifold-rust) or
    /// `manifold-cpp` (the same with the C++ Manifold library; builds with `--features
    /// manifold-ffi` only).
    #[arg(long)]
    pub stl_engine: Option<String>,
    /// STL, manifold engine: segments per great circle of each polyhedral sphere (a multiple
    /// of 4, 8–1024; default 32).
    #[arg(long)]
    pub stl_segments: Option<String>,
    /// STL: `box` (default: the fluid/solid pair cut by the periodic box) or `none` (only
    /// PREFIX_fluid.stl, the union of the bubbles and their images that reach the box, not
    /// cut by it, as snappyHexMesh wants; manifold engine).
    #[arg(long)]
    pub stl_clip: Option<String>,
    /// Length unit of STL/STEP files: `m` (default), `mm` or `um`.
    #[arg(long)]
    pub units: Option<String>,
    /// STL: `keep` (default) or `drop` the fluid shells that touch no box side (closed pores).
    #[arg(long)]
    pub closed_pores: Option<String>,
    /// STL: largest triangle edge, metres (besides the tolerance).
    #[arg(long, value_parser = parse_length)]
    pub max_edge: Option<f64>,
    /// STEP: `brep` (the exact fluid and solid, default) or `primitives` (spheres and box).
    #[arg(long)]
    pub step_mode: Option<String>,
    /// STEP: which bodies to write: `fluid`, `solid` or `both` (default).
    #[arg(long)]
    pub step_body: Option<String>,
    /// OpenFOAM: background cells across the mean bubble diameter (default 16: the meshed
    /// porosity within 2 % of exact).
    #[arg(long)]
    pub cfd_cells_per_diameter: Option<f64>,
    /// OpenFOAM: the scene axis the flow is driven along, `x` (default), `y` or `z` (the case
    /// is written in the cyclically permuted frame whose x axis is that one).
    #[arg(long)]
    pub cfd_direction: Option<String>,
    /// OpenFOAM: body force per unit mass along the flow direction driving the flow, m/s²
    /// (default 0.05).
    #[arg(long)]
    pub cfd_body_force: Option<f64>,
    /// OpenFOAM: largest number of SIMPLE iterations (default 3000).
    #[arg(long)]
    pub cfd_iterations: Option<usize>,
    /// .geo: `step` (merge the exact STEP, default) or `occ` (OpenCASCADE primitives + BooleanFragments).
    #[arg(long)]
    pub geo_mode: Option<String>,
    /// .geo: largest mesh element size, metres (default 0.3 × mean radius).
    #[arg(long, value_parser = parse_length)]
    pub mesh_size: Option<f64>,
    /// .geo: also mesh the script with gmsh (on PATH) and compare meshed and exact volumes.
    #[arg(long)]
    pub check_mesh: bool,
    /// .geo: element order, `2` (curved 10-node tetrahedra with mid-edge nodes on the spheres,
    /// default: meshed volumes within ~1e-4 of exact) or `1` (straight 4-node tetrahedra, for
    /// OpenFOAM's gmshToFoam; they inscribe the spheres: the solid is ~2–3 % too large at the
    /// default size).
    #[arg(long)]
    pub mesh_order: Option<String>,
    /// .geo: windows (contact circles) smaller than this radius, metres, are opened to it by
    /// growing the smaller sphere of the pair before the geometry is written (gmsh cannot mesh
    /// a 40 nm window; the report lists every sphere grown). Default mesh size / 30; `0` off.
    #[arg(long, value_parser = parse_spread)]
    pub geo_min_window: Option<f64>,
    /// STEP: windows (contact circles) smaller than this radius, metres, are opened to it by
    /// growing the smaller sphere of the pair before the file is written (meshers and CAD
    /// kernels cannot resolve a 40 nm window between 150 µm bubbles; the report lists every
    /// sphere grown). Default 0.01 × the mean radius; `0` writes the exact B-rep as given.
    #[arg(long, value_parser = parse_spread)]
    pub step_min_window: Option<f64>,
    /// Also write PREFIX_stats.svg: four histograms of the sample — bubble diameter (µm; with
    /// the requested normal/lognormal law drawn over it as N·Δd·pdf when generated from one),
    /// contact overlap δ/R̄ (dimensionless, R̄ the pair's mean radius), coordination number
    /// (contacts per bubble) and window equivalent radius √(area/π) (µm) — each with its mean
    /// marked.
    #[arg(long)]
    pub plots: bool,
    /// Also write PREFIX_preview.svg: three orthogonal slices through the middle of the box
    /// (x = Lx/2, y = Ly/2, z = Lz/2), computed exactly from the spheres and their periodic
    /// images, showing the solid (foam skeleton) and the bubbles, with a scale bar.
    #[arg(long)]
    pub preview: bool,
    /// No summary or progress on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

impl RunArgs {
    /// The format-specific options, by the names the plugins read (`ExportOptions::extra`).
    pub fn plugin_options(&self) -> std::collections::BTreeMap<String, String> {
        let mut m = std::collections::BTreeMap::new();
        if self.stl_binary {
            m.insert("stl-binary".to_string(), "true".to_string());
        }
        let named = [
            ("stl-engine", &self.stl_engine),
            ("stl-segments", &self.stl_segments),
            ("stl-clip", &self.stl_clip),
            ("units", &self.units),
            ("closed-pores", &self.closed_pores),
            ("step-mode", &self.step_mode),
            ("step-body", &self.step_body),
            ("geo-mode", &self.geo_mode),
            ("mesh-order", &self.mesh_order),
            ("cfd-direction", &self.cfd_direction),
        ];
        for (k, v) in named {
            if let Some(v) = v {
                m.insert(k.to_string(), v.clone());
            }
        }
        if self.check_mesh {
            m.insert("check-mesh".to_string(), "true".to_string());
        }
        if let Some(c) = self.cfd_cells_per_diameter {
            m.insert("cfd-cells-per-diameter".to_string(), c.to_string());
        }
        if let Some(f) = self.cfd_body_force {
            m.insert("cfd-body-force".to_string(), format!("{f:e}"));
        }
        if let Some(n) = self.cfd_iterations {
            m.insert("cfd-iterations".to_string(), n.to_string());
        }
        if let Some(h) = self.mesh_size {
            m.insert("mesh-size".to_string(), format!("{h:e}"));
        }
        if let Some(w) = self.geo_min_window {
            m.insert("geo-min-window".to_string(), format!("{w:e}"));
        }
        if let Some(w) = self.step_min_window {
            m.insert("step-min-window".to_string(), format!("{w:e}"));
        }
        if let Some(e) = self.max_edge {
            m.insert("max-edge".to_string(), format!("{e:e}"));
        }
        let shift = match self.shift_origin {
            crate::brep_stage::OriginShift::Auto => "auto".to_string(),
            crate::brep_stage::OriginShift::None => "none".to_string(),
            crate::brep_stage::OriginShift::By([x, y, z]) => format!("{x:e},{y:e},{z:e}"),
        };
        m.insert("shift-origin".to_string(), shift);
        m
    }
}

/// Parse a length in metres with an optional unit suffix (`m`, `mm`, `um`, `µm`).
pub fn parse_length(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = if let Some(n) = t.strip_suffix("mm") {
        (n, 1e-3)
    } else if let Some(n) = t.strip_suffix("um").or_else(|| t.strip_suffix("µm")) {
        (n, 1e-6)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 1.0)
    } else {
        (t, 1.0)
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a length (a number of metres, optionally with m, mm or um)"))?;
    let v = v * scale;
    if !v.is_finite() || v <= 0.0 {
        return Err(format!("'{s}' is not a positive finite length"));
    }
    Ok(v)
}

/// Parse a length that may be zero (a standard deviation, a threshold that is off at 0).
pub fn parse_spread(s: &str) -> Result<f64, String> {
    let zero = s
        .trim()
        .trim_end_matches(['m', 'u', 'µ'])
        .parse::<f64>()
        .is_ok_and(|v| v == 0.0);
    if zero {
        Ok(0.0)
    } else {
        parse_length(s)
    }
}

/// Parse `L` or `Lx,Ly,Lz` (metres, suffixes as in [`parse_length`]).
pub fn parse_box(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    match parts.as_slice() {
        [l] => {
            let l = parse_length(l)?;
            Ok([l; 3])
        }
        [x, y, z] => Ok([parse_length(x)?, parse_length(y)?, parse_length(z)?]),
        _ => Err(format!("'{s}' is not a box: give L or Lx,Ly,Lz")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_with_units() {
        assert_eq!(parse_length("400um").unwrap(), 400.0 * 1e-6);
        assert_eq!(parse_length("2.5mm").unwrap(), 2.5e-3);
        assert_eq!(parse_length("3e-4").unwrap(), 3e-4);
        assert!(parse_length("nan").is_err());
        assert!(parse_length("-1").is_err());
        assert!(parse_length("abc").is_err());
        assert_eq!(parse_spread("0").unwrap(), 0.0);
        assert_eq!(parse_spread("0um").unwrap(), 0.0);
        assert_eq!(parse_spread("120um").unwrap(), 120.0 * 1e-6);
        assert!(parse_spread("-1").is_err());
        assert_eq!(parse_box("1e-3").unwrap(), [1e-3; 3]);
        assert_eq!(parse_box("1,2,3").unwrap(), [1.0, 2.0, 3.0]);
        assert!(parse_box("1,2").is_err());
    }

    #[test]
    fn formats_comma_and_repeat() {
        let cli = Cli::try_parse_from(["foamexport", "--format", "stl,step", "--format", "txt"]).unwrap();
        assert_eq!(cli.run.formats, ["stl", "step", "txt"]);
        let cli = Cli::try_parse_from(["foamexport", "check", "a.txt"]).unwrap();
        assert!(matches!(cli.command, Some(Command::Check { .. })));
    }
}
