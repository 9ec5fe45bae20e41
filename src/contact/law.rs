//! The Chan et al. bubble contact law in closed form.
//!
//! δ = (F / 2πσ) · ln(8πσR̄ / F), R̄ = (R₁ + R₂)/2. With x = F/(8πσR̄) and t = δ/(4R̄) the law
//! reads t = −x ln x; its physical branch is x < 1/e, i.e. F = 2πσδ / L with
//! L = −ln x = −W₋₁(−t) > 1 (W₋₁ the lower branch of Lambert W).
//!
//! Domain: 0 ≤ δ ≤ δ_max = 4R̄/e. At δ = 0 the force is 0 (the limit). Beyond δ_max every
//! function here returns [`ContactError::BeyondDomain`]; never NaN. The generator's minimiser
//! uses [`pair_scaled`] instead, which extends the law beyond δ_max (documented there).
//!
//! Units: δ and R̄ in metres, σ in N/m, F in N, U in J, stiffness in N/m.

use std::f64::consts::{E, PI};

/// 1/e: the largest t = δ/(4R̄) of the law (where x = 1/e and L = 1).
pub const T_MAX: f64 = 1.0 / E;

/// Force ratio F/(2πσR̄) at the end of the law's domain: 4/e ≈ 1.4715.
pub const FORCE_RATIO_MAX: f64 = 4.0 / E;

/// Errors of the contact law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// δ beyond the law's domain 4R̄/e.
    #[error("overlap δ = {delta:e} m exceeds the law's domain 4R̄/e = {delta_max:e} m (R̄ = {rbar:e} m)")]
    BeyondDomain { delta: f64, rbar: f64, delta_max: f64 },
    /// A non-finite or non-physical input (negative δ, non-positive R̄ or σ).
    #[error("invalid contact input: {0}")]
    InvalidInput(String),
    /// Newton–Raphson did not reach its tolerance.
    #[error(
        "Newton–Raphson did not converge in {iterations} iterations (t = {t:e}, last step {last_step:e})"
    )]
    NoConvergence {
        iterations: usize,
        t: f64,
        last_step: f64,
    },
}

/// δ_max = 4R̄/e, metres.
pub fn delta_max(rbar: f64) -> f64 {
    4.0 * rbar / E
}

fn check(delta: f64, rbar: f64) -> Result<f64, ContactError> {
    if !(delta.is_finite() && delta >= 0.0) {
        return Err(ContactError::InvalidInput(format!(
            "overlap δ = {delta} must be finite and ≥ 0"
        )));
    }
    if !(rbar.is_finite() && rbar > 0.0) {
        return Err(ContactError::InvalidInput(format!(
            "mean radius R̄ = {rbar} must be finite and > 0"
        )));
    }
    let t = delta / (4.0 * rbar);
    if t > T_MAX {
        return Err(ContactError::BeyondDomain {
            delta,
            rbar,
            delta_max: delta_max(rbar),
        });
    }
    Ok(t)
}

fn check_sigma(sigma: f64) -> Result<(), ContactError> {
    if sigma.is_finite() && sigma > 0.0 {
        Ok(())
    } else {
        Err(ContactError::InvalidInput(format!(
            "surface tension σ = {sigma} must be finite and > 0"
        )))
    }
}

/// L(t) = −W₋₁(−t) for 0 < t ≤ 1/e (L ≥ 1); +∞ at t = 0. No domain check.
#[inline]
pub fn log_factor_unchecked(t: f64) -> f64 {
    if t <= 0.0 {
        return f64::INFINITY;
    }
    if t >= T_MAX {
        return 1.0;
    }
    let l = -lambert_w::lambert_wm1(-t);
    // W₋₁ is accurate to 50 bits; guard the rounding right at the end of the domain.
    l.max(1.0)
}

