//! Bubble diameters: truncated normal, lognormal, or a file.
//!
//! # File format
//!
//! Plain UTF-8 text, one record per line; `#` starts a comment (to the end of the line);
//! blank lines are ignored. Either every record is one number — a diameter in metres; the
//! list is an empirical distribution sampled uniformly with replacement — or every record is
//! two numbers `diameter weight` (whitespace or comma separated) — a histogram sampled with
//! probability proportional to the weight (weights finite, ≥ 0, not all 0). Diameters must
//! be finite and > 0. Errors name `file:line: value`.

use super::params::{GeneratorParams, SizeDistribution};
use super::GenerateError;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal, Normal};
use std::path::Path;

/// Diameters drawn for a run, with what the draw did.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnSizes {
    /// Diameters, metres, in draw order.
    pub diameters: Vec<f64>,
    /// Draws rejected by the truncation (resampled).
    pub rejected: usize,
    /// Truncation bounds [lo, hi], metres (None for a file).
    pub bounds: Option<(f64, f64)>,
}

/// Truncation bounds of the normal law: [max(m − 3s, 0.05 m), m + 3s].
pub fn normal_bounds(mean: f64, std: f64) -> (f64, f64) {
    ((mean - 3.0 * std).max(0.05 * mean), mean + 3.0 * std)
}

/// Truncation bounds of the lognormal law: [0.05 m, m + 5s].
pub fn lognormal_bounds(mean: f64, std: f64) -> (f64, f64) {
    (0.05 * mean, mean + 5.0 * std)
}

/// (μ, σ) of ln d for a lognormal diameter with mean `m` and std `s`.
pub fn lognormal_parameters(m: f64, s: f64) -> (f64, f64) {
    let s2 = (1.0 + (s / m).powi(2)).ln();
    (m.ln() - 0.5 * s2, s2.sqrt())
}

const MAX_REJECT_FACTOR: usize = 1000;

/// `n` draws kept within `[lo, hi]` by resampling (bounded: an error after too many rejects).
fn truncated(
    n: usize,
    rng: &mut ChaCha8Rng,
    (lo, hi): (f64, f64),
    mut draw: impl FnMut(&mut ChaCha8Rng) -> f64,
) -> Result<DrawnSizes, GenerateError> {
    let mut out = Vec::with_capacity(n);
    let mut rejected = 0usize;
    while out.len() < n {
        let d = draw(rng);
        if d >= lo && d <= hi {
            out.push(d);
        } else {
            rejected += 1;
            if rejected > MAX_REJECT_FACTOR * n + 1000 {
                return Err(GenerateError::InvalidParameter {
                    name: "distribution",
                    value: format!("[{lo:e}, {hi:e}]"),
                    reason: format!("{rejected} draws rejected by the truncation"),
                });
            }
        }
    }
    Ok(DrawnSizes {
        diameters: out,
        rejected,
        bounds: Some((lo, hi)),
    })
}

/// A size law that `rand_distr` refuses for this std.
fn law_error(s: f64, e: impl std::fmt::Display) -> GenerateError {
    GenerateError::InvalidParameter {
        name: "std_diameter",
        value: s.to_string(),
        reason: e.to_string(),
    }
}

/// Draw `params.count` diameters.
pub fn draw_diameters(params: &GeneratorParams, rng: &mut ChaCha8Rng) -> Result<DrawnSizes, GenerateError> {
    let n = params.count;
    let (m, s) = (params.mean_diameter, params.std_diameter);
    match &params.distribution {
        SizeDistribution::Normal | SizeDistribution::LogNormal if s == 0.0 => Ok(DrawnSizes {
            diameters: vec![m; n],
            rejected: 0,
            bounds: Some((m, m)),
        }),
        SizeDistribution::Normal => {
            let law = Normal::new(m, s).map_err(|e| law_error(s, e))?;
            truncated(n, rng, normal_bounds(m, s), |r| law.sample(r))
        }
        SizeDistribution::LogNormal => {
            let (mu, sg) = lognormal_parameters(m, s);
            let law = LogNormal::new(mu, sg).map_err(|e| law_error(s, e))?;
            truncated(n, rng, lognormal_bounds(m, s), |r| law.sample(r))
        }
        SizeDistribution::File(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| GenerateError::Io {
                path: path.clone(),
                message: e.to_string(),
            })?;
            let table = parse_size_file(path, &text)?;
            Ok(DrawnSizes {
                diameters: table.sample(n, rng),
                rejected: 0,
                bounds: None,
            })
        }
    }
}

