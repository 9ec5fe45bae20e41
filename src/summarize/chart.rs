//! `PREFIX_ssa_vs_n.svg`: the REV-convergence chart of a summary, in the style of
//! [`crate::plots`] (plotters' SVG backend, sans-serif text as `<text>` elements).
//!
//! Left: the mean SSA (m⁻¹) of each (N, porosity target) group against N on a logarithmic
//! axis, with error bars of ±1 sample standard deviation, one colour per porosity target.
//! Right: the relative spread std/mean (%) against N, with the threshold of the summary as a
//! dashed line. Each group is one circle in each panel that has a value for it (the legend
//! uses lines, not circles), so the SVG's circles count the points drawn. Series are moved
//! sideways by a few per cent of N so that error bars of equal N do not hide each other.

use super::{Stat, Summary};
use plotters::backend::SVGBackend;
use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Size of the figure, pixels.
pub const SIZE: (u32, u32) = (1200, 520);
/// Title of the left panel.
pub const SSA_TITLE: &str = "SSA vs N";
/// Title of the right panel.
pub const SPREAD_TITLE: &str = "SSA seed-to-seed spread";
const FONT: &str = "sans-serif";
const THRESHOLD: RGBColor = RGBColor(200, 30, 30);
const PALETTE: [RGBColor; 6] = [
    RGBColor(70, 130, 180),
    RGBColor(214, 120, 30),
    RGBColor(50, 150, 70),
    RGBColor(150, 70, 160),
    RGBColor(120, 90, 60),
    RGBColor(20, 20, 20),
];

/// One porosity target's points: (N, SSA stats).
struct Series {
    label: String,
    color: RGBColor,
    points: Vec<(f64, Stat)>,
}

fn series(summary: &Summary) -> Vec<Series> {
    summary
        .targets()
        .into_iter()
        .enumerate()
        .map(|(k, target)| Series {
            label: format!("porosity target {}", super::target_text(target)),
            color: PALETTE[k % PALETTE.len()],
            points: summary
                .groups
                .iter()
                .filter(|g| super::same_target(g.porosity_target, target))
                .filter_map(|g| g.stats.get("ssa_per_m").map(|s| (g.n as f64, *s)))
                .collect(),
        })
        .collect()
}

/// The SVG text of the chart.
pub fn render(summary: &Summary) -> anyhow::Result<String> {
    let all = series(summary);
    let ns: Vec<f64> = all.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
    let n_lo = ns.iter().copied().fold(f64::INFINITY, f64::min);
    let n_hi = ns.iter().copied().fold(0.0, f64::max);
    let (x0, x1) = if n_lo.is_finite() && n_hi >= n_lo {
        (n_lo / 1.3, n_hi * 1.3)
    } else {
        (1.0, 10.0)
    };
    let mut ticks = ns.clone();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    // Sideways offsets (factor on N) of the series, centred on 1.
    let k = all.len().max(1) as f64;
    let shift = |i: usize| 1.0 + 0.025 * (i as f64 - 0.5 * (k - 1.0));

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(SIZE.0 / 2);

        // Left: SSA with ±1 std.
        let lows = all
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1.mean - p.1.std.unwrap_or(0.0)));
        let highs = all
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1.mean + p.1.std.unwrap_or(0.0)));
        let y_lo = lows.fold(f64::INFINITY, f64::min);
        let y_hi = highs.fold(f64::NEG_INFINITY, f64::max);
        let (y0, y1) = padded(y_lo, y_hi);
        let mut chart = ChartBuilder::on(&left)
            .caption(SSA_TITLE, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale().with_key_points(ticks.clone()), y0..y1)?;
        configure(&mut chart, "bubble count N", "SSA (m⁻¹), mean ± 1 std", y1 - y0)?;
        for (i, s) in all.iter().enumerate() {
            let style = ShapeStyle::from(&s.color).stroke_width(2);
            let pts: Vec<(f64, f64)> = s.points.iter().map(|(n, st)| (n * shift(i), st.mean)).collect();
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    s.color.mix(0.6).stroke_width(1),
                ))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
            for (n, st) in &s.points {
                if let Some(sd) = st.std {
                    let x = n * shift(i);
                    let bar = [(x, st.mean - sd), (x, st.mean + sd)];
                    chart.draw_series(std::iter::once(PathElement::new(bar.to_vec(), style)))?;
                    // Caps: ±4 % of N either side (constant width on the log axis).
                    for y in [st.mean - sd, st.mean + sd] {
                        let cap = vec![(x / 1.04, y), (x * 1.04, y)];
                        chart.draw_series(std::iter::once(PathElement::new(cap, style)))?;
                    }
                }
            }
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, s.color.filled())))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;

        // Right: std/mean in per cent, groups of ≥ 2 runs.
        let target_pct = 100.0 * summary.spread_target;
        let rel: Vec<Vec<(f64, f64)>> = all
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .filter_map(|(n, st)| st.relative_spread().map(|r| (*n, 100.0 * r)))
                    .collect()
            })
            .collect();
        let r_hi = rel
            .iter()
            .flatten()
            .map(|p| p.1)
            .fold(target_pct, f64::max)
            .max(1e-9);
        let mut chart = ChartBuilder::on(&right)
            .caption(SPREAD_TITLE, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale().with_key_points(ticks), 0.0..r_hi * 1.4)?;
        configure(&mut chart, "bubble count N", "SSA std / mean (%)", r_hi)?;
        let label = format!("{} % threshold", super::percent_text(summary.spread_target));
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, target_pct), (x1, target_pct)],
                8,
                5,
                THRESHOLD.stroke_width(2),
            ))?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], THRESHOLD.stroke_width(2)));
        for (s, pts) in all.iter().zip(&rel) {
            let style = ShapeStyle::from(&s.color).stroke_width(2);
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    s.color.mix(0.6).stroke_width(1),
                ))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, s.color.filled())))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present()?;
    }
    Ok(svg)
}

/// A y range around [lo, hi] with an 8 % margin below and 35 % above, where the legend goes
/// (a small range around a single value).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 0.0 {
        let m = lo.abs().max(1.0) * 0.05;
        return (lo - m, hi + m);
    }
    (lo - 0.08 * span, hi + 0.35 * span)
}

/// Both panels: logarithmic N with a tick at every N of the summary, linear y.
type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<WithKeyPoints<LogCoord<f64>>, RangedCoordf64>>;

fn configure(chart: &mut Chart<'_, '_>, x_desc: &str, y_desc: &str, y_span: f64) -> anyhow::Result<()> {
    // Tick values rounded to a few digits below the range's magnitude (no 0.15000000000000002).
    let digits = (2 - (y_span.abs().max(1e-300).log10().floor() as i32)).clamp(0, 12);
    let y_label = move |v: &f64| {
        let scale = 10f64.powi(digits);
        format!("{}", (v * scale).round() / scale)
    };
    let x_label = |v: &f64| format!("{}", v.round());
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    Ok(())
}

fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, pos: SeriesLabelPosition) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 13))
        .draw()?;
    Ok(())
}