/// L = −W₋₁(−δ/4R̄) ≥ 1 (dimensionless); +∞ at δ = 0.
pub fn log_factor(delta: f64, rbar: f64) -> Result<f64, ContactError> {
    Ok(log_factor_unchecked(check(delta, rbar)?))
}

/// Contact force F(δ) = 2πσδ / L, newtons; 0 at δ = 0.
pub fn force(delta: f64, rbar: f64, sigma: f64) -> Result<f64, ContactError> {
    check_sigma(sigma)?;
    let t = check(delta, rbar)?;
    if t == 0.0 {
        return Ok(0.0);
    }
    Ok(2.0 * PI * sigma * delta / log_factor_unchecked(t))
}

/// Force ratio F/(2πσR̄) = 4x = δ/(R̄ L): a function of δ/R̄ alone (dimensionless).
pub fn force_ratio(delta: f64, rbar: f64) -> Result<f64, ContactError> {
    let t = check(delta, rbar)?;
    if t == 0.0 {
        return Ok(0.0);
    }
    Ok(4.0 * t / log_factor_unchecked(t))
}

/// δ/R̄ at a given force ratio F/(2πσR̄) (the inverse of [`force_ratio`]): −4x ln x with x =
/// ratio/4. Valid for 0 ≤ ratio ≤ 4/e.
pub fn overlap_ratio_at_force_ratio(ratio: f64) -> Result<f64, ContactError> {
    if !(ratio.is_finite() && (0.0..=FORCE_RATIO_MAX).contains(&ratio)) {
        return Err(ContactError::InvalidInput(format!(
            "force ratio {ratio} outside [0, 4/e]"
        )));
    }
    if ratio == 0.0 {
        return Ok(0.0);
    }
    let x = ratio / 4.0;
    Ok(-4.0 * x * x.ln())
}

/// Pair energy U(δ) = ∫₀^δ F = 8πσR̄² x² (2L − 1), joules (x = e^{−L}); 0 at δ = 0.
pub fn energy(delta: f64, rbar: f64, sigma: f64) -> Result<f64, ContactError> {
    check_sigma(sigma)?;
    let t = check(delta, rbar)?;
    if t == 0.0 {
        return Ok(0.0);
    }
    let l = log_factor_unchecked(t);
    let x = (-l).exp();
    Ok(8.0 * PI * sigma * rbar * rbar * x * x * (2.0 * l - 1.0))
}

/// Stiffness dF/dδ = 2πσ / (L − 1), N/m; 0 at δ = 0, +∞ at δ = 4R̄/e.
pub fn stiffness(delta: f64, rbar: f64, sigma: f64) -> Result<f64, ContactError> {
    check_sigma(sigma)?;
    let t = check(delta, rbar)?;
    if t == 0.0 {
        return Ok(0.0);
    }
    let l = log_factor_unchecked(t);
    if l <= 1.0 {
        return Ok(f64::INFINITY);
    }
    Ok(2.0 * PI * sigma / (l - 1.0))
}

/// Slope of the minimiser's extension beyond δ_max, in units of 2πσ (dimensionless).
pub const EXTENSION_SLOPE: f64 = 10.0;

/// One pair in the generator's scaled units (lengths / mean radius, forces / (2πσ·mean R),
/// energies / (2πσ·mean R²)): returns (force, energy) at overlap `delta` for pair mean radius
/// `rbar`, both scaled. `delta ≤ 0` gives (0, 0).
///
/// **C¹ extension** (minimiser only): beyond δ_max = 4R̄/e the force continues linearly,
/// f = f_max + EXTENSION_SLOPE·(δ − δ_max), with the matching quadratic energy, so that the
/// energy stays C¹ and finite and an optimiser's trial step never sees NaN. The true law's
/// stiffness is infinite at δ_max, so the extension is softer than any continuation; it is
/// never part of a returned packing (the generator errors if a final contact lies there).
#[inline]
pub fn pair_scaled(delta: f64, rbar: f64, mut l_of_t: impl FnMut(f64) -> f64) -> (f64, f64) {
    if delta <= 0.0 {
        return (0.0, 0.0);
    }
    let t = delta / (4.0 * rbar);
    if t >= T_MAX {
        return pair_scaled_with_t(delta, rbar, t, 1.0);
    }
    pair_scaled_with_t(delta, rbar, t, l_of_t(t))
}

