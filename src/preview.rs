//! `--preview`: `PREFIX_preview.svg`, a picture of the REV a person can look at without CAD.
//!
//! Three orthogonal slices through the middle of the periodic box — x = origin + Lx/2 (the
//! y–z plane), y = origin + Ly/2 (x–z), z = origin + Lz/2 (x–y) — side by side at one
//! common scale, with a scale bar in µm or mm. In each slice the solid (the foam skeleton)
//! is grey and the bubbles (the pores) are light blue, with the bubble–solid interface
//! outlined.
//!
//! The picture is exact, not a raster of samples: a point of a plane is in a bubble when it
//! is within r of a periodic image of that bubble's centre, so each slice is the union of
//! the discs in which the ball images cut the plane. One SVG `<circle>` is written per
//! [`slice_discs`] disc — every (sphere, periodic image) whose ball properly cuts the plane
//! (|distance to the plane| < r) and whose disc of radius √(r² − h²) properly meets the box
//! face (the distance from the disc centre to the face rectangle is < that radius). The
//! discs are clipped to the face with an SVG `clipPath`. To outline only the boundary of the
//! union (not the arcs inside it), the same discs are drawn twice through `<use>`: first
//! stroked, then filled on top, which covers the inner half of every stroke and every arc
//! that lies inside another disc.
//!
//! Written by hand rather than with plotters (the rest of the figures' style): the slices
//! need exact circles and clip paths, which plotters' SVG backend does not offer.
//!
//! Units: the scene is in metres; the SVG is in pixels, one common scale for all three
//! panels (the largest box edge is [`PANEL_PX`] pixels).

use foamexport_api::{PeriodicBox, PluginError, Scene};
use std::fmt::Write;

/// File suffix after the output prefix.
pub const SUFFIX: &str = "_preview.svg";

/// Pixels of the largest box edge in a panel.
pub const PANEL_PX: f64 = 380.0;

/// Most discs drawn in one file: far more than any REV foamexport makes (N = 100 000 cuts
/// about 3 × 12 000 discs) but a bound on the file size for any input.
pub const MAX_DISCS: usize = 3_000_000;

const SOLID: &str = "#8a8f96";
const BUBBLE: &str = "#dcebf7";
const OUTLINE: &str = "#1d3a55";
const FONT: &str = "sans-serif";

/// In-plane axes (u, v) of the slice normal to `axis`: x → (y, z), y → (x, z), z → (x, y).
pub const PLANE_AXES: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];

/// One disc of a slice: a ball image cut by the plane. Metres, in-plane coordinates
/// (the (u, v) axes of [`PLANE_AXES`]), not wrapped: a disc near a side may stick out of the
/// face and is clipped when drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Index of the sphere in `Scene::spheres`.
    pub sphere: usize,
    /// Centre along u, metres.
    pub u: f64,
    /// Centre along v, metres.
    pub v: f64,
    /// Radius √(r² − h²), metres (h = distance of the ball image's centre from the plane).
    pub radius: f64,
}

/// The integers k with |x + k·l − c| < reach: the periodic images of coordinate `x` (period
/// `l`) within `reach` of `c`.
fn images_near(x: f64, l: f64, c: f64, reach: f64) -> impl Iterator<Item = i64> {
    let lo = ((c - reach - x) / l).floor() as i64;
    let hi = ((c + reach - x) / l).ceil() as i64;
    (lo..=hi).filter(move |&k| (x + k as f64 * l - c).abs() < reach)
}

/// Distance² from (u, v) to the rectangle [u0, u1] × [v0, v1] (0 inside).
fn dist2_to_rect(u: f64, v: f64, (u0, u1): (f64, f64), (v0, v1): (f64, f64)) -> f64 {
    let du = (u0 - u).max(0.0).max(u - u1);
    let dv = (v0 - v).max(0.0).max(v - v1);
    du * du + dv * dv
}

/// The plane coordinate of the middle slice normal to `axis`: origin + L/2, metres.
pub fn mid_plane(b: &PeriodicBox, axis: usize) -> f64 {
    b.origin[axis] + 0.5 * b.edges[axis]
}

