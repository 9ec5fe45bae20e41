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

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, .. ProptestConfig::default() })]

    #[test]
    fn every_check_passes_or_the_error_is_clear(
        spheres in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.03f64..0.45), 1..9)
    ) {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scene.txt");
        std::fs::write(&input, scene_text(1e-3, &spheres)).unwrap();
        let prefix = dir.path().join("out");
        let formats = foamexport::registry::Registry::builtin().exporter_names().join(",");
        let cli = Cli::try_parse_from([
            "foamexport", "-i", input.to_str().unwrap(), "--format", &formats, "--check-brep", "-q",
            "-o", prefix.to_str().unwrap(),
        ]).unwrap();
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
}
