//! From a parsed Part 21 file to solids of exact faces, checking the structure on the way:
//! every reference resolves and has the expected type, every loop closes, every REAL that
//! is a coordinate or length is a REAL, every edge of a closed shell is used by exactly two
//! oriented edges of the shell's faces with opposite senses, and no edge is a closed circle.
//!
//! Orientation rules applied (ISO 10303-42, as OCC reads them): an `ORIENTED_EDGE`'s sense is
//! composed with its `FACE_BOUND`'s orientation and, in a void, with the
//! `ORIENTED_CLOSED_SHELL`'s; loops then have the face on their left seen from the face's
//! topological normal, which is the surface normal when `same_sense` is `.T.`.

use crate::geom::{ccw_angle, Arc, HalfEdge, V3};
use crate::parser::{Record, Value, P21};
use std::collections::HashMap;

/// The surface of a face, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SurfaceM {
    /// Sphere (centre, radius); surface normal points away from the centre.
    Sphere(V3, f64),
    /// Plane through a point with unit normal.
    Plane(V3, V3),
}

/// A face as used by its solid.
#[derive(Debug, Clone)]
pub struct FaceM {
    /// Surface.
    pub surface: SurfaceM,
    /// Whether the face's (outward) normal is the surface normal.
    pub same_sense: bool,
    /// Loops with the face on the left seen from the face's outward normal.
    pub loops: Vec<Vec<HalfEdge>>,
}

/// A solid: its name and shells (outer first, then voids, all oriented outward of the
/// material).
#[derive(Debug, Clone)]
pub struct SolidM {
    /// `MANIFOLD_SOLID_BREP` name.
    pub name: String,
    /// Shells of faces.
    pub shells: Vec<Vec<FaceM>>,
}

/// What the file holds.
#[derive(Debug, Clone, Default)]
pub struct Model {
    /// Solids in file order.
    pub solids: Vec<SolidM>,
    /// Entity instances.
    pub entities: usize,
    /// Distinct `ADVANCED_FACE`s used by the solids.
    pub faces: usize,
    /// Distinct `EDGE_CURVE`s used by the solids.
    pub edges: usize,
    /// Length unit in metres (1 or 1e-3 …).
    pub unit: f64,
    /// Declared uncertainty, metres.
    pub uncertainty: Option<f64>,
    /// Largest distance of an edge's vertices from its circle, metres.
    pub max_vertex_deviation: f64,
}

struct Ctx<'a> {
    p: &'a P21,
    unit: f64,
    edges: HashMap<usize, HalfEdge>,
    faces_seen: HashMap<usize, ()>,
    max_dev: f64,
}

fn rec<'a>(p: &'a P21, id: usize, want: &str) -> Result<&'a Record, String> {
    let r = p
        .get(id)
        .ok_or_else(|| format!("#{id} is referenced but not defined"))?;
    r.iter()
        .find(|x| x.name == want)
        .ok_or_else(|| format!("#{id} is {} where {want} was expected", r[0].name))
}

fn arg(r: &Record, i: usize) -> Result<&Value, String> {
    r.args
        .get(i)
        .ok_or_else(|| format!("{} has no parameter {}", r.name, i + 1))
}

fn as_ref(r: &Record, i: usize) -> Result<usize, String> {
    match arg(r, i)? {
        Value::Ref(x) => Ok(*x),
        v => Err(format!(
            "{} parameter {} is {v:?}, not a reference",
            r.name,
            i + 1
        )),
    }
}

fn as_real(r: &Record, i: usize) -> Result<f64, String> {
    match arg(r, i)? {
        Value::Real(x) => Ok(*x),
        v => Err(format!("{} parameter {} is {v:?}, not a REAL", r.name, i + 1)),
    }
}

fn as_bool(r: &Record, i: usize) -> Result<bool, String> {
    match arg(r, i)? {
        Value::Enum(e) if e == "T" => Ok(true),
        Value::Enum(e) if e == "F" => Ok(false),
        v => Err(format!("{} parameter {} is {v:?}, not .T./.F.", r.name, i + 1)),
    }
}

fn as_list(r: &Record, i: usize) -> Result<&[Value], String> {
    match arg(r, i)? {
        Value::List(l) => Ok(l),
        v => Err(format!("{} parameter {} is {v:?}, not a list", r.name, i + 1)),
    }
}

fn ref_list(r: &Record, i: usize) -> Result<Vec<usize>, String> {
    as_list(r, i)?
        .iter()
        .map(|v| match v {
            Value::Ref(x) => Ok(*x),
            v => Err(format!("{} list holds {v:?}, not a reference", r.name)),
        })
        .collect()
}

fn triple(p: &P21, id: usize, name: &str) -> Result<V3, String> {
    let r = rec(p, id, name)?;
    let l = as_list(r, 1)?;
    let mut v = V3::zeros();
    if l.len() != 3 {
        return Err(format!("#{id} {name} has {} coordinates", l.len()));
    }
    for (k, x) in l.iter().enumerate() {
        v[k] = match x {
            Value::Real(x) => *x,
            other => return Err(format!("#{id} {name} coordinate {other:?} is not a REAL")),
        };
    }
    Ok(v)
}