/// Every disc in which the ball images of `scene` cut the plane `x[axis] = at` (metres) and
/// that properly meets the box face there (module docs), in sphere order. The scene must be
/// valid (`Scene::validate`: radii below the smallest edge, so at most three images of a
/// ball per axis); `axis` is 0, 1 or 2.
pub fn slice_discs(scene: &Scene, axis: usize, at: f64) -> Vec<Disc> {
    let b = &scene.periodic_box;
    let (ua, va) = PLANE_AXES[axis.min(2)];
    let ur = (b.origin[ua], b.origin[ua] + b.edges[ua]);
    let vr = (b.origin[va], b.origin[va] + b.edges[va]);
    let mut out = Vec::new();
    for (i, s) in scene.spheres.iter().enumerate() {
        let c = b.wrap(s.centre);
        let r = s.radius;
        for k in images_near(c[axis], b.edges[axis], at, r) {
            let h = c[axis] + k as f64 * b.edges[axis] - at;
            let rho2 = r * r - h * h;
            if rho2 <= 0.0 {
                continue;
            }
            let rho = rho2.sqrt();
            // Images in the plane whose disc reaches the face: within rho of its u and v ranges.
            let mid_u = 0.5 * (ur.0 + ur.1);
            let mid_v = 0.5 * (vr.0 + vr.1);
            for m in images_near(c[ua], b.edges[ua], mid_u, 0.5 * b.edges[ua] + rho) {
                let u = c[ua] + m as f64 * b.edges[ua];
                for n in images_near(c[va], b.edges[va], mid_v, 0.5 * b.edges[va] + rho) {
                    let v = c[va] + n as f64 * b.edges[va];
                    if dist2_to_rect(u, v, ur, vr) < rho2 {
                        out.push(Disc {
                            sphere: i,
                            u,
                            v,
                            radius: rho,
                        });
                    }
                }
            }
        }
    }
    out
}

/// A round length for the scale bar: 1, 2 or 5 × 10^k metres, at most `max`.
fn scale_bar_length(max: f64) -> f64 {
    let e = max.log10().floor();
    let base = 10f64.powf(e);
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|f| f * base)
        .find(|&l| l <= max)
        .unwrap_or(base)
}

/// A length in µm below 1 mm and in mm from 1 mm on, without trailing zeros.
fn length_label(m: f64) -> String {
    let (v, unit) = if m < 1e-3 {
        (m * 1e6, "µm")
    } else {
        (m * 1e3, "mm")
    };
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    format!("{t} {unit}")
}

