//! What a planner returns: [`PlanResult`], the path as flat waypoints plus the search statistics.

use super::tree::{squared_distance, Tree};

/// The outcome of one planning query.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// Whether a collision-free path from start to goal was found.
    pub success: bool,
    /// Waypoints, flat `(len x dim)` row-major: the start first, the goal last; consecutive waypoints are
    /// joined by collision-checked straight edges. Empty on failure.
    pub path: Vec<f64>,
    /// Configuration dimension.
    pub dim: usize,
    /// Outer iterations run (samples drawn); on success, the iteration that joined the trees.
    pub iterations: usize,
    /// Nodes in the tree rooted at the start (root included).
    pub nodes_start_tree: usize,
    /// Nodes in the tree rooted at the goal (root included).
    pub nodes_goal_tree: usize,
    /// Calls made to the caller's `is_free` closure.
    pub collision_checks: usize,
    /// Why the query failed (start or goal in collision, iteration budget spent); `None` on success.
    pub failure: Option<String>,
}

impl PlanResult {
    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.path.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Whether the path has no waypoints (a failed query).
    pub fn is_empty(&self) -> bool {
        self.path.is_empty()
    }

    /// Waypoint `i` `(dim)`; panics when `i >= len()`.
    pub fn waypoint(&self, i: usize) -> &[f64] {
        &self.path[i * self.dim..(i + 1) * self.dim]
    }

    /// Joint-space (L2) length of the path.
    pub fn length(&self) -> f64 {
        path_length(&self.path, self.dim)
    }

    /// A failed result with a reason.
    pub(crate) fn failed(dim: usize, reason: String) -> Self {
        Self {
            success: false,
            path: Vec::new(),
            dim,
            iterations: 0,
            nodes_start_tree: 0,
            nodes_goal_tree: 0,
            collision_checks: 0,
            failure: Some(reason),
        }
    }

    /// The path root(start) → `i_start` in `start_tree`, then `i_goal` → root(goal) in `goal_tree`, the two
    /// junction nodes being joined by a checked edge (or equal, then one is dropped).
    pub(crate) fn joined(
        start_tree: &Tree,
        i_start: usize,
        goal_tree: &Tree,
        i_goal: usize,
        iterations: usize,
    ) -> Self {
        let dim = start_tree.root().len();
        let mut path = Vec::with_capacity(64 * dim);
        start_tree.append_path_from_root(i_start, &mut path);
        let goal_begin = path.len();
        goal_tree.append_path_to_root(i_goal, &mut path);
        if path[goal_begin - dim..goal_begin] == path[goal_begin..goal_begin + dim] {
            path.drain(goal_begin..goal_begin + dim);
        }
        Self {
            success: true,
            path,
            dim,
            iterations,
            nodes_start_tree: start_tree.len(),
            nodes_goal_tree: goal_tree.len(),
            collision_checks: 0,
            failure: None,
        }
    }

    /// A budget-exhausted failure carrying the trees' sizes.
    pub(crate) fn exhausted(start_tree: &Tree, goal_tree: &Tree, iterations: usize) -> Self {
        Self {
            iterations,
            nodes_start_tree: start_tree.len(),
            nodes_goal_tree: goal_tree.len(),
            ..Self::failed(
                start_tree.root().len(),
                format!("trees not connected within {iterations} iterations"),
            )
        }
    }
}

/// Joint-space (L2) length of a flat path `(len x dim)`.
pub fn path_length(path: &[f64], dim: usize) -> f64 {
    if dim == 0 {
        return 0.0;
    }
    path.chunks_exact(dim)
        .zip(path.chunks_exact(dim).skip(1))
        .map(|(a, b)| squared_distance(a, b).sqrt())
        .sum()
}
