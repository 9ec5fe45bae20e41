//! The main job and the `check` subcommand, from parsed arguments to committed files.
//!
//! Order matters for the "no partial output" rule: every format is resolved and every input
//! validated before anything is written; every output goes to a temporary file first and is
//! renamed into place only once all exporters and their checks succeeded.

use crate::cli::RunArgs;
use crate::external::run_external;
use crate::registry::{Registry, Resolved};
use crate::report::Report;
use crate::summary;
use anyhow::Context;
use foamexport_api::{
    plugin::output_path, CheckOutcome, ExportOptions, OutputSet, PendingFile, PluginError, ReadOptions,
};
use std::path::{Path, PathBuf};

/// Exit status of a finished run: 0 all good, 1 a check failed.
pub type Status = i32;

/// Where the scene came from, for the report.
#[derive(Debug, serde::Serialize)]
struct SourceInfo {
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reader: Option<&'static str>,
    folded_images: usize,
    notes: Vec<String>,
}

/// Run the main job.
pub fn run(args: &RunArgs) -> anyhow::Result<Status> {
    let registry = Registry::builtin();
    let mut report = Report::new();
    let t_total = std::time::Instant::now();

    // 1. Resolve every format before any work, so an unknown one costs nothing.
    let names: Vec<String> = if args.formats.is_empty() {
        vec!["txt".to_string()]
    } else {
        args.formats.clone()
    };
    let mut targets = Vec::new();
    for name in &names {
        let name = name.trim();
        if targets.iter().any(|(n, _): &(String, Resolved)| n == name) {
            continue;
        }
        targets.push((name.to_string(), registry.resolve(name)?));
    }
    validate_prefix(&args.output)?;

    // 2. The scene: read or generate.
    let scene = if let Some(input) = &args.input {
        let reader = registry.reader_for(input)?;
        let options = ReadOptions {
            box_edges: args.box_edges,
            fold_tolerance: None,
        };
        let outcome = report.time("read", || reader.read(input, &options))?;
        report.set(
            "source",
            SourceInfo {
                kind: "file",
                file: Some(input.clone()),
                reader: Some(reader.name()),
                folded_images: outcome.folded_images,
                notes: outcome.notes.clone(),
            },
        );
        outcome.scene
    } else {
        let generated = crate::generate::from_args(args, &mut report)?;
        report.set(
            "source",
            SourceInfo {
                kind: "generated",
                file: None,
                reader: None,
                folded_images: 0,
                notes: Vec::new(),
            },
        );
        generated
    };
    scene.validate().map_err(PluginError::BadInput)?;
    report.set("n", scene.spheres.len());
    report.set("box", scene.periodic_box);
    report.set("provenance", &scene.provenance);
    report.set("tool", "foamexport");
    report.set("tool_version", env!("CARGO_PKG_VERSION"));

    // 3. Measures.
    let measures = crate::measures::add_to_report(&scene, args, &mut report)?;
    if args.check_brep {
        crate::brep_stage::build_and_check(&scene, &measures, args.shift_origin, &args.output, &mut report)?;
    }

    // 4. Exports, each checked while still pending.
    let options = ExportOptions {
        tolerance: args.tolerance,
        extra: args.plugin_options(),
    };
    let mut outputs = OutputSet::new();
    let mut externals = Vec::new();
    for (name, target) in &targets {
        match target {
            Resolved::Builtin(exporter) => {
                let stage = format!("export_{name}");
                let result = report.time(&stage, || {
                    exporter.export(&scene, &options, &args.output, &mut outputs)
                });
                match result {
                    Ok(checks) => report.add_checks(checks),
                    Err(PluginError::CheckFailed(message)) => report.add_checks([CheckOutcome {
                        name: format!("{name}-export"),
                        file: args.output.clone(),
                        passed: false,
                        figures: Default::default(),
                        message,
                    }]),
                    Err(e) => return Err(e.into()),
                }
            }
            Resolved::External { name, program } => externals.push((name.clone(), program.clone())),
        }
    }
    let passed = report.all_passed();
    if passed {
        for (name, program) in &externals {
            let stage = format!("export_{name}");
            report.time(&stage, || run_external(name, program, &scene, &args.output))?;
        }
    }
    // The statistics figure, from the report so far; committed with the other outputs.
    if passed && args.plots {
        let t_plots = std::time::Instant::now();
        let svg = crate::plots::render(&scene, &report).context("plotting the statistics")?;
        let path = output_path(&args.output, crate::plots::SUFFIX);
        outputs.push(PendingFile::from_bytes(&path, svg.as_bytes())?);
        report.record_time("plots", t_plots.elapsed().as_secs_f64());
    }
    // The mid-box slices, exact from the spheres; committed with the other outputs.
    if passed && args.preview {
        let t_preview = std::time::Instant::now();
        let svg = crate::preview::render(&scene, Some(measures.porosity)).context("drawing the preview")?;
        let path = output_path(&args.output, crate::preview::SUFFIX);
        outputs.push(PendingFile::from_bytes(&path, svg.as_bytes())?);
        report.record_time("preview", t_preview.elapsed().as_secs_f64());
    }
    report.record_time("total", t_total.elapsed().as_secs_f64());
    report.set(
        "outputs",
        outputs
            .files()
            .iter()
            .map(|f| f.target().to_path_buf())
            .collect::<Vec<_>>(),
    );

    // 5. Commit: everything on success; on a failed check only the report, which says why.
    let report_path = output_path(&args.output, ".report.json");
    let report_file = PendingFile::from_bytes(&report_path, report.to_json().as_bytes())?;
    if passed {
        outputs.push(report_file);
        outputs.commit()?;
    } else {
        drop(outputs);
        report_file.commit()?;
    }
    if !args.quiet {
        summary::print(&report);
    }
    Ok(if passed { 0 } else { 1 })
}

