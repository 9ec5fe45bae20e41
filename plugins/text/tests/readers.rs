//! The SVPGen and plain readers and the fold of periodic images.

mod common;

use common::{export, fixtures, read_any};
use foamexport_api::ReadOptions;
use foamexport_text::check::count_mismatches;
use foamexport_text::text_format;

#[test]
fn svpgen_fixture_gives_100_primitives() {
    let o = read_any(&fixtures("svpgen").join("0_sphin.txt"), &ReadOptions::default()).unwrap();
    let s = &o.scene;
    assert_eq!(s.spheres.len(), 100);
    assert_eq!(o.folded_images, 97);
    assert_eq!(s.periodic_box.edges, [2.37392e-3; 3]);
    assert_eq!(s.periodic_box.origin, [0.0; 3]);
    assert!(s.spheres.iter().all(|p| s.periodic_box.contains(p.centre)));
    let p = &s.provenance;
    assert_eq!(p.tool, "svpgen");
    assert_eq!(p.parameters["svpgen_porosity"], "0.800031");
    assert_eq!(p.parameters["svpgen_mean_radius"], "0.0003");
    assert_eq!(p.parameters["svpgen_count"], "100");
    assert_eq!(p.parameters["svpgen_count_with_images"], "197");
    assert!(o.notes.iter().any(|n| n.contains("folded 97")), "{:?}", o.notes);
}

#[test]
fn svpgen_scene_round_trips_through_txt_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let scene = read_any(&fixtures("svpgen").join("0_sphin.txt"), &ReadOptions::default())
        .unwrap()
        .scene;
    let (txt, outcomes) = export("txt", &scene, &dir.path().join("rev")).unwrap();
    assert!(outcomes[0].passed);
    let back = read_any(&txt, &ReadOptions::default()).unwrap().scene;
    assert_eq!(count_mismatches(&scene, &back), 0);

    let txt_bytes = std::fs::read(&txt).unwrap();
    let (json, _) = export("json", &back, &dir.path().join("rev")).unwrap();
    let from_json = read_any(&json, &ReadOptions::default()).unwrap().scene;
    assert_eq!(text_format::to_text_bytes(&from_json), txt_bytes);
}

#[test]
fn a_tighter_tolerance_than_the_digits_breaks_the_count_check() {
    let e = read_any(
        &fixtures("svpgen").join("0_sphin.txt"),
        &ReadOptions {
            fold_tolerance: Some(0.0),
            ..ReadOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("0_comin.txt:6:") && e.contains("is 100"), "{e}");
}

fn plain(content: &str) -> foamexport_api::ReadOutcome {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("list.txt");
    std::fs::write(&path, content).unwrap();
    read_any(
        &path,
        &ReadOptions {
            box_edges: Some([1e-3; 3]),
            ..ReadOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn images_perturbed_by_1e_7_fold_onto_the_inside_copy() {
    // A bubble near x = 0 listed with its two x images, each off by 1e-7 m, plus a corner
    // bubble listed with an image across all three faces.
    let o = plain(
        "1.1e-3 5e-4 5e-4 1e-4\n\
         1e-4 5e-4 5e-4 1e-4\n\
         -9.000001e-4 5.000001e-4 5e-4 1.000001e-4\n\
         9.5e-4 9.5e-4 9.5e-4 2e-4\n\
         -4.99999e-5 -5e-5 -5.00001e-5 2e-4\n",
    );
    assert_eq!(o.scene.spheres.len(), 2, "{:?}", o.scene.spheres);
    assert_eq!(o.folded_images, 3);
    assert_eq!(o.scene.spheres[0].centre, [1e-4, 5e-4, 5e-4]);
    assert_eq!(o.scene.spheres[1].centre, [9.5e-4; 3]);
    assert!(
        o.notes.iter().any(|n| n.contains("wrapped 3 centres")),
        "{:?}",
        o.notes
    );
}

#[test]
fn distinct_spheres_1e_5_apart_do_not_fold() {
    let o = plain("1e-4 5e-4 5e-4 1e-4\n1.1e-4 5e-4 5e-4 1e-4\n");
    assert_eq!(o.scene.spheres.len(), 2);
    assert_eq!(o.folded_images, 0);
    // Same centre, radii 1e-5 apart: two bubbles too.
    let o = plain("1e-4 5e-4 5e-4 1e-4\n1e-4 5e-4 5e-4 1.1e-4\n");
    assert_eq!(o.scene.spheres.len(), 2);
}

#[test]
fn plain_accepts_commas_comments_and_a_bom() {
    let o = plain("\u{feff}# x, y, z, r\n1e-4, 2e-4, 3e-4, 1e-4 # first\n\n4e-4\t5e-4 6e-4 1e-4\r\n");
    assert_eq!(o.scene.spheres.len(), 2);
    assert_eq!(o.scene.spheres[1].centre, [4e-4, 5e-4, 6e-4]);
}

#[test]
fn fold_is_not_quadratic() {
    use foamexport_api::{PeriodicBox, Sphere};
    use foamexport_text::fold::{fold, Candidate};
    // 50 000 bubbles on a jittered lattice, each listed twice (the copy 1e-9 m off): an
    // O(n²) fold would take minutes here.
    let b = PeriodicBox::cube(1e-2);
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut c = Vec::new();
    for i in 0..50_000usize {
        let p = [
            (i % 37) as f64 * 2.5e-4 + 1e-5 * next(),
            (i / 37 % 37) as f64 * 2.5e-4 + 1e-5 * next(),
            (i / 1369) as f64 * 2.5e-4 + 1e-5 * next(),
        ];
        let s = Sphere {
            centre: p,
            radius: 1e-4,
        };
        let mut t = s;
        t.centre[0] += 1e-9;
        c.push(Candidate {
            sphere: s,
            preferred: false,
        });
        c.push(Candidate {
            sphere: Sphere {
                centre: b.wrap(t.centre),
                ..t
            },
            preferred: true,
        });
    }
    let start = std::time::Instant::now();
    let kept = fold(&b, &c, 1e-6);
    assert_eq!(kept.len(), 50_000);
    assert!(kept.iter().all(|&i| i % 2 == 1));
    assert!(start.elapsed().as_secs() < 20, "{:?}", start.elapsed());
}
