//! The speed-against-accuracy study behind `docs/accuracy.md` (issue 8):
//!
//! ```sh
//! cargo run --release --example study -- --out docs/figures            # the full study (3–8 min on 2 shared cores)
//! cargo run --release --example study -- --out /tmp/fig --quick        # small sizes, a smoke test (~5 s)
//! cargo run --release --example study -- --out docs/figures --only contact,stl
//! ```
//!
//! Each section measures one trade-off and writes `NAME.svg` (plotters) and `NAME.csv` (the
//! numbers behind it) into `--out`:
//!
//! | section | file | what |
//! |---|---|---|
//! | `contact` | `contact_law` | closed form vs Newton–Raphson at several tolerances: time per evaluation vs force error against a double-double reference |
//! | `estimators` | `estimators` | porosity and SSA: exact power cells vs pairwise lens vs Monte Carlo: time vs error |
//! | `equilibrium` | `equilibrium` | final relaxation tolerance 1e-1 … 1e-7: residual, time, SSA, coordination |
//! | `stl` | `stl` | exact-B-rep tessellation (tolerances) and manifold engine (segments): triangles, volume/area error, time |
//! | `scaling` | `scaling` | generation and each exporter vs N, log–log, with YADE's times (NOTES.md §3) as reference points |
//! | `stats` | `rev_statistics`, `rev_preview.svg` | `--plots`' four histograms and `--preview`'s slices of the N = 400 REV |
//!
//! Seeds are fixed, so everything but the times is reproducible to the bit. Times are wall
//! clock on whatever machine runs it (the committed figures: 2 shared cores, so noisy);
//! ratios measured in the same run are the robust figures. Every file is written to a
//! temporary file and renamed into place.

#[path = "study/chart.rs"]
mod chart;
#[path = "study/dd.rs"]
mod dd;