impl Ctx<'_> {
    fn point(&self, id: usize) -> Result<V3, String> {
        Ok(triple(self.p, id, "CARTESIAN_POINT")? * self.unit)
    }

    fn direction(&self, id: usize) -> Result<V3, String> {
        let d = triple(self.p, id, "DIRECTION")?;
        if d.norm() == 0.0 {
            return Err(format!("#{id} DIRECTION is zero"));
        }
        Ok(d.normalize())
    }

    /// (location, axis, ref direction) of an AXIS2_PLACEMENT_3D.
    fn placement(&self, id: usize) -> Result<(V3, V3), String> {
        let r = rec(self.p, id, "AXIS2_PLACEMENT_3D")?;
        let loc = self.point(as_ref(r, 1)?)?;
        let axis = match arg(r, 2)? {
            Value::Unset => V3::z(),
            _ => self.direction(as_ref(r, 2)?)?,
        };
        Ok((loc, axis))
    }

    fn vertex(&self, id: usize) -> Result<V3, String> {
        let r = rec(self.p, id, "VERTEX_POINT")?;
        self.point(as_ref(r, 1)?)
    }

    /// The edge curve `id` as a forward half-edge.
    fn edge(&mut self, id: usize) -> Result<HalfEdge, String> {
        if let Some(h) = self.edges.get(&id) {
            return Ok(*h);
        }
        let r = rec(self.p, id, "EDGE_CURVE")?;
        let p0 = self.vertex(as_ref(r, 1)?)?;
        let p1 = self.vertex(as_ref(r, 2)?)?;
        let cid = as_ref(r, 3)?;
        let same = as_bool(r, 4)?;
        let c = self
            .p
            .get(cid)
            .ok_or_else(|| format!("#{cid} is referenced but not defined"))?;
        let h = match c[0].name.as_str() {
            "CIRCLE" => {
                if as_ref(r, 1)? == as_ref(r, 2)? {
                    return Err(format!(
                        "#{id} EDGE_CURVE is a closed circle (readers reject it: split it)"
                    ));
                }
                let (q, mut n) = self.placement(as_ref(&c[0], 1)?)?;
                let rho = as_real(&c[0], 2)? * self.unit;
                if !same {
                    n = -n;
                }
                for p in [p0, p1] {
                    let d = p - q;
                    let dev = (d.dot(&n)).abs().max((d.norm() - rho).abs());
                    self.max_dev = self.max_dev.max(dev);
                }
                let a0 = (p0 - q) - n * n.dot(&(p0 - q));
                let a1 = (p1 - q) - n * n.dot(&(p1 - q));
                let sweep = ccw_angle(&a0, &a1, &n);
                if sweep <= 0.0 {
                    return Err(format!("#{id} EDGE_CURVE arc has zero sweep"));
                }
                HalfEdge {
                    p0,
                    p1,
                    arc: Some(Arc { q, n, rho, sweep }),
                }
            }
            "LINE" => {
                let lp = self.point(as_ref(&c[0], 1)?)?;
                let dir = (p1 - p0).normalize();
                let off = (p0 - lp) - dir * dir.dot(&(p0 - lp));
                self.max_dev = self.max_dev.max(off.norm());
                HalfEdge { p0, p1, arc: None }
            }
            other => return Err(format!("#{cid} curve {other} is not CIRCLE or LINE")),
        };
        self.edges.insert(id, h);
        Ok(h)
    }

    fn surface(&self, id: usize) -> Result<SurfaceM, String> {
        let r = self
            .p
            .get(id)
            .ok_or_else(|| format!("#{id} is referenced but not defined"))?;
        match r[0].name.as_str() {
            "SPHERICAL_SURFACE" => {
                let (c, _) = self.placement(as_ref(&r[0], 1)?)?;
                Ok(SurfaceM::Sphere(c, as_real(&r[0], 2)? * self.unit))
            }
            "PLANE" => {
                let (p, n) = self.placement(as_ref(&r[0], 1)?)?;
                Ok(SurfaceM::Plane(p, n))
            }
            other => Err(format!("#{id} surface {other} is not SPHERICAL_SURFACE or PLANE")),
        }
    }

    /// A closed shell (`orient` false for a reversed void) with its edge-use check.
    fn shell(&mut self, id: usize, orient: bool) -> Result<Vec<FaceM>, String> {
        let r = rec(self.p, id, "CLOSED_SHELL")?;
        let mut uses: HashMap<usize, [u32; 2]> = HashMap::new();
        let mut faces = Vec::new();
        for fid in ref_list(r, 1)? {
            let f = rec(self.p, fid, "ADVANCED_FACE")?;
            self.faces_seen.insert(fid, ());
            let surface = self.surface(as_ref(f, 2)?)?;
            let same_sense = as_bool(f, 3)? == orient;
            let mut loops = Vec::new();
            for bid in ref_list(f, 1)? {
                let br = &self
                    .p
                    .get(bid)
                    .ok_or_else(|| format!("#{bid} is referenced but not defined"))?[0];
                if br.name != "FACE_BOUND" && br.name != "FACE_OUTER_BOUND" {
                    return Err(format!("#{bid} is {} where a FACE_BOUND was expected", br.name));
                }
                let bo = as_bool(br, 2)?;
                let lr = rec(self.p, as_ref(br, 1)?, "EDGE_LOOP")?;
                let mut lp = Vec::new();
                for oid in ref_list(lr, 1)? {
                    let o = rec(self.p, oid, "ORIENTED_EDGE")?;
                    let eid = as_ref(o, 3)?;
                    // Three senses composed: an odd number of `.T.` means forward.
                    let fwd = as_bool(o, 4)? ^ bo ^ orient;
                    let h = self.edge(eid)?;
                    uses.entry(eid).or_default()[usize::from(!fwd)] += 1;
                    lp.push(if fwd { h } else { h.reversed() });
                }
                if bo ^ orient {
                    lp.reverse();
                }
                if lp.is_empty() {
                    return Err(format!("#{bid}: empty loop"));
                }
                for i in 0..lp.len() {
                    let a = lp[i].p1;
                    let b = lp[(i + 1) % lp.len()].p0;
                    if a != b {
                        return Err(format!(
                            "face #{fid}: loop #{} does not close (gap {:e} m)",
                            as_ref(br, 1)?,
                            (a - b).norm()
                        ));
                    }
                }
                loops.push(lp);
            }
            faces.push(FaceM {
                surface,
                same_sense,
                loops,
            });
        }
        let mut bad: Vec<_> = uses.iter().filter(|(_, u)| **u != [1, 1]).collect();
        bad.sort();
        if let Some((e, u)) = bad.first() {
            return Err(format!(
                "shell #{id} is not closed: {} edge(s) not used once in each sense, e.g. #{e} ({} forward, {} reversed)",
                bad.len(),
                u[0],
                u[1]
            ));
        }
        Ok(faces)
    }
}

