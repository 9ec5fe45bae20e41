//! `foamexport summarize PATH...`: the statistics of a sweep, from the runs' own reports.
//!
//! Every `*.report.json` below the given directories (recursively; folders whose name starts
//! with `.`, such as `.snakemake`, are skipped; symbolic links to folders are not followed)
//! and every report file given directly is read. The reports are grouped by (N, porosity
//! target), both taken from the report itself (`n`, `generator_parameters.porosity`), and
//! each group gets the mean and the sample standard deviation (n − 1) of every metric
//! ([`METRICS`] and every `timings` stage) over its runs. Written, each through a temporary
//! file and all or nothing ([`output_files`]):
//! - `PREFIX.csv`: one row per group, SI units;
//! - `PREFIX.md`: the same as a Markdown table (mean ± std), the N from which the SSA's
//!   seed-to-seed spread stays below the threshold, and the reports left out;
//! - `PREFIX_ssa_vs_n.svg`: SSA vs N with ±1 std error bars, one series per porosity target,
//!   and the spread std/mean vs N ([`chart`]).
//!
//! What is never averaged in, and how it is said:
//! - a file that is not a readable foamexport report (I/O error, bad JSON, a required key
//!   missing or of the wrong type): an error naming the file, exit 2, nothing written;
//! - two reports of one group whose generator recipes differ (any provenance parameter but
//!   the seed), or two copies of the same sample (same seed): an error naming both files;
//! - a report of a run whose check failed (foamexport writes such a report alone, saying
//!   why): left out, listed in the Markdown and on stderr.
//!
//! Output order is deterministic: files are read in sorted path order (so sums are too),
//! groups are sorted by N, then porosity target.

pub mod chart;

use foamexport_api::{OutputSet, PendingFile, PluginError};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Suffix of the files summarized.
pub const REPORT_SUFFIX: &str = ".report.json";
/// Suffix of the chart after the output prefix.
pub const CHART_SUFFIX: &str = "_ssa_vs_n.svg";
/// Default threshold on the SSA's seed-to-seed spread (std/mean), dimensionless: 2 %.
pub const DEFAULT_SPREAD_TARGET: f64 = 0.02;

/// A metric of the table: where it is in a report and how it is shown.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// CSV column stem (`{key}_mean`, `{key}_std`, `{key}_count`).
    pub key: &'static str,
    /// Markdown column header, with the unit shown there.
    pub label: &'static str,
    /// JSON path in the report.
    pub path: &'static [&'static str],
    /// A report without it is malformed (else the metric is averaged over the reports that
    /// have it, and its count says over how many).
    pub required: bool,
    /// Factor from the CSV's SI value to the Markdown's unit.
    pub display_scale: f64,
}

/// The metrics summarized besides the timings, in column order. Units: porosity and ratios
/// dimensionless, SSA m⁻¹, window radius m (µm in the Markdown), coordination in contacts per
/// bubble.
pub const METRICS: [Metric; 6] = [
    Metric {
        key: "porosity",
        label: "porosity",
        path: &["porosity"],
        required: true,
        display_scale: 1.0,
    },
    Metric {
        key: "ssa_per_m",
        label: "SSA (m⁻¹)",
        path: &["ssa_per_m"],
        required: true,
        display_scale: 1.0,
    },
    Metric {
        key: "ssa_overlap_ratio",
        label: "SSA overlap ratio",
        path: &["ssa_overlap_ratio"],
        required: false,
        display_scale: 1.0,
    },
    Metric {
        key: "coordination_mean",
        label: "coordination",
        path: &["coordination_mean"],
        required: false,
        display_scale: 1.0,
    },
    Metric {
        key: "window_radius_mean_m",
        label: "window radius (µm)",
        path: &["windows", "equivalent_radius_mean_m"],
        required: false,
        display_scale: 1e6,
    },
    Metric {
        key: "force_ratio_max",
        label: "max force ratio",
        path: &["force_ratio_max"],
        required: false,
        display_scale: 1.0,
    },
];

