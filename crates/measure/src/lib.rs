//! foamexport-measure: exact measures of a periodic union of balls.
//!
//! The union U of a scene's balls and all their periodic images is measured exactly (up to
//! floating-point rounding) with power (Laguerre) cells: the regions Bᵢ ∩ Cᵢ partition U and
//! Sᵢ ∩ Cᵢ is the exposed part of sphere i, so volume and area are sums over balls of a ball
//! clipped by ~10–20 planes (formulas in the `ball_cell` module). No
//! topology (arcs, triple points) is built, so the results are continuous in the input and the
//! degenerate cases (tangency, coincident or nested spheres, four spheres through one point,
//! a ball overlapping its own images) need no special treatment beyond the explicit tie-breaks
//! documented there.
//!
//! Units: the scene is in metres; volumes are m³, areas m², lengths m, `ssa_per_m` is m⁻¹.
//!
//! Determinism: the per-ball work runs in parallel (rayon) but results are collected in index
//! order and summed sequentially, so the output is bit-identical at any thread count.
//!
//! A Monte-Carlo cross-check ([`monte_carlo_porosity`], [`monte_carlo_interface_area`]) is kept
//! public for tests and for users who want an independent estimate.

mod ball_cell;
mod cell_clip;
mod clusters;
mod monte_carlo;
mod neighbours;

pub use monte_carlo::{monte_carlo_interface_area, monte_carlo_porosity, Estimate};

use foamexport_api::Scene;
use neighbours::{Grid, Neighbour, P3};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Measures of the periodic union of a scene's balls. Volumes m³, areas m², lengths m.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct UnionMeasures {
    /// Volume of the union of all balls and their periodic images inside the box, m³.
    pub union_volume: f64,
    /// Box volume, m³.
    pub box_volume: f64,
    /// union_volume / box_volume (the foam's porosity: bubbles are the pores).
    pub porosity: f64,
    /// Area of the union's boundary inside one period (bubble–solid interface), m².
    pub interface_area: f64,
    /// Specific surface area interface_area / box_volume, m⁻¹.
    pub ssa_per_m: f64,
    /// One entry per scene sphere, in scene order.
    pub per_sphere: Vec<SphereMeasure>,
    /// Openings between overlapping bubbles with area > 0, each unordered periodic pair once,
    /// sorted by (i, j, shift).
    pub windows: Vec<Window>,
    /// Every overlapping pair (distance < r_i + r_j), each unordered periodic pair once,
    /// sorted by (i, j, shift).
    pub contacts: Vec<Contact>,
    /// Connected components of the window graph.
    pub clusters: Clusters,
}

/// One sphere's share of the union.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SphereMeasure {
    /// Volume of ball ∩ its power cell (its share of the union volume), m³. 0 for a ball
    /// nested in another or an exact duplicate of a lower-index sphere.
    pub volume: f64,
    /// Area of the part of its sphere on the union's boundary, m².
    pub exposed_area: f64,
    /// Index into the cluster lists ([`Clusters::open`], [`Clusters::volumes`]); `None` for a
    /// hidden sphere (zero volume and no window).
    pub cluster: Option<usize>,
}

/// The opening between two overlapping bubbles: the part of their radical-plane disc that lies
/// in both power cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// Lower sphere index.
    pub i: usize,
    /// Other sphere index (`j ≥ i`; `j == i` for a ball meeting its own image).
    pub j: usize,
    /// Lattice shift of sphere j's image: centre c_j + shift ∘ L. For `i == j` the shift is
    /// lexicographically positive.
    pub shift: [i32; 3],
    /// Window area, m² (> 0).
    pub area: f64,
    /// sqrt(area / π), m.
    pub equivalent_radius: f64,
    /// Radius of the full radical disc (the circle where the two spheres meet), m.
    pub disc_radius: f64,
}

/// A pair of overlapping balls (distance < r_i + r_j), including nested and duplicate ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Lower sphere index.
    pub i: usize,
    /// Other sphere index (`j ≥ i`).
    pub j: usize,
    /// Lattice shift of sphere j's image (lexicographically positive when `i == j`).
    pub shift: [i32; 3],
    /// Centre distance, m.
    pub distance: f64,
    /// r_i + r_j − distance, m (> 0).
    pub overlap: f64,
}

