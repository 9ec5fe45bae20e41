//! The Part 21 file: header, the exact B-rep bodies, and the AP214 product / unit /
//! representation chain that OCC and gmsh need to find the shapes.
//!
//! Topology is shared wherever STEP allows it, so readers get one edge per B-rep edge:
//! one `VERTEX_POINT` per vertex, one `EDGE_CURVE` per piece of a B-rep edge (an arc is cut
//! at seams and into pieces of at most π/2, so a full circle is at least four:
//! [`crate::frames::seam_splits`]), one `EDGE_LOOP` per stored loop. A spherical patch is used by
//! F as stored (`same_sense .T.`, bounds `.T.`) and by S reversed (`same_sense .F.`, bounds
//! `.F.` on the same loops), two `ADVANCED_FACE`s on one `SPHERICAL_SURFACE`. A region's
//! components become one solid each: `MANIFOLD_SOLID_BREP` when it has no void,
//! `BREP_WITH_VOIDS` otherwise (voids as `ORIENTED_CLOSED_SHELL(.F.)` of a shell whose faces
//! point out of the void, which is what OCC's reader reverses).

use crate::entities::{logical, perpendicular, string, Data};
use crate::frames::{seam_splits, sphere_frames};
use crate::geom::{v3, V3};
use crate::nesting::assign_voids;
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
pub fn finish(d: Data, solids: &[usize], units: Units, min_edge: f64, header: &HeaderInfo) -> String {
    finish_as(
        d,
        "ADVANCED_BREP_SHAPE_REPRESENTATION",
        solids,
        units,
        min_edge,
        header,
    )
}

/// [`finish`] with another shape representation type for the items (e.g.
/// `MANIFOLD_SURFACE_SHAPE_REPRESENTATION` for a surface model).
pub fn finish_as(
    mut d: Data,
    representation: &str,
    solids: &[usize],
    units: Units,
    min_edge: f64,
    header: &HeaderInfo,
) -> String {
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
    let rep = d.add(&format!("{representation}('foam',({items}),#{ctx})"));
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
    /// Per B-rep edge: the `EDGE_CURVE`s of its pieces (see [`seam_splits`]), in stored order.
    edge: Vec<Vec<usize>>,
    /// Per B-rep edge and sense: the `ORIENTED_EDGE`s of its pieces in traversal order.
    oriented: Vec<[Vec<usize>; 2]>,
    loops: Vec<Vec<usize>>,
    surface: Vec<usize>,
    face: Vec<[usize; 2]>,
}

const NONE: usize = 0;

struct BrepWriter<'a> {
    b: &'a Brep,
    d: &'a mut Data,
    ids: Ids,
    /// Per scene sphere: see [`sphere_frames`].
    frames: Vec<Option<(V3, V3)>>,
    /// Per B-rep edge: angles (radians from the start, about the stored normal) where it is
    /// split: see [`seam_splits`].
    splits: Vec<Vec<f64>>,
}

impl<'a> BrepWriter<'a> {
    fn new(b: &'a Brep, d: &'a mut Data) -> Self {
        let frames = sphere_frames(b);
        let splits = seam_splits(b, &frames);
        BrepWriter {
            b,
            d,
            frames,
            splits,
            ids: Ids {
                vertex: vec![NONE; b.vertices.len()],
                edge: vec![Vec::new(); b.edges.len()],
                oriented: vec![[Vec::new(), Vec::new()]; b.edges.len()],
                loops: vec![Vec::new(); b.faces.len()],
                surface: vec![NONE; b.faces.len()],
                face: vec![[NONE; 2]; b.faces.len()],
            },
        }
    }

    fn vertex(&mut self, v: usize) -> usize {
        if self.ids.vertex[v] == NONE {
            let p = self.d.point(&v3(self.b.vertices[v].position));
            self.ids.vertex[v] = self.d.add(&format!("VERTEX_POINT('',#{p})"));
        }
        self.ids.vertex[v]
    }

