//! Small plotters helpers for the study's figures: x–y panels with linear or log axes,
//! marker and line series, labelled points and error bars, in the style of `src/plots.rs`
//! (same font, sizes and light grid).

use plotters::backend::SVGBackend;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

pub const FONT: &str = "sans-serif";

/// Distinct colours, in series order.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(70, 130, 180),
    RGBColor(200, 30, 30),
    RGBColor(40, 150, 60),
    RGBColor(230, 140, 20),
    RGBColor(120, 70, 170),
    RGBColor(20, 20, 20),
    RGBColor(150, 150, 150),
    RGBColor(0, 160, 170),
];

/// Marker shape of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marker {
    None,
    Dot,
    Ring,
    Square,
    Triangle,
    Star,
}

/// One series: points in data units, optionally joined, optionally with a label per point
/// and a vertical error bar (lo, hi) per point.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub marker: Marker,
    pub line: bool,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
    pub point_labels: Vec<String>,
    pub bars: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(label: impl Into<String>, color: RGBColor, marker: Marker, line: bool) -> Self {
        Series {
            label: label.into(),
            color,
            marker,
            line,
            dashed: false,
            points: Vec::new(),
            point_labels: Vec::new(),
            bars: Vec::new(),
        }
    }
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    pub fn with_points(mut self, p: Vec<(f64, f64)>) -> Self {
        self.points = p;
        self
    }
    pub fn with_labels(mut self, l: Vec<String>) -> Self {
        self.point_labels = l;
        self
    }
    pub fn with_bars(mut self, b: Vec<(f64, f64)>) -> Self {
        self.bars = b;
        self
    }
}

/// An axis: linear or log over [lo, hi].
#[derive(Debug, Clone, Copy)]
pub enum Axis {
    Lin(f64, f64),
    Log(f64, f64),
}

impl Axis {
    /// A log axis covering every positive value of `values`, padded by a factor `pad`
    /// (a decade range at least).
    pub fn log_covering(values: impl IntoIterator<Item = f64>, pad: f64) -> Axis {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for v in values {
            if v.is_finite() && v > 0.0 {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if !(lo.is_finite() && hi > 0.0) {
            return Axis::Log(0.1, 10.0);
        }
        let (mut lo, mut hi) = (lo / pad, hi * pad);
        if hi / lo < 10.0 {
            let m = (hi * lo).sqrt();
            lo = m / 10f64.sqrt();
            hi = m * 10f64.sqrt();
        }
        Axis::Log(lo, hi)
    }

    /// A linear axis covering `values` with a margin of `pad` × the span on each side.
    pub fn lin_covering(values: impl IntoIterator<Item = f64>, pad: f64) -> Axis {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return Axis::Lin(0.0, 1.0);
        }
        // All values equal (e.g. a change that is exactly 0): one unit either side.
        if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
            return Axis::Lin(lo - 1.0, hi + 1.0);
        }
        let span = hi - lo;
        Axis::Lin(lo - pad * span, hi + pad * span)
    }

    fn clamp(&self, v: f64) -> f64 {
        match *self {
            Axis::Lin(a, b) => v.clamp(a, b),
            Axis::Log(a, b) => v.clamp(a, b),
        }
    }
}

/// Tick label: plain numbers in [1e-3, 1e4), else mantissa-exponent.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        if (m.abs() - 1.0).abs() < 1e-9 {
            format!("{}1e{e}", if v < 0.0 { "-" } else { "" })
        } else {
            format!("{m:.1}e{e}")
        }
    }
}

/// A panel's texts and axes.
pub struct Panel<'s> {
    pub title: &'s str,
    pub x_label: &'s str,
    pub y_label: &'s str,
    pub x: Axis,
    pub y: Axis,
    pub series: &'s [Series],
    /// Lines of a note in the lower left corner (e.g. what is clamped).
    pub note: Option<&'s str>,
    pub legend: SeriesLabelPosition,
}

/// The glyph of marker `$m` in colour `$c` at `$q` (data or pixel coordinates).
macro_rules! glyph {
    ($q:expr, $m:expr, $c:expr) => {{
        let (r, cs, path, ps) = glyph_parts($m, $c);
        EmptyElement::at($q) + Circle::new((0, 0), r, cs) + PathElement::new(path, ps)
    }};
}

/// Draw `p` on `area`.
pub fn draw(area: &Area<'_>, p: &Panel<'_>) -> anyhow::Result<()> {
    use Axis::*;
    match (p.x, p.y) {
        (Lin(a, b), Lin(c, d)) => draw_in(area, p, a..b, c..d),
        (Log(a, b), Lin(c, d)) => draw_in(area, p, (a..b).log_scale(), c..d),
        (Lin(a, b), Log(c, d)) => draw_in(area, p, a..b, (c..d).log_scale()),
        (Log(a, b), Log(c, d)) => draw_in(area, p, (a..b).log_scale(), (c..d).log_scale()),
    }
}

