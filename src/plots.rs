//! `--plots`: `PREFIX_stats.svg`, four histogram panels of the sample a run made or read.
//!
//! 1. bubble diameter (µm, from the scene's radii), with the requested size law scaled to
//!    counts (N·Δd·pdf) when the scene was generated from `normal` or `lognormal`;
//! 2. contact overlap δ/R̄ (dimensionless);
//! 3. coordination number (contacts per bubble, integer bins);
//! 4. window equivalent radius √(area/π) (µm).
//!
//! Each panel marks its mean with a vertical line, its value in the legend. Panels 2–4 are
//! drawn from the statistics already in the report (`contacts`, `windows`; see
//! [`crate::measures`]); a panel without data (no contacts, no windows) is drawn empty with
//! a note. The SVG is built in memory (plotters' SVG backend) and committed with the run's
//! other outputs, so no partial file is ever left behind.

use crate::contact::contact_statistics;
use crate::generator::distribution::{lognormal_bounds, lognormal_parameters, normal_bounds};
use crate::report::Report;
use foamexport_api::Scene;
use plotters::backend::SVGBackend;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Deserialize;
use serde_json::Value;

/// File suffix after the output prefix.
pub const SUFFIX: &str = "_stats.svg";

/// The panel titles, in drawing order (left to right, top to bottom); each panel's caption
/// starts with its title.
pub const PANEL_TITLES: [&str; 4] = [
    "Bubble diameter",
    "Contact overlap",
    "Coordination number",
    "Window equivalent radius",
];

/// Size of the whole figure, pixels.
const SIZE: (u32, u32) = (1200, 900);
const FONT: &str = "sans-serif";
const BAR: RGBColor = RGBColor(70, 130, 180);
const LAW: RGBColor = RGBColor(20, 20, 20);
const MEAN: RGBColor = RGBColor(200, 30, 30);

/// A law drawn over a histogram: points (x, expected count per bin).
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
}

/// One histogram panel: bin k covers [lo + k·w, lo + (k+1)·w) and holds `counts[k]`.
struct Panel {
    title: String,
    x_label: String,
    y_label: &'static str,
    lo: f64,
    bin_width: f64,
    counts: Vec<usize>,
    /// Bars narrower than the bin (integer bins: a gap between bars).
    bar_fraction: f64,
    /// x range to show (covers the bins and the curve).
    x_range: (f64, f64),
    /// The mean (x) and its legend text.
    mean: Option<(f64, String)>,
    curve: Option<Curve>,
    /// Shown instead of bars when there are none.
    empty_note: &'static str,
    /// Label only integral x values.
    integer_x: bool,
}

impl Panel {
    fn is_empty(&self) -> bool {
        !(self.bin_width > 0.0 && self.bin_width.is_finite())
            || self.counts.iter().all(|&c| c == 0)
            || !(self.x_range.0.is_finite() && self.x_range.1.is_finite() && self.x_range.1 > self.x_range.0)
    }
}

/// The SVG text of the four panels for `scene`, whose run report so far is `report`.
pub fn render(scene: &Scene, report: &Report) -> anyhow::Result<String> {
    let contacts = contacts_view(scene, report)?;
    let panels = [
        diameter_panel(scene, report),
        overlap_panel(&contacts),
        coordination_panel(&contacts),
        window_panel(report),
    ];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((2, 2));
        for (area, panel) in areas.iter().zip(&panels) {
            draw_panel(area, panel)?;
        }
        root.present()?;
    }
    Ok(svg)
}

