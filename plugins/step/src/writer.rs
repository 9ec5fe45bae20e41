//! The Part 21 file: header, the exact B-rep bodies, and the AP214 product / unit /
//! representation chain that OCC and gmsh need to find the shapes.
//!
//! Topology is shared wherever STEP allows it, so readers get one edge per B-rep edge:
//! one `VERTEX_POINT` per vertex, one `EDGE_CURVE` per edge (a full circle is always two
//! arcs: the B-rep splits it), one `EDGE_LOOP` per stored loop. A spherical patch is used by
//! F as stored (`same_sense .T.`, bounds `.T.`) and by S reversed (`same_sense .F.`, bounds
//! `.F.` on the same loops), two `ADVANCED_FACE`s on one `SPHERICAL_SURFACE`. A region's
//! components become one solid each: `MANIFOLD_SOLID_BREP` when it has no void,
//! `BREP_WITH_VOIDS` otherwise (voids as `ORIENTED_CLOSED_SHELL(.F.)` of a shell whose faces
//! point out of the void, which is what OCC's reader reverses).

use crate::entities::{logical, perpendicular, string, Data};
use crate::geom::point_in_sphere_face;
use crate::geom::{v3, V3};
use crate::nesting::{assign_voids, stored_loops};
use crate::{Body, Units};
use foamexport_brep::measure::region_volume;
use foamexport_brep::{Brep, Curve, Region, Surface};
use std::fmt::Write;

/// What the header says.
pub struct HeaderInfo {
    /// `FILE_NAME` name (the target file's base name).
    pub file_name: String,
    /// `FILE_DESCRIPTION` lines.
    pub description: Vec<String>,
}

/// Fixed `FILE_NAME` timestamp: the output must be byte-identical on reruns.
pub const TIMESTAMP: &str = "2000-01-01T00:00:00";

/// AP214 (automotive_design) schema name, as OCC writes it.
pub const SCHEMA: &str = "AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }";