/// Why a summary could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SummarizeError {
    /// A path could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A file is not a readable foamexport report.
    #[error("{}: not a usable foamexport report: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the key and value.
        message: String,
    },
    /// Two reports cannot be averaged together.
    #[error("{} and {}: {message}", first.display(), second.display())]
    Conflict {
        /// One report.
        first: PathBuf,
        /// The other.
        second: PathBuf,
        /// Why they cannot be in one group.
        message: String,
    },
    /// Nothing to summarize.
    #[error("{0}")]
    Empty(String),
    /// A bad option.
    #[error("{0}")]
    BadOption(String),
    /// Writing an output failed.
    #[error(transparent)]
    Write(#[from] PluginError),
    /// The chart could not be drawn.
    #[error("drawing the chart: {0}")]
    Chart(String),
}

impl SummarizeError {
    /// Process exit code: 2 for bad input (unreadable, malformed or conflicting reports, bad
    /// options, nothing found), 1 for a chart that could not be drawn.
    pub fn exit_code(&self) -> i32 {
        match self {
            SummarizeError::Write(e) => e.exit_code(),
            SummarizeError::Chart(_) => 1,
            _ => 2,
        }
    }
}

/// One report, read.
#[derive(Debug, Clone)]
pub struct Run {
    /// The file.
    pub path: PathBuf,
    /// Bubble count.
    pub n: usize,
    /// Target porosity of the generator, dimensionless; `None` for a scene read with `-i`.
    pub porosity_target: Option<f64>,
    /// Generator seed, if the scene has one.
    pub seed: Option<u64>,
    /// Provenance parameters (the recipe), seed excluded.
    pub recipe: BTreeMap<String, String>,
    /// Metric values by CSV stem ([`METRICS`] keys, `time_{stage}_s`), SI units.
    pub values: BTreeMap<String, f64>,
    /// Names of the checks that failed (empty: the run succeeded).
    pub failed_checks: Vec<String>,
}

/// Mean and sample standard deviation of one metric over one group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// Number of runs that have the metric.
    pub count: usize,
    /// Arithmetic mean, in the metric's unit.
    pub mean: f64,
    /// Sample standard deviation (divisor count − 1); `None` for a single run.
    pub std: Option<f64>,
}

impl Stat {
    /// The statistics of `values` (summed in the given order). `None` when empty.
    pub fn of(values: &[f64]) -> Option<Stat> {
        let k = values.len();
        if k == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / k as f64;
        let std = (k > 1).then(|| {
            let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
            (ss / (k - 1) as f64).sqrt()
        });
        Some(Stat { count: k, mean, std })
    }

    /// std/mean, dimensionless (`None` for one run or a zero mean).
    pub fn relative_spread(&self) -> Option<f64> {
        self.std.filter(|_| self.mean != 0.0).map(|s| s / self.mean.abs())
    }
}

/// One (N, porosity target) group.
#[derive(Debug, Clone)]
pub struct Group {
    /// Bubble count.
    pub n: usize,
    /// Target porosity, dimensionless (`None`: scenes read with `-i`).
    pub porosity_target: Option<f64>,
    /// The reports averaged, sorted by path.
    pub runs: Vec<PathBuf>,
    /// Statistics by CSV stem; a metric no run of the group has is absent.
    pub stats: BTreeMap<String, Stat>,
}

/// The summary of a set of reports.
#[derive(Debug, Clone)]
pub struct Summary {
    /// What was searched, as given.
    pub inputs: Vec<PathBuf>,
    /// Groups, by N then porosity target (`None` last).
    pub groups: Vec<Group>,
    /// Timing stages found in any report, sorted (CSV stems `time_{stage}_s`).
    pub timing_stages: Vec<String>,
    /// Reports left out because a check failed, with the failed checks' names.
    pub excluded: Vec<(PathBuf, Vec<String>)>,
    /// Threshold on the SSA's relative spread, dimensionless.
    pub spread_target: f64,
}

/// The files `summarize -o PREFIX` writes: `PREFIX.csv`, `PREFIX.md`, `PREFIX_ssa_vs_n.svg`.
pub fn output_files(prefix: &str) -> Vec<String> {
    vec![
        format!("{prefix}.csv"),
        format!("{prefix}.md"),
        format!("{prefix}{CHART_SUFFIX}"),
    ]
}