    fn edge(&mut self, e: usize) -> Vec<usize> {
        if !self.ids.edge[e].is_empty() {
            return self.ids.edge[e].clone();
        }
        let ed = &self.b.edges[e];
        let (vs, ve) = (self.vertex(ed.start), self.vertex(ed.end));
        let ps = v3(self.b.vertices[ed.start].position);
        let pe = v3(self.b.vertices[ed.end].position);
        let pieces = match ed.curve {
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
                let curve = self.d.add(&format!("CIRCLE('',#{pl},{r})"));
                let v = n.cross(&refd);
                let mut ends = vec![vs];
                for t in self.splits[e].clone() {
                    let pt = self.d.point(&(q + (refd * t.cos() + v * t.sin()) * radius));
                    ends.push(self.d.add(&format!("VERTEX_POINT('',#{pt})")));
                }
                ends.push(ve);
                ends.windows(2)
                    .map(|w| {
                        self.d
                            .add(&format!("EDGE_CURVE('',#{},#{},#{curve},.T.)", w[0], w[1]))
                    })
                    .collect()
            }
            Curve::Segment => {
                let p = self.d.point(&ps);
                let dir = self.d.direction(&(pe - ps).normalize());
                let len = self.d.length((pe - ps).norm());
                let vec = self.d.add(&format!("VECTOR('',#{dir},{len})"));
                let curve = self.d.add(&format!("LINE('',#{p},#{vec})"));
                vec![self.d.add(&format!("EDGE_CURVE('',#{vs},#{ve},#{curve},.T.)"))]
            }
        };
        self.ids.edge[e] = pieces.clone();
        pieces
    }

    fn oriented(&mut self, e: usize, fwd: bool) -> Vec<usize> {
        let k = usize::from(!fwd);
        if self.ids.oriented[e][k].is_empty() {
            let mut pieces = self.edge(e);
            if !fwd {
                pieces.reverse();
            }
            self.ids.oriented[e][k] = pieces
                .iter()
                .map(|ec| {
                    self.d
                        .add(&format!("ORIENTED_EDGE('',*,*,#{ec},{})", logical(fwd)))
                })
                .collect();
        }
        self.ids.oriented[e][k].clone()
    }

    fn edge_loop(&mut self, f: usize, l: usize) -> usize {
        if self.ids.loops[f].is_empty() {
            self.ids.loops[f] = vec![NONE; self.b.faces[f].loops.len()];
        }
        if self.ids.loops[f][l] == NONE {
            let mut list = String::new();
            for &(e, fwd) in &self.b.faces[f].loops[l] {
                for oe in self.oriented(e, fwd) {
                    let _ = write!(list, "{}#{oe}", if list.is_empty() { "" } else { "," });
                }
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
            Surface::Sphere {
                centre,
                radius,
                instance,
            } => {
                let (axis, reference) =
                    self.frames[self.b.instances[instance].sphere].unwrap_or_else(|| (V3::z(), V3::x()));
                let pl = self.d.placement(&v3(centre), &axis, &reference);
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
        let comps = components(self.b, region, name)?;
        let mut ids = Vec::with_capacity(comps.len());
        for (i, (o, voids)) in comps.iter().enumerate() {
            let label = if comps.len() == 1 {
                name.to_string()
            } else {
                format!("{name}.{}", i + 1)
            };
            let cs = self.shell(region, *o, false);
            let id = if voids.is_empty() {
                self.d
                    .add(&format!("MANIFOLD_SOLID_BREP({},#{cs})", string(&label)))
            } else {
                let mut list = String::new();
                for (j, &v) in voids.iter().enumerate() {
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

/// The components of `region`: `(outer shell, void shells)` as indices into `region.shells`,
/// in the order the solids are written.
fn components(b: &Brep, region: &Region, name: &str) -> Result<Vec<(usize, Vec<usize>)>, String> {
    let volumes: Vec<f64> = region
        .shells
        .iter()
        .map(|s| {
            let r = Region {
                faces: s.faces.iter().map(|&i| region.faces[i]).collect(),
                shells: Vec::new(),
            };
            region_volume(b, &r)
        })
        .collect();
    let outer: Vec<usize> = (0..volumes.len()).filter(|&k| volumes[k] > 0.0).collect();
    let voids: Vec<usize> = (0..volumes.len()).filter(|&k| volumes[k] <= 0.0).collect();
    let nested = assign_voids(b, region, &outer, &voids, &volumes).map_err(|e| format!("{name}: {e}"))?;
    Ok(outer.into_iter().zip(nested).collect())
}

/// The B-rep as a surface model for gmsh: every face once (as stored) in an `OPEN_SHELL` of its
/// own, all in one `SHELL_BASED_SURFACE_MODEL`, edges and vertices shared.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FaceSet {
    /// Number of faces; a reader that keeps them numbers them 1, 2, … in file order.
    pub faces: usize,
    /// Per fluid component (solid order of the B-rep file): its shells (outer first, then voids)
    /// as 1-based face numbers.
    pub fluid: Vec<Vec<Vec<usize>>>,
    /// The same for the solid components.
    pub solid: Vec<Vec<Vec<usize>>>,
    /// `(axis, face on the min side, its translate on the max side)`, 1-based face numbers,
    /// from the B-rep's periodic maps.
    pub periodic: Vec<(usize, usize, usize)>,
}

/// Write `b` as a [`FaceSet`]; returns the `SHELL_BASED_SURFACE_MODEL` id and the face numbers
/// of every component's shells.
///
/// Why: STEP solids share no faces, so a reader gives each interface face twice (once per
/// region) and each side curve twice; gmsh then matches periodic curves to the wrong copy and
/// the fluid and solid meshes are not conformal. With one face set, gmsh builds each volume
/// from the shared faces (`Surface Loop`, `Volume`) and meshes one conformal, periodic model.
pub fn write_faceset(b: &Brep, d: &mut Data) -> Result<(usize, FaceSet), String> {
    let mut w = BrepWriter::new(b, d);
    let mut list = String::new();
    for f in 0..b.faces.len() {
        let id = w.face(f, true);
        let sh = w.d.add(&format!("OPEN_SHELL('',(#{id}))"));
        let _ = write!(list, "{}#{sh}", if f == 0 { "" } else { "," });
    }
    let model = w.d.add(&format!("SHELL_BASED_SURFACE_MODEL('faces',({list}))"));
    let numbers = |region: &Region, name: &str| -> Result<Vec<Vec<Vec<usize>>>, String> {
        let shell = |k: usize| -> Vec<usize> {
            region.shells[k]
                .faces
                .iter()
                .map(|&fi| region.faces[fi].0 + 1)
                .collect()
        };
        Ok(components(b, region, name)?
            .into_iter()
            .map(|(o, voids)| std::iter::once(o).chain(voids).map(shell).collect())
            .collect())
    };
    let set = FaceSet {
        faces: b.faces.len(),
        fluid: numbers(&b.fluid, "fluid")?,
        solid: numbers(&b.solid, "solid")?,
        periodic: b
            .periodic
            .iter()
            .flat_map(|m| m.faces.iter().map(move |&(lo, hi)| (m.axis, lo + 1, hi + 1)))
            .collect(),
    };
    Ok((model, set))
}

/// Write the bodies of `b` selected by `body`; returns the solid ids.
pub fn write_brep(b: &Brep, body: Body, d: &mut Data) -> Result<Vec<usize>, String> {
    let mut w = BrepWriter::new(b, d);
    let mut solids = Vec::new();
    if body != Body::Solid {
        solids.extend(w.region(&b.fluid, "fluid")?);
    }
    if body != Body::Fluid {
        solids.extend(w.region(&b.solid, "solid")?);
    }
    Ok(solids)
}
