//! A search tree stored flat: node `i` is `nodes[i*dim..(i+1)*dim]`, its parent `parents[i]` (the root,
//! node 0, is its own parent). Nearest neighbour by linear scan over squared L2 distances, no allocation.

/// A rooted tree of configurations.
#[derive(Debug, Clone)]
pub(crate) struct Tree {
    dim: usize,
    /// Node configurations, `(len x dim)` row-major.
    nodes: Vec<f64>,
    /// Parent index of each node `(len)`; `parents[0] == 0`.
    parents: Vec<u32>,
}

impl Tree {
    /// A tree holding only `root`, with room for `capacity` nodes.
    pub(crate) fn new(root: &[f64], capacity: usize) -> Self {
        let mut nodes = Vec::with_capacity(capacity * root.len());
        nodes.extend_from_slice(root);
        let mut parents = Vec::with_capacity(capacity);
        parents.push(0);
        Self {
            dim: root.len(),
            nodes,
            parents,
        }
    }

    /// Number of nodes.
    pub(crate) fn len(&self) -> usize {
        self.parents.len()
    }

    /// Node `i`'s configuration `(dim)`.
    #[inline]
    pub(crate) fn node(&self, i: usize) -> &[f64] {
        &self.nodes[i * self.dim..(i + 1) * self.dim]
    }

    /// The root configuration (the start or the goal).
    pub(crate) fn root(&self) -> &[f64] {
        self.node(0)
    }

    /// Appends `q` as a child of `parent` and returns its index.
    pub(crate) fn push(&mut self, q: &[f64], parent: usize) -> usize {
        self.nodes.extend_from_slice(q);
        self.parents.push(parent as u32);
        self.parents.len() - 1
    }

    /// Index of the node nearest to `q` (L2) and the squared distance to it. Ties go to the older node.
    #[inline]
    pub(crate) fn nearest(&self, q: &[f64]) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (i, node) in self.nodes.chunks_exact(self.dim).enumerate() {
            let d2 = squared_distance(node, q);
            if d2 < best.1 {
                best = (i, d2);
            }
        }
        best
    }

    /// Appends the configurations from node `i` up to the root (inclusive) to `out`, flat.
    pub(crate) fn append_path_to_root(&self, mut i: usize, out: &mut Vec<f64>) {
        loop {
            out.extend_from_slice(self.node(i));
            if i == 0 {
                return;
            }
            i = self.parents[i] as usize;
        }
    }

    /// Appends the configurations from the root down to node `i` (inclusive) to `out`, flat.
    pub(crate) fn append_path_from_root(&self, i: usize, out: &mut Vec<f64>) {
        let begin = out.len();
        self.append_path_to_root(i, out);
        // Reverse the block of rows just written.
        let rows = (out.len() - begin) / self.dim;
        for r in 0..rows / 2 {
            let (x, y) = (begin + r * self.dim, begin + (rows - 1 - r) * self.dim);
            for k in 0..self.dim {
                out.swap(x + k, y + k);
            }
        }
    }
}

/// Squared L2 distance between two configurations of equal length. Four independent accumulators let the
/// compiler vectorise the sum (the nearest-neighbour scan is the planners' inner loop).
#[inline]
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let (a_rest, b_rest) = (a4.remainder(), b4.remainder());
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            let d = x[k] - y[k];
            lanes[k] += d * d;
        }
    }
    let mut sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    for (x, y) in a_rest.iter().zip(b_rest) {
        sum += (x - y) * (x - y);
    }
    sum
}