/// Every report file under `paths` (directories searched recursively, files taken as given),
/// sorted, without repeats.
pub fn find_reports(paths: &[PathBuf]) -> Result<Vec<PathBuf>, SummarizeError> {
    let mut found = BTreeSet::new();
    for p in paths {
        let meta = std::fs::metadata(p).map_err(|source| SummarizeError::Io {
            path: p.clone(),
            source,
        })?;
        if meta.is_dir() {
            walk(p, &mut found)?;
        } else {
            found.insert(p.clone());
        }
    }
    Ok(found.into_iter().collect())
}

fn walk(dir: &Path, found: &mut BTreeSet<PathBuf>) -> Result<(), SummarizeError> {
    let io = |source| SummarizeError::Io {
        path: dir.to_path_buf(),
        source,
    };
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name().to_string_lossy().to_string();
        let path = entry.path();
        let kind = entry.file_type().map_err(|source| SummarizeError::Io {
            path: path.clone(),
            source,
        })?;
        if kind.is_dir() {
            if !name.starts_with('.') {
                walk(&path, found)?;
            }
        } else if name.ends_with(REPORT_SUFFIX) && !name.starts_with('.') {
            found.insert(path);
        }
    }
    Ok(())
}

fn lookup<'a>(v: &'a Value, path: &[&str]) -> Option<&'a Value> {
    path.iter().try_fold(v, |v, k| v.get(k))
}