use anyhow::{anyhow, bail, Context, Result};
use chart::{Axis, Marker, Panel, Series, PALETTE};
use clap::Parser;
use foamexport::cli::Cli;
use foamexport::contact::{self, ContactSolver};
use foamexport::generator::compression::{self, CompressionOptions, CompressionReport};
use foamexport::generator::minimise::System;
use foamexport::generator::{distribution, order, placement, GenerateError, GeneratorParams};
use foamexport::registry::{Registry, Resolved};
use foamexport::report::Report;
use foamexport_api::{ExportOptions, OutputSet, PendingFile, PeriodicBox, Provenance, Scene, Sphere};
use plotters::backend::SVGBackend;
use plotters::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command line of the study.
#[derive(Debug, Parser)]
#[command(
    name = "study",
    about = "Speed against accuracy: the figures of docs/accuracy.md"
)]
struct Opts {
    /// Directory for the SVG and CSV files (created if missing).
    #[arg(long, default_value = "docs/figures")]
    out: PathBuf,
    /// Small sizes and few repeats: a smoke test, not figures to publish.
    #[arg(long)]
    quick: bool,
    /// Largest N of the scaling section (default 4 000; 100 000 takes 10–30 min to generate
    /// on 2 cores and needs tens of GB of temporary STL).
    #[arg(long, default_value_t = 4000)]
    max_n: usize,
    /// Exporters timed in the scaling section.
    #[arg(long, value_delimiter = ',', default_values_t = ["txt".to_string(), "stl".into(), "step".into(), "geo".into()])]
    formats: Vec<String>,
    /// Sections to run (default all): contact, estimators, equilibrium, stl, scaling, stats.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

const SECTIONS: [&str; 6] = ["contact", "estimators", "equilibrium", "stl", "scaling", "stats"];

fn main() {
    let opts = Opts::parse();
    if let Err(e) = run(&opts) {
        eprintln!("study: error: {e:#}");
        std::process::exit(1);
    }
}

fn run(o: &Opts) -> Result<()> {
    for s in &o.only {
        if !SECTIONS.contains(&s.as_str()) {
            bail!("unknown section '{s}' (known: {})", SECTIONS.join(", "));
        }
    }
    let want = |s: &str| o.only.is_empty() || o.only.iter().any(|x| x == s);
    std::fs::create_dir_all(&o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let t_all = Instant::now();
    let mut log = vec![
        format!(
            "command: cargo run --release --example study -- {}",
            std::env::args().skip(1).collect::<Vec<_>>().join(" ")
        ),
        format!("rayon threads: {}", rayon::current_num_threads()),
        format!(
            "load average at start (other jobs share the machine): {}",
            load_average()
        ),
        format!(
            "started (unix time): {}",
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0)
        ),
    ];
    let rev_n = if o.quick { 60 } else { 400 };
    let needs_rev = ["estimators", "stl", "stats"].iter().any(|s| want(s));
    let rev = if needs_rev {
        let t = Instant::now();
        let r = rev(rev_n, 1)?;
        eprintln!("REV N = {rev_n} seed 1: {:.2} s", t.elapsed().as_secs_f64());
        Some(r)
    } else {
        None
    };
    let mut timed = |name: &str, f: &mut dyn FnMut() -> Result<()>| -> Result<()> {
        if !want(name) {
            return Ok(());
        }
        eprintln!("== {name}");
        let t = Instant::now();
        f().with_context(|| format!("section {name}"))?;
        let s = t.elapsed().as_secs_f64();
        eprintln!("== {name}: {s:.1} s");
        log.push(format!("section {name}: {s:.1} s"));
        Ok(())
    };
    timed("contact", &mut || contact_study(o))?;
    if let Some((scene, report)) = &rev {
        timed("estimators", &mut || estimators_study(o, scene))?;
        timed("stl", &mut || stl_study(o, scene))?;
        timed("stats", &mut || stats_study(o, scene, report))?;
    }
    timed("equilibrium", &mut || equilibrium_study(o))?;
    timed("scaling", &mut || scaling_study(o))?;
    log.push(format!("load average at the end: {}", load_average()));
    log.push(format!("total: {:.1} s", t_all.elapsed().as_secs_f64()));
    if o.only.is_empty() {
        write_file(&o.out, "study_run.txt", (log.join("\n") + "\n").as_bytes())?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Shared helpers

/// The 1, 5 and 15 min load averages (`/proc/loadavg`), to say how shared the machine was.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".into())
}

/// Write `out/name` through a temporary file in the same directory.
fn write_file(out: &Path, name: &str, bytes: &[u8]) -> Result<()> {
    let path = out.join(name);
    PendingFile::from_bytes(&path, bytes)?.commit()?;
    eprintln!("   wrote {}", path.display());
    Ok(())
}

/// An SVG of `rows × cols` panels of `cell` pixels each, drawn by `f`.
fn svg_grid(
    cell: (u32, u32),
    rows: usize,
    cols: usize,
    f: impl FnOnce(&[chart::Area<'_>]) -> Result<()>,
) -> Result<String> {
    let mut svg = String::new();
    {
        let size = (cell.0 * cols as u32, cell.1 * rows as u32);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((rows, cols));
        f(&areas)?;
        root.present()?;
    }
    Ok(svg)
}

/// `n` values log-spaced over [a, b].
fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![a];
    }
    (0..n)
        .map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// The smallest wall time (s) of `runs` calls of `f`, and the last result.
fn best_of<T>(runs: usize, mut f: impl FnMut() -> Result<T>) -> Result<(f64, T)> {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let v = f()?;
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(v);
    }
    Ok((best, last.ok_or_else(|| anyhow!("no run"))?))
}

/// The run arguments of `foamexport ARGS` (the CLI's defaults for the rest).
fn run_args(args: &[&str]) -> Result<foamexport::cli::RunArgs> {
    let mut v = vec!["foamexport"];
    v.extend_from_slice(args);
    Ok(Cli::try_parse_from(v)?.run)
}

/// The paper-default REV with `n` bubbles, made as `foamexport -n N --seed SEED` makes it,
/// with the report the `--plots` figure is drawn from.
fn rev(n: usize, seed: u64) -> Result<(Scene, Report)> {
    let (ns, ss) = (n.to_string(), seed.to_string());
    let args = run_args(&["-n", &ns, "--seed", &ss, "-q"])?;
    let mut report = Report::new();
    let scene = foamexport::generate::from_args(&args, &mut report)?;
    foamexport::measures::add_to_report(&scene, &args, &mut report)?;
    Ok((scene, report))
}

/// `labels` for the points `pts` (log–log), blank for a point within 12 % in x and a factor
/// 2 in y of the last labelled one, so that coinciding points do not print on top of each
/// other.
fn thin_labels(pts: &[(f64, f64)], labels: Vec<String>) -> Vec<String> {
    let mut last: Option<(f64, f64)> = None;
    pts.iter()
        .zip(labels)
        .map(|(&p, l)| {
            let close =
                last.is_some_and(|q| (p.0 / q.0).ln().abs() < 0.12 && (p.1 / q.1).ln().abs() < 2f64.ln());
            if close {
                String::new()
            } else {
                last = Some(p);
                l
            }
        })
        .collect()
}

fn sig(x: f64) -> String {
    format!("{x:.6e}")
}

// ---------------------------------------------------------------------------------------
// a. Contact law

/// Wall seconds per call of `f` over `ts`, the best of 3 trials of at least `min_s` each.
fn time_per_call(ts: &[f64], min_s: f64, f: impl Fn(f64) -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        let mut reps = 0usize;
        let mut acc = 0.0;
        while reps == 0 || t0.elapsed().as_secs_f64() < min_s {
            for &t in ts {
                acc += f(black_box(t));
            }
            reps += 1;
        }
        black_box(acc);
        best = best.min(t0.elapsed().as_secs_f64() / (reps * ts.len()) as f64);
    }
    best
}

fn contact_study(o: &Opts) -> Result<()> {
    dd::self_check().map_err(|e| anyhow!(e))?;
    let m = if o.quick { 256 } else { 4096 };
    let min_s = if o.quick { 0.01 } else { 0.25 };
    // δ/R̄ log-spaced over the range a packing under the paper's force cap F/(2πσR̄) < 0.1
    // uses (δ/R̄ ≤ 0.3689), and over the law's whole domain (up to 0.999 · 4/e).
    let cap = contact::overlap_ratio_at_force_ratio(0.1)?;
    let ranges: [(&str, f64); 2] = [("cap0.1", cap), ("domain", 0.999 * 4.0 / std::f64::consts::E)];
    let mut tols = vec![1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14];
    if o.quick {
        tols = vec![1e-2, 1e-6, 1e-12];
    }
    let mut csv = String::from(
        "method,range,rel_tol,ns_per_eval,max_rel_force_error,rms_rel_force_error,max_identity_residual_f64,mean_iterations,max_iterations,failures,points,max_reference_residual\n",
    );
    // (range, method label, tol, ns, max err)
    let mut rows: Vec<(String, String, f64, f64, f64)> = Vec::new();
    for (range, hi) in ranges {
        let ts: Vec<f64> = logspace(1e-4, hi, m).into_iter().map(|dr| dr / 4.0).collect();
        // Reference: double-double Newton from the closed form; its residual |h(L)| is kept.
        let mut reference = Vec::with_capacity(ts.len());
        let mut ref_resid = 0.0f64;
        for &t in &ts {
            let l0 = ContactSolver::ClosedForm.log_factor(t)?;
            let (l, r) = dd::log_factor(t, l0);
            ref_resid = ref_resid.max(r);
            reference.push(l);
        }
        if ref_resid > 1e-27 {
            bail!("double-double reference residual {ref_resid:e} too large");
        }
        let mut methods: Vec<(String, ContactSolver, f64)> =
            vec![("closed form".into(), ContactSolver::ClosedForm, f64::NAN)];
        for &tol in &tols {
            methods.push((
                "Newton-Raphson".into(),
                ContactSolver::Newton {
                    rel_tol: tol,
                    max_iter: 200,
                },
                tol,
            ));
        }
        for (name, solver, tol) in methods {
            let (mut max_e, mut sum2, mut max_id) = (0.0f64, 0.0f64, 0.0f64);
            let (mut it_sum, mut it_max, mut failures) = (0usize, 0usize, 0usize);
            for (&t, lref) in ts.iter().zip(&reference) {
                let l = match solver.log_factor(t) {
                    Ok(l) => l,
                    Err(_) => {
                        failures += 1;
                        continue;
                    }
                };
                // F ∝ 1/L: relative force error (L_ref − L)/L, in double-double.
                let e = ((*lref - dd::Dd::from(l)) / dd::Dd::from(l)).to_f64().abs();
                max_e = max_e.max(e);
                sum2 += e * e;
                // The law's identity t = L·e^{−L} evaluated in f64 (what a check without
                // extra precision can see).
                max_id = max_id.max((l * (-l).exp() / t - 1.0).abs());
                if let ContactSolver::Newton { rel_tol, max_iter } = solver {
                    if let Ok(s) = contact::solve_newton(t, None, rel_tol, max_iter) {
                        it_sum += s.iterations;
                        it_max = it_max.max(s.iterations);
                    }
                }
            }
            let ok = ts.len() - failures;
            let rms = (sum2 / ok.max(1) as f64).sqrt();
            let ns = 1e9 * time_per_call(&ts, min_s, |t| solver.log_factor(t).unwrap_or(f64::NAN));
            let mean_it = if matches!(solver, ContactSolver::Newton { .. }) {
                it_sum as f64 / ok.max(1) as f64
            } else {
                0.0
            };
            csv.push_str(&format!(
                "{name},{range},{},{ns:.3},{},{},{},{mean_it:.3},{it_max},{failures},{},{}\n",
                if tol.is_nan() {
                    String::new()
                } else {
                    format!("{tol:e}")
                },
                sig(max_e),
                sig(rms),
                sig(max_id),
                ts.len(),
                sig(ref_resid)
            ));
            eprintln!(
                "   {range:7} {name:15} tol {tol:8.1e}: {ns:7.1} ns, max err {max_e:.2e}, iters {mean_it:.2}"
            );
            rows.push((range.to_string(), name, tol, ns, max_e));
        }
    }
    write_file(&o.out, "contact_law.csv", csv.as_bytes())?;

    // The chart: one panel, time vs max error; errors below 1e-17 shown at 1e-17.
    let floor = 1e-17;
    let mut series = Vec::new();
    for (k, (range, label)) in [
        ("cap0.1", "δ/R̄ ≤ 0.369 (force ratio ≤ 0.1, the REVs' range)"),
        ("domain", "δ/R̄ ≤ 0.999·4/e (whole domain)"),
    ]
    .into_iter()
    .enumerate()
    {
        let newton: Vec<&(String, String, f64, f64, f64)> =
            rows.iter().filter(|r| r.0 == range && !r.2.is_nan()).collect();
        let c = PALETTE[k];
        series.push(
            Series::new(format!("Newton–Raphson, {label}"), c, Marker::Dot, true)
                .with_points(newton.iter().map(|r| (r.3, r.4.max(floor))).collect())
                .with_labels(thin_labels(
                    &newton.iter().map(|r| (r.3, r.4.max(floor))).collect::<Vec<_>>(),
                    newton.iter().map(|r| format!("{:.0e}", r.2)).collect(),
                )),
        );
        if let Some(cf) = rows.iter().find(|r| r.0 == range && r.2.is_nan()) {
            series.push(
                Series::new(
                    format!("closed form −W₋₁ (Lambert W), {label}"),
                    c,
                    Marker::Star,
                    false,
                )
                .with_points(vec![(cf.3, cf.4.max(floor))]),
            );
        }
    }
    let xs: Vec<f64> = rows.iter().map(|r| r.3).collect();
    let ys: Vec<f64> = rows.iter().map(|r| r.4.max(floor)).collect();
    let svg = svg_grid((1100, 720), 1, 1, |a| {
        chart::draw(
            &a[0],
            &Panel {
                title: "Contact law L = −W₋₁(−δ/4R̄): time per evaluation vs force error",
                x_label: "time per evaluation of L (ns, best of 3, one core)",
                y_label: "max relative force error |ΔF/F| vs double-double reference",
                x: Axis::log_covering(xs, 1.5),
                y: Axis::log_covering(ys, 5.0),
                series: &series,
                note: Some(
                    "Newton points labelled by their rel_tol (stop when |ΔL| ≤ rel_tol; safe start L₀ = −2 ln t).\nErrors below 1e-17 are drawn at 1e-17. Reference: Newton in double-double (~1e-30).",
                ),
                legend: SeriesLabelPosition::UpperLeft,
            },
        )
    })?;
    write_file(&o.out, "contact_law.svg", svg.as_bytes())
}

// ---------------------------------------------------------------------------------------
// b. Porosity and SSA estimators

/// `scene` translated by `s` (metres) and wrapped: the same periodic material, other rounding.
fn shifted(scene: &Scene, s: [f64; 3]) -> Scene {
    let b = scene.periodic_box;
    let mut out = scene.clone();
    for sp in &mut out.spheres {
        sp.centre = b.wrap([sp.centre[0] + s[0], sp.centre[1] + s[1], sp.centre[2] + s[2]]);
    }
    out
}

fn estimators_study(o: &Opts, scene: &Scene) -> Result<()> {
    let n = scene.spheres.len();
    let vb = scene.periodic_box.volume();
    let runs = if o.quick { 1 } else { 5 };
    let (t_exact, ex) = best_of(runs, || Ok(foamexport_measure::measure(scene)?))?;
    let l = scene.periodic_box.edges;
    let sh = shifted(scene, [0.1234 * l[0], 0.3456 * l[1], 0.5678 * l[2]]);
    let ex2 = foamexport_measure::measure(&sh)?;
    let (t_pair, pw) = best_of(runs, || Ok(foamexport::pairwise::pairwise_lens(scene)?))?;
    let mut csv =
        String::from("method,quantity,samples,seed,value,exact,error,relative_error,std_error,seconds\n");
    let mut row = |method: &str, q: &str, samples: u64, seed: u64, v: f64, x: f64, se: f64, s: f64| {
        csv.push_str(&format!(
            "{method},{q},{samples},{seed},{},{},{},{},{},{s:.6e}\n",
            sig(v),
            sig(x),
            sig(v - x),
            sig((v - x) / x),
            sig(se)
        ));
    };
    row(
        "exact (power cells)",
        "porosity",
        0,
        0,
        ex.porosity,
        ex.porosity,
        0.0,
        t_exact,
    );
    row(
        "exact (power cells)",
        "ssa_per_m",
        0,
        0,
        ex.ssa_per_m,
        ex.ssa_per_m,
        0.0,
        t_exact,
    );
    row(
        "exact (origin shifted)",
        "porosity",
        0,
        0,
        ex2.porosity,
        ex.porosity,
        0.0,
        t_exact,
    );
    row(
        "exact (origin shifted)",
        "ssa_per_m",
        0,
        0,
        ex2.ssa_per_m,
        ex.ssa_per_m,
        0.0,
        t_exact,
    );
    row(
        "pairwise lens",
        "porosity",
        0,
        0,
        pw.porosity,
        ex.porosity,
        0.0,
        t_pair,
    );
    row(
        "pairwise lens",
        "ssa_per_m",
        0,
        0,
        pw.ssa_per_m,
        ex.ssa_per_m,
        0.0,
        t_pair,
    );
    eprintln!(
        "   exact {t_exact:.4} s, pairwise {t_pair:.5} s: porosity {:.6} vs {:.6}, SSA {:.1} vs {:.1}",
        ex.porosity, pw.porosity, ex.ssa_per_m, pw.ssa_per_m
    );
    // The pairwise estimate is exact when no point lies in three bubbles: how often is that
    // so? The same recipe, other seeds.
    let other_seeds: Vec<u64> = if o.quick { vec![2] } else { vec![2, 3, 4, 5, 6] };
    let mut pair_seeds = Vec::new();
    for &seed in &other_seeds {
        let p = GeneratorParams {
            count: n,
            seed,
            ..Default::default()
        };
        let g = foamexport::generator::generate(&p, &mut |_| {})?;
        let x = foamexport_measure::measure(&g.scene)?;
        let t = Instant::now();
        let e = foamexport::pairwise::pairwise_lens(&g.scene)?;
        let te = t.elapsed().as_secs_f64();
        row(
            "pairwise lens (other seed)",
            "porosity",
            0,
            seed,
            e.porosity,
            x.porosity,
            0.0,
            te,
        );
        row(
            "pairwise lens (other seed)",
            "ssa_per_m",
            0,
            seed,
            e.ssa_per_m,
            x.ssa_per_m,
            0.0,
            te,
        );
        let (ep, ea) = (
            (e.porosity - x.porosity).abs(),
            ((e.ssa_per_m - x.ssa_per_m) / x.ssa_per_m).abs(),
        );
        eprintln!(
            "   seed {seed}: pairwise porosity error {ep:.2e}, SSA {ea:.2e}, max δ/R̄ {:.4}",
            g.report.contacts.overlap_ratio_max
        );
        pair_seeds.push((te, ep, ea));
    }
    let samples: Vec<u64> = if o.quick {
        vec![1_000, 10_000, 100_000]
    } else {
        vec![1_000, 10_000, 100_000, 1_000_000, 10_000_000]
    };
    let seeds: Vec<u64> = if o.quick { vec![1, 2] } else { vec![1, 2, 3] };
    // (samples, seed, time, |err|, std error) per quantity.
    let mut mc_p = Vec::new();
    let mut mc_a = Vec::new();
    for &s in &samples {
        for &seed in &seeds {
            let t = Instant::now();
            let p = foamexport_measure::monte_carlo_porosity(scene, s, seed)?;
            let tp = t.elapsed().as_secs_f64();
            let per = (s / n as u64).max(1);
            let t = Instant::now();
            let a = foamexport_measure::monte_carlo_interface_area(scene, per, seed)?;
            let ta = t.elapsed().as_secs_f64();
            row(
                "Monte Carlo",
                "porosity",
                s,
                seed,
                p.value,
                ex.porosity,
                p.std_error,
                tp,
            );
            row(
                "Monte Carlo",
                "ssa_per_m",
                per * n as u64,
                seed,
                a.value / vb,
                ex.ssa_per_m,
                a.std_error / vb,
                ta,
            );
            mc_p.push((s, tp, (p.value - ex.porosity).abs(), p.std_error));
            mc_a.push((
                s,
                ta,
                ((a.value - ex.interface_area) / ex.interface_area).abs(),
                a.std_error / ex.interface_area,
            ));
        }
        eprintln!("   Monte Carlo {s} samples done");
    }
    write_file(&o.out, "estimators.csv", csv.as_bytes())?;

    let floor = 1e-17;
    let d_exact_p = (ex2.porosity - ex.porosity).abs().max(floor);
    let d_exact_a = ((ex2.ssa_per_m - ex.ssa_per_m) / ex.ssa_per_m).abs().max(floor);
    let e_pair_p = (pw.porosity - ex.porosity).abs();
    let e_pair_a = ((pw.ssa_per_m - ex.ssa_per_m) / ex.ssa_per_m).abs();
    let panel_series = |mc: &[(u64, f64, f64, f64)], d_exact: f64, e_pair: f64, others: Vec<(f64, f64)>| {
        let mut v = vec![
            Series::new(
                "exact (power cells): change under an origin shift",
                PALETTE[0],
                Marker::Star,
                false,
            )
            .with_points(vec![(t_exact, d_exact)]),
            Series::new(
                "pairwise lens (Σ balls − Σ lenses)",
                PALETTE[1],
                Marker::Square,
                false,
            )
            .with_points(vec![(t_pair, e_pair.max(floor))]),
            Series::new(
                "pairwise lens, REVs of other seeds",
                PALETTE[1],
                Marker::Triangle,
                false,
            )
            .with_points(others.into_iter().map(|(t, e)| (t, e.max(floor))).collect()),
            Series::new("Monte Carlo, |error| per seed", PALETTE[2], Marker::Ring, false)
                .with_points(mc.iter().map(|m| (m.1, m.2.max(floor))).collect()),
        ];
        // Mean std error per sample count, at the mean time.
        let mut line = Vec::new();
        let mut labels = Vec::new();
        for &s in &samples {
            let g: Vec<&(u64, f64, f64, f64)> = mc.iter().filter(|m| m.0 == s).collect();
            let t = g.iter().map(|m| m.1).sum::<f64>() / g.len() as f64;
            let se = g.iter().map(|m| m.3).sum::<f64>() / g.len() as f64;
            line.push((t, se));
            labels.push(format!("{s:.0e}"));
        }
        v.push(
            Series::new(
                "Monte Carlo: one std error (labels: samples)",
                PALETTE[2],
                Marker::None,
                true,
            )
            .dashed()
            .with_points(line)
            .with_labels(labels),
        );
        v
    };
    let sp = panel_series(
        &mc_p,
        d_exact_p,
        e_pair_p,
        pair_seeds.iter().map(|q| (q.0, q.1)).collect(),
    );
    let sa = panel_series(
        &mc_a,
        d_exact_a,
        e_pair_a,
        pair_seeds.iter().map(|q| (q.0, q.2)).collect(),
    );
    let xs: Vec<f64> = mc_p
        .iter()
        .chain(&mc_a)
        .map(|m| m.1)
        .chain([t_exact, t_pair])
        .collect();
    let title_p = format!("Porosity of the N = {n} REV (exact {:.5})", ex.porosity);
    let title_a = format!("SSA of the N = {n} REV (exact {:.1} m⁻¹)", ex.ssa_per_m);
    let ys_p: Vec<f64> = sp.iter().flat_map(|s| s.points.iter().map(|p| p.1)).collect();
    let ys_a: Vec<f64> = sa.iter().flat_map(|s| s.points.iter().map(|p| p.1)).collect();
    let svg = svg_grid((900, 700), 1, 2, |a| {
        chart::draw(
            &a[0],
            &Panel {
                title: &title_p,
                x_label: "wall time (s)",
                y_label: "|porosity error| (absolute)",
                x: Axis::log_covering(xs.clone(), 2.0),
                y: Axis::log_covering(ys_p, 5.0),
                series: &sp,
                note: Some("Monte Carlo: monte_carlo_porosity, samples uniform in the box.\nValues below 1e-17 drawn at 1e-17."),
                legend: SeriesLabelPosition::LowerRight,
            },
        )?;
        chart::draw(
            &a[1],
            &Panel {
                title: &title_a,
                x_label: "wall time (s)",
                y_label: "|relative SSA error|",
                x: Axis::log_covering(xs.clone(), 2.0),
                y: Axis::log_covering(ys_a, 5.0),
                series: &sa,
                note: Some("Monte Carlo: monte_carlo_interface_area, samples/N points per sphere.\nValues below 1e-17 drawn at 1e-17."),
                legend: SeriesLabelPosition::LowerRight,
            },
        )
    })?;
    write_file(&o.out, "estimators.svg", svg.as_bytes())
}

// ---------------------------------------------------------------------------------------
// c. Equilibrium tolerance

/// The metre scene of `sys` in the bubbles' original order (as the generator returns it).
fn to_scene(sys: &System, z: &[u32], scale: f64, provenance: &Provenance) -> Scene {
    let b = PeriodicBox::cube(sys.edge * scale);
    let internal: Vec<Sphere> = sys
        .pos
        .iter()
        .zip(&sys.radii)
        .map(|(p, r)| Sphere {
            centre: b.wrap([p[0] * scale, p[1] * scale, p[2] * scale]),
            radius: r * scale,
        })
        .collect();
    Scene {
        periodic_box: b,
        spheres: order::unpermute(&internal, z),
        provenance: provenance.clone(),
    }
}

/// `generator::generate_with` without its final equilibrium gate (unbalanced force ≤ 1e-6),
/// so that loose `final_rel_tol` values return their scene instead of an error. The same
/// stages in the same order with the same public functions; [`equilibrium_study`] checks that
/// it returns the generator's scene bit for bit at the default options.
fn generate_ungated(
    p: &GeneratorParams,
    copts: &CompressionOptions,
) -> Result<(Scene, CompressionReport), GenerateError> {
    p.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let drawn = distribution::draw_diameters(p, &mut rng)?;
    let (mean_d, _) = distribution::mean_std(&drawn.diameters);
    let r_mean = 0.5 * mean_d;
    let mut radii: Vec<f64> = drawn.diameters.iter().map(|d| 0.5 * d / r_mean).collect();
    radii.sort_by(|a, b| b.total_cmp(a));
    let iv = p.iv_factor * p.count as f64 * 4.0 / 3.0 * PI;
    let edge0 = iv.cbrt();
    let placed = placement::place(&radii, edge0, &mut rng, r_mean)?;
    let provenance = Provenance {
        tool: "foamexport".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        seed: Some(p.seed),
        parameters: p.provenance_parameters(),
    };
    let z = order::z_order(&placed.centres, edge0);
    let mut sys = System::new(
        order::permute(&placed.centres, &z),
        order::permute(&radii, &z),
        edge0,
        p.contact_solver,
    );
    let mut porosity = |s: &System| -> Result<f64, GenerateError> {
        foamexport_measure::measure(&to_scene(s, &z, r_mean, &provenance))
            .map(|m| m.porosity)
            .map_err(|e| GenerateError::Measure(e.to_string()))
    };
    let crep = compression::compress(
        &mut sys,
        p.porosity,
        p.porosity_tol,
        p.max_force_ratio,
        copts,
        r_mean,
        &mut porosity,
        &mut |_| {},
    )?;
    Ok((to_scene(&sys, &z, r_mean, &provenance), crep))
}

struct EqRow {
    seed: u64,
    tol: f64,
    seconds: f64,
    iterations: usize,
    unbalanced: f64,
    porosity: f64,
    ssa: f64,
    z: f64,
    overlap: f64,
    ratio_max: f64,
    error: String,
}

fn equilibrium_study(o: &Opts) -> Result<()> {
    let n = if o.quick { 60 } else { 400 };
    let seeds: Vec<u64> = if o.quick { vec![1] } else { vec![1, 2, 3] };
    let default_tol = CompressionOptions::default().final_rel_tol;
    let tols: Vec<f64> = if o.quick {
        vec![1e-1, 1e-3, default_tol]
    } else {
        vec![1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6, default_tol, 1e-7]
    };
    let base = GeneratorParams {
        count: n,
        ..Default::default()
    };
    // The replica must be the generator.
    {
        let p = GeneratorParams {
            seed: seeds[0],
            ..base.clone()
        };
        let g = foamexport::generator::generate(&p, &mut |_| {})?;
        let (s, _) = generate_ungated(&p, &CompressionOptions::default())?;
        if s != g.scene {
            bail!("the study's ungated generator differs from generator::generate (update generate_ungated)");
        }
    }
    let sigma = base.surface_tension;
    let mut rows = Vec::new();
    for &seed in &seeds {
        for &tol in &tols {
            let p = GeneratorParams { seed, ..base.clone() };
            let copts = CompressionOptions {
                final_rel_tol: tol,
                ..Default::default()
            };
            let t = Instant::now();
            let r = generate_ungated(&p, &copts);
            let seconds = t.elapsed().as_secs_f64();
            let row = match r {
                Ok((scene, crep)) => {
                    let st = contact::contact_statistics(&scene, sigma);
                    let m = foamexport_measure::measure(&scene)?;
                    EqRow {
                        seed,
                        tol,
                        seconds,
                        iterations: crep.minimiser_iterations,
                        unbalanced: st.unbalanced_force,
                        porosity: m.porosity,
                        ssa: m.ssa_per_m,
                        z: st.mean_coordination,
                        overlap: st.overlap_ratio_mean,
                        ratio_max: st.force_ratio_max,
                        error: String::new(),
                    }
                }
                Err(e) => EqRow {
                    seed,
                    tol,
                    seconds,
                    iterations: 0,
                    unbalanced: f64::NAN,
                    porosity: f64::NAN,
                    ssa: f64::NAN,
                    z: f64::NAN,
                    overlap: f64::NAN,
                    ratio_max: f64::NAN,
                    error: e.to_string().replace(',', ";"),
                },
            };
            eprintln!(
                "   seed {seed} tol {tol:.0e}: {seconds:.2} s, unbalanced {:.2e}, SSA {:.2}, z {:.4} {}",
                row.unbalanced, row.ssa, row.z, row.error
            );
            rows.push(row);
        }
    }
    // Changes against the default tolerance, same seed.
    let reference = |seed: u64| rows.iter().find(|r| r.seed == seed && r.tol == default_tol);
    let mut csv = String::from(
        "seed,final_rel_tol,seconds,minimiser_iterations,unbalanced_force,porosity,ssa_per_m,mean_coordination,overlap_ratio_mean,force_ratio_max,ssa_rel_change_vs_default,coordination_change_vs_default,time_ratio_vs_default,error\n",
    );
    let mut d = Vec::new();
    for r in &rows {
        let (ds, dz, tr) = match reference(r.seed) {
            Some(b) => ((r.ssa - b.ssa) / b.ssa, r.z - b.z, r.seconds / b.seconds),
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        d.push((r.seed, r.tol, ds, dz, tr));
        csv.push_str(&format!(
            "{},{:e},{:.4},{},{},{},{},{},{},{},{},{},{:.4},{}\n",
            r.seed,
            r.tol,
            r.seconds,
            r.iterations,
            sig(r.unbalanced),
            sig(r.porosity),
            sig(r.ssa),
            sig(r.z),
            sig(r.overlap),
            sig(r.ratio_max),
            sig(ds),
            sig(dz),
            tr,
            r.error
        ));
    }
    write_file(&o.out, "equilibrium.csv", csv.as_bytes())?;

    let per_seed = |f: &dyn Fn(&EqRow, usize) -> f64, marker: Marker, line: bool| -> Vec<Series> {
        seeds
            .iter()
            .enumerate()
            .map(|(k, &seed)| {
                let pts = rows
                    .iter()
                    .enumerate()
                    .filter(|(_, r)| r.seed == seed)
                    .map(|(i, r)| (r.tol, f(r, i)))
                    .collect();
                Series::new(format!("seed {seed}"), PALETTE[k], marker, line).with_points(pts)
            })
            .collect()
    };
    let mut s1 = per_seed(&|r, _| r.unbalanced, Marker::Dot, true);
    s1.push(
        Series::new("achieved = requested", PALETTE[6], Marker::None, true)
            .dashed()
            .with_points(vec![(1e-7, 1e-7), (1e-1, 1e-1)]),
    );
    let s2 = per_seed(&|r, _| r.seconds, Marker::Dot, true);
    let s3 = per_seed(&|_, i| 100.0 * d[i].2, Marker::Dot, true);
    let s4 = per_seed(&|_, i| d[i].3, Marker::Dot, true);
    let tx = Axis::Log(
        0.5 * tols.iter().cloned().fold(1.0, f64::min),
        2.0 * tols.iter().cloned().fold(0.0, f64::max),
    );
    let pts = |s: &[Series]| -> Vec<f64> { s.iter().flat_map(|x| x.points.iter().map(|p| p.1)).collect() };
    let (y1, y2, y3, y4) = (pts(&s1), pts(&s2), pts(&s3), pts(&s4));
    let t1 = format!("Residual reached (N = {n})");
    let t2 = format!("Generation time (N = {n}, whole generator)");
    let t3 = "SSA change vs the default 5e-7 (same seed)".to_string();
    let t4 = "Mean coordination change vs the default 5e-7".to_string();
    let xl = "final_rel_tol (unbalanced force bound of the tight relaxations)";
    let svg = svg_grid((800, 560), 2, 2, |a| {
        chart::draw(
            &a[0],
            &Panel {
                title: &t1,
                x_label: xl,
                y_label: "max|ΣF| / mean contact force of the result",
                x: tx,
                y: Axis::log_covering(y1, 3.0),
                series: &s1,
                note: None,
                legend: SeriesLabelPosition::UpperLeft,
            },
        )?;
        chart::draw(
            &a[1],
            &Panel {
                title: &t2,
                x_label: xl,
                y_label: "wall time (s)",
                x: tx,
                y: Axis::log_covering(y2, 1.5),
                series: &s2,
                note: None,
                legend: SeriesLabelPosition::UpperRight,
            },
        )?;
        chart::draw(
            &a[2],
            &Panel {
                title: &t3,
                x_label: xl,
                y_label: "ΔSSA / SSA (%)",
                x: tx,
                y: Axis::lin_covering(y3, 0.15),
                series: &s3,
                note: None,
                legend: SeriesLabelPosition::UpperRight,
            },
        )?;
        chart::draw(
            &a[3],
            &Panel {
                title: &t4,
                x_label: xl,
                y_label: "Δz (contacts per bubble)",
                x: tx,
                y: Axis::lin_covering(y4, 0.15),
                series: &s4,
                note: None,
                legend: SeriesLabelPosition::UpperRight,
            },
        )
    })?;
    write_file(&o.out, "equilibrium.svg", svg.as_bytes())
}

// ---------------------------------------------------------------------------------------
// d. STL

/// Signed volume (m³) of a closed triangle soup and the area (m²) of its `interface` patch.
fn mesh_volume_area(nodes: &[[f64; 3]], tris: &[(u8, [u32; 3])]) -> (f64, f64) {
    let (mut v, mut a) = (0.0, 0.0);
    for (patch, t) in tris {
        let p = t.map(|i| nodes[i as usize]);
        let cross = |u: [f64; 3], w: [f64; 3]| {
            [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ]
        };
        let c = cross(p[1], p[2]);
        v += (p[0][0] * c[0] + p[0][1] * c[1] + p[0][2] * c[2]) / 6.0;
        if *patch == 0 {
            let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            let n = cross(e1, e2);
            a += 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        }
    }
    (v, a)
}

/// One meshing of the STL study.
struct StlRow {
    /// Exact-B-rep engine (else manifold).
    exact: bool,
    /// Tolerance or segments, for the point label.
    label: String,
    /// Triangles of the fluid mesh.
    tris: usize,
    /// Relative errors (signed) of the fluid volume and the interface area.
    volume_error: f64,
    area_error: f64,
    /// Meshing wall time, s.
    seconds: f64,
}

fn stl_study(o: &Opts, scene: &Scene) -> Result<()> {
    let ex = foamexport_measure::measure(scene)?;
    let r = scene.mean_radius();
    let factors: Vec<f64> = if o.quick {
        vec![3e-2, 1e-2]
    } else {
        vec![3e-2, 1e-2, 5e-3, 3e-3, 2e-3, 1e-3]
    };
    let segments: Vec<u32> = if o.quick {
        vec![16, 32]
    } else {
        vec![16, 32, 64, 128]
    };
    let mut csv = String::from(
        "engine,setting,tolerance_m,tol_over_r,segments,fluid_triangles,solid_triangles,mesh_seconds,fluid_volume_rel_error,interface_area_rel_error\n",
    );
    let mut rows: Vec<StlRow> = Vec::new();
    for &f in &factors {
        let opts = ExportOptions {
            tolerance: Some(f * r),
            ..Default::default()
        };
        let s = foamexport_stl::settings(scene, &opts)?;
        let t = Instant::now();
        let p = foamexport_stl::mesh_pair(scene, &s)?;
        let secs = t.elapsed().as_secs_f64();
        let (v, a) = mesh_volume_area(&p.tess.nodes, &p.fluid.tris);
        let (ev, ea) = (
            (v - ex.union_volume) / ex.union_volume,
            (a - ex.interface_area) / ex.interface_area,
        );
        csv.push_str(&format!(
            "exact B-rep,tol/r={f:e},{:e},{f:e},,{},{},{secs:.4},{},{}\n",
            f * r,
            p.fluid.tris.len(),
            p.solid.tris.len(),
            sig(ev),
            sig(ea)
        ));
        eprintln!(
            "   exact tol/r {f:.0e}: {} tris, {secs:.2} s, vol {ev:+.2e}, area {ea:+.2e}",
            p.fluid.tris.len()
        );
        rows.push(StlRow {
            exact: true,
            label: format!("{f:.0e}·r"),
            tris: p.fluid.tris.len(),
            volume_error: ev,
            area_error: ea,
            seconds: secs,
        });
    }
    for &k in &segments {
        let t = Instant::now();
        let p = foamexport_stl::manifold_engine::mesh_pair_manifold(scene, k)?;
        let secs = t.elapsed().as_secs_f64();
        let (v, a) = mesh_volume_area(&p.fluid.nodes, &p.fluid.mesh.tris);
        let (ev, ea) = (
            (v - ex.union_volume) / ex.union_volume,
            (a - ex.interface_area) / ex.interface_area,
        );
        csv.push_str(&format!(
            "manifold,segments={k},,,{k},{},{},{secs:.4},{},{}\n",
            p.fluid.mesh.tris.len(),
            p.solid.mesh.tris.len(),
            sig(ev),
            sig(ea)
        ));
        eprintln!(
            "   manifold {k}: {} tris, {secs:.2} s, vol {ev:+.2e}, area {ea:+.2e}",
            p.fluid.mesh.tris.len()
        );
        rows.push(StlRow {
            exact: false,
            label: format!("{k} seg"),
            tris: p.fluid.mesh.tris.len(),
            volume_error: ev,
            area_error: ea,
            seconds: secs,
        });
    }
    write_file(&o.out, "stl.csv", csv.as_bytes())?;

    let floor = 1e-9;
    let pick = |exact: bool, f: &dyn Fn(&StlRow) -> f64, labels: bool| {
        let g: Vec<&StlRow> = rows.iter().filter(|x| x.exact == exact).collect();
        let s = Series::new("", PALETTE[0], Marker::Dot, true)
            .with_points(g.iter().map(|x| (x.tris as f64, f(x).max(floor))).collect());
        if labels {
            s.with_labels(g.iter().map(|x| x.label.clone()).collect())
        } else {
            s
        }
    };
    let named = |s: Series, label: &str, c: RGBColor, m: Marker, dashed: bool| {
        let mut s = Series {
            label: label.into(),
            color: c,
            marker: m,
            ..s
        };
        s.dashed = dashed;
        s
    };
    let left = vec![
        named(
            pick(true, &|x| x.volume_error.abs(), true),
            "exact B-rep: |fluid volume error|",
            PALETTE[0],
            Marker::Dot,
            false,
        ),
        named(
            pick(true, &|x| x.area_error.abs(), false),
            "exact B-rep: |interface area error|",
            PALETTE[0],
            Marker::Square,
            true,
        ),
        named(
            pick(false, &|x| x.volume_error.abs(), true),
            "manifold: |fluid volume error|",
            PALETTE[1],
            Marker::Dot,
            false,
        ),
        named(
            pick(false, &|x| x.area_error.abs(), false),
            "manifold: |interface area error|",
            PALETTE[1],
            Marker::Square,
            true,
        ),
    ];
    let right = vec![
        named(
            pick(true, &|x| x.seconds, true),
            "exact B-rep (labels: tolerance)",
            PALETTE[0],
            Marker::Dot,
            false,
        ),
        named(
            pick(false, &|x| x.seconds, true),
            "manifold (labels: segments)",
            PALETTE[1],
            Marker::Dot,
            false,
        ),
    ];
    let xs: Vec<f64> = rows.iter().map(|x| x.tris as f64).collect();
    let yl: Vec<f64> = left.iter().flat_map(|s| s.points.iter().map(|p| p.1)).collect();
    let yr: Vec<f64> = rows.iter().map(|x| x.seconds).collect();
    let n = scene.spheres.len();
    let t1 = format!("STL of the N = {n} REV: error vs triangles (fluid file)");
    let t2 = "STL: meshing time vs triangles".to_string();
    let svg = svg_grid((900, 680), 1, 2, |a| {
        chart::draw(
            &a[0],
            &Panel {
                title: &t1,
                x_label: "triangles in PREFIX_fluid.stl",
                y_label: "|relative error| vs the exact measures",
                x: Axis::log_covering(xs.clone(), 1.5),
                y: Axis::log_covering(yl, 3.0),
                series: &left,
                note: Some("Exact engine: volume errors < 0 (inscribed mesh), area errors > 0 (polygonal windows are\nsmaller than the exact circles). Manifold: volume-corrected radii. Signs in the CSV."),
                legend: SeriesLabelPosition::UpperRight,
            },
        )?;
        chart::draw(
            &a[1],
            &Panel {
                title: &t2,
                x_label: "triangles in PREFIX_fluid.stl",
                y_label: "B-rep + tessellation, or Booleans (s, wall)",
                x: Axis::log_covering(xs.clone(), 1.5),
                y: Axis::log_covering(yr, 1.5),
                series: &right,
                note: Some("Meshing only: writing and checking the files come on top\n(the whole default export took ~4× the meshing time at N = 400: chart 5)."),
                legend: SeriesLabelPosition::UpperLeft,
            },
        )
    })?;
    write_file(&o.out, "stl.svg", svg.as_bytes())
}

// ---------------------------------------------------------------------------------------
// e. Scaling

/// YADE 2023.02a, the paper's recipe on this kind of machine (NOTES.md §3). Reference
/// points, not re-measured.
struct Yade {
    n: usize,
    seeds: usize,
    /// DEM engines only, s (min, max over the seeds).
    dem: (f64, f64),
    /// Whole run, s (min, max).
    whole: (f64, f64),
}

const YADE: &[Yade] = &[
    Yade {
        n: 100,
        seeds: 3,
        dem: (1.2, 1.9),
        whole: (14.0, 24.0),
    },
    Yade {
        n: 200,
        seeds: 2,
        dem: (2.2, 2.2),
        whole: (27.0, 27.0),
    },
    Yade {
        n: 400,
        seeds: 2,
        dem: (4.5, 4.5),
        whole: (19.0, 19.0),
    },
    Yade {
        n: 1000,
        seeds: 1,
        dem: (30.0, 30.0),
        whole: (51.0, 51.0),
    },
    Yade {
        n: 4000,
        seeds: 1,
        dem: (281.0, 281.0),
        whole: (315.0, 315.0),
    },
];

/// foamexport's own N = 100 000 generation (docs/generator.md, seed 1, 2026-12-15, machine
/// shared with a build, load average ~8): drawn when the study does not measure N = 100 000.
const GENERATION_100K_S: f64 = 632.0;

fn scaling_study(o: &Opts) -> Result<()> {
    let all = [
        100usize, 200, 400, 1000, 2000, 4000, 10_000, 20_000, 50_000, 100_000,
    ];
    let counts: Vec<usize> = if o.quick {
        vec![30, 60]
    } else {
        all.iter().copied().filter(|&n| n <= o.max_n).collect()
    };
    if counts.is_empty() {
        bail!("--max-n {} is below the smallest N of the study (100)", o.max_n);
    }
    let registry = Registry::builtin();
    let extra = run_args(&[])?.plugin_options();
    let dir = tempfile::tempdir()?;
    let mut csv = String::from("stage,n,seconds,runs,passed,detail\n");
    let mut stages: Vec<(String, Vec<(f64, f64)>)> = vec![("generation".into(), Vec::new())];
    for f in &o.formats {
        stages.push((format!("export {f}"), Vec::new()));
    }
    for &n in &counts {
        let runs = if o.quick || n >= 1000 { 1 } else { 3 };
        let p = GeneratorParams {
            count: n,
            ..Default::default()
        };
        let (tg, g) = best_of(runs, || Ok(foamexport::generator::generate(&p, &mut |_| {})?))?;
        csv.push_str(&format!("generation,{n},{tg:.4},{runs},true,seed 1\n"));
        stages[0].1.push((n as f64, tg));
        eprintln!("   N {n}: generation {tg:.2} s");
        for (k, f) in o.formats.iter().enumerate() {
            let Resolved::Builtin(exporter) = registry.resolve(f)? else {
                bail!("format {f} is not built in");
            };
            let options = ExportOptions {
                tolerance: None,
                extra: extra.clone(),
            };
            let prefix = dir.path().join(format!("n{n}"));
            let export_runs = if f == "stl" || n >= 1000 { 1 } else { runs };
            let (te, checks) = best_of(export_runs, || {
                let mut out = OutputSet::new();
                // Dropped uncommitted: the temporary files go with it.
                Ok(exporter.export(&g.scene, &options, &prefix, &mut out)?)
            })?;
            let passed = checks.iter().all(|c| c.passed);
            csv.push_str(&format!(
                "export {f},{n},{te:.4},{export_runs},{passed},{} checks\n",
                checks.len()
            ));
            stages[k + 1].1.push((n as f64, te));
            eprintln!(
                "   N {n}: export {f} {te:.2} s ({} checks, passed {passed})",
                checks.len()
            );
        }
    }
    for Yade { n, seeds, dem, whole } in YADE {
        csv.push_str(&format!(
            "YADE DEM engines only (NOTES.md §3; reference),{n},{:.3},{seeds},,range {}–{} s\n",
            0.5 * (dem.0 + dem.1),
            dem.0,
            dem.1
        ));
        csv.push_str(&format!(
            "YADE whole run (NOTES.md §3; reference),{n},{:.3},{seeds},,range {}–{} s\n",
            0.5 * (whole.0 + whole.1),
            whole.0,
            whole.1
        ));
    }
    let measured_100k = counts.contains(&100_000);
    if !measured_100k && !o.quick {
        csv.push_str(&format!(
            "generation (docs/generator.md; not re-measured),100000,{GENERATION_100K_S},1,true,seed 1; machine shared with a build (load ~8)\n"
        ));
    }
    // Log–log slopes over N ≥ 400 (least squares).
    for (name, pts) in &stages {
        let q: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.0 >= 400.0)
            .map(|p| (p.0.ln(), p.1.ln()))
            .collect();
        if q.len() >= 2 {
            let m = q.len() as f64;
            let (sx, sy) = (
                q.iter().map(|p| p.0).sum::<f64>() / m,
                q.iter().map(|p| p.1).sum::<f64>() / m,
            );
            let num: f64 = q.iter().map(|p| (p.0 - sx) * (p.1 - sy)).sum();
            let den: f64 = q.iter().map(|p| (p.0 - sx).powi(2)).sum();
            csv.push_str(&format!(
                "slope {name} (log t vs log N; N >= 400),,{:.3},,,\n",
                num / den
            ));
        }
    }
    write_file(&o.out, "scaling.csv", csv.as_bytes())?;

    let mut series: Vec<Series> = stages
        .iter()
        .enumerate()
        .map(|(k, (name, pts))| {
            Series::new(name.clone(), PALETTE[k], Marker::Dot, true).with_points(pts.clone())
        })
        .collect();
    if !o.quick {
        series.push(
            Series::new(
                "YADE whole run (NOTES.md §3, reference; bar: seed range)",
                PALETTE[5],
                Marker::Square,
                false,
            )
            .with_points(
                YADE.iter()
                    .map(|y| (y.n as f64, 0.5 * (y.whole.0 + y.whole.1)))
                    .collect(),
            )
            .with_bars(YADE.iter().map(|y| y.whole).collect()),
        );
        series.push(
            Series::new(
                "YADE DEM engines only (NOTES.md §3, reference)",
                PALETTE[6],
                Marker::Triangle,
                false,
            )
            .with_points(
                YADE.iter()
                    .map(|y| (y.n as f64, 0.5 * (y.dem.0 + y.dem.1)))
                    .collect(),
            )
            .with_bars(YADE.iter().map(|y| y.dem).collect()),
        );
        if !measured_100k {
            series.push(
                Series::new(
                    "generation N = 100 000 (docs/generator.md, not re-measured)",
                    PALETTE[0],
                    Marker::Star,
                    false,
                )
                .with_points(vec![(100_000.0, GENERATION_100K_S)]),
            );
        }
    }
    let xs: Vec<f64> = series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|s| {
            s.points
                .iter()
                .map(|p| p.1)
                .chain(s.bars.iter().flat_map(|b| [b.0, b.1]))
        })
        .collect();
    let title = "Scaling with N: generation and each exporter (with its checks), paper recipe, seed 1";
    let svg = svg_grid((1100, 760), 1, 1, |a| {
        chart::draw(
            &a[0],
            &Panel {
                title,
                x_label: "bubbles N",
                y_label: "wall time (s)",
                x: Axis::log_covering(xs, 1.4),
                y: Axis::log_covering(ys, 2.0),
                series: &series,
                note: Some("Exports at default settings (STL: exact engine, ASCII, default tolerance, 1e-2·r since 2026-12-21, 5e-3·r before); each includes its checks.\nYADE points are measurements from NOTES.md §3, drawn for reference only."),
                legend: SeriesLabelPosition::LowerRight,
            },
        )
    })?;
    write_file(&o.out, "scaling.svg", svg.as_bytes())
}

// ---------------------------------------------------------------------------------------
// f. Statistics of a REV

fn stats_study(o: &Opts, scene: &Scene, report: &Report) -> Result<()> {
    let svg = foamexport::plots::render(scene, report)?;
    let csv = foamexport::plots::histograms_csv(scene, report)?;
    write_file(&o.out, "rev_statistics.csv", csv.as_bytes())?;
    write_file(&o.out, "rev_statistics.svg", svg.as_bytes())?;
    // What `--preview` draws for the same REV.
    let porosity = report.get("porosity").and_then(|v| v.as_f64());
    let preview = foamexport::preview::render(scene, porosity)?;
    write_file(&o.out, "rev_preview.svg", preview.as_bytes())
}
