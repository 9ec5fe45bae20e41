//! `foamexport sweep`: the plan of a parameter sweep, for a workflow engine or a batch
//! scheduler to run. Nothing is generated here.
//!
//! A sweep is the product of bubble counts N × target porosities × replicate indices. Each
//! (N, porosity, replicate) is one job: a plain `foamexport` command line whose outputs live in
//! their own folder `runs/n{N}_p{porosity}_s{replicate}/`, with prefix `foam` there. The
//! generator seed of a job is derived from its parameters alone ([`derive_seed`]), so the
//! same job makes the same sample on any machine, in any plan that contains it, whatever
//! else the plan holds.
//!
//! The sweep directory receives (`docs/sweeps.md`):
//! - `plan.json`: the jobs and their arguments ([`Plan`]), read by the Snakefile;
//! - `plan.tsv`: the same jobs, one line each, for a Slurm job array or any shell loop;
//! - `Snakefile`: a copy of `workflows/Snakefile`, so `snakemake -j 2` runs the sweep there;
//! - `slurm-array.sh`: a copy of `workflows/slurm-array.sh`.
//!
//! Every job path in these files is relative to the sweep directory (jobs run with it as their
//! working directory), so the files are byte-identical wherever the same sweep is planned.
//! Every value is validated before anything is written, and every file goes through a
//! temporary file renamed into place: bad input leaves nothing behind.

use crate::cli::Cli;
use clap::parser::ValueSource;
use clap::{CommandFactory, FromArgMatches};
use foamexport_api::{OutputSet, PendingFile};
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The shipped Snakefile (`workflows/Snakefile`), copied into every sweep directory.
pub const SNAKEFILE: &str = include_str!("../workflows/Snakefile");
/// The shipped Slurm job-array script (`workflows/slurm-array.sh`), copied likewise.
pub const SLURM_ARRAY_SCRIPT: &str = include_str!("../workflows/slurm-array.sh");

/// Identifies the plan format in `plan.json`.
pub const PLAN_FORMAT: &str = "foamexport-sweep-plan";
/// Version of the plan format (bumped when a key changes meaning).
pub const PLAN_VERSION: u32 = 1;
/// Folder of the job folders, relative to the sweep directory.
pub const RUNS_DIR: &str = "runs";
/// Output prefix of every job inside its own folder.
pub const JOB_PREFIX: &str = "foam";
/// Output prefix of the summary, relative to the sweep directory (`summary.csv`, …).
pub const SUMMARY_PREFIX: &str = "summary";
/// Largest number of jobs one plan may hold: a guard against a typo such as `--seeds 1..1e9`
/// writing gigabytes of plan.
pub const MAX_JOBS: usize = 1_000_000;
/// The name of the seed derivation recorded in the plan ([`derive_seed`]).
pub const SEED_DERIVATION: &str =
    "splitmix64-v1: h = 0x666f616d65787031; for w in [N, bits(porosity), replicate]: h = splitmix64(h ^ w); seed = h >> 11";

/// Flags of the main job that the sweep sets itself and that may therefore not be passed
/// through after `--` (clap argument ids of [`crate::cli::RunArgs`], with their spelling).
const OWNED_FLAGS: [(&str, &str); 6] = [
    ("count", "-n/--count"),
    ("porosity", "--porosity"),
    ("seed", "--seed"),
    ("output", "-o/--output"),
    ("formats", "--format"),
    ("input", "-i/--input"),
];

/// Why a sweep could not be planned. Every variant is bad input except a failure to write.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A sweep option has a bad value.
    #[error("--{flag}: {message} (value: {value:?})")]
    BadValue {
        /// The option, without the leading dashes.
        flag: &'static str,
        /// The offending text.
        value: String,
        /// What is wrong with it.
        message: String,
    },
    /// The arguments passed through to every job (after `--`) are not a valid job.
    #[error("job arguments after `--`: {0}")]
    BadJobArgs(String),
    /// The sweep directory cannot take this plan.
    #[error("{}: {message}", path.display())]
    Directory {
        /// The sweep directory.
        path: PathBuf,
        /// Why not.
        message: String,
    },
    /// Creating the directory or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path that could not be written.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// Writing through a temporary file failed.
    #[error(transparent)]
    Write(#[from] foamexport_api::PluginError),
}

