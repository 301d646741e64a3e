//! The two tree-growing primitives of RRT-Connect, in the paper's vocabulary (Kuffner & LaValle, "RRT-Connect:
//! An Efficient Approach to Single-Query Path Planning", ICRA 2000):
//!
//! - EXTEND(T, q): step from the node of T nearest to q towards q by at most `step_size`; the step's edge is
//!   collision-checked and the new node added. Result: `Reached` (the new node is q), `Advanced` (a node was
//!   added short of q) or `Trapped` (the step collides).
//! - CONNECT(T, q): repeat EXTEND until it is no longer `Advanced`.
//!
//! After an `Advanced` step towards q the new node is strictly nearer to q than any other node (it lies on
//! the segment from the previous nearest node, which was no farther than any other), so CONNECT searches the
//! nearest node once and then follows its own chain.

use super::edge::{edge_is_free_with, EdgeEnds};
use super::tree::{squared_distance, Tree};

/// Outcome of EXTEND / CONNECT, carrying the index of the node that ended the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Extend {
    /// The target itself is now in the tree (or within `connect_tolerance` of this node).
    Reached(usize),
    /// A node was added one step towards the target.
    Advanced(usize),
    /// The step towards the target collides; nothing was added.
    Trapped,
}

/// Step length, check resolution and the scratch buffers EXTEND needs, allocated once per query.
pub(crate) struct Stepper {
    step: f64,
    resolution: f64,
    tolerance2: f64,
    /// The candidate node `(dim)`.
    q_new: Vec<f64>,
    /// Interpolated configurations along the candidate edge `(dim)`.
    q_edge: Vec<f64>,
}

impl Stepper {
    /// Scratch for `dim`-dimensional configurations.
    pub(crate) fn new(dim: usize, step: f64, resolution: f64, tolerance: f64) -> Self {
        Self {
            step,
            resolution,
            tolerance2: tolerance * tolerance,
            q_new: vec![0.0; dim],
            q_edge: vec![0.0; dim],
        }
    }

    /// EXTEND(`tree`, `target`).
    pub(crate) fn extend(
        &mut self,
        tree: &mut Tree,
        target: &[f64],
        is_free: &mut dyn FnMut(&[f64]) -> bool,
    ) -> Extend {
        let (near, d2) = tree.nearest(target);
        self.step_from(tree, near, d2, target, is_free)
    }

    /// CONNECT(`tree`, `target`).
    pub(crate) fn connect(
        &mut self,
        tree: &mut Tree,
        target: &[f64],
        is_free: &mut dyn FnMut(&[f64]) -> bool,
    ) -> Extend {
        let (mut near, mut d2) = tree.nearest(target);
        loop {
            match self.step_from(tree, near, d2, target, is_free) {
                Extend::Advanced(i) => {
                    near = i;
                    d2 = squared_distance(tree.node(i), target);
                }
                other => return other,
            }
        }
    }

    /// One EXTEND step from node `near`, at squared distance `d2` from `target`.
    fn step_from(
        &mut self,
        tree: &mut Tree,
        near: usize,
        d2: f64,
        target: &[f64],
        is_free: &mut dyn FnMut(&[f64]) -> bool,
    ) -> Extend {
        if d2 <= self.tolerance2 {
            return Extend::Reached(near);
        }
        let q_near = tree.node(near);
        let d = d2.sqrt();
        let reached = d <= self.step;
        if reached {
            self.q_new.copy_from_slice(target);
        } else {
            let s = self.step / d;
            for ((q, a), b) in self.q_new.iter_mut().zip(q_near).zip(target) {
                *q = a + s * (b - a);
            }
        }
        if !edge_is_free_with(
            q_near,
            &self.q_new,
            self.resolution,
            EdgeEnds::CheckEnd,
            &mut self.q_edge,
            is_free,
        ) {
            return Extend::Trapped;
        }
        let i = tree.push(&self.q_new, near);
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    }
}