/// Length unit (metres per file unit) and uncertainty (file units) from the contexts.
fn units(p: &P21) -> (f64, Option<f64>) {
    let mut unit = None;
    let mut unc = None;
    for &id in &p.order {
        let recs = p.get(id).unwrap_or(&[]);
        if recs.iter().any(|r| r.name == "LENGTH_UNIT") {
            if let Some(si) = recs.iter().find(|r| r.name == "SI_UNIT") {
                let scale = match si.args.first() {
                    Some(Value::Enum(e)) if e == "MILLI" => 1e-3,
                    Some(Value::Enum(e)) if e == "CENTI" => 1e-2,
                    Some(Value::Enum(e)) if e == "MICRO" => 1e-6,
                    Some(Value::Enum(e)) if e == "KILO" => 1e3,
                    _ => 1.0,
                };
                unit.get_or_insert(scale);
            }
        }
        if let Some(r) = recs.iter().find(|r| r.name == "UNCERTAINTY_MEASURE_WITH_UNIT") {
            if let Some(Value::Typed(_, v)) = r.args.first() {
                if let Some(Value::Real(x)) = v.first() {
                    unc.get_or_insert(*x);
                }
            }
        }
    }
    (unit.unwrap_or(1.0), unc)
}

/// Build the model of every solid in the file, or say what is wrong with its structure.
pub fn model(p: &P21) -> Result<Model, String> {
    if let Some((from, to)) = p.unresolved().first() {
        return Err(format!(
            "{} unresolved reference(s), e.g. #{to} in #{from}",
            p.unresolved().len()
        ));
    }
    let (unit, unc) = units(p);
    let mut cx = Ctx {
        p,
        unit,
        edges: HashMap::new(),
        faces_seen: HashMap::new(),
        max_dev: 0.0,
    };
    let mut solids = Vec::new();
    for &id in &p.order {
        let Some(r) = p.get(id).and_then(|r| r.first()) else {
            continue;
        };
        match r.name.as_str() {
            "MANIFOLD_SOLID_BREP" | "BREP_WITH_VOIDS" => {
                let name = match arg(r, 0)? {
                    Value::Str(s) => s.clone(),
                    _ => String::new(),
                };
                let mut shells = vec![cx
                    .shell(as_ref(r, 1)?, true)
                    .map_err(|e| format!("{name}: {e}"))?];
                if r.name == "BREP_WITH_VOIDS" {
                    for v in ref_list(r, 2)? {
                        let o = rec(p, v, "ORIENTED_CLOSED_SHELL")?;
                        let orient = as_bool(o, 3)?;
                        shells.push(
                            cx.shell(as_ref(o, 2)?, orient)
                                .map_err(|e| format!("{name}: {e}"))?,
                        );
                    }
                }
                solids.push(SolidM { name, shells });
            }
            _ => {}
        }
    }
    if solids.is_empty() {
        return Err("no MANIFOLD_SOLID_BREP in the file".into());
    }
    Ok(Model {
        solids,
        entities: p.order.len(),
        faces: cx.faces_seen.len(),
        edges: cx.edges.len(),
        unit,
        uncertainty: unc.map(|u| u * unit),
        max_vertex_deviation: cx.max_dev,
    })
}