/// The SVG text of the three slices of `scene`. `porosity` (the exact union fraction, if
/// measured) goes into the title. Errors: an invalid scene, or more than [`MAX_DISCS`] discs.
pub fn render(scene: &Scene, porosity: Option<f64>) -> Result<String, PluginError> {
    scene.validate().map_err(PluginError::BadInput)?;
    let b = &scene.periodic_box;
    let names = ["x", "y", "z"];
    let mut slices = Vec::with_capacity(3);
    let mut total = 0usize;
    for axis in 0..3 {
        let d = slice_discs(scene, axis, mid_plane(b, axis));
        total += d.len();
        if total > MAX_DISCS {
            return Err(PluginError::BadInput(format!(
                "preview: more than {MAX_DISCS} discs to draw ({} spheres); the scene is too large for a preview",
                scene.spheres.len()
            )));
        }
        slices.push(d);
    }
    let max_edge = b.edges[0].max(b.edges[1]).max(b.edges[2]);
    let k = PANEL_PX / max_edge; // px per metre
    let (margin, gap, top, bottom) = (30.0, 40.0, 70.0, 110.0);
    let widths: Vec<f64> = (0..3).map(|a| b.edges[PLANE_AXES[a].0] * k).collect();
    let heights: Vec<f64> = (0..3).map(|a| b.edges[PLANE_AXES[a].1] * k).collect();
    let panel_h = heights.iter().copied().fold(0.0, f64::max);
    let width = 2.0 * margin + widths.iter().sum::<f64>() + 2.0 * gap;
    let height = top + panel_h + bottom;

    let mut s = String::new();
    // fmt::Write into a String cannot fail; the results are collected for the `?` anyway.
    let mut w = || -> std::fmt::Result {
        writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.3} {height:.3}">"#
        )?;
        writeln!(
            s,
            r#"<rect x="0" y="0" width="{width:.3}" height="{height:.3}" fill="white"/>"#
        )?;
        let por = porosity
            .filter(|p| p.is_finite())
            .map(|p| format!(", porosity {p:.4}"))
            .unwrap_or_default();
        let edges = if b.is_cube() {
            format!("box edge {}", length_label(b.edges[0]))
        } else {
            format!(
                "box {} × {} × {}",
                length_label(b.edges[0]),
                length_label(b.edges[1]),
                length_label(b.edges[2])
            )
        };
        writeln!(
            s,
            r#"<text x="{margin}" y="28" font-family="{FONT}" font-size="18">Mid-box slices of the REV: {} bubbles, {edges}{por}</text>"#,
            scene.spheres.len()
        )?;
        writeln!(
            s,
            r##"<text x="{margin}" y="50" font-family="{FONT}" font-size="13" fill="#444">exact cuts of the bubbles (all periodic images) by the planes x = Lx/2, y = Ly/2, z = Lz/2</text>"##
        )?;
        let mut x0 = margin;
        for axis in 0..3 {
            let (ua, va) = PLANE_AXES[axis];
            let (pw, ph) = (widths[axis], heights[axis]);
            let y0 = top + (panel_h - ph);
            let name = names[axis];
            writeln!(
                s,
                r#"<defs><clipPath id="face-{name}"><rect x="{x0:.3}" y="{y0:.3}" width="{pw:.3}" height="{ph:.3}"/></clipPath>"#
            )?;
            writeln!(s, r#"<g id="discs-{name}">"#)?;
            for d in &slices[axis] {
                // v grows upwards on the page.
                let cx = x0 + (d.u - b.origin[ua]) * k;
                let cy = y0 + ph - (d.v - b.origin[va]) * k;
                writeln!(
                    s,
                    r#"<circle cx="{cx:.3}" cy="{cy:.3}" r="{:.3}"/>"#,
                    d.radius * k
                )?;
            }
            writeln!(s, "</g></defs>")?;
            writeln!(
                s,
                r#"<rect x="{x0:.3}" y="{y0:.3}" width="{pw:.3}" height="{ph:.3}" fill="{SOLID}"/>"#
            )?;
            writeln!(s, r##"<g clip-path="url(#face-{name})">"##)?;
            writeln!(
                s,
                r##"<use xlink:href="#discs-{name}" href="#discs-{name}" fill="none" stroke="{OUTLINE}" stroke-width="2"/>"##
            )?;
            writeln!(
                s,
                r##"<use xlink:href="#discs-{name}" href="#discs-{name}" fill="{BUBBLE}" stroke="none"/>"##
            )?;
            writeln!(s, "</g>")?;
            writeln!(
                s,
                r#"<rect x="{x0:.3}" y="{y0:.3}" width="{pw:.3}" height="{ph:.3}" fill="none" stroke="black" stroke-width="1"/>"#
            )?;
            let at = mid_plane(b, axis) - b.origin[axis];
            writeln!(
                s,
                r#"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="14" text-anchor="middle">{name} = L{name}/2 = {}: {}–{} plane ({} discs)</text>"#,
                x0 + 0.5 * pw,
                top + panel_h + 22.0,
                length_label(at),
                names[ua],
                names[va],
                slices[axis].len()
            )?;
            // Axis directions at the lower-left corner.
            writeln!(
                s,
                r##"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="12" fill="#333">{} →</text>"##,
                x0 + pw - 28.0,
                top + panel_h + 38.0,
                names[ua]
            )?;
            writeln!(
                s,
                r##"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="12" fill="#333">{} ↑</text>"##,
                x0 - 16.0,
                y0 + 12.0,
                names[va]
            )?;
            x0 += pw + gap;
        }
        // Scale bar and legend.
        let bar = scale_bar_length(0.3 * max_edge);
        let (bx, by) = (margin, top + panel_h + 70.0);
        let bl = bar * k;
        writeln!(
            s,
            r#"<path d="M {bx:.3} {by:.3} h {bl:.3} M {bx:.3} {:.3} v 12 M {:.3} {:.3} v 12" stroke="black" stroke-width="3" fill="none"/>"#,
            by - 6.0,
            bx + bl,
            by - 6.0
        )?;
        writeln!(
            s,
            r#"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="14" text-anchor="middle">{}</text>"#,
            bx + 0.5 * bl,
            by + 22.0,
            length_label(bar)
        )?;
        let lx = bx + bl + 60.0;
        writeln!(
            s,
            r#"<rect x="{lx:.3}" y="{:.3}" width="18" height="14" fill="{SOLID}" stroke="black" stroke-width="0.5"/>"#,
            by - 10.0
        )?;
        writeln!(
            s,
            r#"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="14">solid (foam skeleton)</text>"#,
            lx + 26.0,
            by + 2.0
        )?;
        writeln!(
            s,
            r#"<rect x="{:.3}" y="{:.3}" width="18" height="14" fill="{BUBBLE}" stroke="{OUTLINE}" stroke-width="1"/>"#,
            lx + 200.0,
            by - 10.0
        )?;
        writeln!(
            s,
            r#"<text x="{:.3}" y="{:.3}" font-family="{FONT}" font-size="14">bubbles (pores), interface outlined</text>"#,
            lx + 226.0,
            by + 2.0
        )?;
        writeln!(s, "</svg>")
    };
    w().map_err(|e| PluginError::BadInput(format!("preview: formatting the SVG: {e}")))?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_bar_is_round_and_fits() {
        assert_eq!(scale_bar_length(0.9e-3), 5e-4);
        assert_eq!(scale_bar_length(1.2e-3), 1e-3);
        assert_eq!(scale_bar_length(3.0e-3), 2e-3);
        assert_eq!(length_label(5e-4), "500 µm");
        assert_eq!(length_label(2e-3), "2 mm");
        assert_eq!(length_label(1.25e-3), "1.25 mm");
    }

    #[test]
    fn images_cover_the_reach() {
        let v: Vec<i64> = images_near(0.9, 1.0, 0.5, 0.65).collect();
        assert_eq!(v, vec![-1, 0]);
        let v: Vec<i64> = images_near(0.5, 1.0, 0.5, 0.1).collect();
        assert_eq!(v, vec![0]);
    }
}
