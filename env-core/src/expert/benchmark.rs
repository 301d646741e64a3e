//! Dual-arm planning queries and the study's planner benchmark (its Table 2 layout): both arms planned
//! together in 14-D, each a moving obstacle for the other, around the standing worker and obstacles
//! placed between the folded start and the targets.
//!
//! The benchmark scene (documented here, fixed, the same for every seed) is the study's grasp query
//! for both arms at once: the worker squatting (`DOWN`), the study's keep-out box around the squatting
//! body (centre (0.06, 0, 0.44), half sizes 0.25 × 0.22 × 0.44), the tube lying on the floor beside the
//! right hand, both arms folded at the start; the targets are pre-grasp poses 0.10 m above the floor
//! line 1 m behind the hands (main: over the tube at y = −0.23; secondary: mirrored at y = +0.23),
//! tool pointing down. Between the folded arms and their targets, a ball of radius 0.08 m sits on each
//! arm's tool point at the joint-space midpoint of the straight start–goal segment, so the straight
//! line is blocked for both arms.

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::collision::{GeomDesc, Group, Shape};
use crate::env::reset::folded_pose;
use crate::error::{Error, Result};
use crate::ik::{solve_ik, IkOptions, IkWorkspace};
use crate::model::NQ;
use crate::planning::{shortcut, smooth, Method, PlannerOptions, PostprocessOptions, Space};
use crate::scene::avatar::{DOWN, STAND_GRAB};
use crate::scene::tube::TubeModel;

use super::scene::PlanningScene;

/// A world-fixed obstacle for planning queries (JSON: `{"type": "box", "center": [..], "half_extents": [..]}`,
/// `{"type": "sphere", "center": [..], "radius": r}`, `{"type": "capsule", "a": [..], "b": [..], "radius": r}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// An axis-aligned box: centre and half extents (m).
    Box {
        /// Centre (world).
        center: [f64; 3],
        /// Half extents.
        half_extents: [f64; 3],
    },
    /// A ball.
    Sphere {
        /// Centre (world).
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A capsule between two points.
    Capsule {
        /// First end (world).
        a: [f64; 3],
        /// Second end (world).
        b: [f64; 3],
        /// Radius.
        radius: f64,
    },
}

impl Obstacle {
    fn geom(&self, k: usize) -> Result<GeomDesc> {
        let bad = |what: &str| Error::InvalidOption {
            name: format!("obstacles[{k}]"),
            value: what.into(),
            allowed: "finite centres and positive sizes".into(),
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let positive = |r: f64| r.is_finite() && r > 0.0;
        Ok(match *self {
            Obstacle::Box {
                center,
                half_extents,
            } => {
                if !finite(&center) || !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
                    return Err(bad("bad box"));
                }
                GeomDesc::new(
                    format!("obstacle_{k}"),
                    Group::Obstacle,
                    Shape::Cuboid {
                        half_extents: Vector3::from(half_extents),
                    },
                )
                .with_offset(Isometry3::translation(center[0], center[1], center[2]))
            }
            Obstacle::Sphere { center, radius } => {
                if !finite(&center) || !positive(radius) {
                    return Err(bad("bad sphere"));
                }
                GeomDesc::new(
                    format!("obstacle_{k}"),
                    Group::Obstacle,
                    Shape::Sphere { radius },
                )
                .with_offset(Isometry3::translation(center[0], center[1], center[2]))
            }
            Obstacle::Capsule { a, b, radius } => {
                if !finite(&a) || !finite(&b) || !positive(radius) {
                    return Err(bad("bad capsule"));
                }
                let (pose, half_length) = crate::scene::collision_world::capsule_between(
                    &Vector3::from(a),
                    &Vector3::from(b),
                );
                GeomDesc::new(
                    format!("obstacle_{k}"),
                    Group::Obstacle,
                    Shape::Capsule {
                        half_length,
                        radius,
                    },
                )
                .with_offset(pose)
            }
        })
    }
}

