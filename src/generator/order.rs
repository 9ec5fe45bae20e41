//! Spatial (Morton, Z-order) ordering of the bubbles for the minimiser.
//!
//! Why: the placement order is by size, so the neighbours of a bubble sit anywhere in memory
//! and every pair evaluation reads two unrelated cache lines. Relaxing in Z-order keeps
//! neighbours close in memory; the scene is handed back in the original order, so outputs do
//! not change with this internal choice.

/// Interleave the low 10 bits of x, y, z (30-bit Morton code).
fn morton(q: [u32; 3]) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0x3ff;
        v = (v | (v << 16)) & 0x0300_00ff;
        v = (v | (v << 8)) & 0x0300_f00f;
        v = (v | (v << 4)) & 0x030c_30c3;
        v = (v | (v << 2)) & 0x0924_9249;
        v
    }
    spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2)
}

/// The permutation that sorts `centres` (in `[0, edge)³`) by Morton code on a 1024³ grid,
/// ties by index: entry k is the original index of the k-th bubble in Z-order.
pub fn z_order(centres: &[[f64; 3]], edge: f64) -> Vec<u32> {
    let key = |p: &[f64; 3]| {
        let q = p.map(|c| ((c / edge * 1024.0).floor().max(0.0) as u32).min(1023));
        morton(q)
    };
    let mut idx: Vec<(u32, u32)> = centres
        .iter()
        .enumerate()
        .map(|(i, p)| (key(p), i as u32))
        .collect();
    idx.sort_unstable();
    idx.into_iter().map(|(_, i)| i).collect()
}

/// `v` rearranged so that element k is `v[order[k]]`.
pub fn permute<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&i| v[i as usize]).collect()
}

/// The inverse of [`permute`]: element `order[k]` of the result is `v[k]`.
pub fn unpermute<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    let mut inverse = vec![0u32; order.len()];
    for (k, &i) in order.iter().enumerate() {
        inverse[i as usize] = k as u32;
    }
    inverse.iter().map(|&k| v[k as usize]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton([1, 0, 0]), 1);
        assert_eq!(morton([0, 1, 0]), 2);
        assert_eq!(morton([0, 0, 1]), 4);
        assert_eq!(morton([3, 0, 0]), 0b1001);
        assert_eq!(morton([1023, 1023, 1023]), (1 << 30) - 1);
    }

    #[test]
    fn order_is_a_permutation_and_unpermute_inverts_it() {
        let pts: Vec<[f64; 3]> = (0..500)
            .map(|i| {
                let f = i as f64;
                [
                    (f * 0.618).fract() * 7.0,
                    (f * 0.414).fract() * 7.0,
                    (f * 0.732).fract() * 7.0,
                ]
            })
            .collect();
        let o = z_order(&pts, 7.0);
        let mut seen = o.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..500).collect::<Vec<u32>>());
        let p = permute(&pts, &o);
        assert_eq!(unpermute(&p, &o), pts);
        // Z-order keeps consecutive bubbles close on average (a random order would not).
        let mean = |v: &[[f64; 3]]| {
            v.windows(2)
                .map(|w| {
                    ((w[0][0] - w[1][0]).powi(2) + (w[0][1] - w[1][1]).powi(2) + (w[0][2] - w[1][2]).powi(2))
                        .sqrt()
                })
                .sum::<f64>()
                / (v.len() - 1) as f64
        };
        assert!(mean(&p) < 0.5 * mean(&pts), "{} vs {}", mean(&p), mean(&pts));
    }
}
