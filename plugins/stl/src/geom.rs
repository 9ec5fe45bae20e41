//! Small vector helpers and the exact deviation of a flat triangle from a sphere.

pub(crate) type P = [f64; 3];

pub(crate) fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: P, b: P) -> P {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: P, s: f64) -> P {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: P, b: P) -> P {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn norm(a: P) -> f64 {
    dot(a, a).sqrt()
}

/// Closest point of triangle `t` to `p` (Ericson, Real-Time Collision Detection 5.1.5).
pub(crate) fn closest_on_triangle(p: P, t: &[P; 3]) -> P {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return add(a, scale(ab, v));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return add(a, scale(ac, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return add(b, scale(sub(c, b), w));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    add(a, add(scale(ab, v), scale(ac, w)))
}

/// Largest distance, metres, between a flat triangle with vertices on the sphere
/// (`centre`, `r`) and the sphere: `r − dist(centre, triangle)`.
pub(crate) fn sphere_deviation(centre: P, r: f64, t: &[P; 3]) -> f64 {
    r - norm(sub(closest_on_triangle(centre, t), centre))
}

/// Longest edge of a triangle, metres.
pub(crate) fn longest_edge(t: &[P; 3]) -> f64 {
    norm(sub(t[0], t[1]))
        .max(norm(sub(t[1], t[2])))
        .max(norm(sub(t[2], t[0])))
}

/// Smallest interior angle of a triangle, radians.
pub(crate) fn min_angle(t: &[P; 3]) -> f64 {
    // The smallest angle is the one opposite the shortest side (law of sines): one atan2
    // instead of three (with near-equal sides either corner gives the same angle to rounding).
    let l2 = |i: usize, j: usize| dot(sub(t[i], t[j]), sub(t[i], t[j]));
    let opposite = [l2(1, 2), l2(2, 0), l2(0, 1)];
    let k = if opposite[0] <= opposite[1] && opposite[0] <= opposite[2] {
        0
    } else if opposite[1] <= opposite[2] {
        1
    } else {
        2
    };
    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
    let u = sub(b, a);
    let v = sub(c, a);
    norm(cross(u, v)).atan2(dot(u, v))
}

/// One step of Marsaglia's xorshift64 (13, 7, 17): the tests' reproducible random inputs.
#[cfg(test)]
pub(crate) fn xorshift64(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `min_angle` (one corner) equals the smallest of the three corner angles.
    #[test]
    fn min_angle_is_the_smallest_corner() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut rnd = || (crate::geom::xorshift64(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        for case in 0..100_000 {
            let mut t = [
                [rnd(), rnd(), rnd()],
                [rnd(), rnd(), rnd()],
                [rnd(), rnd(), rnd()],
            ];
            if case % 3 == 0 {
                // Slivers and near-isosceles triangles.
                t[2] = [
                    (t[0][0] + t[1][0]) / 2.0 + 1e-3 * rnd(),
                    (t[0][1] + t[1][1]) / 2.0,
                    (t[0][2] + t[1][2]) / 2.0,
                ];
            }
            let all = (0..3)
                .map(|k| {
                    let u = sub(t[(k + 1) % 3], t[k]);
                    let v = sub(t[(k + 2) % 3], t[k]);
                    norm(cross(u, v)).atan2(dot(u, v))
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                (min_angle(&t) - all).abs() <= 1e-12,
                "{t:?}: {} vs {all}",
                min_angle(&t)
            );
        }
    }
}