/// A parsed size file: diameters (m) with weights.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeTable {
    pub diameters: Vec<f64>,
    /// Cumulative weights (last = total).
    pub cumulative: Vec<f64>,
}

impl SizeTable {
    /// Draw n diameters with probability ∝ weight.
    pub fn sample(&self, n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let total = *self.cumulative.last().unwrap();
        (0..n)
            .map(|_| {
                let u = rng.random::<f64>() * total;
                let k = self.cumulative.partition_point(|&c| c <= u);
                self.diameters[k.min(self.diameters.len() - 1)]
            })
            .collect()
    }
}

/// Parse the size file format (module docs). `path` is used in messages only.
pub fn parse_size_file(path: &Path, text: &str) -> Result<SizeTable, GenerateError> {
    let err = |line: usize, value: &str, reason: &str| GenerateError::DistributionFile {
        path: path.to_path_buf(),
        line,
        value: value.to_string(),
        reason: reason.to_string(),
    };
    let mut diameters = Vec::new();
    let mut weights = Vec::new();
    let mut columns: Option<usize> = None;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let fields: Vec<&str> = body
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|f| !f.is_empty())
            .collect();
        if fields.len() > 2 {
            return Err(err(line_no, body, "expected `diameter` or `diameter weight`"));
        }
        match columns {
            None => columns = Some(fields.len()),
            Some(c) if c != fields.len() => {
                return Err(err(
                    line_no,
                    body,
                    &format!("{} column(s) here but {c} on the first record", fields.len()),
                ))
            }
            _ => {}
        }
        let d: f64 = fields[0]
            .parse()
            .map_err(|_| err(line_no, fields[0], "not a number"))?;
        if !(d.is_finite() && d > 0.0) {
            return Err(err(
                line_no,
                fields[0],
                "diameter must be finite and > 0 (metres)",
            ));
        }
        let w = if fields.len() == 2 {
            let w: f64 = fields[1]
                .parse()
                .map_err(|_| err(line_no, fields[1], "not a number"))?;
            if !(w.is_finite() && w >= 0.0) {
                return Err(err(line_no, fields[1], "weight must be finite and ≥ 0"));
            }
            w
        } else {
            1.0
        };
        diameters.push(d);
        weights.push(w);
    }
    if diameters.is_empty() {
        return Err(err(0, "", "no diameters in the file"));
    }
    let mut cumulative = Vec::with_capacity(weights.len());
    let mut acc = 0.0;
    for w in weights {
        acc += w;
        cumulative.push(acc);
    }
    if acc <= 0.0 {
        return Err(err(0, "", "all weights are 0"));
    }
    Ok(SizeTable {
        diameters,
        cumulative,
    })
}