/// Parses a JSON list of obstacles.
///
/// # Errors
/// [`Error::InvalidOption`] naming what is wrong and the allowed forms.
pub fn obstacles_from_json(text: &str) -> Result<Vec<Obstacle>> {
    serde_json::from_str(text).map_err(|e| Error::InvalidOption {
        name: "obstacles".into(),
        value: e.to_string(),
        allowed: "a list of {type: box, center, half_extents} | {type: sphere, center, radius} | {type: capsule, a, b, radius}".into(),
    })
}

/// The worker's posture for a planning query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AvatarPose {
    /// Standing, arms hanging.
    Standing,
    /// Squatting (the grasp stage), arms hanging.
    Squatting,
}

impl AvatarPose {
    /// Every pose, in the order of [`AvatarPose::NAMES`].
    pub const ALL: [AvatarPose; 2] = [AvatarPose::Standing, AvatarPose::Squatting];
    /// The names accepted by [`str::parse`].
    pub const NAMES: [&'static str; 2] = ["standing", "squatting"];

    /// The pose's name (`"standing"`, `"squatting"`).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl std::str::FromStr for AvatarPose {
    type Err = Error;

    /// Parses `"standing"` or `"squatting"`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming `avatar`, the value and the allowed names.
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| Error::InvalidOption {
                name: "avatar".into(),
                value: format!("{s:?}"),
                allowed: Self::NAMES.map(|n| format!("{n:?}")).join(", "),
            })
    }
}

/// A planning scene with `obstacles` and the worker in `pose`, without the tube.
pub fn query_scene(obstacles: &[Obstacle], pose: AvatarPose) -> Result<PlanningScene> {
    let geoms = obstacles
        .iter()
        .enumerate()
        .map(|(k, o)| o.geom(k))
        .collect::<Result<Vec<_>>>()?;
    let mut scene = PlanningScene::new(TubeModel::default(), &geoms)?;
    scene.set_avatar(&match pose {
        AvatarPose::Standing => STAND_GRAB.channels,
        AvatarPose::Squatting => DOWN.channels,
    })?;
    scene.remove_tube();
    Ok(scene)
}

/// The outcome of one dual-arm query.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct DualArmPlan {
    /// Whether a path was found within the iteration budget.
    pub success: bool,
    /// Planner iterations.
    pub iterations: usize,
    /// Path length in nodes for the main arm (waypoints of the raw path at which it moves, plus its start).
    pub nodes_main: usize,
    /// The same for the secondary arm.
    pub nodes_secondary: usize,
    /// Nodes in both trees.
    pub tree_nodes: usize,
    /// Wall time: planning + shortcutting + smoothing (s).
    pub time_s: f64,
    /// Wall time of the tree search alone (s).
    pub search_time_s: f64,
    /// The smoothed, re-checked path (k × 14), empty on failure.
    pub path: Vec<[f64; 14]>,
    /// Why it failed.
    pub failure: Option<String>,
}

fn arm_nodes(path: &[f64], arm: usize) -> usize {
    let k = path.len() / (2 * NQ);
    if k == 0 {
        return 0;
    }
    let mut n = 1;
    for i in 1..k {
        let moved = (0..NQ).any(|j| {
            (path[i * 2 * NQ + arm * NQ + j] - path[(i - 1) * 2 * NQ + arm * NQ + j]).abs() > 1e-12
        });
        n += usize::from(moved);
    }
    n
}

