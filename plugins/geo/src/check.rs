//! Checks of a `.geo` script written by us: the statements parse, every file it merges exists
//! (a merged STEP is checked by the STEP plugin's own check), every volume it names exists, and
//! the physical groups cover both regions and all seven patches. Optionally
//! ([`mesh_check`]) gmsh meshes it and the meshed volumes are compared with the exact ones.

use crate::script::GROUPS;
use foamexport_api::{CheckOutcome, PluginError};
use std::collections::BTreeMap;
use std::path::Path;

/// One statement of the script: its text (comments removed) and first line number.
#[derive(Debug, Clone, PartialEq)]
pub struct Statement {
    /// Text without the trailing `;`, whitespace-trimmed.
    pub text: String,
    /// 1-based line where it starts.
    pub line: usize,
}

/// Split a script into statements at `;` outside strings and comments. `For`/`If` headers and
/// `EndFor`/`EndIf`/`Else` come out as statements of their own too, joined to the next one —
/// good enough for the structural checks here.
pub fn statements(text: &str) -> Result<Vec<Statement>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut start = 1;
    let mut line = 1;
    let mut chars = text.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if c == '\n' {
            line += 1;
        }
        if in_str {
            cur.push(c);
            if c == '"' {
                in_str = false;
            }
            continue;
        }
        match c {
            '"' => {
                in_str = true;
                cur.push(c);
            }
            '/' if chars.peek() == Some(&'/') => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        line += 1;
                        cur.push(' ');
                        break;
                    }
                }
            }
            ';' => {
                let t = cur.trim().to_string();
                if !t.is_empty() {
                    out.push(Statement { text: t, line: start });
                }
                cur.clear();
                start = line;
            }
            _ => {
                if cur.trim().is_empty() && !c.is_whitespace() {
                    start = line;
                }
                cur.push(c);
            }
        }
    }
    if in_str {
        return Err(format!("line {start}: unterminated string"));
    }
    let rest = cur.trim();
    if !rest.is_empty() && !rest.ends_with("EndFor") && !rest.ends_with("EndIf") {
        return Err(format!("line {start}: statement without ';': {rest:?}"));
    }
    Ok(out)
}

fn quoted(s: &str) -> Option<&str> {
    let a = s.find('"')?;
    let b = s[a + 1..].find('"')?;
    Some(&s[a + 1..a + 1 + b])
}

/// The `a:b` range of a statement like `fluid() = {1:7}` → (1, 7).
fn range(s: &str) -> Option<(usize, usize)> {
    let a = s.find('{')?;
    let b = s.find('}')?;
    let (x, y) = s[a + 1..b].split_once(':')?;
    Some((x.trim().parse().ok()?, y.trim().parse().ok()?))
}

/// The comma-separated items between the first `{` and the following `}` of a statement.
fn list_of(s: &str) -> Vec<&str> {
    match (s.find('{'), s.find('}')) {
        (Some(a), Some(b)) if a < b => s[a + 1..b]
            .split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .collect(),
        _ => Vec::new(),
    }
}