/// The data [`render`] draws, as CSV: one row per bin of each panel,
/// `panel,unit,bin_lo,bin_hi,count,panel_mean` (bin edges and mean in the panel's unit: µm
/// for diameters and window radii, dimensionless for δ/R̄ and coordination). For the study
/// in `docs/accuracy.md`, which publishes the numbers behind each figure.
pub fn histograms_csv(scene: &Scene, report: &Report) -> anyhow::Result<String> {
    let contacts = contacts_view(scene, report)?;
    let panels = [
        (diameter_panel(scene, report), "um"),
        (overlap_panel(&contacts), "1"),
        (coordination_panel(&contacts), "1"),
        (window_panel(report), "um"),
    ];
    let mut out = String::from("panel,unit,bin_lo,bin_hi,count,panel_mean\n");
    for ((p, unit), title) in panels.iter().zip(PANEL_TITLES) {
        let mean = p.mean.as_ref().map(|m| m.0).unwrap_or(f64::NAN);
        for (k, c) in p.counts.iter().enumerate() {
            let lo = p.lo + k as f64 * p.bin_width;
            out.push_str(&format!("{title},{unit},{lo},{},{c},{mean}\n", lo + p.bin_width));
        }
    }
    Ok(out)
}

/// The histogram of the scene's diameters (µm), with the generator's law when it had one.
fn diameter_panel(scene: &Scene, report: &Report) -> Panel {
    let d: Vec<f64> = scene.spheres.iter().map(|s| 2.0 * s.radius * 1e6).collect();
    let n = d.len();
    let title = format!("{} ({n} bubbles)", PANEL_TITLES[0]);
    let mut panel = Panel {
        title,
        x_label: "diameter d (µm)".into(),
        y_label: "bubbles",
        lo: 0.0,
        bin_width: 0.0,
        counts: Vec::new(),
        bar_fraction: 1.0,
        x_range: (0.0, 1.0),
        mean: None,
        curve: None,
        empty_note: "no bubbles",
        integer_x: false,
    };
    if n == 0 {
        return panel;
    }
    let min = d.iter().copied().fold(f64::INFINITY, f64::min);
    let max = d.iter().copied().fold(0.0, f64::max);
    let mean = d.iter().sum::<f64>() / n as f64;
    // Rice rule (2·N^(1/3) bins over the range), but bins at least 1 % of the mean wide, so
    // a monodisperse sample (or one whose diameters differ only by rounding, as in SVPGen's
    // 6-digit files) gives one bar instead of a histogram of noise.
    let rice = ((2.0 * (n as f64).cbrt()).ceil()).clamp(5.0, 50.0);
    let w = ((max - min) / rice).max(0.01 * mean);
    let bins = (((max - min) / w).ceil() as usize).max(1);
    let lo = 0.5 * (min + max) - 0.5 * bins as f64 * w;
    panel.bin_width = w;
    panel.lo = lo;
    panel.counts = vec![0; bins];
    for v in &d {
        panel.counts[(((v - lo) / w).max(0.0) as usize).min(bins - 1)] += 1;
    }
    // At least 5 bins' width on the axis, centred on the bars.
    let shown = (bins as f64 + 1.0).max(5.0) * w;
    let centre = lo + 0.5 * bins as f64 * w;
    panel.x_range = (centre - 0.5 * shown, centre + 0.5 * shown);
    if let Some(law) = size_law(report) {
        let (lo, hi) = law.shown_range();
        panel.x_range = (panel.x_range.0.min(lo).max(0.0), panel.x_range.1.max(hi));
        let (x0, x1) = panel.x_range;
        let scale = n as f64 * panel.bin_width;
        let steps = 400;
        let points = (0..=steps)
            .map(|k| {
                let x = x0 + (x1 - x0) * k as f64 / steps as f64;
                (x, scale * law.pdf(x))
            })
            .collect();
        panel.curve = Some(Curve {
            label: law.label(),
            points,
        });
    }
    panel.mean = Some((mean, format!("mean {mean:.1} µm")));
    panel
}

/// The diameter law a generated scene was drawn from (µm), truncated as the generator does.
#[derive(Debug, Clone, PartialEq)]
struct SizeLaw {
    lognormal: bool,
    mean: f64,
    std: f64,
    bounds: (f64, f64),
    /// Probability of the truncation interval under the untruncated law.
    mass: f64,
}

