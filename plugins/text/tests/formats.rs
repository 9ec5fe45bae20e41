//! Golden files, round trips and the export flow of the txt and json formats.

mod common;

use common::{export, fixtures, read_any, small_scene};
use foamexport_api::{ExportOptions, OutputSet, PluginError, ReadOptions};
use foamexport_text::check::count_mismatches;
use foamexport_text::{json_format, text_format};
use std::path::Path;

/// Compare `bytes` with the golden file, or rewrite it when `UPDATE_GOLDEN=1`.
fn golden(name: &str, bytes: &[u8]) {
    let path = fixtures("text").join(name);
    if std::env::var("UPDATE_GOLDEN").as_deref() == Ok("1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        return;
    }
    let want =
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_GOLDEN=1)", path.display()));
    assert!(
        want == bytes,
        "{} differs from the output:\n{}",
        path.display(),
        String::from_utf8_lossy(bytes)
    );
}

/// The golden file, then read back: it must give the scene bit for bit. (One test per
/// file, so that `UPDATE_GOLDEN=1` cannot race a reader of the same file.)
fn golden_and_reread(name: &str, bytes: &[u8]) {
    golden(name, bytes);
    let o = read_any(&fixtures("text").join(name), &ReadOptions::default()).unwrap();
    assert_eq!(count_mismatches(&small_scene(), &o.scene), 0, "{name}");
}

#[test]
fn golden_txt() {
    golden_and_reread("small.txt", &text_format::to_text_bytes(&small_scene()));
}

#[test]
fn golden_json() {
    golden_and_reread("small.json", &json_format::to_json_bytes(&small_scene()));
}

#[test]
fn export_writes_checks_and_rereads_both_formats() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene();
    for (fmt, suffix, check) in [
        ("txt", "small.txt", "txt-roundtrip"),
        ("json", "small.json", "json-roundtrip"),
    ] {
        let (file, outcomes) = export(fmt, &scene, &dir.path().join("small")).unwrap();
        assert_eq!(file, dir.path().join(suffix));
        assert_eq!(outcomes.len(), 1);
        assert_eq!(outcomes[0].name, check);
        assert!(outcomes[0].passed);
        assert_eq!(outcomes[0].figures["spheres"], 5.0);
        assert_eq!(outcomes[0].figures["mismatches"], 0.0);
        let back = read_any(&file, &ReadOptions::default()).unwrap().scene;
        assert_eq!(count_mismatches(&scene, &back), 0);
    }
}

#[test]
fn check_of_existing_files_is_a_canonical_form_check() {
    let dir = tempfile::tempdir().unwrap();
    let (file, _) = export("txt", &small_scene(), &dir.path().join("a")).unwrap();
    let txt = foamexport_text::exporters().remove(0);
    let ok = txt
        .check(std::slice::from_ref(&file), &ExportOptions::default())
        .unwrap();
    assert!(ok[0].passed, "{}", ok[0].message);
    assert_eq!(ok[0].name, "txt-roundtrip");
    assert_eq!(ok[0].figures["spheres"], 5.0);

    // Same scene, non-canonical spelling: a blank line and 1.0e-4 for 1e-4.
    let text = std::fs::read_to_string(&file).unwrap();
    let edited = text.replacen("1e-4\n", "1.0e-4\n", 1) + "\n";
    std::fs::write(&file, edited).unwrap();
    let bad = txt
        .check(std::slice::from_ref(&file), &ExportOptions::default())
        .unwrap();
    assert!(!bad[0].passed);
    assert_eq!(bad[0].figures["mismatches"], 2.0, "{}", bad[0].message);

    let (jfile, _) = export("json", &small_scene(), &dir.path().join("a")).unwrap();
    let json = foamexport_text::exporters().remove(1);
    let ok = json.check(&[jfile], &ExportOptions::default()).unwrap();
    assert!(ok[0].passed && ok[0].name == "json-roundtrip");
}

#[test]
fn json_to_txt_is_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let txt0 = text_format::to_text_bytes(&small_scene());
    let (jfile, _) = export("json", &small_scene(), &dir.path().join("s")).unwrap();
    let scene = read_any(&jfile, &ReadOptions::default()).unwrap().scene;
    assert_eq!(text_format::to_text_bytes(&scene), txt0);
}

#[test]
fn origin_and_negative_zero_round_trip() {
    let mut scene = small_scene();
    scene.periodic_box.origin = [-0.0, -5e-4, 1e-3];
    for s in &mut scene.spheres {
        s.centre[1] -= 5e-4;
        s.centre[2] += 1e-3;
    }
    scene.validate().unwrap();
    let bytes = text_format::to_text_bytes(&scene);
    assert!(String::from_utf8_lossy(&bytes).contains("\n# origin -0e0 -5e-4 1e-3\n"));
    let back = text_format::parse_text(Path::new("o.txt"), &bytes, &ReadOptions::default()).unwrap();
    assert_eq!(count_mismatches(&scene, &back), 0);
}

#[test]
fn exporter_refuses_parameters_that_would_not_read_back() {
    let dir = tempfile::tempdir().unwrap();
    for (k, v) in [("a b", "x"), ("seed", "1"), ("ok", "two\nlines"), ("", "x")] {
        let mut scene = small_scene();
        scene.provenance.parameters.insert(k.into(), v.into());
        let e = export("txt", &scene, &dir.path().join("p")).unwrap_err();
        assert!(matches!(e, PluginError::BadInput(_)), "{k:?}: {e}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn exporter_leaves_no_file_when_the_directory_does_not_exist() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("no-such-dir").join("out");
    for fmt in ["txt", "json"] {
        let exporter = foamexport_text::exporters()
            .into_iter()
            .find(|e| e.name() == fmt)
            .unwrap();
        let mut out = OutputSet::new();
        let e = exporter
            .export(&small_scene(), &ExportOptions::default(), &prefix, &mut out)
            .unwrap_err();
        let want = format!("{}.{fmt}", prefix.display());
        assert!(e.to_string().contains(&want), "{e}");
        assert!(out.files().is_empty());
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn reader_dispatch_order() {
    let dir = tempfile::tempdir().unwrap();
    let names: Vec<_> = foamexport_text::readers().iter().map(|r| r.name()).collect();
    assert_eq!(names, ["json", "txt", "svpgen", "plain"]);
    let f = |name: &str, content: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, content).unwrap();
        common::reader_name(&p)
    };
    assert_eq!(f("a.json", "{}"), "json");
    assert_eq!(f("a.txt", "# foamexport spheres v1\n"), "txt");
    assert_eq!(f("b_sphin.txt", "# foamexport spheres v1\n"), "txt");
    assert_eq!(f("c_sphin.txt", "\t1\t2\t3\t4\n"), "svpgen");
    assert_eq!(f("d.csv", "1,2,3,4\n"), "plain");
    assert_eq!(f("e.dat", "1 2 3 4\n"), "plain");
}