/// Plans both arms from `start` to `goal` (14-D, main then secondary) in `scene`.
///
/// # Errors
/// [`Error::WrongLength`]/[`Error::NonFinite`] for bad configurations, [`Error::InvalidOption`] for bad options.
pub fn plan_dual_arm(
    scene: &mut PlanningScene,
    method: Method,
    start: &[f64],
    goal: &[f64],
    options: &PlannerOptions,
    seed: u64,
) -> Result<DualArmPlan> {
    crate::error::check_finite("start", start, 2 * NQ)?;
    crate::error::check_finite("goal", goal, 2 * NQ)?;
    let mut lower = [0.0; 2 * NQ];
    let mut upper = [0.0; 2 * NQ];
    for k in 0..2 * NQ {
        let j = k % NQ;
        if scene.arm.is_limited(j) {
            lower[k] = scene.arm.lower[j];
            upper[k] = scene.arm.upper[j];
        } else {
            lower[k] = start[k].min(goal[k]) - std::f64::consts::PI;
            upper[k] = start[k].max(goal[k]) + std::f64::consts::PI;
        }
    }
    let space = Space::new(&lower, &upper)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t0 = Instant::now();
    let raw = {
        let mut is_free = |q: &[f64]| scene.is_valid(q);
        crate::planning::plan(method, &space, start, goal, options, &mut rng, &mut is_free)?
    };
    let search_time_s = t0.elapsed().as_secs_f64();
    let mut out = DualArmPlan {
        success: raw.success,
        iterations: raw.iterations,
        nodes_main: arm_nodes(&raw.path, 0),
        nodes_secondary: arm_nodes(&raw.path, 1),
        tree_nodes: raw.nodes_start_tree + raw.nodes_goal_tree,
        time_s: 0.0,
        search_time_s,
        path: Vec::new(),
        failure: raw.failure.clone(),
    };
    if raw.success {
        let post = PostprocessOptions::default();
        let mut is_free = |q: &[f64]| scene.is_valid(q);
        let short = shortcut(
            &raw.path,
            2 * NQ,
            post.shortcut_attempts,
            options.edge_resolution,
            &mut rng,
            &mut is_free,
        );
        let smooth = smooth(
            &short,
            2 * NQ,
            post.max_blend_distance,
            post.blend_halvings,
            options.edge_resolution,
            &mut is_free,
        );
        out.path = (0..smooth.len())
            .map(|i| smooth.waypoint(i).try_into().expect("14-D"))
            .collect();
    }
    out.time_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// The benchmark scene's obstacles: the study's keep-out box and the tube on the floor.
pub fn benchmark_obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle::Box {
            center: [0.06, 0.0, 0.44],
            half_extents: [0.25, 0.22, 0.44],
        },
        Obstacle::Capsule {
            a: [-1.85, -0.23, 0.02],
            b: [0.65, -0.23, 0.02],
            radius: 0.02,
        },
    ]
}

/// A benchmark query: the scene, the start and goal configurations (14-D) and the obstacles.
pub type BenchmarkQuery = (PlanningScene, [f64; 14], [f64; 14], Vec<Obstacle>);

/// The benchmark query (see the module docs). The goals are solved by IK, deterministically, for the
/// pre-grasp tool poses.
pub fn benchmark_query() -> Result<BenchmarkQuery> {
    let mut scene = query_scene(&benchmark_obstacles(), AvatarPose::Squatting)?;
    let mut start = [0.0; 14];
    start[..NQ].copy_from_slice(&folded_pose(&scene.arm, 0));
    start[NQ..].copy_from_slice(&folded_pose(&scene.arm, 1));
    let forward = crate::task::poses::grasp_orientation();
    let targets = [
        Point3::new(-0.85, -0.23, 0.12),
        Point3::new(-0.85, 0.23, 0.12),
    ];
    let mut goal = start;
    let mut ws = IkWorkspace::new(&scene.arm);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for arm in 0..2 {
        let base = scene.world_from_base(arm);
        let target = base.inverse()
            * Isometry3::from_parts(Translation3::from(targets[arm].coords), forward);
        let mut found = false;
        for attempt in 0..200 {
            let mut seed_q = folded_pose(&scene.arm, arm);
            if attempt > 0 {
                for (j, v) in seed_q.iter_mut().enumerate() {
                    let (lo, hi) = if scene.arm.is_limited(j) {
                        (scene.arm.lower[j], scene.arm.upper[j])
                    } else {
                        (-3.1, 3.1)
                    };
                    *v = rand::Rng::random_range(&mut rng, lo..hi);
                }
            }
            let r = solve_ik(
                &scene.arm,
                &mut ws,
                &target,
                &seed_q,
                &IkOptions::default(),
                &mut rng,
            );
            if !r.success {
                continue;
            }
            // Continuous joints: the equivalent angle nearest the start.
            let mut qa = r.q;
            for (j, v) in qa.iter_mut().enumerate() {
                if !scene.arm.is_limited(j) {
                    let s0 = start[arm * NQ + j];
                    *v = s0 + crate::env::wrap_angle(*v - s0);
                }
            }
            let mut q = goal;
            q[arm * NQ..(arm + 1) * NQ].copy_from_slice(&qa);
            let mut only = start;
            only[arm * NQ..(arm + 1) * NQ].copy_from_slice(&qa);
            if scene.is_valid(&only) {
                goal = q;
                found = true;
                break;
            }
        }
        if !found {
            return Err(Error::InvalidState(format!(
                "benchmark goal for arm {arm} not solvable"
            )));
        }
    }
    // The balls that block the straight line, then the final scene.
    let mut mid = [0.0; 14];
    for k in 0..14 {
        mid[k] = 0.5 * (start[k] + goal[k]);
    }
    let mut obstacles = benchmark_obstacles();
    let mut data = crate::dynamics::ArmData::new(&scene.arm);
    for arm in 0..2 {
        let qa: [f64; NQ] = mid[arm * NQ..(arm + 1) * NQ].try_into().expect("7");
        crate::dynamics::forward_kinematics(&scene.arm, &mut data, &qa);
        let p = scene.world_from_base(arm) * Point3::from(data.base_from_tool.translation.vector);
        obstacles.push(Obstacle::Sphere {
            center: [p.x, p.y, p.z],
            radius: 0.08,
        });
    }
    let mut scene = query_scene(&obstacles, AvatarPose::Squatting)?;
    if !scene.is_valid(&start) || !scene.is_valid(&goal) {
        return Err(Error::InvalidState(
            "benchmark start or goal in collision".into(),
        ));
    }
    Ok((scene, start, goal, obstacles))
}

