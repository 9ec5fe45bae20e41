//! `--plots`: the binary writes `PREFIX_stats.svg` (four histogram panels) with the run's
//! other outputs, through a temporary file, and only when asked.

mod common;
use common::*;
use std::path::Path;

/// The panel titles `src/plots.rs` draws (`foamexport::plots::PANEL_TITLES`).
const TITLES: [&str; 4] = [
    "Bubble diameter",
    "Contact overlap",
    "Coordination number",
    "Window equivalent radius",
];

/// A tiny well-formedness check: one SVG document with the four panels.
fn assert_stats_svg(path: &Path) -> String {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head = svg.trim_start();
    assert!(
        head.starts_with("<svg") || head.starts_with("<?xml"),
        "{}",
        &svg[..svg.len().min(200)]
    );
    assert!(
        svg.trim_end().ends_with("</svg>"),
        "{}",
        &svg[svg.len().saturating_sub(200)..]
    );
    assert_eq!(svg.matches("<svg").count(), 1);
    for t in TITLES {
        assert!(svg.contains(t), "panel title {t:?} missing");
    }
    svg
}

fn assert_api_titles_match() {
    assert_eq!(foamexport::plots::PANEL_TITLES, TITLES);
}

#[test]
fn generated_sample_writes_stats_svg_and_lists_it() {
    assert_api_titles_match();
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("x");
    let o = run_in(
        dir.path(),
        &[
            "-n",
            "60",
            "--seed",
            "3",
            "--plots",
            "-q",
            "-o",
            prefix.to_str().unwrap(),
            "--format",
            "txt",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = assert_stats_svg(&dir.path().join("x_stats.svg"));
    // The generator's normal law is drawn over the diameter histogram.
    assert!(svg.contains("normal law 400"), "no law curve label");
    assert!(svg.contains("mean "), "no mean in a legend");
    assert_eq!(
        files_in(dir.path()),
        ["x.report.json", "x.txt", "x_stats.svg"],
        "a temporary file is left or a file is missing"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("x.report.json")).unwrap()).unwrap();
    let outputs: Vec<&str> = report["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(outputs.iter().any(|p| p.ends_with("x_stats.svg")), "{outputs:?}");
}

#[test]
fn read_monodisperse_input_plots_too() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let o = run_in(
        dir.path(),
        &["-i", input.to_str().unwrap(), "--plots", "-q", "-o", "s"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = assert_stats_svg(&dir.path().join("s_stats.svg"));
    // A read scene has no generator law to draw.
    assert!(!svg.contains(" law "), "law curve drawn for a read scene");
    assert_eq!(files_in(dir.path()), ["s.report.json", "s.txt", "s_stats.svg"]);
}

#[test]
fn no_contacts_gives_empty_panels_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("two.xyz");
    std::fs::write(
        &list,
        "0.2e-3 0.2e-3 0.2e-3 0.1e-3\n0.7e-3 0.7e-3 0.7e-3 0.1e-3\n",
    )
    .unwrap();
    let o = run_in(
        dir.path(),
        &["-i", "two.xyz", "--box", "1e-3", "--plots", "-q", "-o", "t"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = assert_stats_svg(&dir.path().join("t_stats.svg"));
    assert!(svg.contains("no contacts"));
    assert!(svg.contains("no windows"));
}

#[test]
fn without_plots_no_stats_svg() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["-n", "30", "--seed", "3", "-q", "-o", "x", "--format", "txt"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let files = files_in(dir.path());
    assert!(!files.iter().any(|f| f.ends_with("_stats.svg")), "{files:?}");
    assert_eq!(files, ["x.report.json", "x.txt"]);
}