/// The structural check of script `file` (text `text`).
pub fn script_check(file: &Path, text: &str) -> CheckOutcome {
    let mut figures = BTreeMap::new();
    let mut problems = Vec::new();
    let sts = match statements(text) {
        Ok(s) => s,
        Err(e) => {
            return CheckOutcome {
                name: "geo-script".into(),
                file: file.to_path_buf(),
                passed: false,
                figures,
                message: format!("{}: {e}", file.display()),
            }
        }
    };
    figures.insert("statements".into(), sts.len() as f64);
    let dir = file.parent().unwrap_or(Path::new("."));
    let mut merged = Vec::new();
    for s in &sts {
        if s.text.starts_with("Merge") {
            match quoted(&s.text) {
                Some(f) => {
                    let p = dir.join(f);
                    if !p.is_file() {
                        problems.push(format!(
                            "line {}: merged file {} does not exist",
                            s.line,
                            p.display()
                        ));
                    }
                    merged.push(p);
                }
                None => problems.push(format!("line {}: Merge without a file name", s.line)),
            }
        }
    }
    for (k, name) in GROUPS.iter().enumerate() {
        let kind = if k < 2 {
            "Physical Volume"
        } else {
            "Physical Surface"
        };
        let want = format!("{kind}(\"{name}\", {})", k + 1);
        if !sts.iter().any(|s| s.text.contains(&want)) {
            problems.push(format!("no {want} group"));
        }
    }
    let fluid = sts
        .iter()
        .find(|s| s.text.starts_with("fluid() = {") && s.text.contains(':'));
    let solid = sts
        .iter()
        .find(|s| s.text.starts_with("solid() = {") && s.text.contains(':'));
    if let Some(step) = merged.iter().find(|p| p.extension().is_some_and(|e| e == "step")) {
        // Step mode: surface loops of the merged model's faces, volumes of defined loops, and
        // the fluid and solid ranges covering exactly those volumes.
        let faces = std::fs::read_to_string(step)
            .map(|t| t.matches("=ADVANCED_FACE(").count())
            .unwrap_or(0);
        figures.insert("faces".into(), faces as f64);
        if !text.contains(&format!("If (#surfaces() != {faces})")) {
            problems.push(format!("no guard on the {faces} surfaces of {}", step.display()));
        }
        let mut loops = 0usize;
        let mut volumes = 0usize;
        for s in &sts {
            let t = s.text.trim_start_matches("EndIf").trim();
            if let Some(rest) = t.strip_prefix("Surface Loop(") {
                loops += 1;
                let tag: Option<usize> = rest.split(')').next().and_then(|x| x.parse().ok());
                if tag != Some(loops) {
                    problems.push(format!(
                        "line {}: surface loops are not numbered 1, 2, … in order",
                        s.line
                    ));
                }
                let ids: Vec<Option<usize>> = list_of(t).into_iter().map(|x| x.parse().ok()).collect();
                if ids.is_empty() || ids.iter().any(|x| !x.is_some_and(|x| (1..=faces).contains(&x))) {
                    problems.push(format!(
                        "line {}: a surface loop names a surface that is not one of the {faces} faces",
                        s.line
                    ));
                }
            } else if let Some(rest) = t.strip_prefix("Volume(") {
                volumes += 1;
                let tag: Option<usize> = rest.split(')').next().and_then(|x| x.parse().ok());
                let ids: Vec<Option<usize>> = list_of(t).into_iter().map(|x| x.parse().ok()).collect();
                if tag != Some(volumes)
                    || ids.is_empty()
                    || ids.iter().any(|x| !x.is_some_and(|x| (1..=loops).contains(&x)))
                {
                    problems.push(format!(
                        "line {}: volume {volumes} is not made of defined surface loops",
                        s.line
                    ));
                }
            }
        }
        figures.insert("volumes".into(), volumes as f64);
        match (
            fluid.and_then(|s| range(&s.text)),
            solid.and_then(|s| range(&s.text)),
        ) {
            (Some((1, nf)), Some((a, b))) if nf >= 1 && a == nf + 1 && b == volumes && b > nf => {}
            (f, sd) => problems.push(format!(
                "volume ranges fluid {f:?} / solid {sd:?} do not cover the {volumes} volumes"
            )),
        }
    } else {
        // Occ mode: spheres 2..=n+1 defined and fragmented with the box.
        // A sphere's statement follows the `}` that closes the previous one's `Rotate` block
        // (the splitter cuts at the `;` inside it).
        fn sphere_text(s: &Statement) -> Option<(usize, &str)> {
            let t = s.text.trim_start_matches(|c: char| c == '}' || c.is_whitespace());
            t.starts_with("Sphere(").then_some((s.line, t))
        }
        let spheres = sts.iter().filter_map(sphere_text).count();
        figures.insert("spheres".into(), spheres as f64);
        let boxes = sts.iter().filter(|s| s.text.starts_with("Box(1)")).count();
        let frag = format!(
            "BooleanFragments{{ Volume{{1}}; Delete; }}{{ Volume{{2:{}}}; Delete; }}",
            spheres + 1
        );
        if boxes != 1 {
            problems.push("no Box(1)".into());
        }
        if spheres == 0 || !text.contains(&frag) {
            problems.push(format!("the {spheres} spheres are not fragmented with the box"));
        }
        for (k, (line, t)) in sts.iter().filter_map(sphere_text).enumerate() {
            if !t.starts_with(&format!("Sphere({})", k + 2)) {
                problems.push(format!("line {line}: sphere tags are not 2, 3, … in order"));
                break;
            }
        }
    }
    let passed = problems.is_empty();
    CheckOutcome {
        name: "geo-script".into(),
        file: file.to_path_buf(),
        passed,
        figures,
        message: if passed {
            format!(
                "{} statements; merged files exist; volumes and the 9 physical groups (fluid, solid, interface, 6 sides) defined",
                sts.len()
            )
        } else {
            problems.join("; ")
        },
    }
}