/// Sample mean and (population) std.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params(dist: SizeDistribution, n: usize) -> GeneratorParams {
        GeneratorParams {
            count: n,
            distribution: dist,
            ..Default::default()
        }
    }

    #[test]
    fn normal_truncated_moments() {
        let p = params(SizeDistribution::Normal, 200_000);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = draw_diameters(&p, &mut rng).unwrap();
        let (lo, hi) = normal_bounds(400e-6, 120e-6);
        assert!(d.diameters.iter().all(|&x| x >= lo && x <= hi));
        let (m, s) = mean_std(&d.diameters);
        // Truncation at ±3σ keeps the mean and shrinks the std by 1.35 %.
        let se = 120e-6 / (200_000f64).sqrt();
        assert!((m - 400e-6).abs() < 4.0 * se, "{m}");
        assert!((s - 120e-6 * 0.98658).abs() < 4.0 * se, "{s}");
        // ~0.27 % of the draws fall outside ±3σ.
        let frac = d.rejected as f64 / 200_000.0;
        assert!((frac - 0.0027).abs() < 0.0005, "{frac}");
    }

    #[test]
    fn normal_wide_is_cut_at_five_percent_of_mean() {
        let mut p = params(SizeDistribution::Normal, 20_000);
        p.std_diameter = 300e-6;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let d = draw_diameters(&p, &mut rng).unwrap();
        assert!(d.diameters.iter().all(|&x| (20e-6..=1300e-6).contains(&x)));
        assert_eq!(d.bounds, Some((20e-6, 1300e-6)));
    }

    #[test]
    fn lognormal_moments() {
        let p = params(SizeDistribution::LogNormal, 200_000);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let d = draw_diameters(&p, &mut rng).unwrap();
        let (m, s) = mean_std(&d.diameters);
        let se = 120e-6 / (200_000f64).sqrt();
        assert!((m - 400e-6).abs() < 4.0 * se, "{m}");
        assert!((s - 120e-6).abs() < 0.01 * 120e-6, "{s}");
        let (lo, hi) = lognormal_bounds(400e-6, 120e-6);
        assert!(d.diameters.iter().all(|&x| x >= lo && x <= hi));
        // Skewed: the median is below the mean.
        let mut v = d.diameters.clone();
        v.sort_by(f64::total_cmp);
        assert!(v[v.len() / 2] < m);
    }

    #[test]
    fn monodisperse() {
        for dist in [SizeDistribution::Normal, SizeDistribution::LogNormal] {
            let mut p = params(dist, 10);
            p.std_diameter = 0.0;
            let d = draw_diameters(&p, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
            assert!(d.diameters.iter().all(|&x| x == 400e-6));
        }
    }

    #[test]
    fn file_parsing_and_errors() {
        let path = Path::new("sizes.txt");
        let t = parse_size_file(path, "# comment\n300e-6\n\n 500e-6 # trailing\n").unwrap();
        assert_eq!(t.diameters, vec![300e-6, 500e-6]);
        let t = parse_size_file(path, "1e-4 1\n2e-4, 3\n").unwrap();
        assert_eq!(t.cumulative, vec![1.0, 4.0]);
        let s = t.sample(40_000, &mut ChaCha8Rng::seed_from_u64(2));
        let f = s.iter().filter(|&&d| d == 2e-4).count() as f64 / 40_000.0;
        assert!((f - 0.75).abs() < 0.01, "{f}");
        for (text, line, value) in [
            ("1e-4\nabc\n", 2, "abc"),
            ("1e-4\n-2e-4\n", 2, "-2e-4"),
            ("1e-4 1\n2e-4\n", 2, "2e-4"),
            ("1e-4 1\n2e-4 -1\n", 2, "-1"),
            ("# only\n\n1e-4 2 3\n", 3, "1e-4 2 3"),
            ("1e-4 inf\n", 1, "inf"),
        ] {
            let e = parse_size_file(path, text).unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("sizes.txt:{line}:")) && msg.contains(value),
                "{text:?}: {msg}"
            );
        }
        assert!(parse_size_file(path, "# nothing\n").is_err());
        assert!(parse_size_file(path, "1e-4 0\n").is_err());
    }

    #[test]
    fn file_distribution_end_to_end_and_missing_file() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("d.txt");
        std::fs::write(&f, "350e-6\n450e-6\n").unwrap();
        let p = params(SizeDistribution::File(f), 50);
        let d = draw_diameters(&p, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert!(d.diameters.iter().all(|&x| x == 350e-6 || x == 450e-6));
        let p = params(SizeDistribution::File(dir.path().join("missing.txt")), 5);
        let e = draw_diameters(&p, &mut ChaCha8Rng::seed_from_u64(1)).unwrap_err();
        assert!(e.to_string().contains("missing.txt"), "{e}");
    }
}
