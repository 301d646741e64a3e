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

use super::options::PlannerOptions;
use super::result::PlanResult;
use super::rrt_connect::rrt_connect;
use super::sampler::{BoxSampler, StartSampler};
use super::space::Space;

/// Runs goal-directional RRT-Connect. Start and goal are already validated and known free. With
/// `sample_area_growth > 1` the start tree's sample area widens by that factor each time its
/// extension is trapped (until it covers the whole space, where it is RRT-Connect).
pub(crate) fn goal_directional_rrt_connect<R: Rng + ?Sized>(
    space: &Space,
    start: &[f64],
    goal: &[f64],
    options: &PlannerOptions,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> PlanResult {
    let mut sample_area = if options.sample_area_growth > 1.0 {
        StartSampler::widening(
            goal,
            options.sample_area_half_width,
            options.sample_area_growth,
            space,
        )
    } else {
        StartSampler::fixed(BoxSampler::around(
            goal,
            options.sample_area_half_width,
            space,
        ))
    };
    let whole = BoxSampler::whole(space);
    rrt_connect(start, goal, &mut sample_area, &whole, options, rng, is_free)
}