/// Connected components ("clusters") of the graph of bubbles joined by a window with area > 0.
///
/// Hidden spheres (zero volume, no window: nested or duplicate) belong to no cluster. A
/// cluster is *open* (percolating) when it wraps around the periodic box, i.e. its unwrapped
/// graph has a cycle with non-zero total lattice shift; otherwise it is a closed pore.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Clusters {
    /// Number of clusters, isolated bubbles included.
    pub count: usize,
    /// Clusters made of one bubble with no window (closed pores).
    pub isolated: usize,
    /// Number of open (percolating) clusters.
    pub open_components: usize,
    /// Spheres in no cluster (zero union share and no window).
    pub hidden: usize,
    /// Union volume of the open clusters / box volume.
    pub porosity_open: f64,
    /// Union volume of the closed clusters / box volume.
    pub porosity_closed: f64,
    /// Whether each cluster is open, indexed by cluster id (ids in order of the lowest sphere
    /// index).
    pub open: Vec<bool>,
    /// Union volume of each cluster, m³.
    pub volumes: Vec<f64>,
}

/// Errors of the measures.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// The scene breaks an invariant of [`Scene::validate`].
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// A result overflowed or was not finite (absurd length scales).
    #[error("measure is not finite: {0}")]
    NonFinite(&'static str),
    /// A Monte-Carlo estimate was asked with zero samples.
    #[error("Monte-Carlo estimate needs at least one sample")]
    NoSamples,
}

/// The scene in internal units: coordinates relative to the box origin, divided by a power of
/// two near the largest radius (exact scaling, and length-independent tolerances).
pub(crate) struct Prepared {
    pub scale: f64,
    pub edges: [f64; 3],
    pub centres: Vec<P3>,
    pub radii: Vec<f64>,
    pub r_max: f64,
}

impl Prepared {
    pub(crate) fn new(scene: &Scene) -> Result<Prepared, MeasureError> {
        scene.validate().map_err(MeasureError::InvalidScene)?;
        let b = &scene.periodic_box;
        let r_max = scene.max_radius();
        let scale = if r_max > 0.0 {
            2f64.powi(r_max.log2().round().clamp(-1000.0, 1000.0) as i32)
        } else {
            1.0
        };
        let edges = [b.edges[0] / scale, b.edges[1] / scale, b.edges[2] / scale];
        let centres = scene
            .spheres
            .iter()
            .map(|s| {
                let mut c = [0.0; 3];
                for k in 0..3 {
                    // In [0, L): a centre that rounds onto the upper face is its image at 0.
                    let mut x = ((s.centre[k] - b.origin[k]) / scale).max(0.0);
                    if x >= edges[k] {
                        x = (x - edges[k]).max(0.0);
                    }
                    c[k] = x;
                }
                c
            })
            .collect();
        let radii = scene.spheres.iter().map(|s| s.radius / scale).collect();
        if !edges.iter().all(|e| e.is_finite() && *e > 0.0) {
            return Err(MeasureError::NonFinite("box edges out of range"));
        }
        Ok(Prepared {
            scale,
            edges,
            centres,
            radii,
            r_max: r_max / scale,
        })
    }
}

/// Whether the pair (i, j, shift) is reported from ball i's side (each unordered periodic pair
/// once).
fn lower_side(i: usize, j: usize, shift: [i32; 3]) -> bool {
    j > i || (j == i && shift > [0, 0, 0])
}

struct BallOut {
    cell: ball_cell::BallCell,
    contacts: Vec<(usize, [i32; 3], f64, f64)>,
}

