//! Sampling-based motion planners and path post-processing, knowing nothing of robots.
//!
//! A query is a [`Space`] (joint bounds), a start, a goal and a collision test `is_free(q) -> bool` supplied
//! by the caller (for the SRL: the 14-D dual-arm joint vector, each arm a moving obstacle for the other).
//! Configurations are `&[f64]` of the space's dimension; paths are flat `Vec<f64>` of `len x dim`.
//! All randomness comes from the `rng` passed in: the same seed gives the same path, bit for bit.
//!
//! | file | concept | source |
//! |---|---|---|
//! | [`space`] | bounds and input checks | |
//! | [`options`] | [`Method`], [`PlannerOptions`], [`PostprocessOptions`] | |
//! | [`edge`] | coarse-to-fine edge collision check | |
//! | `tree`, `extend` | flat trees, EXTEND / CONNECT (`Reached`, `Advanced`, `Trapped`) | Kuffner & LaValle 2000 |
//! | `rrt_connect` | RRT-Connect with swap | Kuffner & LaValle 2000 |
//! | `hybrid_rrt` | bidirectional RRT without swap | the published dual-arm code the study started from |
//! | `goal_directional` | goal-directional RRT-Connect (Algorithms 1 and 2) | the study |
//! | [`result`] | [`PlanResult`] | |
//! | [`shortcut`](mod@shortcut) | random shortcutting | Geraerts & Overmars 2007 |
//! | [`smooth`](mod@smooth) | re-checked Bézier corner blends | |
//! | [`trajectory`] | time parameterisation within velocity and acceleration limits | |
//!
//! "The study" is the MSc project 'Development of Trajectory-Based Control of Supernumerary Robotic Limbs for
//! Assembling Tasks'.

pub mod edge;
mod extend;
mod goal_directional;
mod hybrid_rrt;
pub mod options;
pub mod result;
mod rrt_connect;
mod sampler;
pub mod shortcut;
pub mod smooth;
pub mod space;
pub mod trajectory;
mod tree;

pub use edge::{edge_interior_checks, edge_is_free, edge_is_free_with, EdgeEnds};
pub use options::{Method, PlannerOptions, PostprocessOptions};
pub use result::{path_length, PlanResult};
pub use shortcut::{remove_collinear, shortcut};
pub use smooth::{smooth, SmoothPath};
pub use space::Space;
pub use trajectory::Trajectory;

use rand::Rng;

use crate::error::Result;
use sampler::BoxSampler;

/// Plans a collision-free path from `start` to `goal`.
///
/// # Arguments
/// * `method` – which planner ([`Method`]).
/// * `space` – the joint bounds; `start` and `goal` must lie inside.
/// * `start`, `goal` – configurations `(dim)`.
/// * `options` – tuning ([`PlannerOptions::default`] for the study's settings).
/// * `rng` – the randomness, e.g. `ChaCha8Rng::seed_from_u64(seed)`.
/// * `is_free` – the caller's configuration validity test (the expensive part: the planner calls it as
///   little as it can, see [`PlanResult::collision_checks`]).
///
/// # Returns
/// `Err` for invalid inputs (wrong length, non-finite, out of bounds, bad options). Otherwise a
/// [`PlanResult`]: on success its path starts at `start`, ends at `goal` and every edge is free at
/// `options.edge_resolution`; a start or goal in collision, or an exhausted budget, gives `success == false`
/// with the reason in `failure`.
///
/// # Example
/// ```
/// use env_core::planning::{plan, Method, PlannerOptions, Space};
/// use rand::SeedableRng;
///
/// // 2-D space with a wall at x ∈ [-0.1, 0.1] for y < 0.5.
/// let space = Space::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let mut is_free = |q: &[f64]| !(q[0].abs() < 0.1 && q[1] < 0.5);
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
/// let result = plan(
///     Method::GoalDirectionalRrtConnect, &space, &[-0.5, -0.5], &[0.5, -0.5],
///     &PlannerOptions::default(), &mut rng, &mut is_free,
/// ).unwrap();
/// assert!(result.success);
/// assert_eq!(result.waypoint(0), &[-0.5, -0.5]);
/// assert_eq!(result.waypoint(result.len() - 1), &[0.5, -0.5]);
/// ```
pub fn plan<R: Rng + ?Sized>(
    method: Method,
    space: &Space,
    start: &[f64],
    goal: &[f64],
    options: &PlannerOptions,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> Result<PlanResult> {
    options.validate()?;
    space.check("start", start)?;
    space.check("goal", goal)?;
    let dim = space.dim();

    let mut checks = 0usize;
    let mut counted = |q: &[f64]| {
        checks += 1;
        is_free(q)
    };
    let mut result = if !counted(start) {
        PlanResult::failed(dim, "start configuration is in collision".into())
    } else if !counted(goal) {
        PlanResult::failed(dim, "goal configuration is in collision".into())
    } else {
        match method {
            Method::HybridRrt => hybrid_rrt::hybrid_rrt(
                start,
                goal,
                &BoxSampler::whole(space),
                options,
                rng,
                &mut counted,
            ),
            Method::RrtConnect => {
                let whole = BoxSampler::whole(space);
                rrt_connect::rrt_connect(
                    start,
                    goal,
                    &mut sampler::StartSampler::fixed(whole.clone()),
                    &whole,
                    options,
                    rng,
                    &mut counted,
                )
            }
            Method::GoalDirectionalRrtConnect => goal_directional::goal_directional_rrt_connect(
                space,
                start,
                goal,
                options,
                rng,
                &mut counted,
            ),
        }
    };
    result.collision_checks = checks;
    Ok(result)
}

/// Plans, then shortcuts and smooths the path (all re-checked), ready for [`Trajectory::new`].
///
/// # Arguments
/// As [`plan`], plus `post` ([`PostprocessOptions`]); checks use `options.edge_resolution`, and the same
/// `rng` continues into the shortcutting.
///
/// # Returns
/// The raw [`PlanResult`] and, when it succeeded, the smoothed path.
#[allow(clippy::too_many_arguments)]
pub fn plan_and_smooth<R: Rng + ?Sized>(
    method: Method,
    space: &Space,
    start: &[f64],
    goal: &[f64],
    options: &PlannerOptions,
    post: &PostprocessOptions,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> Result<(PlanResult, Option<SmoothPath>)> {
    post.validate()?;
    let result = plan(method, space, start, goal, options, rng, is_free)?;
    if !result.success {
        return Ok((result, None));
    }
    let short = shortcut(
        &result.path,
        result.dim,
        post.shortcut_attempts,
        options.edge_resolution,
        rng,
        is_free,
    );
    let smoothed = smooth(
        &short,
        result.dim,
        post.max_blend_distance,
        post.blend_halvings,
        options.edge_resolution,
        is_free,
    );
    Ok((result, Some(smoothed)))
}
