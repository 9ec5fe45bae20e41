//! The DATA section being built: entity instances `#n=...;` numbered in writing order, with
//! helpers for the few geometric entities we use. Written as text directly (no entity
//! graph in memory) because that is the fastest and keeps the output byte-deterministic.
//!
//! Reals are written by [`real`]: Rust's shortest round-trip `{:e}` with a decimal point
//! added to the mantissa (`1.E-3`, `2.5E0`), because ISO 10303-21 requires the `.` in every
//! REAL; `-0` is written as `0.E0`.

use crate::geom::V3;
use std::fmt::Write;

/// A Part 21 REAL: shortest round-trip digits, always with a decimal point.
pub fn real(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    let s = format!("{x:e}");
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    if mant.contains('.') {
        format!("{mant}E{exp}")
    } else {
        format!("{mant}.E{exp}")
    }
}

/// A Part 21 string literal: `'` doubled, `\` doubled, non-printable or non-ASCII characters
/// replaced by `?` (we only write names we made).
pub fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('\'');
    for ch in s.chars() {
        match ch {
            '\'' => out.push_str("''"),
            '\\' => out.push_str("\\\\"),
            ' '..='~' => out.push(ch),
            _ => out.push('?'),
        }
    }
    out.push('\'');
    out
}

/// `.T.` / `.F.`.
pub fn logical(b: bool) -> &'static str {
    if b {
        ".T."
    } else {
        ".F."
    }
}

/// Entity instances in writing order. `scale` converts metres to the file's length unit.
pub struct Data {
    buf: String,
    next: usize,
    /// Metres → file unit (1 for m, 1000 for mm).
    pub scale: f64,
}

impl Data {
    /// Empty section; lengths multiplied by `scale` when written.
    pub fn new(scale: f64) -> Self {
        Self {
            buf: String::with_capacity(1 << 16),
            next: 1,
            scale,
        }
    }

    /// Append `#n=body;` and return n.
    pub fn add(&mut self, body: &str) -> usize {
        let id = self.next;
        self.next += 1;
        let _ = writeln!(self.buf, "#{id}={body};");
        id
    }

    /// Number of entities written so far.
    pub fn count(&self) -> usize {
        self.next - 1
    }

    /// The text so far.
    pub fn text(&self) -> &str {
        &self.buf
    }

    /// `CARTESIAN_POINT` at `p` metres.
    pub fn point(&mut self, p: &V3) -> usize {
        let s = self.scale;
        self.add(&format!(
            "CARTESIAN_POINT('',({},{},{}))",
            real(p.x * s),
            real(p.y * s),
            real(p.z * s)
        ))
    }

    /// `DIRECTION` (unitless).
    pub fn direction(&mut self, d: &V3) -> usize {
        self.add(&format!(
            "DIRECTION('',({},{},{}))",
            real(d.x),
            real(d.y),
            real(d.z)
        ))
    }

    /// `AXIS2_PLACEMENT_3D` at `p` (metres) with axis `z` and reference direction `x`.
    pub fn placement(&mut self, p: &V3, z: &V3, x: &V3) -> usize {
        let pt = self.point(p);
        let a = self.direction(z);
        let r = self.direction(x);
        self.add(&format!("AXIS2_PLACEMENT_3D('',#{pt},#{a},#{r})"))
    }

    /// A length (metres) in the file unit, as a REAL.
    pub fn length(&self, x: f64) -> String {
        real(x * self.scale)
    }
}

/// A unit vector ⟂ `n`, chosen deterministically (the axis least aligned with `n`, projected).
pub fn perpendicular(n: &V3) -> V3 {
    let a = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        V3::x()
    } else if n.y.abs() <= n.z.abs() {
        V3::y()
    } else {
        V3::z()
    };
    (a - n * n.dot(&a)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_always_have_a_point_and_round_trip() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -2.0,
            1e-3,
            0.1 + 0.2,
            1.5e300,
            -7.25e-12,
            123456789.0,
        ] {
            let s = real(x);
            assert!(s.contains('.'), "{s}");
            let back: f64 = s.replace(".E", ".0E").parse().unwrap();
            assert_eq!(back, if x == 0.0 { 0.0 } else { x }, "{s}");
        }
        assert_eq!(real(1.0), "1.E0");
        assert_eq!(real(-0.0), "0.E0");
        assert_eq!(real(1.5e-3), "1.5E-3");
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(string("a'b\\c\u{e9}"), "'a''b\\\\c?'");
    }
}