/// The outcome of [`planner_benchmark`]: one plan per seed (paths dropped) and the query it solved.
#[derive(Debug, Clone)]
pub struct PlannerBenchmark {
    /// Run `k` planned with seed `k`; paths are left empty (only the figures are kept).
    pub runs: Vec<DualArmPlan>,
    /// Start configuration (14-D, main then secondary arm).
    pub start: [f64; 14],
    /// Goal configuration (14-D).
    pub goal: [f64; 14],
    /// The scene's obstacles.
    pub obstacles: Vec<Obstacle>,
}

/// The planner benchmark: `runs` queries of `method` with seeds `0..runs` on the [`benchmark_query`].
///
/// # Errors
/// [`Error::InvalidOption`] for bad `options`; the benchmark query's own errors.
pub fn planner_benchmark(
    runs: usize,
    method: Method,
    options: &PlannerOptions,
) -> Result<PlannerBenchmark> {
    options.validate()?;
    let (mut scene, start, goal, obstacles) = benchmark_query()?;
    let runs = (0..runs as u64)
        .map(|seed| {
            let mut plan = plan_dual_arm(&mut scene, method, &start, &goal, options, seed)?;
            plan.path.clear();
            Ok(plan)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(PlannerBenchmark {
        runs,
        start,
        goal,
        obstacles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avatar_pose_parses_its_names_and_lists_them_on_error() {
        for pose in AvatarPose::ALL {
            assert_eq!(pose.name().parse::<AvatarPose>().unwrap(), pose);
        }
        let err = "sitting".parse::<AvatarPose>().unwrap_err().to_string();
        assert!(
            err.contains("avatar") && err.contains("\"sitting\"") && err.contains("\"squatting\""),
            "{err}"
        );
    }

    #[test]
    fn planner_benchmark_runs_one_plan_per_seed_without_paths() {
        let options = PlannerOptions {
            max_iterations: 50,
            ..PlannerOptions::default()
        };
        let b = planner_benchmark(2, Method::RrtConnect, &options).unwrap();
        assert_eq!(b.runs.len(), 2);
        assert!(b
            .runs
            .iter()
            .all(|r| r.path.is_empty() && r.iterations <= 50));
        let bad = PlannerOptions {
            step_size: -1.0,
            ..PlannerOptions::default()
        };
        assert!(planner_benchmark(1, Method::RrtConnect, &bad).is_err());
    }
}
