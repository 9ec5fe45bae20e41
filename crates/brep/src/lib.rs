//! # foamexport-brep
//!
//! The exact boundary representation (B-rep) of a periodic foam cell:
//!
//! * the **fluid** region F = (union of all balls and their periodic images) ∩ box, and
//! * the **solid** region S = box \ F.
//!
//! Faces are spherical patches (the exposed part of each image sphere inside the box, shared
//! by F and S with opposite orientation) and planar pieces of the six box sides (for F the
//! part of a side inside the union, for S the rest). Edges are circle arcs (on the radical
//! circle of two spheres, or on the circle where a sphere meets a box side) and straight
//! pieces of box edges. Vertices are triple points of three spheres, points where the circle
//! of two spheres crosses a box side, points where a sphere crosses a box edge, box corners,
//! and split points that cut a full circle into two arcs (exporters reject closed circle
//! edges).
//!
//! **Units.** Every length is in metres (the scene's unit), areas in m², volumes in m³,
//! angles in radians.
//!
//! **Orientation.** A face's loops are stored so that, walking along a loop, the face lies on
//! the left when seen from the side its stored normal points to. Spherical patches are stored
//! with the normal pointing *away from the sphere centre*: that is the outward normal of F
//! (F is inside the balls) and the inward normal of S; so F uses every patch as stored and S
//! uses it reversed. Planar faces are stored with the box's outward normal, which is the
//! outward normal of both regions there.
//!
//! **Topology by construction.** Each vertex is computed once from a canonical key (sorted
//! instance ids), each arc once per circle, and faces refer to them by id. The max side of
//! every axis is the translated copy of the min side (with images shifted by one box edge),
//! so the two sides are periodic exactly, and the shared box edges and corners are copies
//! of one representative each.
//!
//! Build with [`Brep::build`]; verify with [`Brep::check`].

mod arcs;
pub mod check;
pub mod degeneracy;
mod faces;
mod fxhash;
mod geom;
mod instances;
mod loops;
pub mod measure;
mod periodic;
mod power;
mod shells;
mod vertices;

pub use check::BrepCheck;
pub use degeneracy::{
    choose_origin_shift, origin_clearance, shifted_scene, BrepError, Degeneracy, DegeneracyKind,
};

use foamexport_api::{PeriodicBox, Scene};
use serde::Serialize;

/// Options of [`Brep::build`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrepOptions {
    /// B-rep tolerance, metres: coincidences closer than this are degenerate. `None`: 1e-9 ×
    /// mean radius.
    pub eps: Option<f64>,
    /// Contacts whose window (radical circle) radius is below this, metres, are treated as
    /// tangent: external ones as separated (no window), internal ones as nested (the smaller
    /// sphere dropped). `None`: `sqrt(2 · eps · r_min)`, the window radius at which the
    /// dropped cap is `eps` high, so the surfaces interpenetrate by at most `eps`.
    pub min_window: Option<f64>,
    /// Run per-instance work on the rayon pool (results are identical either way).
    pub parallel: bool,
}

impl Default for BrepOptions {
    fn default() -> Self {
        Self {
            eps: None,
            min_window: None,
            parallel: true,
        }
    }
}

/// One box side: the plane `x_axis = origin[axis]` (`max == false`) or `origin[axis] +
/// edges[axis]` (`max == true`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Side {
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Whether this is the side at the larger coordinate.
    pub max: bool,
}

impl Side {
    /// Outward unit normal of the box on this side.
    pub fn outward(&self) -> [f64; 3] {
        let mut n = [0.0; 3];
        n[self.axis] = if self.max { 1.0 } else { -1.0 };
        n
    }
}

/// An image instance: primitive sphere `sphere` translated by `shift` box edges. Only images
/// whose ball meets the closed box exist. Ids are sorted by (sphere, shift).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Instance {
    /// Index into `Scene::spheres`.
    pub sphere: usize,
    /// Shift in box edges per axis, each in {−1, 0, 1}.
    pub shift: [i32; 3],
    /// Centre, metres.
    pub centre: [f64; 3],
    /// Radius, metres.
    pub radius: f64,
}

/// What made a vertex (instance ids sorted ascending).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum VertexKind {
    /// Common point of three spheres.
    Triple {
        /// The three instances.
        instances: [usize; 3],
    },
    /// Where the circle of two spheres crosses a box side.
    SphereSpherePlane {
        /// The two instances.
        instances: [usize; 2],
        /// The side.
        side: Side,
    },
    /// Where a sphere crosses a box edge (`box_edge` as in [`box_edge_axis`]).
    SphereBoxEdge {
        /// The instance.
        instance: usize,
        /// Box edge id 0..12.
        box_edge: usize,
    },
    /// A box corner; `corner` bit k set means the max coordinate along axis k.
    BoxCorner {
        /// Corner id 0..8.
        corner: usize,
    },
    /// A split point cutting a full circle into two arcs.
    CircleSplit {
        /// The instances whose spheres carry the circle (1 for a circle on a box side).
        instances: [usize; 2],
    },
}

/// A vertex.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vertex {
    /// Position, metres.
    pub position: [f64; 3],
    /// What made it.
    pub kind: VertexKind,
}

/// The curve of an edge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Curve {
    /// A circle arc from the start vertex to the end vertex, counter-clockwise about `normal`
    /// by `sweep` radians (in (0, 2π)).
    Arc {
        /// Circle centre, metres.
        centre: [f64; 3],
        /// Unit normal of the circle's plane.
        normal: [f64; 3],
        /// Circle radius, metres.
        radius: f64,
        /// Swept angle, radians.
        sweep: f64,
    },
    /// A straight segment (a piece of a box edge).
    Segment,
}

