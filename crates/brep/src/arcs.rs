//! Arcs of one circle: given the valid vertices on it, each with the direction in which the
//! circle is exposed as it leaves the vertex, the exposed arcs run from a vertex exposed
//! towards +θ to the next vertex (counter-clockwise about the circle normal). Exposure can
//! only change at a valid vertex, so the directions must alternate; if they do not, the
//! configuration is degenerate below the tolerance and we say so instead of guessing.

use std::f64::consts::TAU;

/// A vertex on a circle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OnCircle {
    /// Vertex id.
    pub vid: usize,
    /// Angle about the circle normal, radians in [0, 2π).
    pub theta: f64,
    /// Whether the circle is exposed on the +θ side of the vertex.
    pub plus: bool,
}

/// An exposed arc: start vertex, end vertex, start angle, sweep (radians, CCW).
pub(crate) type ArcSpan = (usize, usize, f64, f64);

/// Why a circle's vertices could not be paired.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ArcFailure {
    /// Two vertices closer than `eps` (arc length, metres).
    Coincident(f64),
    /// Exposure directions do not alternate.
    NotAlternating,
}

/// Pair the vertices on a circle of radius `rho` into exposed arcs.
pub(crate) fn exposed_arcs(mut pts: Vec<OnCircle>, rho: f64, eps: f64) -> Result<Vec<ArcSpan>, ArcFailure> {
    pts.sort_by(|a, b| a.theta.total_cmp(&b.theta).then(a.vid.cmp(&b.vid)));
    let n = pts.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    for i in 0..n {
        let a = pts[i];
        let b = pts[(i + 1) % n];
        let mut gap = b.theta - a.theta;
        if i + 1 == n {
            gap += TAU;
        }
        if n > 1 && gap * rho <= eps {
            return Err(ArcFailure::Coincident(gap * rho));
        }
    }
    if n & 1 == 1 {
        return Err(ArcFailure::NotAlternating);
    }
    let mut out = Vec::with_capacity(n / 2);
    for i in 0..n {
        let a = pts[i];
        let b = pts[(i + 1) % n];
        if a.plus == b.plus {
            return Err(ArcFailure::NotAlternating);
        }
        if a.plus {
            out.push((a.vid, b.vid, a.theta, crate::geom::ccw_sweep(a.theta, b.theta)));
        }
    }
    Ok(out)
}
