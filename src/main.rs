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
