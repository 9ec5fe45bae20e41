//! Double-double arithmetic (≈ 106-bit significand): just enough — +, −, ×, ÷, exp, ln — to
//! solve the contact law t = L·e^{−L} to ~1e-30 as the reference of the contact-law chart.
//! Algorithms: Dekker / Knuth error-free transforms (two-sum, FMA two-product), as in Hida,
//! Li & Bailey's QD library; exp by argument reduction (k·ln 2, then 2⁻¹⁰) and Taylor series,
//! ln by Newton on exp. [`self_check`] verifies ln 2 and e against their published
//! double-double constants before the study trusts any reference value.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// hi + lo with |lo| ≤ ulp(hi)/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

/// ln 2 and e as double-doubles (QD library constants).
pub const LN2: Dd = Dd {
    hi: std::f64::consts::LN_2,
    lo: 2.319_046_813_846_299_6e-17,
};
pub const E: Dd = Dd {
    hi: std::f64::consts::E,
    lo: 1.445_646_891_729_250_2e-16,
};

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

impl Dd {
    pub fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }
    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
    fn scale_pow2(self, k: i32) -> Dd {
        let f = 2f64.powi(k);
        Dd {
            hi: self.hi * f,
            lo: self.lo * f,
        }
    }

    /// e^x (|x| ≲ 700).
    pub fn exp(self) -> Dd {
        let k = (self.hi / LN2.hi).round();
        let r = (self - LN2 * Dd::from(k)).scale_pow2(-10);
        // exp(r) − 1 by Taylor (|r| ≤ 3.4e-4: 12 terms reach 1e-45).
        let mut term = r;
        let mut s = r;
        for n in 2..=12 {
            term = term * r / Dd::from(n as f64);
            s = s + term;
        }
        // (1 + s)² − 1 = s(s + 2), ten times: keeps the small part exact.
        for _ in 0..10 {
            s = s * (s + Dd::from(2.0));
        }
        (s + Dd::from(1.0)).scale_pow2(k as i32)
    }

    /// ln x (x > 0): Newton on exp from the f64 logarithm, twice (53 → 106 → 106 bits).
    pub fn ln(self) -> Dd {
        let mut y = Dd::from(self.hi.ln());
        for _ in 0..2 {
            y = y + self * (-y).exp() - Dd::from(1.0);
        }
        y
    }
}

impl Add for Dd {
    type Output = Dd;
    fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let (s, e) = quick_two_sum(s, e + t);
        let (hi, lo) = quick_two_sum(s, e + f);
        Dd { hi, lo }
    }
}

impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for Dd {
    type Output = Dd;
    fn sub(self, o: Dd) -> Dd {
        self + (-o)
    }
}

impl Mul for Dd {
    type Output = Dd;
    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p) + (self.hi * o.lo + self.lo * o.hi);
        let (hi, lo) = quick_two_sum(p, e);
        Dd { hi, lo }
    }
}

impl Div for Dd {
    type Output = Dd;
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self - o * Dd::from(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Dd::from(q2);
        let q3 = r.hi / o.hi;
        let (hi, lo) = quick_two_sum(q1, q2);
        Dd { hi, lo } + Dd::from(q3)
    }
}

/// L(t) = −W₋₁(−t), the physical root L > 1 of h(L) = L − ln L + ln t = 0, in double-double,
/// by Newton from the f64 start `l0` (any value > 1 right of, or close to, the root).
/// Returns the root and |h| there.
pub fn log_factor(t: f64, l0: f64) -> (Dd, f64) {
    let ln_t = Dd::from(t).ln();
    let one = Dd::from(1.0);
    let mut l = Dd::from(l0.max(1.0 + 1e-12));
    let h = |l: Dd| l - l.ln() + ln_t;
    for _ in 0..60 {
        let step = h(l) / (one - one / l);
        l = l - step;
        if step.hi.abs() <= 1e-31 * l.hi {
            break;
        }
    }
    (l, h(l).to_f64().abs())
}

/// ln 2, e and e^{ln 3} against known values: `Err` if the arithmetic is below ~1e-30.
pub fn self_check() -> Result<(), String> {
    let ln2 = Dd::from(2.0).ln();
    let d = (ln2 - LN2).to_f64().abs();
    if d > 1e-31 {
        return Err(format!("double-double ln 2 off by {d:e}"));
    }
    let e = Dd::from(1.0).exp();
    let d = (e - E).to_f64().abs();
    if d > 1e-30 {
        return Err(format!("double-double e off by {d:e}"));
    }
    let three = Dd::from(3.0).ln().exp();
    let d = (three - Dd::from(3.0)).to_f64().abs();
    if d > 1e-30 {
        return Err(format!("double-double exp(ln 3) off by {d:e}"));
    }
    Ok(())
}
