//! Issue 5: a spherical patch that is a whole ball minus a window (or a cap cut off by a box
//! side) whose sagitta is below the tolerance. Its boundary nodes all lie on the small
//! circle, so the first CDT of the patch is a few flat triangles across the window, each
//! within the tolerance of the sphere although they stand for the rest of the ball; the
//! fluid then missed about the ball's volume. Scans of the window size at the default
//! tolerance, and a random scene at coarse tolerances: the export (with its volume check)
//! must pass and the fluid volume be within the exporter's own bound of the exact value.

mod common;
use common::*;
use foamexport_api::{ExportOptions, PeriodicBox, Provenance, Scene, Sphere};

const MM: f64 = 1e-3;

fn scene(spheres: &[([f64; 3], f64)]) -> Scene {
    Scene {
        periodic_box: PeriodicBox::cube(MM),
        spheres: spheres
            .iter()
            .map(|&(c, r)| Sphere {
                centre: [c[0] * MM, c[1] * MM, c[2] * MM],
                radius: r * MM,
            })
            .collect(),
        provenance: Provenance::default(),
    }
}

/// Export at tolerance `tol` (`None`: the default); every check passes and the fluid volume
/// error is within the bound. Returns the relative fluid volume error and the bound
/// relative to the exact volume (1.05 tol·A/V).
fn fluid_error(sc: &Scene, tol: Option<f64>, name: &str) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let opts = ExportOptions {
        tolerance: tol,
        ..Default::default()
    };
    let (_, _, o) = export(sc, &opts, dir.path(), name);
    show(&o);
    assert!(o.iter().all(|o| o.passed), "{name}: a check failed");
    let v = o
        .iter()
        .find(|x| x.name == "stl-volume" && x.message.starts_with("fluid:"))
        .expect("fluid stl-volume outcome");
    let (e, bound) = (v.figures["error_m3"], v.figures["bound_m3"]);
    assert!(
        e.abs() <= bound,
        "{name}: fluid volume error {e:e} m³ > bound {bound:e} m³"
    );
    (v.figures["relative_error"], bound / v.figures["exact_volume_m3"])
}

/// The inscribed mesh is short by about half its bound (0.47–0.57 × tol·A/V on the REVs),
/// never by a ball or a cap: at most 0.75 × the bound.
fn assert_inscribed_error(what: &str, (rel, bound): (f64, f64)) {
    println!("{what}: fluid relative error {rel:+.3e} (bound {bound:.3e})");
    assert!(
        rel < 0.0 && rel > -0.75 * bound,
        "{what}: relative error {rel:e}, bound {bound:e}"
    );
}

/// The regression scene of `tests/property.rs` with the small ball moved along the line of
/// centres: overlap `delta` (box units) from 2e-3 (window radius 22 µm, about where the
/// window's sagitta on the small ball equals the tolerance) down to 1e-7 (0.15 µm).
#[test]
fn small_ball_through_a_tiny_window() {
    let c1 = [0.07125743802103383, 0.875220207627226, 0.9046488914093533];
    let r1 = 0.41829896141126227;
    let c2 = [0.378548085516827, 0.40181673980667737, 0.7550758892029835];
    let r2 = 0.16666529123536233;
    let d: [f64; 3] = std::array::from_fn(|k| c2[k] - c1[k]);
    let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    for (k, delta) in [2e-3, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7].into_iter().enumerate() {
        let t = (r1 + r2 - delta) / len;
        let c: [f64; 3] = std::array::from_fn(|i| c1[i] + d[i] * t);
        let e = fluid_error(&scene(&[(c1, r1), (c, r2)]), None, &format!("window{k}"));
        assert_inscribed_error(&format!("overlap {delta:e} L"), e);
    }
}

/// A ball crossing the x-min side by a sliver `delta` (box units): its main patch is the
/// ball minus a cap much smaller than the tolerance.
#[test]
fn ball_barely_crossing_a_side() {
    for (k, delta) in [1e-3, 1e-4, 1e-5, 1e-6].into_iter().enumerate() {
        let r = 0.2;
        let sc = scene(&[([r - delta, 0.45, 0.55], r), ([0.6, 0.5, 0.5], 0.15)]);
        let e = fluid_error(&sc, None, &format!("side{k}"));
        assert_inscribed_error(&format!("crossing {delta:e} L"), e);
    }
}

/// The same defect at coarse tolerances in a random 25-sphere scene (seed 4 of
/// `export.rs`): at 2e-6 m (1.4 % of the mean radius) the fluid volume error was 1.13 × the
/// bound (export refused), at 3e-6 and 4e-6 m 0.89 and 0.76 × (now about 0.41 × at all).
#[test]
fn coarse_tolerance_random_scene() {
    let sc = random_scene(25, 4, 1e-3, 0.14e-3);
    for (k, tol) in [2e-6, 4e-6].into_iter().enumerate() {
        let (rel, bound) = fluid_error(&sc, Some(tol), &format!("coarse{k}"));
        println!("tol {tol:e} m: fluid relative error {rel:+.3e} (bound {bound:.3e})");
    }
}
