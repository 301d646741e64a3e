//! Hybrid RRT: bidirectional RRT without swap, the published dual-arm planner the study started from. The
//! start tree always samples the whole space and EXTENDs; the goal tree only CONNECTs to the start tree's
//! new node (vocabulary of Kuffner & LaValle, ICRA 2000). Expectedly weaker than RRT-Connect: the goal tree
//! never explores on its own, so a goal in a cluttered pocket is reached only from outside.
//!
//! ```text
//! for k in 1..=K:
//!     q_rand ← uniform sample
//!     if EXTEND(T_start, q_rand) ≠ Trapped:
//!         if CONNECT(T_goal, q_new) = Reached: return PATH
//! ```

use rand::Rng;

use super::extend::{Extend, Stepper};
use super::options::PlannerOptions;
use super::result::PlanResult;
use super::rrt_connect::TREE_CAPACITY;
use super::sampler::BoxSampler;
use super::tree::Tree;

/// Runs hybrid RRT. Start and goal are already validated and known free.
pub(crate) fn hybrid_rrt<R: Rng + ?Sized>(
    start: &[f64],
    goal: &[f64],
    sampler: &BoxSampler,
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
    for iteration in 1..=options.max_iterations {
        if options.goal_bias > 0.0 && rng.random::<f64>() < options.goal_bias {
            q_rand.copy_from_slice(goal);
        } else {
            sampler.sample(rng, &mut q_rand);
        }
        if let Extend::Reached(i) | Extend::Advanced(i) =
            stepper.extend(&mut start_tree, &q_rand, is_free)
        {
            if let Extend::Reached(j) = stepper.connect(&mut goal_tree, start_tree.node(i), is_free)
            {
                return PlanResult::joined(&start_tree, i, &goal_tree, j, iteration);
            }
        }
    }
    PlanResult::exhausted(&start_tree, &goal_tree, options.max_iterations)
}