/// `foamexport check FILE...`: group files by the plugin that wrote them and run its check.
pub fn check(files: &[PathBuf], tolerance: Option<f64>, quiet: bool) -> anyhow::Result<Status> {
    let registry = Registry::builtin();
    let options = ExportOptions {
        tolerance,
        extra: Default::default(),
    };
    let mut groups: Vec<(&dyn foamexport_api::Exporter, Vec<PathBuf>)> = Vec::new();
    for f in files {
        if !f.exists() {
            return Err(PluginError::io(f, std::io::Error::from(std::io::ErrorKind::NotFound)).into());
        }
        let exporter = registry.exporter_for_file(f).ok_or_else(|| {
            PluginError::in_file(
                f,
                "",
                "no plugin checks files with this name (known: .txt, .json, …)",
            )
        })?;
        match groups.iter_mut().find(|(e, _)| e.name() == exporter.name()) {
            Some((_, v)) => v.push(f.clone()),
            None => groups.push((exporter, vec![f.clone()])),
        }
    }
    let mut all = Vec::new();
    for (exporter, files) in groups {
        let outcomes = exporter
            .check(&files, &options)
            .with_context(|| format!("{} check", exporter.name()))?;
        all.extend(outcomes);
    }
    let passed = !all.is_empty() && all.iter().all(|c| c.passed);
    if !quiet {
        for c in &all {
            eprintln!(
                "{} {} {}: {}",
                if c.passed { "PASS" } else { "FAIL" },
                c.name,
                c.file.display(),
                c.message
            );
        }
    }
    Ok(if passed { 0 } else { 1 })
}

/// The output prefix must name a file in an existing directory.
fn validate_prefix(prefix: &Path) -> Result<(), PluginError> {
    if prefix.as_os_str().is_empty() || prefix.file_name().is_none() {
        return Err(PluginError::BadInput(format!(
            "output prefix '{}' does not name a file",
            prefix.display()
        )));
    }
    let dir = match prefix.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(PluginError::BadInput(format!(
            "{}: output directory does not exist",
            dir.display()
        )));
    }
    Ok(())
}

/// `foamexport permeability CASE`: read a finished OpenFOAM case, print the summary, write
/// `--json`; exit 0 if the flow converged with K > 0 and periodic coupled points, else 1.
/// With `forchheimer`, also run (or read) the case at several body forces and fit the
/// Darcy–Forchheimer law (JSON key `forchheimer`; exit 1 unless every run converged).
pub fn permeability(
    case: &Path,
    json: Option<&Path>,
    converged_below: f64,
    forchheimer: Option<&foamexport_openfoam::permeability::forchheimer::Options>,
) -> anyhow::Result<Status> {
    let criteria = foamexport_openfoam::permeability::Criteria {
        rel_change: converged_below,
    };
    let mut r = foamexport_openfoam::permeability::read_case(case, &criteria).map_err(PluginError::from)?;
    println!("{}", r.summary());
    if let Some(o) = forchheimer {
        let fit = foamexport_openfoam::permeability::forchheimer::study(case, o, &criteria)
            .map_err(PluginError::from)?;
        println!("{}", fit.summary());
        r.forchheimer = Some(fit);
    }
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&r)? + "\n";
        let f = PendingFile::from_bytes(path, text.as_bytes())?;
        f.commit()?;
    }
    let ok = r.converged
        && r.coupled_points_match
        && r.permeability_m2 > 0.0
        && !matches!(&r.forchheimer, Some(f) if !f.all_converged);
    Ok(if ok { 0 } else { 1 })
}