/// Volumes of physical volumes 1 (fluid) and 2 (solid) of an ASCII msh 2.2 file, in the
/// file's unit cubed.
pub fn msh22_volumes(text: &str) -> Result<(f64, f64, usize), String> {
    let mut lines = text.lines();
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let (mut f, mut s, mut n) = (0.0, 0.0, 0);
    while let Some(l) = lines.next() {
        match l.trim() {
            "$Nodes" => {
                let count: usize = lines
                    .next()
                    .and_then(|x| x.trim().parse().ok())
                    .ok_or("bad $Nodes")?;
                for _ in 0..count {
                    let v: Vec<f64> = lines
                        .next()
                        .ok_or("short $Nodes")?
                        .split_whitespace()
                        .map(|x| x.parse::<f64>().map_err(|e| e.to_string()))
                        .collect::<Result<_, _>>()?;
                    if v.len() < 4 {
                        return Err("bad node line".into());
                    }
                    index.insert(v[0] as usize, nodes.len());
                    nodes.push([v[1], v[2], v[3]]);
                }
            }
            "$Elements" => {
                let count: usize = lines
                    .next()
                    .and_then(|x| x.trim().parse().ok())
                    .ok_or("bad $Elements")?;
                for _ in 0..count {
                    let v: Vec<usize> = lines
                        .next()
                        .ok_or("short $Elements")?
                        .split_whitespace()
                        .map(|x| x.parse::<usize>().map_err(|e| e.to_string()))
                        .collect::<Result<_, _>>()?;
                    // Type 4: 4-node tetrahedron; type 11: 10-node (second order).
                    let want = match v.get(1) {
                        Some(4) => 4,
                        Some(11) => 10,
                        _ => continue,
                    };
                    if v.len() < 4 {
                        return Err("bad element line".into());
                    }
                    let ntags = v[2];
                    let phys = v[3];
                    let ids = v.get(3 + ntags..).ok_or("bad element line")?;
                    if ids.len() != want {
                        return Err("bad tetrahedron".into());
                    }
                    let p: Vec<[f64; 3]> = ids
                        .iter()
                        .map(|i| index.get(i).map(|&k| nodes[k]).ok_or("unknown node"))
                        .collect::<Result<_, _>>()?;
                    let vol = if want == 4 {
                        let d = |a: [f64; 3], b: [f64; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                        det(d(p[0], p[1]), d(p[0], p[2]), d(p[0], p[3])).abs() / 6.0
                    } else {
                        quadratic_tet_volume(&p)
                    };
                    n += 1;
                    match phys {
                        1 => f += vol,
                        2 => s += vol,
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    Ok((f, s, n))
}

fn det(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

/// Volume of a 10-node tetrahedron (gmsh order: corners 0–3, then mid-edge nodes of edges
/// 0–1, 1–2, 2–0, 3–0, 3–2, 3–1): ∫ det J over the reference element by Keast's degree-3 rule,
/// exact because det J of a quadratic map is cubic.
fn quadratic_tet_volume(p: &[[f64; 3]]) -> f64 {
    const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)];
    let rule: [([f64; 4], f64); 5] = [
        ([0.25; 4], -0.8),
        ([0.5, 1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0], 0.45),
        ([1.0 / 6.0, 0.5, 1.0 / 6.0, 1.0 / 6.0], 0.45),
        ([1.0 / 6.0, 1.0 / 6.0, 0.5, 1.0 / 6.0], 0.45),
        ([1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0, 0.5], 0.45),
    ];
    let mut vol = 0.0;
    for (l, w) in rule {
        // ∂x/∂L_k of x = Σ L_i(2L_i − 1) x_i + Σ 4 L_i L_j x_ij, then the chain rule for
        // (ξ, η, ζ) = (L1, L2, L3), L0 = 1 − ξ − η − ζ: ∂/∂ξ_k = ∂/∂L_k − ∂/∂L_0.
        let mut dl = [[0.0; 3]; 4];
        for (i, d) in dl.iter_mut().enumerate() {
            for c in 0..3 {
                d[c] += (4.0 * l[i] - 1.0) * p[i][c];
            }
        }
        for (m, &(i, j)) in EDGES.iter().enumerate() {
            for c in 0..3 {
                dl[i][c] += 4.0 * l[j] * p[4 + m][c];
                dl[j][c] += 4.0 * l[i] * p[4 + m][c];
            }
        }
        let col = |k: usize| std::array::from_fn(|c| dl[k][c] - dl[0][c]);
        vol += w * det(col(1), col(2), col(3)) / 6.0;
    }
    vol.abs()
}

/// Mesh `file` with the `gmsh` binary on PATH and compare the tetrahedra volumes (m³, after
/// dividing by `unit³`) with `exact` = (fluid, solid) within `rel_tol`.
pub fn mesh_check(
    file: &Path,
    exact: (f64, f64),
    unit_m: f64,
    rel_tol: f64,
) -> Result<CheckOutcome, PluginError> {
    let dir = tempfile::tempdir().map_err(|e| PluginError::io(std::env::temp_dir(), e))?;
    let msh = dir.path().join("check.msh");
    let t = std::time::Instant::now();
    let run = std::process::Command::new("gmsh")
        .arg(file)
        .args(["-3", "-format", "msh22", "-o"])
        .arg(&msh)
        .output()
        .map_err(|e| PluginError::BadInput(format!("geo: --check-mesh needs gmsh on PATH: {e}")))?;
    let secs = t.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&msh).unwrap_or_default();
    drop(dir);
    let mut figures = BTreeMap::new();
    figures.insert("gmsh_seconds".into(), secs);
    let err = String::from_utf8_lossy(&run.stderr)
        .lines()
        .chain(String::from_utf8_lossy(&run.stdout).lines())
        .filter(|l| l.starts_with("Error"))
        .map(str::to_string)
        .collect::<Vec<_>>();
    let (f, s, n) = msh22_volumes(&text).unwrap_or((0.0, 0.0, 0));
    let (f, s) = (f * unit_m.powi(3), s * unit_m.powi(3));
    figures.insert("tetrahedra".into(), n as f64);
    figures.insert("fluid_volume".into(), f);
    figures.insert("solid_volume".into(), s);
    let ef = (f - exact.0) / exact.0;
    let es = (s - exact.1) / exact.1;
    figures.insert("fluid_rel_error".into(), ef);
    figures.insert("solid_rel_error".into(), es);
    let passed =
        run.status.success() && err.is_empty() && n > 0 && ef.abs() <= rel_tol && es.abs() <= rel_tol;
    Ok(CheckOutcome {
        name: "geo-mesh".into(),
        file: file.to_path_buf(),
        passed,
        figures,
        message: if passed {
            format!("gmsh -3: {n} tetrahedra in {secs:.1} s; fluid {f:.6e} m³ (rel {ef:.1e}), solid {s:.6e} m³ (rel {es:.1e})")
        } else {
            format!(
                "gmsh -3 (exit {:?}): {n} tetrahedra, fluid rel error {ef:.2e}, solid rel error {es:.2e} (limit {rel_tol}); {}",
                run.status.code(),
                err.join(" | ")
            )
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statements_skip_comments_and_keep_lines() {
        let s = statements("// a; b\nx = 1;\nMerge \"a;b.step\";\n").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].text, "Merge \"a;b.step\"");
        assert_eq!(s[1].line, 3);
    }

    #[test]
    fn unterminated_statement_is_an_error() {
        assert!(statements("x = 1").is_err());
    }

    /// A 10-node tetrahedron with straight edges has its corners' volume. Moving one mid-edge
    /// node by d adds δ(x) = 4 L1 L2 d to the map; ∇δ is rank one, so the volume grows by
    /// exactly the flux of δ through the faces holding both corners 1 and 2: with d = (t, t, t)
    /// that is +4·(t√3)·(area √3/2)/12 = t/2 through x + y + z = 1 and −4·t·(1/2)/12 = −t/6
    /// through z = 0 (∫ L1 L2 dA = area/12), t/3 in all — which a 4-node reading would miss.
    #[test]
    fn quadratic_tetrahedron_volume() {
        let c = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mid = |i: usize, j: usize| std::array::from_fn(|k| 0.5 * (c[i][k] + c[j][k]));
        let mut p: Vec<[f64; 3]> = c.to_vec();
        for (i, j) in [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)] {
            p.push(mid(i, j));
        }
        assert!((quadratic_tet_volume(&p) - 1.0 / 6.0).abs() < 1e-15);
        let t = 0.01;
        p[5] = [0.5 + t, 0.5 + t, t];
        let v = quadratic_tet_volume(&p);
        assert!((v - (1.0 / 6.0 + t / 3.0)).abs() < 1e-14, "{v}");
    }

    #[test]
    fn tetrahedron_volume_from_msh() {
        let m = "$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n$Elements\n1\n1 4 2 2 7 1 2 3 4\n$EndElements\n";
        let (f, s, n) = msh22_volumes(m).unwrap();
        assert_eq!((f, n), (0.0, 1));
        assert!((s - 1.0 / 6.0).abs() < 1e-15);
    }
}
