//! Connected components of the window graph on the torus, and which of them percolate.
//!
//! Why a union–find with lattice offsets: a component "wraps around" the periodic box exactly
//! when its graph, unwrapped into R³ with the edge shifts, contains a cycle whose lattice
//! shifts do not sum to zero. Each node stores the lattice offset from itself to its parent
//! (unwrapped position of x = that of parent(x) + offset(x)); an edge (i, j, s) between two
//! nodes already in one tree is consistent with the tree iff offset(j) − offset(i) = s, and a
//! mismatch is such a cycle. The order of edges does not change the result.

/// Components of the graph on `n` nodes with edges `(i, j, shift)` meaning ball i (image 0)
/// touches the image of ball j shifted by `shift`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Components {
    /// Component label of each node, numbered by first appearance (smallest node index).
    pub label: Vec<usize>,
    /// Whether each component wraps around the box.
    pub open: Vec<bool>,
    /// Number of nodes in each component.
    pub size: Vec<usize>,
}

struct PeriodicUnionFind {
    parent: Vec<usize>,
    offset: Vec<[i64; 3]>,
    size: Vec<usize>,
    open: Vec<bool>,
}

impl PeriodicUnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            offset: vec![[0; 3]; n],
            size: vec![1; n],
            open: vec![false; n],
        }
    }

    /// Root of `x` and the offset from `x` to the root; compresses the path.
    fn find(&mut self, x: usize) -> (usize, [i64; 3]) {
        let mut r = x;
        let mut acc = [0i64; 3];
        while self.parent[r] != r {
            for (a, o) in acc.iter_mut().zip(self.offset[r]) {
                *a += o;
            }
            r = self.parent[r];
        }
        let mut y = x;
        let mut acc_y = acc;
        while self.parent[y] != y {
            let next = self.parent[y];
            let oy = self.offset[y];
            self.parent[y] = r;
            self.offset[y] = acc_y;
            for (a, o) in acc_y.iter_mut().zip(oy) {
                *a -= o;
            }
            y = next;
        }
        (r, acc)
    }

    fn union(&mut self, i: usize, j: usize, s: [i32; 3]) {
        let (ri, oi) = self.find(i);
        let (rj, oj) = self.find(j);
        let s = [s[0] as i64, s[1] as i64, s[2] as i64];
        if ri == rj {
            if (0..3).any(|k| oj[k] - oi[k] != s[k]) {
                self.open[ri] = true;
            }
            return;
        }
        // u_j = u_i + s, u_i = u_ri + oi, u_j = u_rj + oj.
        let (child, root, off) = if self.size[ri] >= self.size[rj] {
            (
                rj,
                ri,
                [oi[0] + s[0] - oj[0], oi[1] + s[1] - oj[1], oi[2] + s[2] - oj[2]],
            )
        } else {
            (
                ri,
                rj,
                [oj[0] - s[0] - oi[0], oj[1] - s[1] - oi[1], oj[2] - s[2] - oi[2]],
            )
        };
        self.parent[child] = root;
        self.offset[child] = off;
        self.size[root] += self.size[child];
        self.open[root] = self.open[root] || self.open[child];
    }
}

/// Components of the window graph; see the module docs.
pub(crate) fn components(n: usize, edges: impl IntoIterator<Item = (usize, usize, [i32; 3])>) -> Components {
    let mut uf = PeriodicUnionFind::new(n);
    for (i, j, s) in edges {
        uf.union(i, j, s);
    }
    let mut label_of_root = vec![usize::MAX; n];
    let mut label = vec![0; n];
    let mut open = Vec::new();
    let mut size = Vec::new();
    for x in 0..n {
        let (r, _) = uf.find(x);
        if label_of_root[r] == usize::MAX {
            label_of_root[r] = open.len();
            open.push(uf.open[r]);
            size.push(0);
        }
        label[x] = label_of_root[r];
        size[label[x]] += 1;
    }
    Components { label, open, size }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_around_the_box_is_open_and_a_tree_is_not() {
        // 0 - 1 - 2 - 0 through the boundary: shifts sum to (1, 0, 0).
        let c = components(4, [(0, 1, [0, 0, 0]), (1, 2, [0, 0, 0]), (2, 0, [1, 0, 0])]);
        assert_eq!(c.label, vec![0, 0, 0, 1]);
        assert_eq!(c.open, vec![true, false]);
        assert_eq!(c.size, vec![3, 1]);
        // A cycle with zero net shift is closed, whatever the intermediate shifts.
        let c = components(3, [(0, 1, [1, 0, 0]), (1, 2, [0, -1, 0]), (0, 2, [1, -1, 0])]);
        assert_eq!(c.open, vec![false]);
        // A ball touching its own image.
        let c = components(1, [(0, 0, [0, 0, 1])]);
        assert_eq!(c.open, vec![true]);
    }
}