/// Add the unit/uncertainty context and the product chain, then assemble the whole file.
///
/// `solids` are the `MANIFOLD_SOLID_BREP` ids; `min_edge` is the smallest box edge, metres.
///
/// Declared uncertainty: the power of ten 7 decades below the smallest box edge (in the file
/// unit: `1.E-10` m or `1.E-7` mm for a 1 mm cell), written exactly. Far above our rounding
/// (1e-15 relative), far below any feature a reader would mesh; for a 1 mm cell it is OCC's
/// default confusion tolerance (1e-7 mm).
pub fn finish(mut d: Data, solids: &[usize], units: Units, min_edge: f64, header: &HeaderInfo) -> String {
    let app = d.add("APPLICATION_CONTEXT('core data for automotive mechanical design processes')");
    d.add(&format!(
        "APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#{app})"
    ));
    let pc = d.add(&format!("PRODUCT_CONTEXT('',#{app},'mechanical')"));
    let prod = d.add(&format!(
        "PRODUCT('foam','foam','periodic foam REV: fluid and solid',(#{pc}))"
    ));
    d.add(&format!("PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,(#{prod}))"));
    let pdf = d.add(&format!("PRODUCT_DEFINITION_FORMATION('','',#{prod})"));
    let pdc = d.add(&format!(
        "PRODUCT_DEFINITION_CONTEXT('part definition',#{app},'design')"
    ));
    let pd = d.add(&format!("PRODUCT_DEFINITION('design','',#{pdf},#{pdc})"));
    let pds = d.add(&format!("PRODUCT_DEFINITION_SHAPE('','',#{pd})"));
    let prefix = match units {
        Units::Metre => "$",
        Units::Millimetre => ".MILLI.",
    };
    let len = d.add(&format!("(LENGTH_UNIT()NAMED_UNIT(*)SI_UNIT({prefix},.METRE.))"));
    let ang = d.add("(NAMED_UNIT(*)PLANE_ANGLE_UNIT()SI_UNIT($,.RADIAN.))");
    let sol = d.add("(NAMED_UNIT(*)SI_UNIT($,.STERADIAN.)SOLID_ANGLE_UNIT())");
    let decade = (min_edge * d.scale).log10().floor() as i32 - 7;
    let unc = d.add(&format!(
        "UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E{decade}),#{len},'distance_accuracy_value','confusion accuracy')"
    ));
    let ctx = d.add(&format!(
        "(GEOMETRIC_REPRESENTATION_CONTEXT(3)GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{unc}))\
         GLOBAL_UNIT_ASSIGNED_CONTEXT((#{len},#{ang},#{sol}))\
         REPRESENTATION_CONTEXT('Context #1','3D Context with UNIT and UNCERTAINTY'))"
    ));
    let ax = d.placement(&V3::zeros(), &V3::z(), &V3::x());
    let mut items = format!("#{ax}");
    for s in solids {
        let _ = write!(items, ",#{s}");
    }
    let rep = d.add(&format!(
        "ADVANCED_BREP_SHAPE_REPRESENTATION('foam',({items}),#{ctx})"
    ));
    d.add(&format!("SHAPE_DEFINITION_REPRESENTATION(#{pds},#{rep})"));

    let mut out = String::with_capacity(d.text().len() + 1024);
    out.push_str("ISO-10303-21;\nHEADER;\n");
    let desc: Vec<String> = header.description.iter().map(|s| string(s)).collect();
    let _ = writeln!(out, "FILE_DESCRIPTION(({}),'2;1');", desc.join(","));
    let _ = writeln!(
        out,
        "FILE_NAME({},'{TIMESTAMP}',('foamexport'),('foamexport'),'foamexport-step {}','foamexport {}','none');",
        string(&header.file_name),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(out, "FILE_SCHEMA(('{SCHEMA}'));");
    out.push_str("ENDSEC;\nDATA;\n");
    out.push_str(d.text());
    out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
    out
}

/// Caches so that each B-rep entity is written once.
struct Ids {
    vertex: Vec<usize>,
    edge: Vec<usize>,
    oriented: Vec<[usize; 2]>,
    loops: Vec<Vec<usize>>,
    surface: Vec<usize>,
    face: Vec<[usize; 2]>,
}

const NONE: usize = 0;

struct BrepWriter<'a> {
    b: &'a Brep,
    d: &'a mut Data,
    ids: Ids,
}

