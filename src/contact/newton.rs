//! Newton–Raphson solution of the implicit law, kept as an alternative to the closed form.
//!
//! The law t = −x ln x (t = δ/4R̄, x = F/8πσR̄) has two roots for 0 < t < 1/e; the physical
//! one is x < 1/e. Newton is run on h(L) = L − ln L + ln t with L = −ln x: h is increasing
//! and convex on the physical branch L > 1, so from any start L₀ ≥ root the iterates decrease
//! monotonically to the root, and from a start in (1, root) the first step overshoots to the
//! right and then converges monotonically. A start on the wrong side (x₀ ≥ 1/e, i.e. L₀ ≤ 1,
//! where plain Newton on the implicit form converges to the other branch or leaves the
//! domain) is detected and replaced by the safe start L₀ = −2 ln t, which always lies right
//! of the root since h(−2 ln t) = u − ln 2u > 0 with u = −ln t ≥ 1.

use super::law::{ContactError, T_MAX};

/// How the generator and the statistics solve the law.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum ContactSolver {
    /// L = −W₋₁(−t) (Fukushima's 50-bit minimax approximation): the default.
    #[default]
    ClosedForm,
    /// Newton–Raphson on the implicit form, relative tolerance on the force (the paper used
    /// 1e-3; the generator's minimiser needs ≲ 1e-10 for force and energy to agree).
    Newton { rel_tol: f64, max_iter: usize },
}

/// The outcome of one Newton solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSolution {
    /// x = F/(8πσR̄) on the physical branch (x ≤ 1/e).
    pub x: f64,
    /// L = −ln x ≥ 1.
    pub log_factor: f64,
    /// Newton iterations used.
    pub iterations: usize,
    /// Whether the given start was on the wrong side (x₀ ≥ 1/e or not in (0, 1)) and was
    /// replaced by the safe start.
    pub start_corrected: bool,
}

/// Solve t = −x ln x for the physical root x < 1/e by Newton–Raphson.
///
/// `x0`: optional start (e.g. the previous solution of a contact); `None` uses the safe
/// start. Stops when the relative change of the force (|Δx/x| = |ΔL|) is ≤ `rel_tol`.
pub fn solve_newton(
    t: f64,
    x0: Option<f64>,
    rel_tol: f64,
    max_iter: usize,
) -> Result<NewtonSolution, ContactError> {
    if !(t.is_finite() && t > 0.0) {
        return Err(ContactError::InvalidInput(format!(
            "t = δ/4R̄ = {t} must be finite and > 0"
        )));
    }
    if t > T_MAX {
        return Err(ContactError::BeyondDomain {
            delta: 4.0 * t,
            rbar: 1.0,
            delta_max: 4.0 * T_MAX,
        });
    }
    if !(rel_tol.is_finite() && rel_tol > 0.0) {
        return Err(ContactError::InvalidInput(format!(
            "Newton rel_tol = {rel_tol} must be finite and > 0"
        )));
    }
    let ln_t = t.ln();
    let safe = (-2.0 * ln_t).max(1.0 + 1e-9);
    let (mut l, start_corrected) = match x0 {
        Some(x) if x.is_finite() && x > 0.0 && x < T_MAX => (-x.ln(), false),
        _ => (safe, true),
    };
    let mut last_step = f64::INFINITY;
    for it in 1..=max_iter {
        let h = l - l.ln() + ln_t;
        let dh = 1.0 - 1.0 / l;
        let mut next = if dh > 0.0 { l - h / dh } else { safe };
        // Convexity keeps iterates right of the root (> 1); guard rounding at t ≈ 1/e.
        if !(next.is_finite() && next >= 1.0) {
            next = 1.0;
        }
        last_step = (next - l).abs();
        l = next;
        if last_step <= rel_tol || h == 0.0 {
            return Ok(NewtonSolution {
                x: (-l).exp(),
                log_factor: l,
                iterations: it,
                start_corrected,
            });
        }
    }
    Err(ContactError::NoConvergence {
        iterations: max_iter,
        t,
        last_step,
    })
}

