//! `--preview`: the binary writes `PREFIX_preview.svg` (three mid-box slices) with the run's
//! other outputs, through a temporary file, and only when asked. The SVG is well-formed XML
//! and holds one `<circle>` per ball image cut by each plane, counted here independently.

mod common;
use common::*;
use foamexport_api::{ReadOptions, Scene};
use std::collections::HashMap;
use std::path::Path;

/// A small XML well-formedness check (no external parser in the tree): balanced tags,
/// quoted unique attributes, entities only as `&name;`/`&#…;`, no stray `<` in text. Returns
/// the number of `<circle>` elements inside each `<g id="…">`.
fn check_xml(svg: &str) -> HashMap<String, usize> {
    let mut stack: Vec<(String, Option<String>)> = Vec::new();
    let mut circles: HashMap<String, usize> = HashMap::new();
    let mut roots = 0;
    let b = svg.as_bytes();
    let mut i = 0;
    let check_text = |t: &str| {
        let mut rest = t;
        while let Some(k) = rest.find('&') {
            let after = &rest[k + 1..];
            let end = after.find(';').unwrap_or_else(|| panic!("bare & in {t:?}"));
            let ent = &after[..end];
            assert!(
                ["amp", "lt", "gt", "quot", "apos"].contains(&ent) || ent.starts_with('#'),
                "entity {ent:?}"
            );
            rest = &after[end + 1..];
        }
    };
    while i < b.len() {
        if b[i] != b'<' {
            let j = svg[i..].find('<').map_or(b.len(), |k| i + k);
            let text = &svg[i..j];
            if stack.is_empty() {
                assert!(text.trim().is_empty(), "text outside the root: {text:?}");
            }
            check_text(text);
            i = j;
            continue;
        }
        if svg[i..].starts_with("<?") {
            i += svg[i..].find("?>").expect("unterminated <?") + 2;
            continue;
        }
        if svg[i..].starts_with("<!--") {
            i += svg[i..].find("-->").expect("unterminated comment") + 3;
            continue;
        }
        // A tag: find its end outside quotes.
        let mut j = i + 1;
        let mut quote = None;
        while j < b.len() {
            match (quote, b[j]) {
                (None, b'"') | (None, b'\'') => quote = Some(b[j]),
                (Some(q), c) if c == q => quote = None,
                (None, b'>') => break,
                (None, b'<') => panic!("'<' inside a tag at byte {j}"),
                _ => {}
            }
            j += 1;
        }
        assert!(j < b.len(), "unterminated tag at byte {i}");
        let tag = &svg[i + 1..j];
        i = j + 1;
        if let Some(name) = tag.strip_prefix('/') {
            let (open, _) = stack
                .pop()
                .unwrap_or_else(|| panic!("</{name}> without an open tag"));
            assert_eq!(open, name.trim(), "mismatched end tag");
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name_end = body.find(char::is_whitespace).unwrap_or(body.len());
        let name = &body[..name_end];
        assert!(
            !name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || ":-_".contains(c)),
            "tag name {name:?}"
        );
        // Attributes: name="value" pairs, unique.
        let mut attrs: HashMap<String, String> = HashMap::new();
        let mut rest = body[name_end..].trim_start();
        while !rest.is_empty() {
            let eq = rest
                .find('=')
                .unwrap_or_else(|| panic!("attribute without value in <{tag}>"));
            let key = rest[..eq].trim().to_string();
            assert!(
                !key.is_empty() && !key.contains(char::is_whitespace),
                "attribute name {key:?}"
            );
            let v = rest[eq + 1..].trim_start();
            let q = v.chars().next().expect("attribute value");
            assert!(q == '"' || q == '\'', "unquoted attribute {key} in <{tag}>");
            let close = v[1..].find(q).expect("unterminated attribute value") + 1;
            let value = v[1..close].to_string();
            assert!(!value.contains('<'), "'<' in an attribute");
            check_text(&value);
            assert!(
                attrs.insert(key.clone(), value).is_none(),
                "duplicate attribute {key}"
            );
            rest = v[close + 1..].trim_start();
        }
        if stack.is_empty() {
            roots += 1;
            assert_eq!(name, "svg", "root element");
        }
        if name == "circle" {
            let group = stack
                .iter()
                .rev()
                .find_map(|(_, id)| id.clone())
                .unwrap_or_default();
            *circles.entry(group).or_default() += 1;
            for k in ["cx", "cy", "r"] {
                let v: f64 = attrs[k]
                    .parse()
                    .unwrap_or_else(|_| panic!("circle {k} = {}", attrs[k]));
                assert!(v.is_finite());
            }
        }
        if !self_closing {
            let id = (name == "g").then(|| attrs.get("id").cloned()).flatten();
            stack.push((name.to_string(), id));
        }
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    assert_eq!(roots, 1);
    circles
}

/// Discs cut by the plane x[axis] = origin + L/2, counted by brute force over image shifts
/// −2..=2 on all axes: |h| < r and the disc properly meets the face rectangle.
fn direct_count(scene: &Scene, axis: usize) -> usize {
    let b = &scene.periodic_box;
    let (ua, va) = [(1, 2), (0, 2), (0, 1)][axis];
    let at = b.origin[axis] + 0.5 * b.edges[axis];
    let mut n = 0;
    for s in &scene.spheres {
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                for k in -2i32..=2 {
                    let sh = [i, j, k];
                    let c: Vec<f64> = (0..3).map(|a| s.centre[a] + sh[a] as f64 * b.edges[a]).collect();
                    let h = c[axis] - at;
                    let rho2 = s.radius * s.radius - h * h;
                    if h.abs() >= s.radius || rho2 <= 0.0 {
                        continue;
                    }
                    let du = (b.origin[ua] - c[ua])
                        .max(0.0)
                        .max(c[ua] - b.origin[ua] - b.edges[ua]);
                    let dv = (b.origin[va] - c[va])
                        .max(0.0)
                        .max(c[va] - b.origin[va] - b.edges[va]);
                    if du * du + dv * dv < rho2 {
                        n += 1;
                    }
                }
            }
        }
    }
    n
}

