//! From CLI arguments to a generated scene (the generator itself lives in
//! [`crate::generator`]); progress on stderr for runs longer than about a second.

use crate::cli::RunArgs;
use crate::contact::ContactSolver;
use crate::generator::{generate, GenerateError, GeneratorParams, Progress, SizeDistribution, Stage};
use crate::report::Report;
use foamexport_api::Scene;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Relative force tolerance of `--contact-solver newton` (tight enough that force and energy
/// agree for the minimiser).
const NEWTON_REL_TOL: f64 = 1e-12;
/// Iteration bound of one Newton solve.
const NEWTON_MAX_ITER: usize = 60;

/// The generator parameters the arguments ask for (the paper's defaults for the rest).
pub fn params_from_args(args: &RunArgs) -> Result<GeneratorParams, GenerateError> {
    let d = GeneratorParams::default();
    let distribution = match args.distribution.as_deref() {
        None | Some("normal") => SizeDistribution::Normal,
        Some("lognormal") => SizeDistribution::LogNormal,
        Some(file) => SizeDistribution::File(PathBuf::from(file)),
    };
    let contact_solver = match args.contact_solver.as_deref() {
        None | Some("closed-form") => ContactSolver::ClosedForm,
        Some("newton") => ContactSolver::Newton {
            rel_tol: NEWTON_REL_TOL,
            max_iter: NEWTON_MAX_ITER,
        },
        Some(other) => {
            return Err(GenerateError::InvalidParameter {
                name: "contact_solver",
                value: other.to_string(),
                reason: "must be closed-form or newton".into(),
            })
        }
    };
    Ok(GeneratorParams {
        count: args.count.unwrap_or(d.count),
        mean_diameter: args.mean_diameter.unwrap_or(d.mean_diameter),
        std_diameter: args.std_diameter.unwrap_or(d.std_diameter),
        distribution,
        porosity: args.porosity.unwrap_or(d.porosity),
        porosity_tol: args.porosity_tol.unwrap_or(d.porosity_tol),
        surface_tension: args.surface_tension.unwrap_or(d.surface_tension),
        max_force_ratio: args.max_force_ratio.unwrap_or(d.max_force_ratio),
        iv_factor: args.iv_factor.unwrap_or(d.iv_factor),
        seed: args.seed.unwrap_or(d.seed),
        contact_solver,
    })
}

/// Generate the scene the arguments ask for and record the generator's report.
pub fn from_args(args: &RunArgs, report: &mut Report) -> anyhow::Result<Scene> {
    let params = params_from_args(args)?;
    let t0 = Instant::now();
    let mut progress = ProgressLine::new(args.quiet);
    let generated = generate(&params, &mut |p| progress.update(p, t0.elapsed()));
    progress.finish();
    let generated = generated?;
    report.record_time("generate", t0.elapsed().as_secs_f64());
    report.set("generator", &generated.report);
    report.set("generator_parameters", &params);
    Ok(generated.scene)
}

/// A one-line progress display on stderr (indicatif), created only once a run has taken over
/// a second, so short runs print nothing; indicatif itself hides it when stderr is not a
/// terminal.
struct ProgressLine {
    enabled: bool,
    bar: Option<indicatif::ProgressBar>,
}

impl ProgressLine {
    fn new(quiet: bool) -> Self {
        Self {
            enabled: !quiet,
            bar: None,
        }
    }

    fn update(&mut self, p: Progress, elapsed: Duration) {
        if !self.enabled || elapsed < Duration::from_secs(1) {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
            if let Ok(style) = indicatif::ProgressStyle::with_template("[{elapsed_precise}] {spinner} {msg}")
            {
                bar.set_style(style);
            }
            bar
        });
        let stage = match p.stage {
            Stage::Sizes => "sizes",
            Stage::Placement => "placement",
            Stage::Compression => "compression",
            Stage::Bisection => "bisection",
            Stage::Done => "done",
        };
        let porosity = p
            .porosity
            .map(|v| format!("{v:.5}"))
            .unwrap_or_else(|| "-".into());
        bar.set_message(format!(
            "{stage} step {}: sum fraction {:.4}, porosity {porosity}, max force ratio {:.4}",
            p.step, p.sum_fraction, p.max_force_ratio
        ));
        bar.tick();
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