impl SweepError {
    /// Process exit code: 2 (bad input) for every variant; an unwritable directory counts as
    /// bad input too, as everywhere in foamexport.
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Write(e) => e.exit_code(),
            _ => 2,
        }
    }
}

/// What the user asked for, before validation.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// Bubble counts N (number of bubbles per REV).
    pub counts: Vec<usize>,
    /// Target porosities, dimensionless, each in (0, 1).
    pub porosities: Vec<f64>,
    /// Replicate indices as typed: `1..10` (inclusive), `3`, or a comma-separated mix.
    pub seeds: String,
    /// Output formats of every job (empty: `txt`).
    pub formats: Vec<String>,
    /// The binary the jobs run (`foamexport` on PATH by default).
    pub foamexport_bin: String,
    /// Arguments passed through to every job, after the sweep's own.
    pub job_args: Vec<String>,
}

/// One job of the plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Job {
    /// Stable name, `n{N}_p{porosity}_s{replicate}`; also the job folder's name.
    pub id: String,
    /// Bubble count.
    pub n: usize,
    /// Target porosity, dimensionless.
    pub porosity: f64,
    /// Replicate index (the value from `--seeds`).
    pub replicate: u64,
    /// Generator seed passed as `--seed` ([`derive_seed`]).
    pub seed: u64,
    /// Job folder, relative to the sweep directory.
    pub dir: String,
    /// Output prefix, relative to the sweep directory.
    pub prefix: String,
    /// The report the job writes last: its completion marker.
    pub report: String,
    /// The arguments of the `foamexport` command (without the binary), run in the sweep
    /// directory.
    pub args: Vec<String>,
}

/// The sweep's parameters as recorded in the plan (sorted, validated).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanParameters {
    /// Bubble counts, ascending.
    pub counts: Vec<usize>,
    /// Target porosities, ascending, dimensionless.
    pub porosities: Vec<f64>,
    /// Replicate indices, ascending.
    pub replicates: Vec<u64>,
    /// Output formats of every job.
    pub formats: Vec<String>,
    /// Arguments passed through to every job.
    pub job_args: Vec<String>,
}

/// Where the summary goes and what it reads.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Paths given to `foamexport summarize`, relative to the sweep directory.
    pub inputs: Vec<String>,
    /// Its `-o` prefix.
    pub prefix: String,
    /// The files it writes.
    pub outputs: Vec<String>,
}

/// The whole plan, as written to `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// Always [`PLAN_FORMAT`].
    pub format: &'static str,
    /// Always [`PLAN_VERSION`].
    pub version: u32,
    /// The binary every job runs.
    pub foamexport: String,
    /// How seeds are derived ([`SEED_DERIVATION`]).
    pub seed_derivation: &'static str,
    /// The validated parameters.
    pub parameters: PlanParameters,
    /// Folder holding the job folders.
    pub runs_dir: &'static str,
    /// Report path of a job with `{job}` for its id (a Snakemake output pattern).
    pub report_pattern: String,
    /// The final summary step.
    pub summary: PlanSummary,
    /// The jobs: N ascending, then porosity, then replicate.
    pub jobs: Vec<Job>,
}

