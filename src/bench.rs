//! `foamexport bench`: whole-process wall times and peak memory of the main job, the figures
//! the speed targets are stated in (the job as a user runs it: start-up, generation, measures,
//! export, checks, writing files).
//!
//! Each case runs this same binary as a child process, `runs` times after one warm-up, and
//! reports the minimum, median and maximum wall time (seconds) and the peak resident memory
//! (MiB) of the child. YADE's times from the same recipe on this kind of machine (NOTES.md §3)
//! are printed beside them as reference points, labelled as such: they were not measured in
//! this run.

use serde::Serialize;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// YADE 2023.02a whole-run times for the paper's recipe (NOTES.md §3), seconds, by N.
const YADE_REFERENCE_S: &[(usize, f64)] = &[(100, 14.0), (400, 19.0), (1000, 51.0), (4000, 315.0)];

/// One benchmark case's figures.
#[derive(Debug, Serialize)]
pub struct BenchRow {
    /// Bubble count.
    pub n: usize,
    /// Extra arguments passed to the job.
    pub args: Vec<String>,
    /// Counted runs.
    pub runs: usize,
    /// Wall time, seconds: minimum, median, maximum.
    pub wall_s: [f64; 3],
    /// Peak resident memory of the child, MiB (largest over the runs).
    pub peak_mib: f64,
    /// YADE's whole-run time for this N, seconds, if measured (reference, not this run).
    pub yade_reference_s: Option<f64>,
    /// Exit code of the last run (0 = success).
    pub exit_code: i32,
}

/// Run the benchmark: `counts` bubble counts, `runs` counted runs each, extra job arguments.
pub fn run(counts: &[usize], runs: usize, extra: &[String], json: Option<&PathBuf>) -> anyhow::Result<i32> {
    let exe = std::env::current_exe()?;
    let dir = tempfile::tempdir()?;
    let mut rows = Vec::new();
    eprintln!(
        "whole-process wall time of `foamexport -n N {}` ({} runs after 1 warm-up)",
        extra.join(" "),
        runs
    );
    eprintln!(
        "{:>8} {:>10} {:>10} {:>10} {:>10} {:>14}",
        "N", "min s", "median s", "max s", "peak MiB", "YADE s (ref)"
    );
    for &n in counts {
        let mut walls = Vec::new();
        let mut peak = 0.0f64;
        let mut exit_code = 0;
        for k in 0..=runs {
            let prefix = dir.path().join(format!("bench_{n}"));
            let mut cmd = Command::new(&exe);
            cmd.arg("-n")
                .arg(n.to_string())
                .arg("-q")
                .arg("-o")
                .arg(&prefix)
                .args(extra);
            let t0 = Instant::now();
            let (code, maxrss_kib) = spawn_and_measure(&mut cmd)?;
            let wall = t0.elapsed().as_secs_f64();
            exit_code = code;
            if k > 0 {
                walls.push(wall);
                peak = peak.max(maxrss_kib / 1024.0);
            }
        }
        walls.sort_by(f64::total_cmp);
        let row = BenchRow {
            n,
            args: extra.to_vec(),
            runs,
            wall_s: [walls[0], walls[walls.len() / 2], walls[walls.len() - 1]],
            peak_mib: peak,
            yade_reference_s: YADE_REFERENCE_S.iter().find(|(m, _)| *m == n).map(|(_, t)| *t),
            exit_code,
        };
        eprintln!(
            "{:>8} {:>10.4} {:>10.4} {:>10.4} {:>10.1} {:>14}{}",
            row.n,
            row.wall_s[0],
            row.wall_s[1],
            row.wall_s[2],
            row.peak_mib,
            row.yade_reference_s
                .map(|t| format!("{t:.0}"))
                .unwrap_or_else(|| "-".into()),
            if exit_code != 0 {
                format!("  (exit {exit_code})")
            } else {
                String::new()
            }
        );
        rows.push(row);
    }
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(&rows)? + "\n")?;
    }
    Ok(if rows.iter().all(|r| r.exit_code == 0) {
        0
    } else {
        1
    })
}

/// Spawn `cmd`, wait for it with `wait4` to get its own peak RSS (KiB), return (exit, rss).
#[cfg(unix)]
fn spawn_and_measure(cmd: &mut Command) -> anyhow::Result<(i32, f64)> {
    let child = cmd.stdout(std::process::Stdio::null()).spawn()?;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain data, zero-initialised; wait4 fills it for our own child `pid`,
    // which has not been waited for (the `Child` handle is leaked below, never waited).
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    std::mem::forget(child);
    if r < 0 {
        return Err(std::io::Error::last_os_error().into());
    }
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128
    };
    Ok((code, usage.ru_maxrss as f64))
}

#[cfg(not(unix))]
fn spawn_and_measure(cmd: &mut Command) -> anyhow::Result<(i32, f64)> {
    let status = cmd.status()?;
    Ok((status.code().unwrap_or(1), 0.0))
}
