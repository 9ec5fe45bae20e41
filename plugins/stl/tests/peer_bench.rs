//! The C++ Manifold peer of the STL speed benchmark (`benches/stl_manifold3d_peer.py`,
//! numbers in `docs/stl.md`) still runs and does the job it is timed for: on the N = 100
//! REV fixture, a closed fluid/solid pair whose volumes add up to the box and whose fluid
//! is short of the exact union by the inscribed polyhedra's deficit (~2 % at 32 segments,
//! NOTES.md §5). With `CI=true` a missing `manifold3d` wheel is a failure.

use foamexport_api::ReadOptions;
use std::path::Path;
use std::process::Command;

#[test]
fn manifold3d_peer_makes_the_pair() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let probe = Command::new("python3")
        .args(["-c", "import manifold3d, numpy"])
        .output();
    if !probe.map(|o| o.status.success()).unwrap_or(false) {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("manifold3d is not installed (scripts/setup.sh installs it) and CI=true");
        }
        println!("skipped: manifold3d not installed (run scripts/setup.sh)");
        return;
    }
    let scene_path = root.join("fixtures/step/rev100.txt");
    let bytes = std::fs::read(&scene_path).unwrap();
    let scene =
        foamexport_text::text_format::parse_text(&scene_path, &bytes, &ReadOptions::default()).unwrap();
    let exact = foamexport_measure::measure(&scene).unwrap().union_volume;
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("peer");
    let out = Command::new("python3")
        .arg(root.join("benches/stl_manifold3d_peer.py"))
        .arg(&scene_path)
        .args(["--segments", "32", "--ascii", "-o"])
        .arg(&prefix)
        .args(["--exact-fluid", &exact.to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    let rel: f64 = text
        .split(" rel)")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no relative error in: {text}"));
    assert!(rel < -0.01 && rel > -0.03, "fluid volume error {rel}");
    for side in ["fluid", "solid"] {
        let path = dir.path().join(format!("peer_{side}.stl"));
        let m = foamexport_stl::check::read_stl(&path).unwrap();
        let f = foamexport_stl::check::figures(&m, false);
        assert_eq!(
            f.bad_edges + f.misoriented_edges,
            0,
            "{side}: not closed and oriented"
        );
        assert!(f.triangles > 10_000, "{side}: {} triangles", f.triangles);
    }
}