fn read_txt(path: &Path) -> Scene {
    let bytes = std::fs::read(path).unwrap();
    foamexport_text::text_format::parse_text(path, &bytes, &ReadOptions::default()).unwrap()
}

fn assert_preview(svg_path: &Path, scene: &Scene) {
    let svg = std::fs::read_to_string(svg_path).unwrap_or_else(|e| panic!("{}: {e}", svg_path.display()));
    let circles = check_xml(&svg);
    for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
        let want = direct_count(scene, axis);
        let api = foamexport::preview::slice_discs(
            scene,
            axis,
            foamexport::preview::mid_plane(&scene.periodic_box, axis),
        );
        assert_eq!(api.len(), want, "slice_discs vs direct count, plane {name}");
        let got = circles.get(&format!("discs-{name}")).copied().unwrap_or(0);
        assert_eq!(got, want, "circles in plane {name}");
    }
    assert_eq!(
        circles.values().sum::<usize>(),
        (0..3).map(|a| direct_count(scene, a)).sum::<usize>()
    );
    assert!(svg.contains("µm") || svg.contains(" mm"), "no scale bar label");
    assert!(svg.contains("solid (foam skeleton)") && svg.contains("bubbles"));
}

#[test]
fn generated_rev_writes_preview_with_one_circle_per_cut() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "-n",
            "40",
            "--seed",
            "2",
            "--preview",
            "-q",
            "-o",
            "x",
            "--format",
            "txt",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files_in(dir.path()), ["x.report.json", "x.txt", "x_preview.svg"]);
    let scene = read_txt(&dir.path().join("x.txt"));
    assert_preview(&dir.path().join("x_preview.svg"), &scene);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("x.report.json")).unwrap()).unwrap();
    let outputs = report["outputs"].as_array().unwrap();
    assert!(outputs
        .iter()
        .any(|p| p.as_str().unwrap().ends_with("x_preview.svg")));
}

/// Spheres across a side, through a corner, exactly tangent to a mid plane, and a
/// non-cubic box with its origin off zero: the images are counted right.
#[test]
fn images_across_sides_and_corners_are_drawn() {
    let dir = tempfile::tempdir().unwrap();
    // Box 1 mm × 1.2 mm × 0.9 mm; a plain list takes --box and an origin of 0.
    let list = "\
0.05e-3 0.05e-3 0.05e-3 0.3e-3
0.5e-3 0.6e-3 0.2e-3 0.25e-3
0.95e-3 0.6e-3 0.45e-3 0.2e-3
0.3e-3 1.15e-3 0.85e-3 0.32e-3
0.7e-3 0.3e-3 0.7e-3 0.25e-3
";
    std::fs::write(dir.path().join("s.xyz"), list).unwrap();
    let o = run_in(
        dir.path(),
        &[
            "-i",
            "s.xyz",
            "--box",
            "1e-3,1.2e-3,0.9e-3",
            "--preview",
            "-q",
            "-o",
            "s",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = read_txt(&dir.path().join("s.txt"));
    assert_preview(&dir.path().join("s_preview.svg"), &scene);
    // Sphere 2 is centred in the plane z = 0.45 mm and crosses the side x = L: drawn with
    // its image. Sphere 1 is tangent to that plane (|h| = r): not drawn.
    let z = foamexport::preview::slice_discs(&scene, 2, 0.45e-3);
    assert!(z.iter().filter(|d| d.sphere == 2).count() >= 2, "{z:?}");
    assert!(!z.iter().any(|d| d.sphere == 1), "{z:?}");
}

#[test]
fn failed_run_leaves_no_preview() {
    let dir = tempfile::tempdir().unwrap();
    let input = root().join("fixtures/svpgen/0_sphin.txt");
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![root().join("tests/plugins")];
    dirs.extend(std::env::split_paths(&path));
    let o = bin()
        .current_dir(dir.path())
        .args([
            "-i",
            input.to_str().unwrap(),
            "--format",
            "txt,fails",
            "--preview",
            "-o",
            "out",
            "-q",
        ])
        .env("PATH", std::env::join_paths(dirs).unwrap())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(7), "{}", stderr(&o));
    assert!(files_in(dir.path()).is_empty(), "{:?}", files_in(dir.path()));
    // An unknown format fails before anything is made.
    let o = run_in(
        dir.path(),
        &["-n", "20", "--format", "nosuch", "--preview", "-o", "y", "-q"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(files_in(dir.path()).is_empty(), "{:?}", files_in(dir.path()));
}

#[test]
fn without_preview_no_preview_svg() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["-n", "20", "--seed", "3", "-q", "-o", "x"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files_in(dir.path()), ["x.report.json", "x.txt"]);
}