impl BrepWriter<'_> {
    fn vertex(&mut self, v: usize) -> usize {
        if self.ids.vertex[v] == NONE {
            let p = self.d.point(&v3(self.b.vertices[v].position));
            self.ids.vertex[v] = self.d.add(&format!("VERTEX_POINT('',#{p})"));
        }
        self.ids.vertex[v]
    }

    fn edge(&mut self, e: usize) -> usize {
        if self.ids.edge[e] != NONE {
            return self.ids.edge[e];
        }
        let ed = &self.b.edges[e];
        let (vs, ve) = (self.vertex(ed.start), self.vertex(ed.end));
        let ps = v3(self.b.vertices[ed.start].position);
        let pe = v3(self.b.vertices[ed.end].position);
        let curve = match ed.curve {
            Curve::Arc {
                centre,
                normal,
                radius,
                ..
            } => {
                let (q, n) = (v3(centre), v3(normal));
                let r0 = ps - q;
                let r0 = r0 - n * n.dot(&r0);
                let refd = if r0.norm() > 0.0 {
                    r0.normalize()
                } else {
                    perpendicular(&n)
                };
                let pl = self.d.placement(&q, &n, &refd);
                let r = self.d.length(radius);
                self.d.add(&format!("CIRCLE('',#{pl},{r})"))
            }
            Curve::Segment => {
                let p = self.d.point(&ps);
                let dir = self.d.direction(&(pe - ps).normalize());
                let len = self.d.length((pe - ps).norm());
                let vec = self.d.add(&format!("VECTOR('',#{dir},{len})"));
                self.d.add(&format!("LINE('',#{p},#{vec})"))
            }
        };
        self.ids.edge[e] = self.d.add(&format!("EDGE_CURVE('',#{vs},#{ve},#{curve},.T.)"));
        self.ids.edge[e]
    }

    fn oriented(&mut self, e: usize, fwd: bool) -> usize {
        let k = usize::from(!fwd);
        if self.ids.oriented[e][k] == NONE {
            let ec = self.edge(e);
            self.ids.oriented[e][k] = self
                .d
                .add(&format!("ORIENTED_EDGE('',*,*,#{ec},{})", logical(fwd)));
        }
        self.ids.oriented[e][k]
    }

    fn edge_loop(&mut self, f: usize, l: usize) -> usize {
        if self.ids.loops[f].is_empty() {
            self.ids.loops[f] = vec![NONE; self.b.faces[f].loops.len()];
        }
        if self.ids.loops[f][l] == NONE {
            let mut list = String::new();
            for (i, &(e, fwd)) in self.b.faces[f].loops[l].iter().enumerate() {
                let oe = self.oriented(e, fwd);
                let _ = write!(list, "{}#{oe}", if i == 0 { "" } else { "," });
            }
            self.ids.loops[f][l] = self.d.add(&format!("EDGE_LOOP('',({list}))"));
        }
        self.ids.loops[f][l]
    }

    fn surface(&mut self, f: usize) -> usize {
        if self.ids.surface[f] != NONE {
            return self.ids.surface[f];
        }
        let bx = &self.b.periodic_box;
        let id = match self.b.faces[f].surface {
            Surface::Sphere { centre, radius, .. } => {
                let axis = sphere_axis(self.b, f);
                let pl = self.d.placement(&v3(centre), &axis, &perpendicular(&axis));
                let r = self.d.length(radius);
                self.d.add(&format!("SPHERICAL_SURFACE('',#{pl},{r})"))
            }
            Surface::Plane { axis, max } => {
                let mut p = v3(bx.origin);
                if max {
                    p[axis] += bx.edges[axis];
                }
                let mut n = V3::zeros();
                n[axis] = if max { 1.0 } else { -1.0 };
                let mut x = V3::zeros();
                x[(axis + 1) % 3] = 1.0;
                let pl = self.d.placement(&p, &n, &x);
                self.d.add(&format!("PLANE('',#{pl})"))
            }
        };
        self.ids.surface[f] = id;
        id
    }

    /// `ADVANCED_FACE` of face `f`, as stored (`fwd`) or reversed.
    fn face(&mut self, f: usize, fwd: bool) -> usize {
        let k = usize::from(!fwd);
        if self.ids.face[f][k] != NONE {
            return self.ids.face[f][k];
        }
        let planar = matches!(self.b.faces[f].surface, Surface::Plane { .. });
        let mut bounds = String::new();
        for l in 0..self.b.faces[f].loops.len() {
            let lp = self.edge_loop(f, l);
            let kind = if planar && l == 0 {
                "FACE_OUTER_BOUND"
            } else {
                "FACE_BOUND"
            };
            let bid = self.d.add(&format!("{kind}('',#{lp},{})", logical(fwd)));
            let _ = write!(bounds, "{}#{bid}", if l == 0 { "" } else { "," });
        }
        let s = self.surface(f);
        self.ids.face[f][k] = self
            .d
            .add(&format!("ADVANCED_FACE('',({bounds}),#{s},{})", logical(fwd)));
        self.ids.face[f][k]
    }

    /// `CLOSED_SHELL` of shell `k` of `region`, faces as the region uses them or all flipped.
    fn shell(&mut self, region: &Region, k: usize, flip: bool) -> usize {
        let mut list = String::new();
        for (i, &fi) in region.shells[k].faces.iter().enumerate() {
            let (f, fwd) = region.faces[fi];
            let id = self.face(f, fwd != flip);
            let _ = write!(list, "{}#{id}", if i == 0 { "" } else { "," });
        }
        self.d.add(&format!("CLOSED_SHELL('',({list}))"))
    }

    /// One solid per component of `region`; returns their ids.
    fn region(&mut self, region: &Region, name: &str) -> Result<Vec<usize>, String> {
        let volumes: Vec<f64> = region
            .shells
            .iter()
            .map(|s| {
                let r = Region {
                    faces: s.faces.iter().map(|&i| region.faces[i]).collect(),
                    shells: Vec::new(),
                };
                region_volume(self.b, &r)
            })
            .collect();
        let outer: Vec<usize> = (0..volumes.len()).filter(|&k| volumes[k] > 0.0).collect();
        let voids: Vec<usize> = (0..volumes.len()).filter(|&k| volumes[k] <= 0.0).collect();
        let nested =
            assign_voids(self.b, region, &outer, &voids, &volumes).map_err(|e| format!("{name}: {e}"))?;
        let mut ids = Vec::with_capacity(outer.len());
        for (i, &o) in outer.iter().enumerate() {
            let label = if outer.len() == 1 {
                name.to_string()
            } else {
                format!("{name}.{}", i + 1)
            };
            let cs = self.shell(region, o, false);
            let id = if nested[i].is_empty() {
                self.d
                    .add(&format!("MANIFOLD_SOLID_BREP({},#{cs})", string(&label)))
            } else {
                let mut list = String::new();
                for (j, &v) in nested[i].iter().enumerate() {
                    let vs = self.shell(region, v, true);
                    let ocs = self.d.add(&format!("ORIENTED_CLOSED_SHELL('',*,#{vs},.F.)"));
                    let _ = write!(list, "{}#{ocs}", if j == 0 { "" } else { "," });
                }
                self.d
                    .add(&format!("BREP_WITH_VOIDS({},#{cs},({list}))", string(&label)))
            };
            ids.push(id);
        }
        Ok(ids)
    }
}

