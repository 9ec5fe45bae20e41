//! The short human summary printed on stderr after a run (silent with `-q`).

use crate::report::Report;

/// Print what was made, measured and checked.
pub fn print(report: &Report) {
    let num = |k: &str| report.get(k).and_then(|v| v.as_f64());
    let n = report.get("n").and_then(|v| v.as_u64()).unwrap_or(0);
    let edge = report
        .get("box")
        .and_then(|b| b["edges"][0].as_f64())
        .unwrap_or(f64::NAN);
    eprintln!("foamexport: {n} bubbles in a periodic box of edge {edge:.6e} m");
    if let (Some(p), Some(ssa)) = (num("porosity"), num("ssa_per_m")) {
        eprintln!(
            "  porosity {p:.6} (open {:.6}), SSA {ssa:.1} 1/m (overlap ratio {:.4})",
            num("porosity_open").unwrap_or(f64::NAN),
            num("ssa_overlap_ratio").unwrap_or(f64::NAN)
        );
    }
    if let Some(z) = num("coordination_mean") {
        eprintln!(
            "  coordination {z:.3}, force ratio mean {:.4} max {:.4}, unbalanced force {:.2e}",
            num("force_ratio_mean").unwrap_or(f64::NAN),
            num("force_ratio_max").unwrap_or(f64::NAN),
            num("unbalanced_force").unwrap_or(f64::NAN)
        );
    }
    if let Some(w) = report.get("windows") {
        eprintln!(
            "  {} windows, equivalent radius mean {:.3e} m",
            w["count"].as_u64().unwrap_or(0),
            w["equivalent_radius_mean_m"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if let Some(mc) = report.get("monte_carlo") {
        eprintln!(
            "  Monte Carlo: porosity {:.5} ± {:.1e} (z {:.2}), SSA {:.1} ± {:.1} 1/m (z {:.2})",
            mc["porosity"].as_f64().unwrap_or(f64::NAN),
            mc["porosity_std_error"].as_f64().unwrap_or(f64::NAN),
            mc["porosity_z"].as_f64().unwrap_or(f64::NAN),
            mc["ssa_per_m"].as_f64().unwrap_or(f64::NAN),
            mc["ssa_std_error_per_m"].as_f64().unwrap_or(f64::NAN),
            mc["ssa_z"].as_f64().unwrap_or(f64::NAN)
        );
    }
    for c in report.checks() {
        eprintln!(
            "  {} {}: {}",
            if c.passed { "PASS" } else { "FAIL" },
            c.name,
            c.message
        );
    }
}