impl ContactSolver {
    /// L(t) = −ln x for 0 < t ≤ 1/e; +∞ at t ≤ 0.
    pub fn log_factor(&self, t: f64) -> Result<f64, ContactError> {
        match *self {
            ContactSolver::ClosedForm => {
                if t > T_MAX {
                    return Err(ContactError::BeyondDomain {
                        delta: 4.0 * t,
                        rbar: 1.0,
                        delta_max: 4.0 * T_MAX,
                    });
                }
                Ok(super::law::log_factor_unchecked(t))
            }
            ContactSolver::Newton { rel_tol, max_iter } => {
                if t <= 0.0 {
                    return Ok(f64::INFINITY);
                }
                if t == T_MAX {
                    return Ok(1.0);
                }
                solve_newton(t, None, rel_tol, max_iter).map(|s| s.log_factor)
            }
        }
    }

    /// Check the solver's own parameters.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            ContactSolver::ClosedForm => Ok(()),
            ContactSolver::Newton { rel_tol, max_iter } => {
                if !(rel_tol.is_finite() && rel_tol > 0.0 && rel_tol < 1.0) {
                    Err(format!("Newton rel_tol = {rel_tol} must be in (0, 1)"))
                } else if max_iter == 0 {
                    Err("Newton max_iter must be ≥ 1".into())
                } else {
                    Ok(())
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::law::log_factor_unchecked;
    use super::*;

    #[test]
    fn newton_matches_closed_form() {
        for t in [1e-12, 1e-6, 1e-3, 0.01, 0.05, 0.1, 0.2, 0.3, 0.36, 0.3678] {
            let want = log_factor_unchecked(t);
            for tol in [1e-3, 1e-8, 1e-13] {
                let s = solve_newton(t, None, tol, 200).unwrap();
                // Monotone convergence from the right: the error after the last step is
                // below the last step for quadratic convergence; allow a factor 10 for the
                // linear convergence near the double root at t = 1/e.
                assert!(
                    (s.log_factor - want).abs() <= 10.0 * tol + 1e-13,
                    "t {t} tol {tol}: {} vs {want}",
                    s.log_factor
                );
                assert!(s.x < T_MAX && s.x > 0.0);
                assert!(s.start_corrected);
            }
            let solver = ContactSolver::Newton {
                rel_tol: 1e-14,
                max_iter: 200,
            };
            assert!((solver.log_factor(t).unwrap() - want).abs() < 1e-12);
        }
    }

    #[test]
    fn wrong_side_start_is_corrected() {
        // For t = 0.2 the two roots are x ≈ 0.0917 (physical) and x ≈ 0.6256 (other branch).
        let t = 0.2;
        let phys = (-log_factor_unchecked(t)).exp();
        for x0 in [0.5, 0.6256, 0.9, 1.0, 2.0, -1.0, f64::NAN, T_MAX] {
            let s = solve_newton(t, Some(x0), 1e-13, 100).unwrap();
            assert!(s.start_corrected, "start {x0} not flagged");
            assert!((s.x - phys).abs() < 1e-12, "start {x0} → {}", s.x);
        }
        // A good start (physical side) is kept and converges fast.
        let s = solve_newton(t, Some(phys * 1.1), 1e-13, 100).unwrap();
        assert!(!s.start_corrected && s.iterations < 8);
        assert!((s.x - phys).abs() < 1e-12);
        // Plain Newton on the implicit form in x from the wrong side reaches the other root:
        // the hazard the correction avoids.
        let mut x: f64 = 0.5;
        for _ in 0..50 {
            x -= (-x * x.ln() - t) / (-x.ln() - 1.0);
        }
        assert!(x > T_MAX && (x - phys).abs() > 0.3);
    }

    #[test]
    fn newton_errors_are_typed() {
        assert!(matches!(
            solve_newton(0.5, None, 1e-6, 10),
            Err(ContactError::BeyondDomain { .. })
        ));
        assert!(matches!(
            solve_newton(0.3678, None, 1e-15, 2),
            Err(ContactError::NoConvergence { .. })
        ));
        assert!(matches!(
            solve_newton(0.0, None, 1e-6, 10),
            Err(ContactError::InvalidInput(_))
        ));
    }
}
