//! External acceptance of `PREFIX.step` on freshly generated paper-default REVs, not
//! fixtures: `foamexport -n N --seed S --format step`, then OpenCASCADE
//! (`plugins/step/tests/occ_check.py`: reader with no failures, every solid valid under
//! `BRepCheck_Analyzer`, only Plane and Sphere faces, fluid and solid volumes within 1e-6 of
//! their exact values) and gmsh (`gmsh_check.py`: imports through OCC and meshes every face).
//!
//! In CI: N = 400, seed 1 (about two minutes, most of it OCC reading the file). For a sweep
//! set `STEP_N` and `STEP_SEEDS` (comma-separated), e.g.
//! `STEP_N=400 STEP_SEEDS=1,2,3,4,5 cargo test --release --test step_fresh_revs -- --nocapture`.
//!
//! gmsh's 3D mesh of `PREFIX.step` itself: a fresh N = 100 REV (seed 5; `STEP_MESH_N`,
//! `STEP_MESH_SEEDS`) exported as `step,geo`, then `gmsh_check.py --dim 3 --sizes-from
//! PREFIX.geo`: the STEP file's solids meshed with the `.geo` script's mesh sizes (its neck
//! refinements; about two minutes), every volume must get tetrahedra.
//! Prints each check's JSON line. Without python3 with the OCP and gmsh modules it fails when
//! `CI=true` and prints a skip line otherwise (`scripts/setup.sh` installs them).

mod common;

use std::path::Path;
use std::process::Command;

fn have_python() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import OCP, gmsh"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but python3 with the OCP (cadquery-ocp) and gmsh modules is missing: run scripts/setup.sh"
        );
        println!("SKIP: python3 with OCP and gmsh not available (pip install cadquery-ocp gmsh)");
    }
    ok
}

/// Exact fluid and solid volumes (m³) that the export's own `step-volume` check compared with.
fn exact_volumes(report: &Path) -> (f64, f64) {
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(report).unwrap()).unwrap();
    let check = r["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "step-volume")
        .expect("the report has the step-volume check");
    let f = &check["figures"];
    (
        f["exact_fluid_volume"].as_f64().unwrap(),
        f["exact_solid_volume"].as_f64().unwrap(),
    )
}

/// Start one of the STEP plugin's check scripts.
fn spawn(name: &str, args: &[String]) -> std::process::Child {
    Command::new("python3")
        .arg(common::root().join("plugins/step/tests").join(name))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("python3 runs")
}

/// Wait for a check script; returns (passed, its last stdout line or its stderr).
fn finish(child: std::process::Child) -> (bool, String) {
    let out = child.wait_with_output().expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let last = text.lines().last().unwrap_or("").to_string();
    let detail = if last.is_empty() {
        String::from_utf8_lossy(&out.stderr).to_string()
    } else {
        last
    };
    (out.status.success(), detail)
}

/// For each seed of `$seeds_var` (default 1), export a fresh REV of `$n_var` (default
/// `n_default`) bubbles in `formats` to `DIR/foam.*` and run `check(label, DIR)`, which returns
/// its failures; panics with all of them at the end.
fn on_fresh_revs(
    (n_var, n_default): (&str, &str),
    (seeds_var, seeds_default): (&str, &str),
    formats: &str,
    mut check: impl FnMut(&str, &Path) -> Vec<String>,
) {
    let n = std::env::var(n_var).unwrap_or_else(|_| n_default.into());
    let seeds = std::env::var(seeds_var).unwrap_or_else(|_| seeds_default.into());
    let mut failures = Vec::new();
    for seed in seeds.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let d = tempfile::tempdir().unwrap();
        let out = common::bin()
            .args(["-n", &n, "--seed", seed, "--format", formats, "-q", "-o"])
            .arg(d.path().join("foam"))
            .output()
            .unwrap();
        let label = format!("N = {n} seed {seed}");
        if out.status.success() {
            failures.extend(check(&label, d.path()));
        } else {
            failures.push(format!("{label}: export failed: {}", common::stderr(&out)));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Run check scripts side by side (one core each); the failures, each line printed.
fn run_checks(label: &str, checks: &[(&str, &[String])]) -> Vec<String> {
    let running: Vec<_> = checks
        .iter()
        .map(|&(name, args)| (name, spawn(name, args)))
        .collect();
    let mut failures = Vec::new();
    for (name, child) in running {
        let (ok, line) = finish(child);
        println!("{label} {name}: {line}");
        if !ok {
            failures.push(format!("{label} {name}: {line}"));
        }
    }
    failures
}

#[test]
fn occ_and_gmsh_accept_fresh_revs() {
    if !have_python() {
        return;
    }
    on_fresh_revs(("STEP_N", "400"), ("STEP_SEEDS", "1"), "step", |label, dir| {
        let step = dir.join("foam.step").display().to_string();
        let (fluid, solid) = exact_volumes(&dir.join("foam.report.json"));
        let occ_args = [
            step.clone(),
            "--fluid".into(),
            format!("{fluid:e}"),
            "--solid".into(),
            format!("{solid:e}"),
        ];
        // Surface mesh here: gmsh's 3D mesher leaves the fluid of these files empty at the
        // script's coarse size (docs/step.md); the 3D test below uses the `.geo` sizes.
        let gmsh_args = [step, "--dim".into(), "2".into()];
        run_checks(
            label,
            &[("occ_check.py", &occ_args), ("gmsh_check.py", &gmsh_args)],
        )
    });
}

/// gmsh meshes every solid of a fresh REV's `PREFIX.step` in 3D, sized by the `.geo` script
/// foamexport writes for the same scene. Seed 5 by default: its 40 nm window (opened to 2 µm
/// by the exporter, `step-windows`) stopped gmsh with "overlapping facets" while PREFIX.step
/// was the exact B-rep of the scene as generated.
#[test]
fn gmsh_meshes_fresh_rev_step_files_in_3d_with_the_geo_sizes() {
    if !have_python() {
        return;
    }
    on_fresh_revs(
        ("STEP_MESH_N", "100"),
        ("STEP_MESH_SEEDS", "5"),
        "step,geo",
        |label, dir| {
            let args = [
                dir.join("foam.step").display().to_string(),
                "--dim".into(),
                "3".into(),
                "--sizes-from".into(),
                dir.join("foam.geo").display().to_string(),
            ];
            run_checks(label, &[("gmsh_check.py", &args)])
        },
    );
}