/// [`pair_scaled`] from t = δ/(4R̄) and L(t) already computed (any L for t ≥ 1/e, where the
/// extension applies): for callers that evaluate L for many pairs in one batch. `delta > 0`.
#[inline]
pub fn pair_scaled_with_t(delta: f64, rbar: f64, t: f64, l: f64) -> (f64, f64) {
    if t >= T_MAX {
        let dmax = 4.0 * rbar * T_MAX;
        let fmax = dmax; // L = 1 at the end
        let umax = 4.0 * rbar * rbar * T_MAX * T_MAX; // x = 1/e, 2L − 1 = 1
        let s = delta - dmax;
        return (
            fmax + EXTENSION_SLOPE * s,
            umax + fmax * s + 0.5 * EXTENSION_SLOPE * s * s,
        );
    }
    let x = t / l; // = e^{−L} since t = L e^{−L}
    (delta / l, 4.0 * rbar * rbar * x * x * (2.0 * l - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIGMA: f64 = 0.035;

    #[test]
    fn reference_points() {
        let r = 200e-6;
        // NOTES §2, each to half a unit of its last quoted digit.
        for (dr, want, tol) in [
            (0.01, 0.00124, 0.5e-5),
            (0.1, 0.0186, 0.5e-4),
            (0.3, 0.0756, 0.5e-4),
            (0.3689, 0.1000, 0.5e-4),
        ] {
            let f = force(dr * r, r, SIGMA).unwrap();
            let ratio = f / (2.0 * PI * SIGMA * r);
            assert!((ratio - want).abs() <= tol, "{dr}: {ratio}");
            assert!((force_ratio(dr * r, r).unwrap() - ratio).abs() < 1e-15);
            let back = overlap_ratio_at_force_ratio(ratio).unwrap();
            assert!((back - dr).abs() < 1e-12, "{back} vs {dr}");
        }
        // The law itself: δ = F/(2πσ) ln(8πσR̄/F).
        let d = 0.2 * r;
        let f = force(d, r, SIGMA).unwrap();
        let back = f / (2.0 * PI * SIGMA) * (8.0 * PI * SIGMA * r / f).ln();
        assert!((back - d).abs() < 1e-13 * r);
    }

    #[test]
    fn stiffness_at_ratio_point_one() {
        let r = 200e-6;
        let d = overlap_ratio_at_force_ratio(0.1).unwrap() * r;
        let k = stiffness(d, r, SIGMA).unwrap();
        assert!((k - 0.0818).abs() < 5e-5, "{k}");
        // dF/dδ by central differences.
        let h = 1e-6 * d;
        let fd = (force(d + h, r, SIGMA).unwrap() - force(d - h, r, SIGMA).unwrap()) / (2.0 * h);
        assert!((fd - k).abs() < 1e-6 * k, "{fd} vs {k}");
    }

    #[test]
    fn energy_derivative_is_force() {
        for r in [50e-6, 200e-6, 1e-3] {
            for dr in [1e-4, 0.01, 0.1, 0.3, 0.8, 1.4] {
                let d = dr * r;
                let h = 1e-6 * d;
                let du = (energy(d + h, r, SIGMA).unwrap() - energy(d - h, r, SIGMA).unwrap()) / (2.0 * h);
                let f = force(d, r, SIGMA).unwrap();
                assert!((du - f).abs() < 1e-6 * f, "r {r} δ/R {dr}: {du} vs {f}");
            }
        }
        assert_eq!(energy(0.0, 1e-4, SIGMA).unwrap(), 0.0);
    }

    #[test]
    fn zero_and_end_of_domain() {
        let r = 1e-4;
        assert_eq!(force(0.0, r, SIGMA).unwrap(), 0.0);
        assert_eq!(stiffness(0.0, r, SIGMA).unwrap(), 0.0);
        // Continuity at 0: tiny δ gives tiny force.
        let f = force(1e-300, r, SIGMA).unwrap();
        assert!(f.is_finite() && f > 0.0 && f < 1e-298);
        let dm = delta_max(r);
        let f_end = force(dm, r, SIGMA).unwrap();
        assert!((f_end / (2.0 * PI * SIGMA * r) - FORCE_RATIO_MAX).abs() < 1e-12);
        assert_eq!(stiffness(dm, r, SIGMA).unwrap(), f64::INFINITY);
        assert!(energy(dm, r, SIGMA).unwrap().is_finite());
        let beyond = dm * (1.0 + 1e-9);
        for e in [
            force(beyond, r, SIGMA),
            energy(beyond, r, SIGMA),
            stiffness(beyond, r, SIGMA),
            force_ratio(beyond, r),
        ] {
            assert!(matches!(e, Err(ContactError::BeyondDomain { .. })), "{e:?}");
        }
        assert!(matches!(
            force(-1.0, r, SIGMA),
            Err(ContactError::InvalidInput(_))
        ));
        assert!(matches!(
            force(f64::NAN, r, SIGMA),
            Err(ContactError::InvalidInput(_))
        ));
        assert!(matches!(
            force(1e-5, 0.0, SIGMA),
            Err(ContactError::InvalidInput(_))
        ));
        assert!(matches!(force(1e-5, r, -1.0), Err(ContactError::InvalidInput(_))));
    }

    #[test]
    fn scaled_pair_matches_law_and_extension_is_c1() {
        let r = 1.3;
        for dr in [1e-3, 0.05, 0.3, 1.0, 1.47] {
            let d = dr * r;
            let (f, u) = pair_scaled(d, r, log_factor_unchecked);
            let fl = force(d, r, 1.0).unwrap() / (2.0 * PI);
            let ul = energy(d, r, 1.0).unwrap() / (2.0 * PI);
            assert!((f - fl).abs() < 1e-14 * fl && (u - ul).abs() < 1e-14 * ul);
        }
        let dm = delta_max(r);
        let (f0, u0) = pair_scaled(dm, r, log_factor_unchecked);
        let (f1, u1) = pair_scaled(dm * (1.0 + 1e-12), r, log_factor_unchecked);
        assert!((f1 - f0).abs() < 1e-9 && (u1 - u0).abs() < 1e-9);
        for d in [dm * 1.01, dm * 2.0, dm * 10.0] {
            let h = 1e-6;
            let (f, _) = pair_scaled(d, r, log_factor_unchecked);
            let du = (pair_scaled(d + h, r, log_factor_unchecked).1
                - pair_scaled(d - h, r, log_factor_unchecked).1)
                / (2.0 * h);
            assert!(f.is_finite() && (du - f).abs() < 1e-6 * f);
        }
        assert_eq!(pair_scaled(-1.0, r, log_factor_unchecked), (0.0, 0.0));
    }
}

#[cfg(test)]
mod bench {
    #[test]
    #[ignore]
    fn bench_lambert() {
        let n = 2_000_000;
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            let tt = 1e-4 + 0.3 * (k as f64 / n as f64);
            acc += super::log_factor_unchecked(tt);
        }
        let dt = t.elapsed().as_secs_f64();
        println!("lambert_wm1: {:.1} ns/call ({acc})", dt / n as f64 * 1e9);
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            let tt = 1e-4 + 0.3 * (k as f64 / n as f64);
            acc += super::pair_scaled(tt, 1.0, super::log_factor_unchecked).1;
        }
        let dt = t.elapsed().as_secs_f64();
        println!("pair_scaled: {:.1} ns/call ({acc})", dt / n as f64 * 1e9);
    }
}