/// An edge.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Edge {
    /// Its curve.
    pub curve: Curve,
    /// Start vertex id.
    pub start: usize,
    /// End vertex id.
    pub end: usize,
    /// The instances whose spheres carry it (two for a radical-circle arc, one for an arc
    /// on a box side, none for a segment).
    pub instances: Vec<usize>,
    /// The box side carrying it (arcs on a side), if any.
    pub side: Option<Side>,
    /// The box edge carrying it (segments), if any.
    pub box_edge: Option<usize>,
    /// For segments: whether it lies inside the union (bounds F faces) or not (S faces).
    pub fluid: bool,
}

/// The surface of a face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Surface {
    /// Part of a sphere; stored normal points away from the centre.
    Sphere {
        /// Centre, metres.
        centre: [f64; 3],
        /// Radius, metres.
        radius: f64,
        /// The instance.
        instance: usize,
    },
    /// Part of a box side; stored normal is the box's outward normal.
    Plane {
        /// 0, 1, 2 for x, y, z.
        axis: usize,
        /// Whether the side at the larger coordinate.
        max: bool,
    },
}

/// Which region(s) a face bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FaceKind {
    /// A spherical patch: bounds F (as stored) and S (reversed).
    Interface,
    /// A box-side piece inside the union: bounds F.
    FluidSide,
    /// A box-side piece outside the union: bounds S.
    SolidSide,
}

/// A face: its surface and its loops of `(edge id, forward)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Face {
    /// Its surface.
    pub surface: Surface,
    /// Which region(s) it bounds.
    pub kind: FaceKind,
    /// Boundary loops; face on the left seen from the stored normal's side. For planar
    /// faces the first loop is the outer one.
    pub loops: Vec<Vec<(usize, bool)>>,
}

/// A connected component of a region's boundary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shell {
    /// Indices into the region's `faces`.
    pub faces: Vec<usize>,
    /// Vertices, edges, faces, inner loops (loops beyond one per face).
    pub counts: [usize; 4],
    /// V − E + F − R.
    pub euler: i64,
    /// Genus from Euler–Poincaré, (2 − euler) / 2.
    pub genus: i64,
}

/// One region (F or S): its faces with orientation (`true` = as stored) and its shells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Region {
    /// `(face id, as stored?)`.
    pub faces: Vec<(usize, bool)>,
    /// Connected components of the boundary.
    pub shells: Vec<Shell>,
}

/// Correspondence between the min side and the max side of one axis (translation by
/// `edges[axis]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodicMap {
    /// The axis.
    pub axis: usize,
    /// `(vertex on min side, vertex on max side)`.
    pub vertices: Vec<(usize, usize)>,
    /// `(edge on min side, edge on max side)`.
    pub edges: Vec<(usize, usize)>,
    /// `(face on min side, face on max side)`.
    pub faces: Vec<(usize, usize)>,
}

/// Counts and policy figures of a build.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BrepStats {
    /// Primitive spheres in the scene.
    pub spheres: usize,
    /// Image instances.
    pub instances: usize,
    /// Vertices, edges, faces (all regions).
    pub vertices: usize,
    /// Edges.
    pub edges: usize,
    /// Faces.
    pub faces: usize,
    /// Spherical patches.
    pub interface_faces: usize,
    /// Shells of F and of S.
    pub fluid_shells: usize,
    /// Shells of S.
    pub solid_shells: usize,
    /// Total genus of F's boundary (Euler–Poincaré).
    pub fluid_genus: i64,
    /// Total genus of S's boundary.
    pub solid_genus: i64,
    /// Tolerance used, metres.
    pub eps: f64,
    /// Minimum window radius used, metres.
    pub min_window: f64,
    /// Coincident spheres merged (the higher index dropped).
    pub duplicates_merged: usize,
    /// Spheres inside another sphere (dropped: they contribute nothing).
    pub nested_dropped: usize,
    /// External contacts with window < `min_window`, treated as separated.
    pub contacts_ignored: usize,
    /// Internal near-tangencies with window < `min_window`: smaller sphere dropped.
    pub buried_by_tangency: usize,
    /// Pairs separated by less than `eps` (kept separated; no change).
    pub near_tangent_separated: usize,
    /// Upper bound of |change of union volume| caused by the policy, m³.
    pub volume_change_bound: f64,
}

/// The B-rep of F and S. See the crate docs for conventions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Brep {
    /// The box, metres.
    pub periodic_box: PeriodicBox,
    /// Image instances.
    pub instances: Vec<Instance>,
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Edges.
    pub edges: Vec<Edge>,
    /// Faces.
    pub faces: Vec<Face>,
    /// The fluid region F.
    pub fluid: Region,
    /// The solid region S.
    pub solid: Region,
    /// Periodic maps for x, y, z.
    pub periodic: Vec<PeriodicMap>,
    /// Figures.
    pub stats: BrepStats,
}

/// Axis along which box edge `e` (0..12) runs. Edge `e = 4·axis + b1 + 2·b2`, where `b1`,
/// `b2` say whether the coordinates along `(axis+1)%3` and `(axis+2)%3` are at the max.
pub fn box_edge_axis(e: usize) -> usize {
    e / 4
}

impl Brep {
    /// Build the B-rep of `scene` (validated first).
    pub fn build(scene: &Scene, opts: &BrepOptions) -> Result<Brep, BrepError> {
        faces::build(scene, opts)
    }

    /// Check topology, Euler–Poincaré, volumes and periodicity from the B-rep alone.
    pub fn check(&self) -> BrepCheck {
        check::check(self)
    }
}