/// Measure the periodic union of `scene`'s balls exactly (see the crate docs).
///
/// Validates the scene first; never panics on a valid scene and never returns NaN.
pub fn measure(scene: &Scene) -> Result<UnionMeasures, MeasureError> {
    let prep = Prepared::new(scene)?;
    let box_volume = scene.periodic_box.volume();
    let n = prep.radii.len();
    // Work in a spatially coherent order (by grid cell) for cache locality; `order[k]` is the
    // scene index of the k-th ball. Results are put back in scene order below.
    let order: Vec<usize> = Grid::new(&prep.centres, prep.edges, 0.5 * prep.r_max)
        .cell_order()
        .collect();
    let centres_p: Vec<P3> = order.iter().map(|&i| prep.centres[i]).collect();
    let radii_p: Vec<f64> = order.iter().map(|&i| prep.radii[i]).collect();
    let grid = Grid::new(&centres_p, prep.edges, 0.5 * prep.r_max);

    let per_ball_p: Vec<BallOut> = (0..n)
        .into_par_iter()
        .map_init(
            || (Vec::<Neighbour>::new(), ball_cell::Scratch::default()),
            |(nbs, scratch), k| {
                neighbours::overlapping(&grid, &centres_p, &radii_p, prep.r_max, k, nbs);
                for nb in nbs.iter_mut() {
                    nb.j = order[nb.j];
                }
                let i = order[k];
                let ri = prep.radii[i];
                let mut cell = ball_cell::ball_cell(i, ri, &prep.radii, nbs, scratch);
                cell.faces.retain(|f| lower_side(i, f.j, f.shift));
                cell.faces.sort_by_key(|f| (f.j, f.shift));
                let mut contacts: Vec<_> = nbs
                    .iter()
                    .filter(|nb| lower_side(i, nb.j, nb.shift))
                    .map(|nb| (nb.j, nb.shift, nb.d, (ri + prep.radii[nb.j]) - nb.d))
                    .collect();
                contacts.sort_by_key(|c| (c.0, c.1));
                BallOut { cell, contacts }
            },
        )
        .collect();
    let mut slots: Vec<Option<BallOut>> = (0..n).map(|_| None).collect();
    for (k, b) in per_ball_p.into_iter().enumerate() {
        slots[order[k]] = Some(b);
    }
    let per_ball: Vec<BallOut> = slots.into_iter().flatten().collect();

    let s = prep.scale;
    let (s2, s3) = (s * s, s * s * s);
    let mut union_scaled = 0.0;
    let mut area_scaled = 0.0;
    let mut per_sphere = Vec::with_capacity(n);
    let mut windows = Vec::new();
    let mut contacts = Vec::new();
    let mut has_window = vec![false; n];
    for (i, b) in per_ball.iter().enumerate() {
        union_scaled += b.cell.volume;
        area_scaled += b.cell.area;
        per_sphere.push(SphereMeasure {
            volume: b.cell.volume * s3,
            exposed_area: b.cell.area * s2,
            cluster: None,
        });
        for f in &b.cell.faces {
            let area = f.area * s2;
            has_window[i] = true;
            has_window[f.j] = true;
            windows.push(Window {
                i,
                j: f.j,
                shift: f.shift,
                area,
                equivalent_radius: (area / PI).sqrt(),
                disc_radius: f.rho * s,
            });
        }
        for &(j, shift, d, overlap) in &b.contacts {
            contacts.push(Contact {
                i,
                j,
                shift,
                distance: d * s,
                overlap: overlap * s,
            });
        }
    }
    let union_volume = union_scaled * s3;
    let interface_area = area_scaled * s2;
    if !(union_volume.is_finite() && interface_area.is_finite() && box_volume.is_finite()) {
        return Err(MeasureError::NonFinite("union volume or interface area"));
    }
    if windows.iter().any(|w| !w.area.is_finite()) {
        return Err(MeasureError::NonFinite("window area"));
    }

    // Clusters.
    let comps = clusters::components(n, windows.iter().map(|w| (w.i, w.j, w.shift)));
    let visible: Vec<bool> = (0..n)
        .map(|i| per_sphere[i].volume > 0.0 || has_window[i])
        .collect();
    let mut id_of_label = vec![usize::MAX; comps.open.len()];
    let mut cl = Clusters::default();
    for i in 0..n {
        if !visible[i] {
            cl.hidden += 1;
            continue;
        }
        let lab = comps.label[i];
        if id_of_label[lab] == usize::MAX {
            id_of_label[lab] = cl.open.len();
            cl.open.push(comps.open[lab]);
            cl.volumes.push(0.0);
            if comps.size[lab] == 1 && !has_window[i] {
                cl.isolated += 1;
            }
        }
        let id = id_of_label[lab];
        per_sphere[i].cluster = Some(id);
        cl.volumes[id] += per_sphere[i].volume;
    }
    cl.count = cl.open.len();
    cl.open_components = cl.open.iter().filter(|o| **o).count();
    let (mut v_open, mut v_closed) = (0.0, 0.0);
    for (v, o) in cl.volumes.iter().zip(&cl.open) {
        if *o {
            v_open += v;
        } else {
            v_closed += v;
        }
    }
    cl.porosity_open = v_open / box_volume;
    cl.porosity_closed = v_closed / box_volume;

    Ok(UnionMeasures {
        union_volume,
        box_volume,
        porosity: union_volume / box_volume,
        interface_area,
        ssa_per_m: interface_area / box_volume,
        per_sphere,
        windows,
        contacts,
        clusters: cl,
    })
}
