//! Does the fluid connect through the box along the flow direction? Checked on the exact
//! window graph before anything is meshed: without such a path a permeability run has no
//! through-flow, and snappyHexMesh and simpleFoam would spend minutes to fail or to report
//! K = 0 instead of saying why.
//!
//! The graph's nodes are the bubbles, its edges the windows (openings of area > 0 between
//! overlapping bubbles, each with the lattice shift of the second bubble's image). Walking it
//! breadth-first from each unvisited bubble and recording every bubble's unwrapped image
//! (an integer lattice offset), an edge that reaches a visited bubble at another offset
//! closes a cycle that wraps around the box by the difference. Every cycle of the graph is a
//! sum of such fundamental cycles, so the fluid percolates along an axis exactly when some
//! difference has a non-zero component on that axis.

use foamexport_measure::Window;

/// Whether some chain of bubbles joined by windows wraps around the periodic box along
/// `axis` (0 = x, 1 = y, 2 = z). `bubbles` is the number of scene spheres.
pub fn percolates(bubbles: usize, windows: &[Window], axis: usize) -> bool {
    let mut adjacency: Vec<Vec<(usize, [i64; 3])>> = vec![Vec::new(); bubbles];
    for w in windows {
        let s = w.shift.map(i64::from);
        if w.i == w.j {
            // A bubble open to its own image: a cycle by itself.
            if s[axis] != 0 {
                return true;
            }
            continue;
        }
        adjacency[w.i].push((w.j, s));
        adjacency[w.j].push((w.i, s.map(|c| -c)));
    }
    let mut offset: Vec<Option<[i64; 3]>> = vec![None; bubbles];
    let mut queue = std::collections::VecDeque::new();
    for root in 0..bubbles {
        if offset[root].is_some() {
            continue;
        }
        offset[root] = Some([0; 3]);
        queue.push_back(root);
        while let Some(u) = queue.pop_front() {
            let ou = offset[u].unwrap_or([0; 3]);
            for &(v, s) in &adjacency[u] {
                let want = [ou[0] + s[0], ou[1] + s[1], ou[2] + s[2]];
                match offset[v] {
                    None => {
                        offset[v] = Some(want);
                        queue.push_back(v);
                    }
                    Some(ov) if ov[axis] != want[axis] => return true,
                    Some(_) => {}
                }
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use foamexport_api::{PeriodicBox, Provenance, Scene, Sphere};

    fn windows(edge: f64, spheres: &[([f64; 3], f64)]) -> (usize, Vec<Window>) {
        let scene = Scene {
            periodic_box: PeriodicBox::cube(edge),
            spheres: spheres
                .iter()
                .map(|&(centre, radius)| Sphere { centre, radius })
                .collect(),
            provenance: Provenance::default(),
        };
        let m = foamexport_measure::measure(&scene).unwrap();
        (scene.spheres.len(), m.windows)
    }

    #[test]
    fn a_chain_along_x_percolates_in_x_only() {
        // Four bubbles 0.25 apart along x, radius 0.15: each overlaps the next, the last the
        // first's image through the x side.
        let chain: Vec<([f64; 3], f64)> = (0..4)
            .map(|k| ([0.125 + 0.25 * k as f64, 0.5, 0.5], 0.15))
            .collect();
        let (n, w) = windows(1.0, &chain);
        assert_eq!(w.len(), 4);
        assert!(percolates(n, &w, 0));
        assert!(!percolates(n, &w, 1));
        assert!(!percolates(n, &w, 2));
    }

    #[test]
    fn a_broken_chain_does_not_percolate() {
        // The same chain with one gap: windows remain, no path around the box.
        let chain: Vec<([f64; 3], f64)> = (0..3)
            .map(|k| ([0.125 + 0.25 * k as f64, 0.5, 0.5], 0.15))
            .collect();
        let (n, w) = windows(1.0, &chain);
        assert_eq!(w.len(), 2);
        assert!(!percolates(n, &w, 0));
    }

    #[test]
    fn a_bubble_open_to_its_own_image_percolates() {
        // Radius 0.55 in a unit box: it meets its own images on every axis.
        let (n, w) = windows(1.0, &[([0.5, 0.5, 0.5], 0.55)]);
        assert!((0..3).all(|a| percolates(n, &w, a)));
    }

    #[test]
    fn a_loop_inside_the_box_does_not_wrap() {
        // Three mutually overlapping bubbles in the middle: a cycle with zero total shift.
        let (n, w) = windows(
            1.0,
            &[
                ([0.45, 0.5, 0.5], 0.1),
                ([0.55, 0.5, 0.5], 0.1),
                ([0.5, 0.58, 0.5], 0.1),
            ],
        );
        assert_eq!(w.len(), 3);
        assert!((0..3).all(|a| !percolates(n, &w, a)));
    }
}