/// Write the bodies of `b` selected by `body`; returns the solid ids.
pub fn write_brep(b: &Brep, body: Body, d: &mut Data) -> Result<Vec<usize>, String> {
    let mut w = BrepWriter {
        b,
        d,
        ids: Ids {
            vertex: vec![NONE; b.vertices.len()],
            edge: vec![NONE; b.edges.len()],
            oriented: vec![[NONE; 2]; b.edges.len()],
            loops: vec![Vec::new(); b.faces.len()],
            surface: vec![NONE; b.faces.len()],
            face: vec![[NONE; 2]; b.faces.len()],
        },
    };
    let mut solids = Vec::new();
    if body != Body::Solid {
        solids.extend(w.region(&b.fluid, "fluid")?);
    }
    if body != Body::Fluid {
        solids.extend(w.region(&b.solid, "solid")?);
    }
    Ok(solids)
}

/// Polar axis of the `SPHERICAL_SURFACE` of spherical face `f`.
///
/// OCC parametrises a sphere by longitude/latitude about this axis; a face whose loops wind
/// around a pole gets pcurves spanning more than one period and fails `BRepCheck` (seen on
/// the SVPGen fixture with a fixed z axis). So the axis is chosen per face: towards the centre
/// of one of its circles, whose cap beyond the circle is buried in the neighbour ball or lies
/// outside the box, so that pole is never on the face; the first such circle (in loop order)
/// whose antipodal pole is not on the face either wins. Deterministic.
fn sphere_axis(b: &Brep, f: usize) -> V3 {
    let Surface::Sphere { centre, radius, .. } = b.faces[f].surface else {
        return V3::z();
    };
    let c = v3(centre);
    let loops = stored_loops(b, f);
    let mut first = None;
    for h in loops.iter().flatten() {
        if let Some(a) = &h.arc {
            let d = a.q - c;
            // A great circle (centre at c) gives no buried pole direction: use its normal,
            // whose two poles are on either side; accepted only if both are off the face.
            let u = if d.norm() > 1e-9 * radius {
                d.normalize()
            } else {
                a.n
            };
            first.get_or_insert(u);
            let south = c - u * radius;
            let north = c + u * radius;
            if !point_in_sphere_face(&loops, &c, radius, &south)
                && !point_in_sphere_face(&loops, &c, radius, &north)
            {
                return u;
            }
        }
    }
    first.unwrap_or_else(V3::z)
}
