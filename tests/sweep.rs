//! End-to-end tests of `foamexport sweep` and `foamexport summarize` (issue 9): the plan is
//! deterministic and its seeds depend on the job's parameters only; bad input is refused
//! with exit 2 and nothing written; every job is a plain command; the summary's means and
//! standard deviations are those of the reports; and Snakemake runs the plan, does nothing on
//! a rerun and redoes only a deleted job. With `CI=true` a missing `snakemake` is a failure;
//! otherwise that test is skipped with a line (scripts/setup.sh installs it).

mod common;
use common::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

/// The 2 × 2 × 2 sweep of the issue: small N so that every job takes milliseconds.
const SMALL: [&str; 8] = [
    "--count",
    "20,40",
    "--porosity",
    "0.75,0.80",
    "--seeds",
    "1..2",
    "--format",
    "txt",
];

fn plan_in(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep"];
    args.extend(SMALL);
    args.extend(["-o", "sweep", "-q"]);
    args.extend(extra);
    run_in(dir, &args)
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn jobs(plan: &Value) -> &Vec<Value> {
    plan["jobs"].as_array().unwrap()
}

/// Run every job of the plan in `dir` as the plain command it is.
fn run_jobs_directly(dir: &Path) {
    let plan = read_json(&dir.join("plan.json"));
    for job in jobs(&plan) {
        std::fs::create_dir_all(dir.join(job["dir"].as_str().unwrap())).unwrap();
        let args: Vec<&str> = job["args"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        let o = run_in(dir, &args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn plan_is_deterministic_and_seeds_depend_only_on_the_parameters() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for d in [&a, &b] {
        let o = plan_in(d.path(), &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in ["plan.json", "plan.tsv", "Snakefile", "slurm-array.sh"] {
        let x = std::fs::read(a.path().join("sweep").join(f)).unwrap();
        let y = std::fs::read(b.path().join("sweep").join(f)).unwrap();
        assert_eq!(x, y, "{f} differs between two plans of the same sweep");
    }
    let dir = a.path().join("sweep");
    // The shipped workflow files are what the sweep directory gets.
    assert_eq!(
        std::fs::read(dir.join("Snakefile")).unwrap(),
        std::fs::read(root().join("workflows/Snakefile")).unwrap()
    );
    assert_eq!(
        std::fs::read(dir.join("slurm-array.sh")).unwrap(),
        std::fs::read(root().join("workflows/slurm-array.sh")).unwrap()
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(dir.join("slurm-array.sh"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o111, 0o111, "slurm-array.sh is not executable");
    }
    // Nothing ran: only the four plan files.
    assert_eq!(
        files_in(&dir),
        ["Snakefile", "plan.json", "plan.tsv", "slurm-array.sh"]
    );

    let plan = read_json(&dir.join("plan.json"));
    assert_eq!(plan["format"], "foamexport-sweep-plan");
    assert_eq!(plan["foamexport"], "foamexport");
    let jobs = jobs(&plan);
    assert_eq!(jobs.len(), 8);
    let mut seeds = std::collections::BTreeSet::new();
    for job in jobs {
        let (n, p, r) = (
            job["n"].as_u64().unwrap() as usize,
            job["porosity"].as_f64().unwrap(),
            job["replicate"].as_u64().unwrap(),
        );
        let seed = job["seed"].as_u64().unwrap();
        assert_eq!(seed, foamexport::sweep::derive_seed(n, p, r));
        assert!(seed < 1 << 53, "seed {seed} does not fit a double");
        assert!(seeds.insert(seed), "seed {seed} used twice");
        let id = foamexport::sweep::job_id(n, p, r);
        assert_eq!(job["id"], id.as_str());
        assert_eq!(job["report"], format!("runs/{id}/foam.report.json").as_str());
        let args: Vec<&str> = job["args"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_str().unwrap())
            .collect();
        let seed_text = seed.to_string();
        let n_text = n.to_string();
        let p_text = p.to_string();
        let prefix = format!("runs/{id}/foam");
        let want = [
            "-n",
            n_text.as_str(),
            "--porosity",
            p_text.as_str(),
            "--seed",
            seed_text.as_str(),
            "--format",
            "txt",
            "-o",
            prefix.as_str(),
        ];
        assert_eq!(args, want);
    }
    assert_eq!(jobs[7]["id"], "n40_p0.80_s2");

    // plan.tsv: a header and one line per job, the job index first (the Slurm task id).
    let tsv = std::fs::read_to_string(dir.join("plan.tsv")).unwrap();
    let lines: Vec<&str> = tsv.lines().collect();
    assert_eq!(lines.len(), 9);
    for (k, line) in lines[1..].iter().enumerate() {
        let fields: Vec<&str> = line.split('\t').collect();
        assert_eq!(fields.len(), 10, "{line}");
        assert_eq!(fields[0], (k + 1).to_string());
        assert_eq!(fields[1], jobs[k]["id"].as_str().unwrap());
        assert_eq!(fields[5], jobs[k]["seed"].to_string());
    }

    // A seed depends on (N, porosity, replicate) only: a smaller plan written in another
    // order and spelling has the same jobs, byte for byte.
    let c = tempfile::tempdir().unwrap();
    let o = run_in(
        c.path(),
        &[
            "sweep",
            "--count",
            "40",
            "--porosity",
            "0.8",
            "--seeds",
            "2,1",
            "-o",
            "part",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let part = read_json(&c.path().join("part/plan.json"));
    let part_jobs = self::jobs(&part);
    assert_eq!(part_jobs.len(), 2);
    assert_eq!(part_jobs[0], jobs[6]);
    assert_eq!(part_jobs[1], jobs[7]);
}

#[test]
fn bad_sweeps_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 13] = [
        (&["--count", "20", "--seeds", "5..1"], "--seeds"),
        (&["--count", "20", "--seeds", ""], "--seeds"),
        (&["--count", "20", "--seeds", "a..b"], "--seeds"),
        (&["--count", "20", "--seeds", "1..2,2"], "twice"),
        (&["--count", "20", "--porosity", "1.2"], "(0, 1)"),
        (&["--count", "20", "--porosity", "0"], "(0, 1)"),
        (&["--count", "20", "--porosity", "abc"], "abc"),
        (&["--count", "x"], "x"),
        (&["--count", "0"], "--count"),
        (&["--count", "20,20"], "twice"),
        (&["--count", "20", "--format", "nope"], "unknown format"),
        (&["--count", "20", "--", "--seed", "3"], "--seed"),
        (&["--count", "20", "--", "--no-such-flag"], "no-such-flag"),
    ];
    for (args, want) in cases {
        let mut all = vec!["sweep", "-o", "out"];
        all.extend(args);
        let o = run_in(dir.path(), &all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        assert!(!dir.path().join("out").exists(), "{args:?} left output behind");
    }
    // A directory holding runs of another plan is refused, and left as it was.
    let stale = dir.path().join("out/runs/n99_p0.80_s1");
    std::fs::create_dir_all(&stale).unwrap();
    let o = run_in(dir.path(), &["sweep", "--count", "20", "-o", "out"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("n99_p0.80_s1"), "{}", stderr(&o));
    assert_eq!(files_in(&dir.path().join("out")), ["runs"]);
}

/// The statistics of one metric over some reports, as the summary defines them.
fn mean_std(values: &[f64]) -> (f64, f64) {
    let k = values.len() as f64;
    let mean = values.iter().sum::<f64>() / k;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1.0);
    (mean, var.sqrt())
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .map(|h| h.to_string())
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect()
}

/// The summary of `dir/runs` against a recomputation from the report files themselves.
fn assert_summary_matches_reports(dir: &Path, prefix: &str) {
    let plan = read_json(&dir.join("plan.json"));
    let csv = csv_rows(&dir.join(format!("{prefix}.csv")));
    assert_eq!(csv.len(), 4, "one row per (N, porosity)");
    let metrics: [(&str, &[&str]); 6] = [
        ("porosity", &["porosity"]),
        ("ssa_per_m", &["ssa_per_m"]),
        ("ssa_overlap_ratio", &["ssa_overlap_ratio"]),
        ("coordination_mean", &["coordination_mean"]),
        ("window_radius_mean_m", &["windows", "equivalent_radius_mean_m"]),
        ("force_ratio_max", &["force_ratio_max"]),
    ];
    let mut expected_order = Vec::new();
    for (n, p) in [(20, 0.75), (20, 0.8), (40, 0.75), (40, 0.8)] {
        expected_order.push((n.to_string(), p.to_string()));
        let reports: Vec<Value> = jobs(&plan)
            .iter()
            .filter(|j| j["n"] == n && j["porosity"].as_f64() == Some(p))
            .map(|j| read_json(&dir.join(j["report"].as_str().unwrap())))
            .collect();
        assert_eq!(reports.len(), 2);
        let row = csv
            .iter()
            .find(|r| r["n"] == n.to_string() && r["porosity_target"] == p.to_string())
            .unwrap_or_else(|| panic!("no row for N = {n}, porosity {p}"));
        assert_eq!(row["runs"], "2");
        let check = |key: &str, values: Vec<f64>| {
            let (mean, std) = mean_std(&values);
            let got_mean: f64 = row[&format!("{key}_mean")].parse().unwrap();
            let got_std: f64 = row[&format!("{key}_std")].parse().unwrap();
            assert!(
                close(got_mean, mean),
                "{key} N={n} p={p}: mean {got_mean} vs {mean}"
            );
            assert!(close(got_std, std), "{key} N={n} p={p}: std {got_std} vs {std}");
            assert_eq!(row[&format!("{key}_count")], "2");
        };
        for (key, path) in metrics {
            let values = reports
                .iter()
                .map(|r| path.iter().fold(r, |v, k| &v[k]).as_f64().unwrap())
                .collect();
            check(key, values);
        }
        for stage in ["generate", "measure", "total"] {
            let values = reports
                .iter()
                .map(|r| r["timings"][stage].as_f64().unwrap())
                .collect();
            check(&format!("time_{stage}_s"), values);
        }
        let ssa: Vec<f64> = reports.iter().map(|r| r["ssa_per_m"].as_f64().unwrap()).collect();
        let (m, s) = mean_std(&ssa);
        let rel: f64 = row["ssa_per_m_rel_std"].parse().unwrap();
        assert!(close(rel, s / m), "relative spread {rel} vs {}", s / m);
    }
    let order: Vec<(String, String)> = csv
        .iter()
        .map(|r| (r["n"].clone(), r["porosity_target"].clone()))
        .collect();
    assert_eq!(order, expected_order, "rows sorted by N, then porosity");

    let md = std::fs::read_to_string(dir.join(format!("{prefix}.md"))).unwrap();
    for (n, p) in [(20, "0.75"), (20, "0.8"), (40, "0.75"), (40, "0.8")] {
        assert!(md.contains(&format!("\n| {n} | {p} | 2 |")), "{md}");
    }
    assert!(md.contains("SSA (m⁻¹)") && md.contains("±"), "{md}");

    let svg = std::fs::read_to_string(dir.join(format!("{prefix}_ssa_vs_n.svg"))).unwrap();
    assert!(svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for t in [
        foamexport::summarize::chart::SSA_TITLE,
        foamexport::summarize::chart::SPREAD_TITLE,
        "porosity target 0.75",
        "porosity target 0.8",
    ] {
        assert!(svg.contains(t), "{t:?} missing from the chart");
    }
    // One point per group in each panel (the legend draws no circles).
    assert_eq!(svg.matches("<circle").count(), 8);
}

#[test]
fn plain_jobs_then_summarize_gives_the_reports_statistics() {
    let tmp = tempfile::tempdir().unwrap();
    let o = plan_in(tmp.path(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tmp.path().join("sweep");
    run_jobs_directly(&dir);

    let o = run_in(&dir, &["summarize", "runs", "-o", "summary"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_summary_matches_reports(&dir, "summary");

    // Deterministic: the same reports give the same bytes.
    let o = run_in(&dir, &["summarize", "runs", "-o", "again", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for ext in [".csv", ".md", "_ssa_vs_n.svg"] {
        assert_eq!(
            std::fs::read(dir.join(format!("summary{ext}"))).unwrap(),
            std::fs::read(dir.join(format!("again{ext}"))).unwrap(),
            "summary{ext} is not reproducible"
        );
    }

    // A report whose check failed is left out and listed, not averaged in.
    let plan = read_json(&dir.join("plan.json"));
    let first = dir.join(jobs(&plan)[0]["report"].as_str().unwrap());
    let mut failed = read_json(&first);
    failed["checks"][0]["passed"] = Value::Bool(false);
    failed["ssa_per_m"] = Value::from(1e9);
    std::fs::create_dir_all(dir.join("runs/failed")).unwrap();
    std::fs::write(dir.join("runs/failed/foam.report.json"), failed.to_string()).unwrap();
    let o = run_in(&dir, &["summarize", "runs", "-o", "with_failed"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("runs/failed/foam.report.json"),
        "{}",
        stderr(&o)
    );
    assert_summary_matches_reports(&dir, "with_failed");
    let md = std::fs::read_to_string(dir.join("with_failed.md")).unwrap();
    assert!(
        md.contains("Left out") && md.contains("runs/failed/foam.report.json"),
        "{md}"
    );

    // An unreadable report is an error naming it; nothing is written.
    std::fs::write(
        dir.join("runs/failed/foam.report.json"),
        "{\"tool\": \"foamexport\", \"n\": ",
    )
    .unwrap();
    let o = run_in(&dir, &["summarize", "runs", "-o", "broken"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("runs/failed/foam.report.json"),
        "{}",
        stderr(&o)
    );
    assert!(!files_in(&dir).iter().any(|f| f.starts_with("broken")));

    // The same sample twice (a copied run folder) would shrink the spread: refused.
    std::fs::remove_dir_all(dir.join("runs/failed")).unwrap();
    std::fs::create_dir_all(dir.join("runs/copy")).unwrap();
    std::fs::copy(&first, dir.join("runs/copy/foam.report.json")).unwrap();
    let o = run_in(&dir, &["summarize", "runs", "-o", "copied"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("same sample twice"), "{}", stderr(&o));

    // Nothing to summarize.
    let empty = tempfile::tempdir().unwrap();
    let o = run_in(empty.path(), &["summarize", "."]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no *.report.json"), "{}", stderr(&o));
}

fn snakemake_available() -> bool {
    let ok = Command::new("snakemake")
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return true;
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("snakemake is not installed (scripts/setup.sh installs it) and CI=true");
    }
    println!("skipped: snakemake not installed (run scripts/setup.sh)");
    false
}

/// Run snakemake in `dir` with the test binary's folder first on PATH; stdout + stderr.
fn snakemake(dir: &Path, args: &[&str]) -> String {
    let bin_dir = PathBuf::from(env!("CARGO_BIN_EXE_foamexport"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = std::env::join_paths(std::iter::once(bin_dir).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let o = Command::new("snakemake")
        .current_dir(dir)
        .env("PATH", path)
        .args(args)
        .output()
        .expect("spawn snakemake");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert!(o.status.success(), "snakemake {args:?} failed:\n{text}");
    text
}

/// The `count` of `rule` in snakemake's "Job stats" table (0 when absent).
fn jobs_run(log: &str, rule: &str) -> usize {
    log.lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(rule)).then(|| w.next()?.parse().ok()).flatten()
        })
        .next()
        .unwrap_or(0)
}

fn mtimes(dir: &Path, plan: &Value) -> BTreeMap<String, SystemTime> {
    jobs(plan)
        .iter()
        .map(|j| {
            let r = j["report"].as_str().unwrap().to_string();
            let t = std::fs::metadata(dir.join(&r)).unwrap().modified().unwrap();
            (r, t)
        })
        .collect()
}

/// A report without its wall times (top level and the generator's), the only part that
/// differs between two runs of the same job.
fn without_timings(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timings");
    if let Some(g) = v.get_mut("generator").and_then(Value::as_object_mut) {
        g.remove("timings");
    }
    v
}

#[test]
fn snakemake_runs_the_plan_resumes_and_redoes_only_a_deleted_job() {
    if !snakemake_available() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let o = plan_in(
        tmp.path(),
        &["--foamexport-bin", env!("CARGO_BIN_EXE_foamexport")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tmp.path().join("sweep");
    let plan = read_json(&dir.join("plan.json"));

    // 1. The whole sweep, with the Snakefile the sweep wrote into its directory.
    let log = snakemake(&dir, &["-j", "2"]);
    assert_eq!(jobs_run(&log, "rev"), 8, "{log}");
    assert_eq!(jobs_run(&log, "summarize"), 1, "{log}");
    assert_summary_matches_reports(&dir, "summary");
    let before = mtimes(&dir, &plan);

    // 2. A rerun, with the shipped Snakefile on the same directory, does nothing.
    let snakefile = root().join("workflows/Snakefile");
    let dir_text = dir.to_str().unwrap();
    let log = snakemake(
        tmp.path(),
        &[
            "-s",
            snakefile.to_str().unwrap(),
            "--directory",
            dir_text,
            "-j",
            "2",
        ],
    );
    assert!(log.contains("Nothing to be done"), "{log}");
    assert_eq!(mtimes(&dir, &plan), before);

    // 3. Deleting one job's report reruns that job only (and the summary after it).
    let victim = jobs(&plan)[5]["report"].as_str().unwrap().to_string();
    let old = without_timings(read_json(&dir.join(&victim)));
    let scene = victim.replace(".report.json", ".txt");
    let old_scene = std::fs::read(dir.join(&scene)).unwrap();
    std::fs::remove_file(dir.join(&victim)).unwrap();
    let log = snakemake(&dir, &["-j", "2"]);
    assert_eq!(jobs_run(&log, "rev"), 1, "{log}");
    assert_eq!(jobs_run(&log, "summarize"), 1, "{log}");
    let after = mtimes(&dir, &plan);
    for (report, t) in &before {
        if *report == victim {
            assert!(after[report] > *t, "{report} was not redone");
        } else {
            assert_eq!(after[report], *t, "{report} was redone");
        }
    }
    // The same job makes the same sample again.
    assert_eq!(without_timings(read_json(&dir.join(&victim))), old);
    assert_eq!(std::fs::read(dir.join(&scene)).unwrap(), old_scene);
    assert_summary_matches_reports(&dir, "summary");
}