fn draw_in<X, Y>(area: &Area<'_>, p: &Panel<'_>, x: X, y: Y) -> anyhow::Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let note_lines = p.note.map_or(0, |n| n.lines().count()) as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, (FONT, 19))
        .margin(14)
        .x_label_area_size(48 + 15 * note_lines)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)?;
    // Ticks of a linear axis within 1e-9 of its span from 0 are 0 (rounding of the tick
    // positions, not data).
    let snap = |a: Axis| match a {
        Axis::Lin(lo, hi) => 1e-9 * (hi - lo),
        Axis::Log(..) => 0.0,
    };
    let (sx, sy) = (snap(p.x), snap(p.y));
    // A log axis gets a label at 1, 2 and 5 × 10^k when it spans at most 3 decades, else at
    // 10^k only (plotters puts a tick at every integer multiple: the labels would collide).
    let keep = |a: Axis| match a {
        Axis::Log(lo, hi) => {
            let few = (hi / lo).log10() > 3.0;
            Some(move |v: f64| {
                let m = v / 10f64.powf(v.abs().log10().floor());
                let near = |t: f64| (m - t).abs() < 1e-6 * t;
                near(1.0) || near(10.0) || (!few && (near(2.0) || near(5.0)))
            })
        }
        Axis::Lin(..) => None,
    };
    let (kx, ky) = (keep(p.x), keep(p.y));
    let fmt_x = move |v: &f64| match &kx {
        Some(k) if !k(*v) => String::new(),
        _ => tick(if v.abs() < sx { 0.0 } else { *v }),
    };
    let fmt_y = move |v: &f64| match &ky {
        Some(k) if !k(*v) => String::new(),
        _ => tick(if v.abs() < sy { 0.0 } else { *v }),
    };
    chart
        .configure_mesh()
        .x_desc(p.x_label)
        .y_desc(p.y_label)
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let (xa, ya) = (p.x, p.y);
    let clampp = |q: (f64, f64)| (xa.clamp(q.0), ya.clamp(q.1));
    let ok = |q: &(f64, f64)| q.0.is_finite() && q.1.is_finite();
    for s in p.series {
        let color = s.color;
        let pts: Vec<(f64, f64)> = s.points.iter().filter(|q| ok(q)).map(|&q| clampp(q)).collect();
        // Error bars first, under the markers.
        for (q, &(lo, hi)) in s.points.iter().zip(&s.bars) {
            if !(ok(q) && lo.is_finite() && hi.is_finite()) {
                continue;
            }
            let (a, b) = (clampp((q.0, lo)), clampp((q.0, hi)));
            chart.draw_series(std::iter::once(PathElement::new(
                vec![a, b],
                color.stroke_width(1),
            )))?;
            for e in [a, b] {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(e) + PathElement::new(vec![(-4, 0), (4, 0)], color.stroke_width(1)),
                ))?;
            }
        }
        let style = color.stroke_width(2);
        let mut legend_done = false;
        if s.line && pts.len() > 1 {
            let anno = if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 6, 4, style))?
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style))?
            };
            if !s.label.is_empty() {
                let marker = s.marker;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    EmptyElement::at((x + 8, y))
                        + PathElement::new(vec![(-8, 0), (8, 0)], color.stroke_width(2))
                        + Circle::new((0, 0), glyph_parts(marker, color).0, glyph_parts(marker, color).1)
                        + PathElement::new(glyph_parts(marker, color).2, glyph_parts(marker, color).3)
                });
            }
            legend_done = true;
        }
        if s.marker != Marker::None {
            let marker = s.marker;
            let anno = chart.draw_series(pts.iter().map(|&q| glyph!(q, marker, color)))?;
            if !legend_done && !s.label.is_empty() {
                anno.label(s.label.as_str())
                    .legend(move |(x, y)| glyph!((x + 8, y), marker, color));
            }
        }
        for (q, text) in s.points.iter().zip(&s.point_labels) {
            if !ok(q) || text.is_empty() {
                continue;
            }
            chart.draw_series(std::iter::once(
                EmptyElement::at(clampp(*q))
                    + Text::new(text.clone(), (6, -14), (FONT, 11).into_font().color(&color)),
            ))?;
        }
    }
    chart
        .configure_series_labels()
        .position(p.legend.clone())
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 12))
        .draw()?;
    if let Some(note) = p.note {
        // Between the tick labels and the x-axis description, in the label area reserved for it.
        let (_, h) = area.dim_in_pixel();
        let top = h as i32 - 14 - (48 + 15 * note_lines as i32);
        for (k, line) in note.lines().enumerate() {
            area.draw(&Text::new(
                line.to_string(),
                (84, top + 26 + 15 * k as i32),
                (FONT, 12).into_font().color(&RGBColor(90, 90, 90)),
            ))?;
        }
    }
    Ok(())
}

/// The parts of a marker glyph: circle radius and style, then a path (pixel offsets) and its
/// style. Every kind is the same composition (empty anchor + circle + path), so one concrete
/// element type serves all of them (see [`glyph!`]).
pub fn glyph_parts(m: Marker, c: RGBColor) -> (u32, ShapeStyle, Vec<(i32, i32)>, ShapeStyle) {
    let none = TRANSPARENT.filled();
    let thin = c.stroke_width(2);
    match m {
        Marker::None => (0, none, Vec::new(), none),
        Marker::Dot => (4, c.filled(), Vec::new(), none),
        Marker::Ring => (5, thin, Vec::new(), none),
        Marker::Square => (0, none, vec![(-4, -4), (4, -4), (4, 4), (-4, 4), (-4, -4)], thin),
        Marker::Triangle => (0, none, vec![(0, -6), (5, 4), (-5, 4), (0, -6)], thin),
        Marker::Star => (
            2,
            c.filled(),
            vec![
                (-7, 0),
                (7, 0),
                (0, 0),
                (0, -7),
                (0, 7),
                (0, 0),
                (-5, -5),
                (5, 5),
                (0, 0),
                (-5, 5),
                (5, -5),
            ],
            thin,
        ),
    }
}