impl SizeLaw {
    /// The truncated density at `x` (µm), 1/µm.
    fn pdf(&self, x: f64) -> f64 {
        if x < self.bounds.0 || x > self.bounds.1 || x <= 0.0 {
            return 0.0;
        }
        let raw = if self.lognormal {
            let (mu, s) = lognormal_parameters(self.mean, self.std);
            let z = (x.ln() - mu) / s;
            (-0.5 * z * z).exp() / (x * s * (2.0 * std::f64::consts::PI).sqrt())
        } else {
            let z = (x - self.mean) / self.std;
            (-0.5 * z * z).exp() / (self.std * (2.0 * std::f64::consts::PI).sqrt())
        };
        raw / self.mass
    }

    /// x range worth showing: the truncation interval, at most 4 std either side of the mean.
    fn shown_range(&self) -> (f64, f64) {
        (
            self.bounds.0.max(self.mean - 4.0 * self.std),
            self.bounds.1.min(self.mean + 4.0 * self.std),
        )
    }

    fn label(&self) -> String {
        format!(
            "{} law {:.0} ± {:.0} µm, N·Δd·pdf",
            if self.lognormal { "lognormal" } else { "normal" },
            self.mean,
            self.std
        )
    }
}

/// The size law recorded in the report (`generator_parameters`, `generator`), if the scene
/// was generated from `normal` or `lognormal` with a positive spread.
fn size_law(report: &Report) -> Option<SizeLaw> {
    let params = report.get("generator_parameters")?;
    let lognormal = match params.get("distribution")?.as_str()? {
        "Normal" => false,
        "LogNormal" => true,
        _ => return None,
    };
    let mean = params.get("mean_diameter")?.as_f64()? * 1e6;
    let std = params.get("std_diameter")?.as_f64()? * 1e6;
    if !(mean > 0.0 && std > 0.0 && mean.is_finite() && std.is_finite()) {
        return None;
    }
    let recorded = report
        .get("generator")
        .and_then(|g| g.get("truncation_bounds_m"))
        .and_then(|b| Some((b.get(0)?.as_f64()? * 1e6, b.get(1)?.as_f64()? * 1e6)));
    let bounds = recorded.unwrap_or_else(|| {
        if lognormal {
            lognormal_bounds(mean, std)
        } else {
            normal_bounds(mean, std)
        }
    });
    SizeLaw::new(lognormal, mean, std, bounds)
}

impl SizeLaw {
    /// The law truncated to `bounds`; `None` when the interval carries no probability.
    fn new(lognormal: bool, mean: f64, std: f64, bounds: (f64, f64)) -> Option<Self> {
        let mut law = SizeLaw {
            lognormal,
            mean,
            std,
            bounds,
            mass: 1.0,
        };
        law.mass = law.cdf(bounds.1) - law.cdf(bounds.0);
        (bounds.1 > bounds.0 && law.mass > 1e-12).then_some(law)
    }

    /// The untruncated CDF at `x` (µm).
    fn cdf(&self, x: f64) -> f64 {
        if self.lognormal {
            if x <= 0.0 {
                return 0.0;
            }
            let (mu, s) = lognormal_parameters(self.mean, self.std);
            normal_cdf((x.ln() - mu) / s)
        } else {
            normal_cdf((x - self.mean) / self.std)
        }
    }
}

/// Φ(z), the standard normal CDF (erf by Abramowitz & Stegun 7.1.26, |error| < 1.5e-7 —
/// plenty for a curve on a plot).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The contact figures the panels need, as [`crate::contact::ContactStats`] serialises them.
#[derive(Debug, Deserialize)]
struct ContactsView {
    contacts: usize,
    mean_coordination: f64,
    coordination_histogram: Vec<usize>,
    overlap_ratio_mean: f64,
    overlap_ratio_histogram: HistogramView,
}