/// One step of SplitMix64 (Steele, Lea & Flood 2014) on `state`: advance by the golden gamma,
/// then the finaliser. Spelled out here rather than taken from a crate or std's hashers,
/// whose output is not promised to stay the same across versions.
pub fn splitmix64(state: u64) -> u64 {
    let mut z = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator seed of job (N, porosity, replicate): the words N, the IEEE-754 bits of the
/// porosity and the replicate are mixed in turn into a state that starts at the ASCII bytes
/// of `foamexp1`, by one SplitMix64 step each; the top 53 bits are the seed.
///
/// Why: the seed depends on the job's parameters only, so a job makes the same sample in any
/// plan that contains it (adding seeds or counts to a sweep keeps the finished jobs valid),
/// and different jobs get unrelated streams instead of neighbouring seeds. `0.8` and `0.80`
/// are the same f64 and so the same job. 53 bits keep the seed exact in any JSON reader
/// (JavaScript, jq), which reads numbers as doubles. Changing this function changes every
/// sample of every sweep: it is pinned by a unit test.
pub fn derive_seed(n: usize, porosity: f64, replicate: u64) -> u64 {
    let mut h: u64 = u64::from_be_bytes(*b"foamexp1");
    for w in [n as u64, porosity.to_bits(), replicate] {
        h = splitmix64(h ^ w);
    }
    h >> 11
}

/// The job id and folder name of (N, porosity, replicate): `n400_p0.80_s3`. The porosity is
/// its shortest round-trip decimal with at least two decimals, so equal porosities always get
/// the same name and distinct ones distinct names.
pub fn job_id(n: usize, porosity: f64, replicate: u64) -> String {
    format!("n{n}_p{}_s{replicate}", porosity_label(porosity))
}

fn porosity_label(p: f64) -> String {
    let mut s = format!("{p}");
    match s.find('.') {
        None => s.push_str(".00"),
        Some(dot) if s.len() - dot - 1 < 2 => s.push('0'),
        Some(_) => {}
    }
    s
}

/// Parse `--seeds`: comma-separated items, each `a..b` (inclusive, a ≤ b) or a single index;
/// no index may appear twice. Returns the indices ascending.
pub fn parse_replicates(text: &str) -> Result<Vec<u64>, SweepError> {
    let bad = |message: String| SweepError::BadValue {
        flag: "seeds",
        value: text.to_string(),
        message,
    };
    if text.trim().is_empty() {
        return Err(bad(
            "is empty: give a range such as 1..10 or a list such as 1,2,5".into(),
        ));
    }
    let number = |s: &str| -> Result<u64, SweepError> {
        s.trim()
            .parse::<u64>()
            .map_err(|_| bad(format!("'{}' is not a non-negative integer", s.trim())))
    };
    let mut set = BTreeSet::new();
    let mut total: u64 = 0;
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(bad("has an empty item".into()));
        }
        let (a, b) = match item.split_once("..") {
            Some((a, b)) => {
                let b = b.strip_prefix('=').unwrap_or(b);
                (number(a)?, number(b)?)
            }
            None => {
                let v = number(item)?;
                (v, v)
            }
        };
        if a > b {
            return Err(bad(format!(
                "range {item} is empty: it is inclusive and must run upwards (e.g. {b}..{a})"
            )));
        }
        total = total.saturating_add(b - a + 1);
        if total > MAX_JOBS as u64 {
            return Err(bad(format!("more than {MAX_JOBS} replicates")));
        }
        for v in a..=b {
            if !set.insert(v) {
                return Err(bad(format!("replicate {v} is given twice")));
            }
        }
    }
    Ok(set.into_iter().collect())
}

/// Check the counts: at least one, each ≥ 1, none twice. Returns them ascending.
fn validate_counts(counts: &[usize]) -> Result<Vec<usize>, SweepError> {
    let bad = |value: String, message: String| SweepError::BadValue {
        flag: "count",
        value,
        message,
    };
    if counts.is_empty() {
        return Err(bad(String::new(), "give at least one bubble count".into()));
    }
    let mut set = BTreeSet::new();
    for &n in counts {
        if n == 0 {
            return Err(bad(n.to_string(), "a bubble count must be ≥ 1".into()));
        }
        if !set.insert(n) {
            return Err(bad(n.to_string(), "given twice".into()));
        }
    }
    Ok(set.into_iter().collect())
}

