//! The `foamexport` command. Errors are reported here, at the edge: exit code 2 for bad
//! input, 1 for a failed check or any other failure.

use clap::Parser;
use foamexport::cli::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Check {
            files,
            tolerance,
            quiet,
        }) => foamexport::app::check(files, *tolerance, *quiet),
        Some(Command::Bench {
            counts,
            runs,
            json,
            job_args,
        }) => foamexport::bench::run(counts, (*runs).max(1), job_args, json.as_ref()),
        Some(Command::Sweep {
            counts,
            porosities,
            seeds,
            formats,
            foamexport_bin,
            dir,
            quiet,
            job_args,
        }) => {
            let request = foamexport::sweep::SweepRequest {
                counts: counts.clone(),
                porosities: porosities.clone(),
                seeds: seeds.clone(),
                formats: formats.clone(),
                foamexport_bin: foamexport_bin.clone(),
                job_args: job_args.clone(),
            };
            foamexport::sweep::write(&request, dir)
                .map(|plan| {
                    if !*quiet {
                        foamexport::sweep::print_next_steps(&plan, dir);
                    }
                    0
                })
                .map_err(anyhow::Error::from)
        }
        Some(Command::Summarize {
            paths,
            output,
            spread_target,
            quiet,
        }) => foamexport::summarize::run(paths, output, *spread_target, *quiet)
            .map(|_| 0)
            .map_err(anyhow::Error::from),
        Some(Command::Permeability {
            case,
            json,
            converged_below,
            forchheimer,
            forchheimer_factors,
            forchheimer_relax_u,
            forchheimer_iterations,
            np,
            no_run,
        }) => {
            let f = forchheimer.then(|| foamexport_openfoam::permeability::forchheimer::Options {
                factors: forchheimer_factors.clone(),
                np: *np,
                run: !no_run,
                relax_u: *forchheimer_relax_u,
                iterations: *forchheimer_iterations,
            });
            foamexport::app::permeability(case, json.as_deref(), *converged_below, f.as_ref())
        }
        None => foamexport::app::run(&cli.run),
    };
    match result {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            eprintln!("foamexport: error: {e:#}");
            ExitCode::from(foamexport::exit_code(&e) as u8)
        }
    }
}