#[derive(Debug, Deserialize)]
struct HistogramView {
    bin_width: f64,
    counts: Vec<usize>,
}

/// The report's `contacts` (computed for generated and read scenes alike); computed here by
/// the same function when a report lacks it.
fn contacts_view(scene: &Scene, report: &Report) -> anyhow::Result<ContactsView> {
    if let Some(v) = report.get("contacts") {
        if let Ok(c) = ContactsView::deserialize(v) {
            return Ok(c);
        }
    }
    let sigma = report
        .get("generator_parameters")
        .and_then(|p| p.get("surface_tension"))
        .and_then(Value::as_f64)
        .unwrap_or(crate::generator::GeneratorParams::default().surface_tension);
    let stats = contact_statistics(scene, sigma);
    Ok(ContactsView::deserialize(serde_json::to_value(&stats)?)?)
}

fn overlap_panel(c: &ContactsView) -> Panel {
    let h = &c.overlap_ratio_histogram;
    let w = h.bin_width;
    let bins = h.counts.len() as f64;
    Panel {
        title: format!("{} δ/R̄ ({} contacts)", PANEL_TITLES[1], c.contacts),
        x_label: "overlap δ/R̄ (δ = r_i + r_j − distance, R̄ = pair mean radius; –)".into(),
        y_label: "contacts",
        lo: 0.0,
        bin_width: w,
        counts: if c.contacts == 0 {
            Vec::new()
        } else {
            h.counts.clone()
        },
        bar_fraction: 1.0,
        x_range: (0.0, (bins + 1.0) * w),
        mean: (c.contacts > 0).then(|| (c.overlap_ratio_mean, format!("mean {:.4}", c.overlap_ratio_mean))),
        curve: None,
        empty_note: "no contacts",
        integer_x: false,
    }
}

fn coordination_panel(c: &ContactsView) -> Panel {
    let k = c.coordination_histogram.len() as f64;
    Panel {
        title: format!("{} (mean {:.2})", PANEL_TITLES[2], c.mean_coordination),
        x_label: "contacts per bubble Z (–)".into(),
        y_label: "bubbles",
        lo: -0.5,
        bin_width: 1.0,
        counts: c.coordination_histogram.clone(),
        bar_fraction: 0.8,
        x_range: (-0.5, k.max(5.0) - 0.5),
        mean: Some((c.mean_coordination, format!("mean {:.2}", c.mean_coordination))),
        curve: None,
        empty_note: "no bubbles",
        integer_x: true,
    }
}

