//! RRT-Connect with swap, after Kuffner & LaValle, "RRT-Connect: An Efficient Approach to Single-Query Path
//! Planning", ICRA 2000 (the CONNECT heuristic of its Figure 5):
//!
//! ```text
//! for k in 1..=K:
//!     q_rand ← sample of T_a's sampler
//!     if EXTEND(T_a, q_rand) ≠ Trapped:
//!         if CONNECT(T_b, q_new) = Reached: return PATH(T_a, T_b)
//!     SWAP(T_a, T_b)
//! ```
//!
//! Each tree keeps its own sampler through the swaps: both sample the whole space for plain RRT-Connect; for
//! the study's goal-directional variant (see [`super::goal_directional`]) the start tree samples the area
//! around the goal.

use rand::Rng;

use super::extend::{Extend, Stepper};
use super::options::PlannerOptions;
use super::result::PlanResult;
use super::sampler::{BoxSampler, StartSampler};
use super::tree::Tree;

/// Initial node capacity of each tree.
pub(crate) const TREE_CAPACITY: usize = 512;

/// Runs the swap loop with `start_sampler` for the start tree (told when its extension is trapped)
/// and `goal_sampler` for the goal tree. Start and goal are already validated and known free.
pub(crate) fn rrt_connect<R: Rng + ?Sized>(
    start: &[f64],
    goal: &[f64],
    start_sampler: &mut StartSampler<'_>,
    goal_sampler: &BoxSampler,
    options: &PlannerOptions,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> PlanResult {
    let dim = start.len();
    let mut start_tree = Tree::new(start, TREE_CAPACITY);
    let mut goal_tree = Tree::new(goal, TREE_CAPACITY);
    let mut stepper = Stepper::new(
        dim,
        options.step_size,
        options.edge_resolution,
        options.connect_tolerance,
    );
    let mut q_rand = vec![0.0; dim];
    // T_a is the start tree when `a_is_start`; SWAP flips it, each tree keeping its sampler.
    let mut a_is_start = true;
    for iteration in 1..=options.max_iterations {
        let (tree_a, tree_b) = if a_is_start {
            (&mut start_tree, &mut goal_tree)
        } else {
            (&mut goal_tree, &mut start_tree)
        };
        // Sample: T_a's own sampler, or (goal bias) T_b's root.
        if options.goal_bias > 0.0 && rng.random::<f64>() < options.goal_bias {
            q_rand.copy_from_slice(tree_b.root());
        } else if a_is_start {
            start_sampler.sample(rng, &mut q_rand);
        } else {
            goal_sampler.sample(rng, &mut q_rand);
        }
        // EXTEND T_a, then CONNECT T_b to the new node.
        match stepper.extend(tree_a, &q_rand, is_free) {
            Extend::Reached(i) | Extend::Advanced(i) => {
                if let Extend::Reached(j) = stepper.connect(tree_b, tree_a.node(i), is_free) {
                    return if a_is_start {
                        PlanResult::joined(tree_a, i, tree_b, j, iteration)
                    } else {
                        PlanResult::joined(tree_b, j, tree_a, i, iteration)
                    };
                }
            }
            Extend::Trapped if a_is_start => start_sampler.trapped(),
            Extend::Trapped => {}
        }
        a_is_start = !a_is_start;
    }
    PlanResult::exhausted(&start_tree, &goal_tree, options.max_iterations)
}