/// Read one report. Required keys: `tool` = `foamexport`, `n`, `porosity`, `ssa_per_m`,
/// `timings`; an optional metric that is absent or `null` is simply not counted.
pub fn read_run(path: &Path) -> Result<Run, SummarizeError> {
    let malformed = |message: String| SummarizeError::Malformed {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| SummarizeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        malformed(format!(
            "JSON error at line {} column {}: {e}",
            e.line(),
            e.column()
        ))
    })?;
    if !v.is_object() {
        return Err(malformed("not a JSON object".into()));
    }
    match v.get("tool").and_then(Value::as_str) {
        Some("foamexport") => {}
        other => {
            return Err(malformed(format!(
                "key 'tool' is {other:?}, expected \"foamexport\""
            )))
        }
    }
    let n = v
        .get("n")
        .and_then(Value::as_u64)
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| {
            malformed(format!(
                "key 'n' is missing or not a count (value: {:?})",
                v.get("n")
            ))
        })?;
    let mut values = BTreeMap::new();
    for m in METRICS {
        match lookup(&v, m.path) {
            None | Some(Value::Null) if !m.required => {}
            Some(x) if x.as_f64().is_some_and(f64::is_finite) => {
                values.insert(m.key.to_string(), x.as_f64().unwrap_or_default());
            }
            other => {
                return Err(malformed(format!(
                    "key '{}' is {} (value: {:?})",
                    m.path.join("."),
                    if other.is_none() {
                        "missing"
                    } else {
                        "not a finite number"
                    },
                    other
                )))
            }
        }
    }
    let timings = v
        .get("timings")
        .and_then(Value::as_object)
        .ok_or_else(|| malformed("key 'timings' is missing or not an object".into()))?;
    for (stage, t) in timings {
        let t = t.as_f64().filter(|t| t.is_finite() && *t >= 0.0).ok_or_else(|| {
            malformed(format!(
                "timings.{stage} is not a duration in seconds (value: {t})"
            ))
        })?;
        values.insert(format!("time_{stage}_s"), t);
    }
    let porosity_target = match lookup(&v, &["generator_parameters", "porosity"]) {
        None | Some(Value::Null) => None,
        Some(p) => Some(
            p.as_f64()
                .filter(|p| p.is_finite())
                .ok_or_else(|| malformed(format!("generator_parameters.porosity is not a number ({p})")))?,
        ),
    };
    let seed = lookup(&v, &["provenance", "seed"]).and_then(Value::as_u64);
    let recipe = lookup(&v, &["provenance", "parameters"])
        .and_then(Value::as_object)
        .map(|m| {
            m.iter()
                .filter(|(k, _)| k.as_str() != "seed")
                .map(|(k, v)| {
                    (
                        k.clone(),
                        v.as_str().map_or_else(|| v.to_string(), str::to_string),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let failed_checks = match v.get("checks") {
        None => Vec::new(),
        Some(Value::Array(checks)) => checks
            .iter()
            .filter(|c| c.get("passed").and_then(Value::as_bool) != Some(true))
            .map(|c| c.get("name").and_then(Value::as_str).unwrap_or("?").to_string())
            .collect(),
        Some(_) => return Err(malformed("key 'checks' is not an array".into())),
    };
    Ok(Run {
        path: path.to_path_buf(),
        n,
        porosity_target,
        seed,
        recipe,
        values,
        failed_checks,
    })
}

/// Group runs (already sorted by path) and compute their statistics.
pub fn summarize_runs(
    runs: Vec<Run>,
    inputs: &[PathBuf],
    spread_target: f64,
) -> Result<Summary, SummarizeError> {
    let mut excluded = Vec::new();
    let mut stages = BTreeSet::new();
    // Key: (N, porosity target's total order, present?) — None sorts last.
    let mut by_key: BTreeMap<(usize, bool, u64), Vec<Run>> = BTreeMap::new();
    let found = runs.len();
    for run in runs {
        if !run.failed_checks.is_empty() {
            excluded.push((run.path.clone(), run.failed_checks.clone()));
            continue;
        }
        for k in run.values.keys() {
            if let Some(stage) = k.strip_prefix("time_").and_then(|s| s.strip_suffix("_s")) {
                stages.insert(stage.to_string());
            }
        }
        let key = match run.porosity_target {
            Some(p) => (run.n, false, ordered_bits(p)),
            None => (run.n, true, 0),
        };
        by_key.entry(key).or_default().push(run);
    }
    if by_key.is_empty() {
        return Err(SummarizeError::Empty(if found == 0 {
            format!("no *{REPORT_SUFFIX} found under {}", display_list(inputs))
        } else {
            format!(
                "all {found} reports under {} record a failed check",
                display_list(inputs)
            )
        }));
    }
    let mut groups = Vec::new();
    for runs in by_key.into_values() {
        check_group(&runs)?;
        let mut stats = BTreeMap::new();
        let keys: BTreeSet<&String> = runs.iter().flat_map(|r| r.values.keys()).collect();
        for key in keys {
            let vals: Vec<f64> = runs.iter().filter_map(|r| r.values.get(key).copied()).collect();
            if let Some(s) = Stat::of(&vals) {
                stats.insert(key.clone(), s);
            }
        }
        groups.push(Group {
            n: runs[0].n,
            porosity_target: runs[0].porosity_target,
            runs: runs.iter().map(|r| r.path.clone()).collect(),
            stats,
        });
    }
    Ok(Summary {
        inputs: inputs.to_vec(),
        groups,
        timing_stages: stages.into_iter().collect(),
        excluded,
        spread_target,
    })
}

/// f64 → u64 whose unsigned order is the f64's total order.
fn ordered_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// One group must hold one recipe and distinct samples.
fn check_group(runs: &[Run]) -> Result<(), SummarizeError> {
    let first = &runs[0];
    for r in &runs[1..] {
        if r.recipe != first.recipe {
            let keys: BTreeSet<&String> = first.recipe.keys().chain(r.recipe.keys()).collect();
            let differing = keys
                .into_iter()
                .find(|k| first.recipe.get(*k) != r.recipe.get(*k))
                .map_or("?", |k| k.as_str());
            return Err(SummarizeError::Conflict {
                first: first.path.clone(),
                second: r.path.clone(),
                message: format!(
                    "same group (N = {}, porosity target {}) but different generator parameter '{differing}' \
                     ({:?} vs {:?}): summarize them separately",
                    r.n,
                    target_text(r.porosity_target),
                    first.recipe.get(differing),
                    r.recipe.get(differing)
                ),
            });
        }
    }
    let mut seeds: BTreeMap<u64, &Path> = BTreeMap::new();
    for r in runs {
        if let Some(s) = r.seed {
            if let Some(other) = seeds.insert(s, &r.path) {
                return Err(SummarizeError::Conflict {
                    first: other.to_path_buf(),
                    second: r.path.clone(),
                    message: format!(
                        "the same sample twice (N = {}, porosity target {}, seed {s}): averaging it twice \
                         would shrink the spread; summarize each sample once",
                        r.n,
                        target_text(r.porosity_target)
                    ),
                });
            }
        }
    }
    Ok(())
}

fn display_list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The porosity target as written in the tables: shortest round-trip decimal, `-` for none.
pub fn target_text(p: Option<f64>) -> String {
    p.map_or_else(|| "-".to_string(), |p| format!("{p}"))
}

impl Summary {
    /// The metric stems in column order: [`METRICS`], then `time_{stage}_s`.
    fn columns(&self) -> Vec<(String, String, f64)> {
        let mut cols: Vec<(String, String, f64)> = METRICS
            .iter()
            .map(|m| (m.key.to_string(), m.label.to_string(), m.display_scale))
            .collect();
        for s in &self.timing_stages {
            cols.push((format!("time_{s}_s"), format!("time {s} (s)"), 1.0));
        }
        cols
    }

    /// The CSV text: header, then one row per group. Columns `n`, `porosity_target` (empty
    /// for none), `runs`, then per metric `{key}_mean`, `{key}_std` (empty for one run),
    /// `{key}_count`, and after the SSA `ssa_per_m_rel_std` (std/mean). SI units; numbers are
    /// shortest round-trip decimals.
    pub fn to_csv(&self) -> String {
        let cols = self.columns();
        let mut s = String::from("n,porosity_target,runs");
        for (key, _, _) in &cols {
            let _ = write!(s, ",{key}_mean,{key}_std,{key}_count");
            if key == "ssa_per_m" {
                s.push_str(",ssa_per_m_rel_std");
            }
        }
        s.push('\n');
        for g in &self.groups {
            let _ = write!(
                s,
                "{},{},{}",
                g.n,
                g.porosity_target.map(|p| p.to_string()).unwrap_or_default(),
                g.runs.len()
            );
            for (key, _, _) in &cols {
                match g.stats.get(key) {
                    Some(st) => {
                        let std = st.std.map(|x| x.to_string()).unwrap_or_default();
                        let _ = write!(s, ",{},{std},{}", st.mean, st.count);
                    }
                    None => s.push_str(",,,0"),
                }
                if key == "ssa_per_m" {
                    let rel = g.stats.get(key).and_then(Stat::relative_spread);
                    let _ = write!(s, ",{}", rel.map(|x| x.to_string()).unwrap_or_default());
                }
            }
            s.push('\n');
        }
        s
    }

    /// For each porosity target, the smallest N from which every larger N of the series has a
    /// SSA spread (std/mean, groups of ≥ 2 runs) below the threshold; `None` if the largest N
    /// does not meet it.
    pub fn spread_threshold_n(&self) -> Vec<(Option<f64>, Option<usize>)> {
        let mut out = Vec::new();
        for target in self.targets() {
            let series: Vec<(usize, Option<f64>)> = self
                .groups
                .iter()
                .filter(|g| same_target(g.porosity_target, target))
                .map(|g| (g.n, g.stats.get("ssa_per_m").and_then(Stat::relative_spread)))
                .filter(|(_, r)| r.is_some())
                .collect();
            let mut from = None;
            for &(n, rel) in series.iter().rev() {
                if rel.is_some_and(|r| r < self.spread_target) {
                    from = Some(n);
                } else {
                    break;
                }
            }
            out.push((target, from));
        }
        out
    }

    /// The porosity targets present, ascending (`None` last).
    pub fn targets(&self) -> Vec<Option<f64>> {
        let mut t: Vec<Option<f64>> = Vec::new();
        for g in &self.groups {
            if !t.iter().any(|&x| same_target(x, g.porosity_target)) {
                t.push(g.porosity_target);
            }
        }
        t.sort_by(|a, b| match (a, b) {
            (Some(a), Some(b)) => a.total_cmp(b),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        });
        t
    }

    /// The Markdown text: a table of mean ± sample std per group (units in the headers), the
    /// SSA spread threshold per porosity target, and the reports left out.
    pub fn to_markdown(&self) -> String {
        let cols = self.columns();
        let runs: usize = self.groups.iter().map(|g| g.runs.len()).sum();
        let mut s = String::from("# foamexport summary\n\n");
        let _ = writeln!(
            s,
            "{runs} runs in {} groups, from {}. Mean ± sample standard deviation over the runs of each \
             group; a count in parentheses says over how many runs, when fewer than all have the value.\n",
            self.groups.len(),
            display_list(&self.inputs)
        );
        s.push_str("| N | porosity target | runs |");
        for (key, label, _) in &cols {
            let _ = write!(s, " {label} |");
            if key == "ssa_per_m" {
                s.push_str(" SSA std/mean |");
            }
        }
        s.push_str("\n|---:|---:|---:|");
        for (key, _, _) in &cols {
            s.push_str("---:|");
            if key == "ssa_per_m" {
                s.push_str("---:|");
            }
        }
        s.push('\n');
        for g in &self.groups {
            let _ = write!(
                s,
                "| {} | {} | {} |",
                g.n,
                target_text(g.porosity_target),
                g.runs.len()
            );
            for (key, _, scale) in &cols {
                let cell = match g.stats.get(key) {
                    Some(st) => {
                        let mut c = pm(st.mean * scale, st.std.map(|x| x * scale));
                        if st.count < g.runs.len() {
                            let _ = write!(c, " ({})", st.count);
                        }
                        c
                    }
                    None => "–".to_string(),
                };
                let _ = write!(s, " {cell} |");
                if key == "ssa_per_m" {
                    let rel = g.stats.get(key).and_then(Stat::relative_spread);
                    let _ = write!(
                        s,
                        " {} |",
                        rel.map_or("–".to_string(), |r| format!("{:.2} %", 100.0 * r))
                    );
                }
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "\nSSA seed-to-seed spread (std/mean) below {} %:",
            percent_text(self.spread_target)
        );
        for (target, from) in self.spread_threshold_n() {
            let largest = self
                .groups
                .iter()
                .filter(|g| same_target(g.porosity_target, target))
                .map(|g| g.n)
                .max()
                .unwrap_or(0);
            let what = match from {
                Some(n) => format!("from N = {n} on (every N ≥ {n} here)"),
                None => format!("not reached up to N = {largest}"),
            };
            let _ = writeln!(s, "- porosity target {}: {what}", target_text(target));
        }
        if !self.excluded.is_empty() {
            let _ = writeln!(s, "\nLeft out, because a check failed ({}):", self.excluded.len());
            for (path, checks) in &self.excluded {
                let _ = writeln!(s, "- `{}`: {}", path.display(), checks.join(", "));
            }
        }
        s
    }
}

fn same_target(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a.to_bits() == b.to_bits(),
        (None, None) => true,
        _ => false,
    }
}

/// `mean ± std` with the std to two significant digits and the mean to the same decimal
/// place; `mean` alone (4 significant digits) without a std.
pub fn pm(mean: f64, std: Option<f64>) -> String {
    match std {
        Some(sd) if sd > 0.0 && sd.is_finite() => {
            // Decimal place of the std's second significant digit.
            let place = sd.log10().floor() as i32 - 1;
            let decimals = (-place).max(0) as usize;
            if place > 0 {
                let q = 10f64.powi(place);
                format!("{} ± {}", (mean / q).round() * q, (sd / q).round() * q)
            } else {
                format!("{mean:.decimals$} ± {sd:.decimals$}")
            }
        }
        Some(_) => format!("{} ± 0", fmt_sig(mean, 4)),
        None => fmt_sig(mean, 4),
    }
}

/// A fraction as a percentage for text: `0.02` → `2`, `0.015` → `1.5` (3 significant digits,
/// trailing zeros dropped).
pub fn percent_text(fraction: f64) -> String {
    let s = fmt_sig(100.0 * fraction, 3);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `x` to `sig` significant digits, without an exponent.
pub fn fmt_sig(x: f64, sig: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let place = x.abs().log10().floor() as i32 - (sig - 1);
    if place >= 0 {
        let q = 10f64.powi(place);
        format!("{}", (x / q).round() * q)
    } else {
        format!("{x:.prec$}", prec = (-place) as usize)
    }
}

/// `foamexport summarize`: read, group, write `PREFIX.csv`, `PREFIX.md`, `PREFIX_ssa_vs_n.svg`
/// (all or nothing). Returns the summary; left-out reports are also reported on stderr
/// unless `quiet`.
pub fn run(
    paths: &[PathBuf],
    prefix: &Path,
    spread_target: f64,
    quiet: bool,
) -> Result<Summary, SummarizeError> {
    if !(spread_target.is_finite() && spread_target > 0.0 && spread_target < 1.0) {
        return Err(SummarizeError::BadOption(format!(
            "--spread-target {spread_target}: must be a fraction in (0, 1), e.g. 0.02 for 2 %"
        )));
    }
    let prefix_text = prefix.to_string_lossy();
    if prefix.file_name().is_none() || prefix_text.is_empty() {
        return Err(SummarizeError::BadOption(format!(
            "output prefix '{prefix_text}' does not name a file"
        )));
    }
    let files = find_reports(paths)?;
    let runs = files.iter().map(|f| read_run(f)).collect::<Result<Vec<_>, _>>()?;
    let summary = summarize_runs(runs, paths, spread_target)?;
    let svg = chart::render(&summary).map_err(|e| SummarizeError::Chart(e.to_string()))?;
    let names = output_files(&prefix_text);
    let contents = [summary.to_csv(), summary.to_markdown(), svg];
    let mut set = OutputSet::new();
    for (name, text) in names.iter().zip(&contents) {
        set.push(PendingFile::from_bytes(Path::new(name), text.as_bytes())?);
    }
    set.commit()?;
    if !quiet {
        for (path, checks) in &summary.excluded {
            eprintln!(
                "foamexport: warning: {} left out: check(s) failed: {}",
                path.display(),
                checks.join(", ")
            );
        }
        let runs: usize = summary.groups.iter().map(|g| g.runs.len()).sum();
        eprintln!(
            "summarized {runs} runs in {} groups: {}",
            summary.groups.len(),
            names.join(", ")
        );
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_statistics() {
        let s = Stat::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.count, 4);
        assert_eq!(s.mean, 2.5);
        // Σ(x − 2.5)² = 5, / 3.
        assert!((s.std.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(Stat::of(&[7.0]).unwrap().std, None);
        assert_eq!(Stat::of(&[]), None);
        assert_eq!(Stat::of(&[2.0, 2.0]).unwrap().relative_spread(), Some(0.0));
    }

    #[test]
    fn plus_minus_formatting() {
        assert_eq!(pm(7620.458, Some(123.4)), "7620 ± 120");
        assert_eq!(pm(0.799_998_3, Some(3.1e-5)), "0.799998 ± 0.000031");
        assert_eq!(pm(9.1, Some(0.25)), "9.10 ± 0.25");
        assert_eq!(pm(9.1, None), "9.100");
        assert_eq!(pm(0.8, Some(0.0)), "0.8000 ± 0");
        assert_eq!(fmt_sig(63.806, 4), "63.81");
        assert_eq!(fmt_sig(12345.0, 3), "12300");
        assert_eq!(percent_text(0.02), "2");
        assert_eq!(percent_text(0.015), "1.5");
        assert_eq!(percent_text(0.07), "7");
    }

    fn report(n: u64, target: f64, seed: u64, ssa: f64, passed: bool) -> String {
        serde_json::json!({
            "tool": "foamexport", "n": n, "porosity": target - 1e-6, "ssa_per_m": ssa,
            "coordination_mean": 9.0, "force_ratio_max": null,
            "windows": {"equivalent_radius_mean_m": 6e-5},
            "generator_parameters": {"porosity": target},
            "provenance": {"seed": seed, "parameters": {"count": n.to_string(), "iv_factor": "5"}},
            "checks": [{"name": "txt-roundtrip", "passed": passed}],
            "timings": {"generate": 0.01, "total": 0.02}
        })
        .to_string()
    }

    fn write_reports(dir: &Path, reports: &[(&str, String)]) {
        for (name, text) in reports {
            let p = dir.join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
    }

    #[test]
    fn groups_means_and_exclusions() {
        let dir = tempfile::tempdir().unwrap();
        write_reports(
            dir.path(),
            &[
                ("a/x.report.json", report(40, 0.8, 1, 100.0, true)),
                ("a/y.report.json", report(40, 0.8, 2, 110.0, true)),
                ("b/x.report.json", report(20, 0.8, 3, 200.0, true)),
                ("b/f.report.json", report(20, 0.8, 4, 999.0, false)),
                ("c/x.report.json", report(20, 0.75, 5, 300.0, true)),
                (".snakemake/x.report.json", "garbage".into()),
                ("a/other.json", "garbage".into()),
            ],
        );
        let files = find_reports(&[dir.path().to_path_buf()]).unwrap();
        assert_eq!(files.len(), 5);
        let runs = files
            .iter()
            .map(|f| read_run(f))
            .collect::<Result<Vec<_>, _>>()
            .unwrap();
        let s = summarize_runs(runs, &[dir.path().to_path_buf()], 0.02).unwrap();
        let keys: Vec<(usize, Option<f64>, usize)> = s
            .groups
            .iter()
            .map(|g| (g.n, g.porosity_target, g.runs.len()))
            .collect();
        assert_eq!(
            keys,
            [(20, Some(0.75), 1), (20, Some(0.8), 1), (40, Some(0.8), 2)]
        );
        let ssa = s.groups[2].stats["ssa_per_m"];
        assert_eq!(ssa.mean, 105.0);
        assert!((ssa.std.unwrap() - 50f64.sqrt()).abs() < 1e-12);
        assert!(!s.groups[2].stats.contains_key("force_ratio_max"));
        assert_eq!(s.excluded.len(), 1);
        assert_eq!(s.timing_stages, ["generate", "total"]);
        let csv = s.to_csv();
        assert_eq!(csv.lines().count(), 4);
        assert!(csv.lines().nth(3).unwrap().starts_with("40,0.8,2,"));
        let md = s.to_markdown();
        assert!(md.contains("b/f.report.json"), "{md}");
        assert!(md.contains("| 40 | 0.8 | 2 |"), "{md}");
    }

    #[test]
    fn malformed_and_conflicting_reports_are_errors_naming_the_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.report.json");
        for (text, want) in [
            ("{ not json", "JSON error at line 1"),
            ("[]", "not a JSON object"),
            (r#"{"tool": "other"}"#, "'tool'"),
            (r#"{"tool": "foamexport", "n": 3}"#, "'porosity' is missing"),
            (
                r#"{"tool": "foamexport", "n": 3, "porosity": "0.8", "ssa_per_m": 1}"#,
                "'porosity' is not a finite number",
            ),
            (
                r#"{"tool": "foamexport", "n": 3, "porosity": 0.8, "ssa_per_m": 1}"#,
                "'timings'",
            ),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = read_run(&p).unwrap_err();
            let m = e.to_string();
            assert!(m.contains("bad.report.json") && m.contains(want), "{text}: {m}");
            assert_eq!(e.exit_code(), 2);
        }
        let a = dir.path().join("a.report.json");
        let b = dir.path().join("b.report.json");
        std::fs::write(&a, report(20, 0.8, 1, 1.0, true)).unwrap();
        std::fs::write(&b, report(20, 0.8, 1, 1.0, true)).unwrap();
        let runs = vec![read_run(&a).unwrap(), read_run(&b).unwrap()];
        let e = summarize_runs(runs, &[], 0.02).unwrap_err().to_string();
        assert!(
            e.contains("same sample twice") && e.contains("a.report.json"),
            "{e}"
        );
        let other_recipe =
            report(20, 0.8, 2, 1.0, true).replace("\"iv_factor\":\"5\"", "\"iv_factor\":\"4\"");
        std::fs::write(&b, other_recipe).unwrap();
        let runs = vec![read_run(&a).unwrap(), read_run(&b).unwrap()];
        let e = summarize_runs(runs, &[], 0.02).unwrap_err().to_string();
        assert!(e.contains("iv_factor"), "{e}");
    }

    #[test]
    fn spread_threshold_is_the_n_from_which_every_larger_n_meets_it() {
        let g = |n, mean, std| Group {
            n,
            porosity_target: Some(0.8),
            runs: vec![PathBuf::new(); 2],
            stats: [(
                "ssa_per_m".to_string(),
                Stat {
                    count: 2,
                    mean,
                    std: Some(std),
                },
            )]
            .into(),
        };
        let mut s = Summary {
            inputs: vec![],
            groups: vec![
                g(50, 100.0, 5.0),
                g(100, 100.0, 1.0),
                g(200, 100.0, 3.0),
                g(400, 100.0, 1.5),
            ],
            timing_stages: vec![],
            excluded: vec![],
            spread_target: 0.02,
        };
        assert_eq!(s.spread_threshold_n(), [(Some(0.8), Some(400))]);
        s.groups[2] = g(200, 100.0, 1.0);
        assert_eq!(s.spread_threshold_n(), [(Some(0.8), Some(100))]);
        s.groups[3] = g(400, 100.0, 2.5);
        assert_eq!(s.spread_threshold_n(), [(Some(0.8), None)]);
    }
}
