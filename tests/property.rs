//! Property: on random small scenes, every built-in exporter's check passes (with the exact
//! B-rep checked too), or the run ends in a clear bad-input error — never a failed check, a
//! panic, or NaN.

use clap::Parser;
use foamexport::cli::Cli;
use proptest::prelude::*;

fn scene_text(edge: f64, spheres: &[(f64, f64, f64, f64)]) -> String {
    let mut s = format!("# foamexport spheres v1\n# box {edge:e} {edge:e} {edge:e}\n");
    for (x, y, z, r) in spheres {
        s.push_str(&format!(
            "{:e} {:e} {:e} {:e}\n",
            x * edge,
            y * edge,
            z * edge,
            r * edge
        ));
    }
    s
}

/// Run every built-in exporter with the B-rep check on `spheres` (box edge 1 mm); the run must
/// succeed with every check passing, or fail as clear bad input leaving only the input file.
fn run_all(spheres: &[(f64, f64, f64, f64)]) -> Result<(), TestCaseError> {
    {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scene.txt");
        std::fs::write(&input, scene_text(1e-3, spheres)).unwrap();
        let prefix = dir.path().join("out");
        let formats = foamexport::registry::Registry::builtin()
            .exporter_names()
            .join(",");
        let cli = Cli::try_parse_from([
            "foamexport",
            "-i",
            input.to_str().unwrap(),
            "--format",
            &formats,
            "--check-brep",
            "-q",
            "-o",
            prefix.to_str().unwrap(),
        ])
        .unwrap();
        match foamexport::app::run(&cli.run) {
            Ok(code) => {
                let report = std::fs::read_to_string(dir.path().join("out.report.json")).unwrap();
                prop_assert_eq!(code, 0, "a check failed: {}", report);
                prop_assert!(!report.contains("NaN"));
            }
            Err(e) => {
                let msg = format!("{e:#}");
                prop_assert_eq!(foamexport::exit_code(&e), 2, "not a bad-input error: {}", msg);
                prop_assert!(msg.contains("sphere"), "error does not name the spheres: {}", msg);
                let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
                prop_assert_eq!(left.len(), 1, "files left after an error");
            }
        }
    }
    Ok(())
}

proptest! {
    // A fixed seed: CI reruns the same 32 scenes (a random seed found the STL failure below
    // on one run in many, which is a finding, not a reason for a flaky gate). Failures are not
    // persisted into the source tree; found ones become explicit tests here.
    #![proptest_config(ProptestConfig {
        cases: 32,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261214),
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    #[test]
    fn every_check_passes_or_the_error_is_clear(
        spheres in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.03f64..0.45), 1..9)
    ) {
        run_all(&spheres)?;
    }
}

/// Regression (issue 5), found by the property test with a random seed: a two-sphere scene (a
/// ball of radius 0.42 L crossing three sides, a smaller one inside the box touching it
/// through a window whose sagitta on the small ball is below the default tolerance). The
/// default STL engine's fluid mesh was 6.4 % short of the exact volume (the small ball's
/// patch was meshed as flat triangles across the window: each within the tolerance of the
/// sphere, standing for the rest of the ball), so the STL volume check refused the export.
/// Fixed in `plugins/stl/src/sphere_patch.rs` (`off_plane`); window-size scans are in
/// `plugins/stl/tests/tiny_window.rs`.
#[test]
fn regression_stl_fluid_volume_two_spheres() {
    run_all(&[
        (
            0.07125743802103383,
            0.875220207627226,
            0.9046488914093533,
            0.41829896141126227,
        ),
        (
            0.378548085516827,
            0.40181673980667737,
            0.7550758892029835,
            0.16666529123536233,
        ),
    ])
    .unwrap();
}
