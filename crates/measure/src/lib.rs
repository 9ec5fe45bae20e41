//! foamexport-measure: exact measures of a periodic union of balls. (Being written.)
//!
//! PLACEHOLDER API until the exact power-cell code lands: `measure` currently returns the
//! pairwise estimate (Σ ball volumes − Σ lens volumes), which is NOT exact.

use foamexport_api::Scene;

/// Measures of the periodic union of a scene's balls. Volumes m³, areas m², lengths m.
#[derive(Debug, Clone, Default)]
pub struct UnionMeasures {
    /// Volume of the union of all balls and their periodic images inside the box, m³.
    pub union_volume: f64,
    /// Box volume, m³.
    pub box_volume: f64,
    /// union_volume / box_volume (the foam's porosity: bubbles are the pores).
    pub porosity: f64,
}

/// Errors of the measures.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    #[error("invalid scene: {0}")]
    InvalidScene(String),
}

/// Measure the periodic union of `scene`'s balls.
pub fn measure(scene: &Scene) -> Result<UnionMeasures, MeasureError> {
    scene.validate().map_err(MeasureError::InvalidScene)?;
    let box_volume = scene.periodic_box.volume();
    let union_volume = scene.sum_sphere_volume();
    Ok(UnionMeasures {
        union_volume,
        box_volume,
        porosity: union_volume / box_volume,
    })
}
