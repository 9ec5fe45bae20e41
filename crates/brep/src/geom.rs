//! Small vector helpers shared by the modules (all lengths in metres).

pub(crate) type V3 = nalgebra::Vector3<f64>;

pub(crate) fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

pub(crate) fn arr(v: &V3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

pub(crate) fn unit(k: usize) -> V3 {
    let mut v = V3::zeros();
    v[k] = 1.0;
    v
}

/// A deterministic orthonormal basis `(u, v)` of the plane ⟂ `n` with `(u, v, n)`
/// right-handed. Deterministic so that every circle gets the same parametrisation each run.
pub(crate) fn basis(n: &V3) -> (V3, V3) {
    let k = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        0
    } else if n.y.abs() <= n.z.abs() {
        1
    } else {
        2
    };
    let a = unit(k);
    let u = (a - n * n.dot(&a)).normalize();
    let v = n.cross(&u);
    (u, v)
}

/// Angle in `[0, 2π)` of `p` on the circle (centre `q`, basis `u`, `v`).
pub(crate) fn angle_on(p: &V3, q: &V3, u: &V3, v: &V3) -> f64 {
    let d = p - q;
    let t = d.dot(v).atan2(d.dot(u));
    if t < 0.0 {
        t + std::f64::consts::TAU
    } else {
        t
    }
}

/// Counter-clockwise sweep in `(0, 2π]` from angle `a` to angle `b`.
pub(crate) fn ccw_sweep(a: f64, b: f64) -> f64 {
    let mut s = b - a;
    while s <= 0.0 {
        s += std::f64::consts::TAU;
    }
    while s > std::f64::consts::TAU {
        s -= std::f64::consts::TAU;
    }
    s
}

/// Signed area of the spherical triangle of unit vectors `a`, `b`, `c` (unit sphere),
/// positive when counter-clockwise seen from outside.
pub(crate) fn tri_area(a: &V3, b: &V3, c: &V3) -> f64 {
    let num = a.dot(&b.cross(c));
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// Rotate `x` about the unit axis `n` by angle `t` (Rodrigues).
pub(crate) fn rotate(x: &V3, n: &V3, t: f64) -> V3 {
    let (s, c) = t.sin_cos();
    x * c + n.cross(x) * s + n * (n.dot(x) * (1.0 - c))
}