/// Check the porosities: at least one, each finite and in (0, 1), none twice (as f64: `0.8`
/// and `0.80` are the same). Returns them ascending.
fn validate_porosities(porosities: &[f64]) -> Result<Vec<f64>, SweepError> {
    let bad = |value: f64, message: &str| SweepError::BadValue {
        flag: "porosity",
        value: value.to_string(),
        message: message.to_string(),
    };
    if porosities.is_empty() {
        return Err(SweepError::BadValue {
            flag: "porosity",
            value: String::new(),
            message: "give at least one target porosity".into(),
        });
    }
    let mut v: Vec<f64> = Vec::with_capacity(porosities.len());
    for &p in porosities {
        if !(p.is_finite() && p > 0.0 && p < 1.0) {
            return Err(bad(p, "a target porosity must be in (0, 1)"));
        }
        if v.iter().any(|q| q.to_bits() == p.to_bits()) {
            return Err(bad(p, "given twice"));
        }
        v.push(p);
    }
    v.sort_by(f64::total_cmp);
    Ok(v)
}

/// Quote `arg` for a POSIX shell: bare when it only has characters no shell treats specially,
/// else in single quotes.
pub fn shell_quote(arg: &str) -> String {
    let plain = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// Check the pass-through arguments on their own: none of the flags the sweep sets, no
/// subcommand, nothing that breaks a TSV line.
fn validate_pass_through(args: &[String]) -> Result<(), SweepError> {
    if let Some(a) = args.iter().find(|a| a.contains(['\t', '\n', '\r'])) {
        return Err(SweepError::BadJobArgs(format!(
            "{a:?} contains a tab or line break, which plan.tsv cannot hold"
        )));
    }
    let argv = std::iter::once("foamexport".to_string()).chain(args.iter().cloned());
    let matches = Cli::command()
        .try_get_matches_from(argv)
        .map_err(|e| SweepError::BadJobArgs(first_line(&e.to_string())))?;
    if let Some((name, _)) = matches.subcommand() {
        return Err(SweepError::BadJobArgs(format!(
            "'{name}' is a subcommand; only options of the main job can be passed through"
        )));
    }
    for (id, spelling) in OWNED_FLAGS {
        if matches.value_source(id) == Some(ValueSource::CommandLine) {
            let how = match id {
                "formats" => "use the sweep's own --format",
                "input" => "a sweep generates its samples",
                _ => "the sweep sets it for every job",
            };
            return Err(SweepError::BadJobArgs(format!(
                "{spelling} cannot be passed through: {how}"
            )));
        }
    }
    Ok(())
}

fn first_line(s: &str) -> String {
    let line = s.lines().find(|l| !l.trim().is_empty()).unwrap_or(s);
    line.trim().trim_start_matches("error: ").to_string()
}

/// Parse one job's full argument list as the main job would and validate its generator
/// parameters, so a bad pass-through value (`--iv-factor -1`) fails here, once, instead of
/// in every job.
fn validate_job(args: &[String], dir: &Path) -> Result<(), SweepError> {
    let argv = std::iter::once("foamexport".to_string()).chain(args.iter().cloned());
    let cli = Cli::command()
        .try_get_matches_from(argv)
        .and_then(|m| Cli::from_arg_matches(&m))
        .map_err(|e| SweepError::BadJobArgs(first_line(&e.to_string())))?;
    let params = crate::generate::params_from_args(&cli.run)
        .and_then(|p| p.validate().map(|()| p))
        .map_err(|e| SweepError::BadJobArgs(e.to_string()))?;
    if let crate::generator::SizeDistribution::File(f) = &params.distribution {
        if !dir.join(f).is_file() {
            return Err(SweepError::BadJobArgs(format!(
                "--distribution {}: no such file as seen from the sweep directory {} (jobs run \
                 there; give an absolute path)",
                f.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

/// Validate a request and build its plan. `dir` is the sweep directory (used only to check
/// that a `--distribution FILE` is reachable from it; nothing is written).
pub fn plan(request: &SweepRequest, dir: &Path) -> Result<Plan, SweepError> {
    let counts = validate_counts(&request.counts)?;
    let porosities = validate_porosities(&request.porosities)?;
    let replicates = parse_replicates(&request.seeds)?;
    let jobs_total = counts
        .len()
        .saturating_mul(porosities.len())
        .saturating_mul(replicates.len());
    if jobs_total > MAX_JOBS {
        return Err(SweepError::BadValue {
            flag: "seeds",
            value: request.seeds.clone(),
            message: format!("the plan would hold {jobs_total} jobs, more than {MAX_JOBS}"),
        });
    }
    let mut formats: Vec<String> = Vec::new();
    for f in &request.formats {
        let f = f.trim();
        if f.is_empty() {
            return Err(SweepError::BadValue {
                flag: "format",
                value: request.formats.join(","),
                message: "has an empty item".into(),
            });
        }
        if !formats.iter().any(|g| g == f) {
            formats.push(f.to_string());
        }
    }
    if formats.is_empty() {
        formats.push("txt".to_string());
    }
    // Unknown formats fail now rather than in every job. An external plugin must therefore be
    // on PATH when planning as well as when running.
    let registry = crate::registry::Registry::builtin();
    for f in &formats {
        registry.resolve(f).map_err(|e| SweepError::BadValue {
            flag: "format",
            value: f.clone(),
            message: e.to_string(),
        })?;
    }
    if request.foamexport_bin.trim().is_empty() || request.foamexport_bin.contains(['\t', '\n', '\r']) {
        return Err(SweepError::BadValue {
            flag: "foamexport-bin",
            value: request.foamexport_bin.clone(),
            message: "must name the foamexport binary (no tabs or line breaks)".into(),
        });
    }
    validate_pass_through(&request.job_args)?;

    let format_arg = formats.join(",");
    let mut jobs = Vec::with_capacity(jobs_total);
    for &n in &counts {
        for &porosity in &porosities {
            for &replicate in &replicates {
                let id = job_id(n, porosity, replicate);
                let seed = derive_seed(n, porosity, replicate);
                let job_dir = format!("{RUNS_DIR}/{id}");
                let prefix = format!("{job_dir}/{JOB_PREFIX}");
                let mut args = vec![
                    "-n".to_string(),
                    n.to_string(),
                    "--porosity".to_string(),
                    format!("{porosity}"),
                    "--seed".to_string(),
                    seed.to_string(),
                    "--format".to_string(),
                    format_arg.clone(),
                    "-o".to_string(),
                    prefix.clone(),
                ];
                args.extend(request.job_args.iter().cloned());
                jobs.push(Job {
                    report: format!("{prefix}.report.json"),
                    id,
                    n,
                    porosity,
                    replicate,
                    seed,
                    dir: job_dir,
                    prefix,
                    args,
                });
            }
        }
    }
    // Every job has the same flags; the first stands for all (the values that differ were
    // validated above).
    if let Some(first) = jobs.first() {
        validate_job(&first.args, dir)?;
    }
    Ok(Plan {
        format: PLAN_FORMAT,
        version: PLAN_VERSION,
        foamexport: request.foamexport_bin.clone(),
        seed_derivation: SEED_DERIVATION,
        parameters: PlanParameters {
            counts,
            porosities,
            replicates,
            formats,
            job_args: request.job_args.clone(),
        },
        runs_dir: RUNS_DIR,
        report_pattern: format!("{RUNS_DIR}/{{job}}/{JOB_PREFIX}.report.json"),
        summary: PlanSummary {
            inputs: vec![RUNS_DIR.to_string()],
            prefix: SUMMARY_PREFIX.to_string(),
            outputs: crate::summarize::output_files(SUMMARY_PREFIX),
        },
        jobs,
    })
}

impl Plan {
    /// `plan.json`: pretty JSON, keys in declaration order, final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// `plan.tsv`: a header, then one line per job, tab-separated: `job` (1-based line index
    /// of the job, the Slurm array task id), `id`, `n`, `porosity`, `replicate`, `seed`,
    /// `dir`, `report`, `foamexport` (the binary), `args` (shell-quoted, for `eval`).
    pub fn to_tsv(&self) -> String {
        let mut s = String::from("job\tid\tn\tporosity\treplicate\tseed\tdir\treport\tfoamexport\targs\n");
        for (k, j) in self.jobs.iter().enumerate() {
            let args: Vec<String> = j.args.iter().map(|a| shell_quote(a)).collect();
            s.push_str(&format!(
                "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n",
                k + 1,
                j.id,
                j.n,
                j.porosity,
                j.replicate,
                j.seed,
                j.dir,
                j.report,
                self.foamexport,
                args.join(" ")
            ));
        }
        s
    }
}

/// Plan the sweep and write it into `dir` (created if missing): `plan.json`, `plan.tsv`,
/// `Snakefile`, `slurm-array.sh`. Refuses a directory whose `runs/` holds job folders this
/// plan does not have (they would be summarized with it); extending a sweep (more seeds, more
/// counts) into the same directory is fine and keeps the finished jobs.
pub fn write(request: &SweepRequest, dir: &Path) -> Result<Plan, SweepError> {
    let plan = plan(request, dir)?;
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::Directory {
            path: dir.to_path_buf(),
            message: "exists and is not a directory".into(),
        });
    }
    let runs = dir.join(RUNS_DIR);
    if runs.is_dir() {
        let known: BTreeSet<&str> = plan.jobs.iter().map(|j| j.id.as_str()).collect();
        let mut stale = Vec::new();
        let entries = std::fs::read_dir(&runs).map_err(|source| SweepError::Io {
            path: runs.clone(),
            source,
        })?;
        for e in entries {
            let e = e.map_err(|source| SweepError::Io {
                path: runs.clone(),
                source,
            })?;
            let name = e.file_name().to_string_lossy().to_string();
            if !name.starts_with('.') && !known.contains(name.as_str()) {
                stale.push(name);
            }
        }
        if !stale.is_empty() {
            stale.sort();
            let shown: Vec<&str> = stale.iter().take(5).map(String::as_str).collect();
            return Err(SweepError::Directory {
                path: dir.to_path_buf(),
                message: format!(
                    "{RUNS_DIR}/ holds {} folder(s) that are not jobs of this plan ({}{}); they would be \
                     summarized with it: remove them or plan into another directory",
                    stale.len(),
                    shown.join(", "),
                    if stale.len() > shown.len() { ", …" } else { "" }
                ),
            });
        }
    }
    std::fs::create_dir_all(dir).map_err(|source| SweepError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let (json, tsv) = (plan.to_json(), plan.to_tsv());
    let mut set = OutputSet::new();
    let files: [(&str, &[u8]); 4] = [
        ("plan.json", json.as_bytes()),
        ("plan.tsv", tsv.as_bytes()),
        ("Snakefile", SNAKEFILE.as_bytes()),
        ("slurm-array.sh", SLURM_ARRAY_SCRIPT.as_bytes()),
    ];
    for (name, bytes) in files {
        set.push(PendingFile::from_bytes(&dir.join(name), bytes)?);
    }
    set.commit()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let script = dir.join("slurm-array.sh");
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755))
            .map_err(|source| SweepError::Io { path: script, source })?;
    }
    Ok(plan)
}

/// Tell the user (stderr) what was written and how to run it.
pub fn print_next_steps(plan: &Plan, dir: &Path) {
    let d = shell_quote(&dir.display().to_string());
    let n = plan.jobs.len();
    eprintln!("planned {n} jobs in {d} (plan.json, plan.tsv, Snakefile, slurm-array.sh); nothing was run.");
    eprintln!(
        "  run here:     cd {d} && snakemake -j 2   (or: snakemake -s {d}/Snakefile --directory {d} -j 2)"
    );
    eprintln!("  Slurm array:  sbatch --array=1-{n} {d}/slurm-array.sh {d}");
    eprintln!("  then:         foamexport summarize {d}/{RUNS_DIR} -o {d}/{SUMMARY_PREFIX}");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(counts: &[usize], porosities: &[f64], seeds: &str) -> SweepRequest {
        SweepRequest {
            counts: counts.to_vec(),
            porosities: porosities.to_vec(),
            seeds: seeds.to_string(),
            formats: Vec::new(),
            foamexport_bin: "foamexport".into(),
            job_args: Vec::new(),
        }
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // The first outputs of SplitMix64 seeded with 0 (Vigna's splitmix64.c): next() adds
        // the gamma to the state, then applies the finaliser — our step on the previous state.
        let mut state = 0u64;
        let mut out = Vec::new();
        for _ in 0..3 {
            out.push(splitmix64(state));
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        }
        assert_eq!(
            out,
            [
                0xE220_A839_7B1D_CDAF,
                0x6E78_9E6A_A1B9_65F4,
                0x06C4_5D18_8009_454F
            ]
        );
    }

    #[test]
    fn seeds_are_pinned() {
        // These values are the samples of every existing sweep: they must never change.
        assert_eq!(derive_seed(100, 0.8, 1), derive_seed(100, 0.80, 1));
        let pinned = [
            (derive_seed(100, 0.8, 1), PINNED[0]),
            (derive_seed(400, 0.75, 3), PINNED[1]),
            (derive_seed(50, 0.8, 10), PINNED[2]),
        ];
        for (got, want) in pinned {
            assert_eq!(got, want);
            assert!(got < 1 << 53);
        }
    }
    // Also computed by the Python transcription in docs/sweeps.md.
    const PINNED: [u64; 3] = [
        3_241_088_840_224_134,
        6_592_755_023_395_793,
        3_279_880_951_756_373,
    ];

    #[test]
    fn seeds_differ_between_parameters() {
        let mut seen = BTreeSet::new();
        for n in [20, 40, 100, 200, 400, 800] {
            for p in [0.7, 0.75, 0.8, 0.85] {
                for r in 0..20 {
                    assert!(seen.insert(derive_seed(n, p, r)), "collision at {n} {p} {r}");
                }
            }
        }
    }

    #[test]
    fn replicate_ranges() {
        assert_eq!(parse_replicates("1..3").unwrap(), [1, 2, 3]);
        assert_eq!(parse_replicates("1..=3").unwrap(), [1, 2, 3]);
        assert_eq!(parse_replicates("7, 1..2").unwrap(), [1, 2, 7]);
        assert_eq!(parse_replicates("4").unwrap(), [4]);
        assert_eq!(parse_replicates("0..0").unwrap(), [0]);
        for bad in [
            "", " ", "5..1", "a..b", "1..", "..3", "1,,2", "1..3,2", "-1", "1.5", "1..2..3",
        ] {
            let e = parse_replicates(bad).unwrap_err();
            assert!(e.to_string().starts_with("--seeds:"), "{bad}: {e}");
        }
        assert!(parse_replicates("0..10000000")
            .unwrap_err()
            .to_string()
            .contains("more than"));
    }

    #[test]
    fn job_ids_name_the_parameters() {
        assert_eq!(job_id(400, 0.8, 3), "n400_p0.80_s3");
        assert_eq!(job_id(50, 0.75, 10), "n50_p0.75_s10");
        assert_eq!(job_id(50, 0.755, 1), "n50_p0.755_s1");
        assert_ne!(job_id(50, 0.8, 1), job_id(50, 0.8000001, 1));
    }

    #[test]
    fn shell_quoting() {
        assert_eq!(shell_quote("runs/n20_p0.80_s1/foam"), "runs/n20_p0.80_s1/foam");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
        assert_eq!(shell_quote("$HOME"), "'$HOME'");
    }

    #[test]
    fn plan_is_sorted_and_independent_of_input_order() {
        let dir = Path::new(".");
        let a = plan(&request(&[40, 20], &[0.8, 0.75], "2,1"), dir).unwrap();
        let b = plan(&request(&[20, 40], &[0.75, 0.80], "1..2"), dir).unwrap();
        assert_eq!(a.to_json(), b.to_json());
        assert_eq!(a.to_tsv(), b.to_tsv());
        assert_eq!(a.jobs.len(), 8);
        assert_eq!(a.jobs[0].id, "n20_p0.75_s1");
        assert_eq!(a.jobs[7].id, "n40_p0.80_s2");
        let j = &a.jobs[7];
        assert_eq!(j.seed, derive_seed(40, 0.8, 2));
        assert_eq!(
            j.args,
            [
                "-n",
                "40",
                "--porosity",
                "0.8",
                "--seed",
                &j.seed.to_string(),
                "--format",
                "txt",
                "-o",
                "runs/n40_p0.80_s2/foam"
            ]
        );
        assert_eq!(j.report, "runs/n40_p0.80_s2/foam.report.json");
        assert_eq!(a.report_pattern.replace("{job}", &j.id), j.report);
    }

    #[test]
    fn bad_requests() {
        let dir = Path::new(".");
        let cases: [(SweepRequest, &str); 9] = [
            (request(&[], &[0.8], "1"), "--count"),
            (request(&[0], &[0.8], "1"), "--count"),
            (request(&[20, 20], &[0.8], "1"), "given twice"),
            (request(&[20], &[1.0], "1"), "(0, 1)"),
            (request(&[20], &[0.0], "1"), "(0, 1)"),
            (request(&[20], &[f64::NAN], "1"), "(0, 1)"),
            (request(&[20], &[0.8, 0.80], "1"), "given twice"),
            (request(&[20], &[], "1"), "--porosity"),
            (request(&[20], &[0.8], "3..1"), "--seeds"),
        ];
        for (r, want) in cases {
            let e = plan(&r, dir).unwrap_err();
            assert!(e.to_string().contains(want), "{r:?}: {e}");
            assert_eq!(e.exit_code(), 2);
        }
    }

    #[test]
    fn pass_through_arguments_are_checked() {
        let dir = Path::new(".");
        let with = |args: &[&str]| {
            let mut r = request(&[20], &[0.8], "1");
            r.job_args = args.iter().map(|s| s.to_string()).collect();
            plan(&r, dir)
        };
        let ok = with(&["--iv-factor", "4", "--plots", "-q"]).unwrap();
        assert_eq!(ok.jobs[0].args[10..], ["--iv-factor", "4", "--plots", "-q"]);
        for (args, want) in [
            (&["--seed", "3"][..], "--seed"),
            (&["-n", "3"][..], "--count"),
            (&["-o", "x"][..], "--output"),
            (&["--format", "stl"][..], "--format"),
            (&["-i", "a.txt"][..], "--input"),
            (&["--porosity", "0.7"][..], "--porosity"),
            (&["--no-such-flag"][..], "no-such-flag"),
            (&["--iv-factor=-1"][..], "iv_factor"),
            (&["--contact-solver", "magic"][..], "contact_solver"),
            (&["check", "a.txt"][..], ""),
            (&["--distribution", "/no/such/file.txt"][..], "no such file"),
            (&["--mean-diameter", "a\tb"][..], "tab"),
        ] {
            let e = with(args).unwrap_err();
            assert!(e.to_string().contains(want), "{args:?}: {e}");
        }
        let mut r = request(&[20], &[0.8], "1");
        r.formats = vec!["no-such-format-xyz".into()];
        assert!(plan(&r, dir).unwrap_err().to_string().contains("unknown format"));
    }
}
