//! Goal-directional RRT-Connect, the study's Algorithms 1 and 2 (MSc project 'Development of
//! Trajectory-Based Control of Supernumerary Robotic Limbs for Assembling Tasks').
//!
//! Algorithm 1 is RRT-Connect with the swap (Kuffner & LaValle, ICRA 2000). Algorithm 2 changes only the
//! sampling: the tree rooted at the start draws its samples in a "sample area", the box
//! `goal ± sample_area_half_width` clipped to the joint bounds, so it grows towards the goal; the tree rooted
//! at the goal samples the whole space, so it still explores around obstacles. Through the swaps each tree
//! keeps its own sampler.
//!
//! Measured behaviour (14-D synthetic bench): when obstacles sit on the straight line near the start, the
//! start tree stalls, since both its own samples and the goal tree's nodes lie behind the obstacle; with a
//! sample area covering the whole space the planner is exactly RRT-Connect (tested bit for bit).

use rand::Rng;

use super::extend::{Extend, Stepper};
use super::options::PlannerOptions;
use super::result::PlanResult;
use super::rrt_connect::rrt_connect;
use super::rrt_connect::TREE_CAPACITY;
use super::sampler::BoxSampler;
use super::space::Space;
use super::tree::Tree;

/// Runs goal-directional RRT-Connect. Start and goal are already validated and known free.
pub(crate) fn goal_directional_rrt_connect<R: Rng + ?Sized>(
    space: &Space,
    start: &[f64],
    goal: &[f64],
    options: &PlannerOptions,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> PlanResult {
    if options.sample_area_growth <= 1.0 {
        let sample_area = BoxSampler::around(goal, options.sample_area_half_width, space);
        let whole = BoxSampler::whole(space);
        return rrt_connect(start, goal, &sample_area, &whole, options, rng, is_free);
    }
    adaptive(space, start, goal, options, rng, is_free)
}

/// Goal-directional RRT-Connect whose sample area grows by `sample_area_growth` each time the start
/// tree's extension is trapped (until it covers the whole space, where it is RRT-Connect).
fn adaptive<R: Rng + ?Sized>(
    space: &Space,
    start: &[f64],
    goal: &[f64],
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
    let max_width = space
        .upper()
        .iter()
        .zip(space.lower())
        .map(|(u, l)| u - l)
        .fold(0.0, f64::max);
    let mut half_width = options.sample_area_half_width;
    let mut area = BoxSampler::around(goal, half_width, space);
    let whole = BoxSampler::whole(space);
    let mut a_is_start = true;
    for iteration in 1..=options.max_iterations {
        let (tree_a, tree_b) = if a_is_start {
            (&mut start_tree, &mut goal_tree)
        } else {
            (&mut goal_tree, &mut start_tree)
        };
        if options.goal_bias > 0.0 && rng.random::<f64>() < options.goal_bias {
            q_rand.copy_from_slice(tree_b.root());
        } else if a_is_start {
            area.sample(rng, &mut q_rand);
        } else {
            whole.sample(rng, &mut q_rand);
        }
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
            Extend::Trapped => {
                if a_is_start && half_width < max_width {
                    half_width *= options.sample_area_growth;
                    area = BoxSampler::around(goal, half_width, space);
                }
            }
        }
        a_is_start = !a_is_start;
    }
    PlanResult::exhausted(&start_tree, &goal_tree, options.max_iterations)
}