/// The report's `windows` summary (m) as a panel in µm.
fn window_panel(report: &Report) -> Panel {
    #[derive(Deserialize)]
    struct WindowsView {
        count: usize,
        equivalent_radius_mean_m: f64,
        histogram: HistogramView,
    }
    let view = report
        .get("windows")
        .and_then(|v| WindowsView::deserialize(v).ok());
    let mut panel = Panel {
        title: format!("{} (0 windows)", PANEL_TITLES[3]),
        x_label: "equivalent radius √(area/π) (µm)".into(),
        y_label: "windows",
        lo: 0.0,
        bin_width: 0.0,
        counts: Vec::new(),
        bar_fraction: 1.0,
        x_range: (0.0, 1.0),
        mean: None,
        curve: None,
        empty_note: "no windows",
        integer_x: false,
    };
    if let Some(w) = view {
        panel.title = format!("{} ({} windows)", PANEL_TITLES[3], w.count);
        if w.count > 0 && w.histogram.bin_width > 0.0 {
            let bw = w.histogram.bin_width * 1e6;
            let mean = w.equivalent_radius_mean_m * 1e6;
            panel.bin_width = bw;
            panel.x_range = (0.0, (w.histogram.counts.len() as f64 + 0.5) * bw);
            panel.counts = w.histogram.counts;
            panel.mean = Some((mean, format!("mean {mean:.1} µm")));
        }
    }
    panel
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

fn draw_panel(area: &Area<'_>, p: &Panel) -> anyhow::Result<()> {
    let empty = p.is_empty();
    let (x0, x1) = if empty { (0.0, 1.0) } else { p.x_range };
    let top = p.counts.iter().copied().max().unwrap_or(0) as f64;
    let curve_top = p
        .curve
        .iter()
        .flat_map(|c| c.points.iter().map(|q| q.1))
        .filter(|y| y.is_finite())
        .fold(0.0, f64::max);
    let y1 = if empty {
        1.0
    } else {
        (top.max(curve_top) * 1.3).max(1.0)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, 0.0..y1)?;
    let int_label = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 {
            format!("{}", v.round() as i64)
        } else {
            String::new()
        }
    };
    // Tick values rounded to a few digits below the range's magnitude (no 0.15000000000000002).
    let digits = (3 - ((x1 - x0).abs().max(1e-300).log10().floor() as i32)).clamp(0, 12);
    let num_label = move |v: &f64| {
        let scale = 10f64.powi(digits);
        format!("{}", (v * scale).round() / scale)
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.as_str())
        .y_desc(p.y_label)
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .y_label_formatter(&int_label)
        .light_line_style(RGBColor(235, 235, 235));
    if p.integer_x {
        mesh.x_label_formatter(&int_label);
    } else {
        mesh.x_label_formatter(&num_label).x_labels(8);
    }
    mesh.draw()?;
    if empty {
        let style = (FONT, 20)
            .into_font()
            .color(&RGBColor(120, 120, 120))
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart.draw_series(std::iter::once(Text::new(p.empty_note, (0.5, 0.5), style)))?;
        return Ok(());
    }

    let gap = 0.5 * (1.0 - p.bar_fraction) * p.bin_width;
    // Corners of the non-empty bars, drawn twice: filled, then outlined.
    let corners: Vec<[(f64, f64); 2]> = p
        .counts
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| {
            let a = p.lo + k as f64 * p.bin_width;
            [(a + gap, 0.0), (a + p.bin_width - gap, c as f64)]
        })
        .collect();
    let bars = corners.iter().map(|&c| Rectangle::new(c, BAR.mix(0.75).filled()));
    chart
        .draw_series(bars)?
        .label(p.y_label)
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BAR.mix(0.75).filled()));
    let outlines = corners.iter().map(|&c| Rectangle::new(c, BAR.stroke_width(1)));
    chart.draw_series(outlines)?;
    if let Some(curve) = &p.curve {
        chart
            .draw_series(LineSeries::new(curve.points.iter().copied(), LAW.stroke_width(2)))?
            .label(curve.label.as_str())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], LAW.stroke_width(2)));
    }
    if let Some((m, label)) = &p.mean {
        if m.is_finite() {
            chart
                .draw_series(LineSeries::new([(*m, 0.0), (*m, y1)], MEAN.stroke_width(2)))?
                .label(label.as_str())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], MEAN.stroke_width(2)));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 13))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_cdf_matches_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 2e-7);
        assert!((normal_cdf(-3.0) - 0.001_349_898).abs() < 2e-7);
    }

    #[test]
    fn truncated_law_integrates_to_one() {
        for lognormal in [false, true] {
            let (mean, std) = (400.0, 120.0);
            let bounds = if lognormal {
                lognormal_bounds(mean, std)
            } else {
                normal_bounds(mean, std)
            };
            let law = SizeLaw::new(lognormal, mean, std, bounds).unwrap();
            assert!(law.mass > 0.99 && law.mass < 1.0, "{law:?}");
            assert!((integrate(&law) - 1.0).abs() < 1e-5, "{law:?}");
        }
    }

    fn integrate(law: &SizeLaw) -> f64 {
        let (a, b) = law.bounds;
        let n = 20_000;
        let h = (b - a) / n as f64;
        (0..n).map(|k| law.pdf(a + (k as f64 + 0.5) * h) * h).sum()
    }
}
