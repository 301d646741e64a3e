//! Planner tests on synthetic joint-space scenes: every returned edge re-checked at a finer resolution against
//! the true obstacles, determinism, endpoints, invalid inputs, post-processing and time limits.
//!
//! The planner sees obstacles inflated by half its check spacing (L2 for spheres, L∞ for boxes), so a correct
//! planner's edges are provably free of the true obstacles between its check points; a planner that skipped
//! checks, or checked at a coarser spacing, would fail the fine re-check.

use env_core::planning::{
    edge_interior_checks, edge_is_free, edge_is_free_with, path_length, plan, plan_and_smooth,
    remove_collinear, shortcut, smooth, EdgeEnds, Method, PlanResult, PlannerOptions,
    PostprocessOptions, SmoothPath, Space, Trajectory,
};
use env_core::Error;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const RESOLUTION: f64 = 0.01;
const FINE: f64 = 0.001;

/// Obstacles in joint space: balls (center, radius) and boxes (lower, upper).
struct Scene {
    dim: usize,
    balls: Vec<(Vec<f64>, f64)>,
    boxes: Vec<(Vec<f64>, Vec<f64>)>,
    start: Vec<f64>,
    goal: Vec<f64>,
    space: Space,
}

impl Scene {
    /// Whether `q` is outside every obstacle grown by `margin` (L2 for balls, L∞ for boxes).
    fn free(&self, q: &[f64], margin_l2: f64, margin_inf: f64) -> bool {
        let in_ball = |(c, r): &(Vec<f64>, f64)| {
            q.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum::<f64>()
                < (r + margin_l2) * (r + margin_l2)
        };
        let in_box = |(lo, hi): &(Vec<f64>, Vec<f64>)| {
            q.iter()
                .zip(lo)
                .zip(hi)
                .all(|((x, l), h)| *x > l - margin_inf && *x < h + margin_inf)
        };
        !self.balls.iter().any(in_ball) && !self.boxes.iter().any(in_box)
    }

    /// The planner's view: obstacles inflated so that check spacing cannot hide a true collision. Along an
    /// edge checked at L∞ spacing `RESOLUTION` the L2 spacing is at most `RESOLUTION·sqrt(dim)`.
    fn planner_free(&self, q: &[f64]) -> bool {
        self.free(
            q,
            0.5 * RESOLUTION * (self.dim as f64).sqrt(),
            0.5 * RESOLUTION,
        )
    }

    /// The truth.
    fn true_free(&self, q: &[f64]) -> bool {
        self.free(q, 0.0, 0.0)
    }

    fn plan(&self, method: Method, seed: u64, options: &PlannerOptions) -> PlanResult {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        plan(
            method,
            &self.space,
            &self.start,
            &self.goal,
            options,
            &mut rng,
            &mut |q| self.planner_free(q),
        )
        .unwrap()
    }
}

/// 2-D: a wall at |x| < 0.05 with a narrow gap y ∈ [0.30, 0.36] (wider than the obstacle inflation, narrower
/// than two steps).
fn narrow_passage_2d() -> Scene {
    Scene {
        dim: 2,
        balls: vec![],
        boxes: vec![
            (vec![-0.05, -1.5], vec![0.05, 0.30]),
            (vec![-0.05, 0.36], vec![0.05, 1.5]),
        ],
        start: vec![-0.5, 0.0],
        goal: vec![0.5, 0.0],
        space: Space::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap(),
    }
}

/// n-D: a large ball on the straight line from start to goal, two smaller ones beside it and a slab.
fn clutter(dim: usize) -> Scene {
    let at = |x: f64| vec![x; dim];
    let mut off = at(0.0);
    off[0] = 0.9;
    let mut off2 = at(-0.3);
    off2[1] = -1.0;
    let mut slab_lo = at(0.55);
    let mut slab_hi = at(0.65);
    slab_lo[0] = -3.2;
    slab_hi[0] = 0.4;
    Scene {
        dim,
        balls: vec![(at(0.0), 0.9), (off, 0.5), (off2, 0.4)],
        boxes: vec![(slab_lo, slab_hi)],
        start: at(-0.7),
        goal: at(0.8),
        space: Space::new(
            &vec![-std::f64::consts::PI; dim],
            &vec![std::f64::consts::PI; dim],
        )
        .unwrap(),
    }
}

/// The default options with a 20 000-iteration budget: the synthetic clutter (a ball straddling the straight
/// line) is harder than the study's queries, and these tests check correctness, not speed.
fn budget() -> PlannerOptions {
    PlannerOptions {
        max_iterations: 20_000,
        ..PlannerOptions::default()
    }
}

fn scenes() -> Vec<(&'static str, Scene)> {
    vec![
        ("narrow 2-D", narrow_passage_2d()),
        ("clutter 7-D", clutter(7)),
        ("clutter 14-D", clutter(14)),
    ]
}

/// Every edge of a flat path is free of the true obstacles at the fine resolution (ends included).
fn assert_path_truly_free(scene: &Scene, path: &[f64], what: &str) {
    let dim = scene.dim;
    let mut buf = vec![0.0; dim];
    let rows: Vec<&[f64]> = path.chunks_exact(dim).collect();
    for (k, edge) in rows.windows(2).enumerate() {
        let free = edge_is_free_with(
            edge[0],
            edge[1],
            FINE,
            EdgeEnds::CheckBoth,
            &mut buf,
            &mut |q| scene.true_free(q),
        );
        assert!(free, "{what}: edge {k} collides");
    }
}

#[test]
fn method_names_round_trip_and_unknown_is_rejected() {
    for m in Method::ALL {
        assert_eq!(m.as_str().parse::<Method>().unwrap(), m);
    }
    assert_eq!(
        "gd_rrt_connect".parse::<Method>().unwrap(),
        Method::GoalDirectionalRrtConnect
    );
    assert!(matches!(
        "rrt_star".parse::<Method>(),
        Err(Error::InvalidOption { .. })
    ));
}

#[test]
fn scenes_are_not_trivial() {
    // Guards the tests below: the straight start-goal edge must collide in every scene.
    for (name, scene) in scenes() {
        assert!(
            scene.planner_free(&scene.start) && scene.planner_free(&scene.goal),
            "{name}"
        );
        assert!(
            !edge_is_free(&scene.start, &scene.goal, RESOLUTION, &mut |q| scene
                .true_free(q)),
            "{name}"
        );
    }
}

#[test]
fn every_method_finds_truly_free_paths_from_start_to_goal() {
    let options = budget();
    for (name, scene) in scenes() {
        for method in Method::ALL {
            for seed in 0..5 {
                let what = format!("{name}, {method}, seed {seed}");
                let r = scene.plan(method, seed, &options);
                assert!(r.success, "{what}: {:?}", r.failure);
                assert_eq!(r.failure, None);
                assert_eq!(r.dim, scene.dim);
                assert!(
                    r.len() >= 3,
                    "{what}: a 2-waypoint path would be the colliding straight edge"
                );
                assert_eq!(r.waypoint(0), &scene.start[..], "{what}");
                assert_eq!(r.waypoint(r.len() - 1), &scene.goal[..], "{what}");
                assert!(r.nodes_start_tree >= 1 && r.nodes_goal_tree >= 1 && r.iterations >= 1);
                // Consecutive waypoints are tree edges: at most one step long.
                for k in 0..r.len() - 1 {
                    let d = path_length(&r.path[k * r.dim..(k + 2) * r.dim], r.dim);
                    assert!(
                        d <= options.step_size + 1e-12,
                        "{what}: edge {k} has length {d}"
                    );
                }
                assert_path_truly_free(&scene, &r.path, &what);
            }
        }
    }
}

#[test]
fn same_seed_gives_identical_paths_and_different_seeds_differ() {
    let scene = clutter(14);
    let options = budget();
    for method in Method::ALL {
        let a = scene.plan(method, 42, &options);
        let b = scene.plan(method, 42, &options);
        let c = scene.plan(method, 43, &options);
        assert!(a.success && c.success, "{method}");
        assert_eq!(a, b, "{method}: same seed");
        assert_ne!(a.path, c.path, "{method}: different seeds");
    }
    // The goal-directional sampler is wired in: same seed, different method, different path.
    let rc = scene.plan(Method::RrtConnect, 42, &options);
    let gd = scene.plan(Method::GoalDirectionalRrtConnect, 42, &options);
    assert_ne!(rc.path, gd.path);
}

#[test]
fn collision_checks_counts_every_closure_call() {
    let scene = clutter(7);
    let mut calls = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let r = plan(
        Method::RrtConnect,
        &scene.space,
        &scene.start,
        &scene.goal,
        &budget(),
        &mut rng,
        &mut |q| {
            calls += 1;
            scene.planner_free(q)
        },
    )
    .unwrap();
    assert!(r.success);
    assert_eq!(r.collision_checks, calls);
    assert!(calls > r.len(), "at least one check per waypoint");
}

#[test]
fn start_or_goal_in_collision_is_an_unsuccessful_result() {
    let scene = narrow_passage_2d();
    let options = PlannerOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut free = |q: &[f64]| scene.planner_free(q);
    for method in Method::ALL {
        let r = plan(
            method,
            &scene.space,
            &[0.0, 0.0],
            &scene.goal,
            &options,
            &mut rng,
            &mut free,
        )
        .unwrap();
        assert!(!r.success && r.path.is_empty() && r.is_empty());
        assert!(
            r.failure.as_deref().unwrap().contains("start"),
            "{:?}",
            r.failure
        );
        assert_eq!(r.collision_checks, 1);
        let r = plan(
            method,
            &scene.space,
            &scene.start,
            &[0.0, 0.9],
            &options,
            &mut rng,
            &mut free,
        )
        .unwrap();
        assert!(!r.success);
        assert!(
            r.failure.as_deref().unwrap().contains("goal"),
            "{:?}",
            r.failure
        );
    }
}

#[test]
fn exhausted_budget_reports_failure_with_tree_sizes() {
    // The goal is enclosed: a box shell around it, no way in.
    let space = Space::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
    let mut free = |q: &[f64]| {
        !(q[0].abs() < 0.3 && q[1].abs() < 0.3 && (q[0].abs() > 0.2 || q[1].abs() > 0.2))
    };
    let options = PlannerOptions {
        max_iterations: 300,
        ..PlannerOptions::default()
    };
    for method in Method::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let r = plan(
            method,
            &space,
            &[-0.8, -0.8],
            &[0.0, 0.0],
            &options,
            &mut rng,
            &mut free,
        )
        .unwrap();
        assert!(!r.success, "{method}");
        assert_eq!(r.iterations, 300);
        assert!(r.failure.as_deref().unwrap().contains("300 iterations"));
        assert!(
            r.nodes_start_tree > 10 && r.nodes_goal_tree > 1,
            "{method}: {r:?}"
        );
    }
}

#[test]
fn invalid_inputs_are_errors() {
    let space = Space::new(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
    let ok = PlannerOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut free = |_: &[f64]| true;
    let mut run = |start: &[f64], goal: &[f64], options: &PlannerOptions| {
        plan(
            Method::RrtConnect,
            &space,
            start,
            goal,
            options,
            &mut rng,
            &mut free,
        )
    };
    assert!(matches!(
        run(&[0.0], &[0.0, 0.0], &ok),
        Err(Error::WrongLength {
            name: "start",
            got: 1,
            expected: 2
        })
    ));
    assert!(matches!(
        run(&[0.0, 0.0], &[0.0, 0.0, 0.0], &ok),
        Err(Error::WrongLength { name: "goal", .. })
    ));
    assert!(matches!(
        run(&[f64::NAN, 0.0], &[0.0, 0.0], &ok),
        Err(Error::NonFinite {
            name: "start",
            index: 0
        })
    ));
    assert!(matches!(
        run(&[0.0, 0.0], &[0.0, 1.5], &ok),
        Err(Error::JointOutOfRange { joint: 1, .. })
    ));
    for bad in [
        PlannerOptions {
            step_size: 0.0,
            ..ok.clone()
        },
        PlannerOptions {
            edge_resolution: f64::NAN,
            ..ok.clone()
        },
        PlannerOptions {
            max_iterations: 0,
            ..ok.clone()
        },
        PlannerOptions {
            goal_bias: 1.5,
            ..ok.clone()
        },
        PlannerOptions {
            sample_area_half_width: -0.1,
            ..ok.clone()
        },
        PlannerOptions {
            connect_tolerance: 0.1,
            ..ok.clone()
        },
    ] {
        assert!(
            matches!(
                run(&[0.0, 0.0], &[0.5, 0.5], &bad),
                Err(Error::InvalidOption { .. })
            ),
            "{bad:?}"
        );
    }
    assert!(run(&[0.0, 0.0], &[0.5, 0.5], &ok).unwrap().success);

    assert!(matches!(
        Space::new(&[0.0, 0.0], &[1.0]),
        Err(Error::WrongLength { name: "upper", .. })
    ));
    assert!(matches!(
        Space::new(&[], &[]),
        Err(Error::WrongLength { .. })
    ));
    let err = Space::new(&[0.0, 1.0], &[1.0, 1.0]).unwrap_err();
    assert!(err.to_string().contains("lower[1]/upper[1]"), "{err}");
    assert!(matches!(
        Space::new(&[0.0], &[f64::INFINITY]),
        Err(Error::NonFinite { name: "upper", .. })
    ));

    let path = SmoothPath::from_waypoints(&[0.0, 0.0, 1.0, 1.0], 2);
    assert!(matches!(
        Trajectory::new(&path, &[1.0], &[1.0, 1.0]),
        Err(Error::WrongLength { .. })
    ));
    assert!(matches!(
        Trajectory::new(&path, &[1.0, 0.0], &[1.0, 1.0]),
        Err(Error::InvalidOption { .. })
    ));
    assert!(matches!(
        Trajectory::new(&path, &[1.0, 1.0], &[1.0, -1.0]),
        Err(Error::InvalidOption { .. })
    ));
}

#[test]
fn edge_check_visits_each_point_once_middle_first_and_exits_early() {
    // Record the visited x along 0 → 1 at resolution 0.1: interior points 0.1..0.9 exactly once.
    let mut seen = Vec::new();
    assert!(edge_is_free(&[0.0, 0.0], &[1.0, 0.0], 0.1, &mut |q| {
        seen.push((q[0] * 10.0).round() as i32);
        true
    }));
    assert_eq!(
        seen.len(),
        edge_interior_checks(&[0.0, 0.0], &[1.0, 0.0], 0.1)
    );
    assert_eq!(
        seen[..3],
        [5, 2, 7],
        "bisection order: middle, then the halves' middles: {seen:?}"
    );
    let mut sorted = seen.clone();
    sorted.sort();
    assert_eq!(sorted, (1..10).collect::<Vec<_>>());

    // An obstacle in the middle of a long edge is found within a couple of calls.
    let mut calls = 0;
    let hit = !edge_is_free(&[0.0], &[4.0], 0.01, &mut |q| {
        calls += 1;
        (q[0] - 2.0).abs() > 0.3
    });
    assert!(hit && calls == 1, "calls = {calls}");

    // Ends: CheckEnd checks the end, CheckBoth both, Known neither.
    let mut buf = [0.0];
    let mut bad_end = |q: &[f64]| q[0] < 0.95;
    assert!(edge_is_free_with(
        &[0.0],
        &[1.0],
        0.1,
        EdgeEnds::Known,
        &mut buf,
        &mut bad_end
    ));
    assert!(!edge_is_free_with(
        &[0.0],
        &[1.0],
        0.1,
        EdgeEnds::CheckEnd,
        &mut buf,
        &mut bad_end
    ));
    let mut bad_start = |q: &[f64]| q[0] > 0.05;
    assert!(edge_is_free_with(
        &[0.0],
        &[1.0],
        0.1,
        EdgeEnds::CheckEnd,
        &mut buf,
        &mut bad_start
    ));
    assert!(!edge_is_free_with(
        &[0.0],
        &[1.0],
        0.1,
        EdgeEnds::CheckBoth,
        &mut buf,
        &mut bad_start
    ));
    // A thin wall between two check points of a coarse check is found at the fine one.
    let mut wall = |q: &[f64]| (q[0] - 0.555).abs() > 0.002;
    assert!(edge_is_free(&[0.0], &[1.0], 0.01, &mut wall));
    assert!(!edge_is_free(&[0.0], &[1.0], 0.001, &mut wall));
}

#[test]
fn shortcut_shortens_keeps_ends_and_stays_free() {
    for (name, scene) in scenes() {
        let r = scene.plan(Method::GoalDirectionalRrtConnect, 11, &budget());
        assert!(r.success, "{name}");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let short = shortcut(&r.path, r.dim, 200, RESOLUTION, &mut rng, &mut |q| {
            scene.planner_free(q)
        });
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let again = shortcut(&r.path, r.dim, 200, RESOLUTION, &mut rng, &mut |q| {
            scene.planner_free(q)
        });
        assert_eq!(short, again, "{name}: deterministic");
        let n = short.len() / r.dim;
        assert!(
            n >= 3 && n < r.len(),
            "{name}: {n} of {} waypoints",
            r.len()
        );
        assert_eq!(&short[..r.dim], r.waypoint(0));
        assert_eq!(&short[(n - 1) * r.dim..], r.waypoint(r.len() - 1));
        assert!(path_length(&short, r.dim) < r.length(), "{name}");
        assert_path_truly_free(&scene, &short, &format!("{name}, shortcut"));
    }
}

#[test]
fn remove_collinear_drops_straight_and_repeated_waypoints_only() {
    let path = [0.0, 0.0, 0.5, 0.0, 0.5, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0];
    assert_eq!(
        remove_collinear(&path, 2),
        vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0]
    );
    // A back-and-forth is not straight: the turning point stays.
    assert_eq!(remove_collinear(&[0.0, 1.0, 0.5], 1), vec![0.0, 1.0, 0.5]);
}

#[test]
fn smoothed_paths_are_free_and_no_longer_than_the_shortcut_path() {
    let post = PostprocessOptions::default();
    for (name, scene) in scenes() {
        for method in Method::ALL {
            let mut rng = ChaCha8Rng::seed_from_u64(21);
            let options = budget();
            let (r, smoothed) = plan_and_smooth(
                method,
                &scene.space,
                &scene.start,
                &scene.goal,
                &options,
                &post,
                &mut rng,
                &mut |q| scene.planner_free(q),
            )
            .unwrap();
            let what = format!("{name}, {method}");
            assert!(r.success, "{what}");
            let s = smoothed.unwrap();
            assert_eq!(s.waypoint(0), &scene.start[..]);
            assert_eq!(s.waypoint(s.len() - 1), &scene.goal[..]);
            assert!(
                s.blend_distances().iter().any(|&d| d > 0.0),
                "{what}: some corner is blended"
            );
            assert!(s
                .blend_distances()
                .iter()
                .all(|&d| d <= post.max_blend_distance));
            let corners = path_length(s.waypoints(), s.dim());
            let direct = path_length(&[scene.start.clone(), scene.goal.clone()].concat(), s.dim());
            assert!(
                s.length() <= corners + 1e-12,
                "{what}: {} > {corners}",
                s.length()
            );
            assert!(s.length() > direct, "{what}");
            assert!(
                corners <= r.length() + 1e-12,
                "{what}: shortcut made it longer"
            );
            // Re-check the curve itself, densely, against the true obstacles.
            let dense = s.densify(FINE);
            assert_path_truly_free(&scene, &dense, &format!("{what}, smoothed"));
        }
    }
}

#[test]
fn colliding_blend_is_halved_then_left_sharp() {
    // Corner at (1, 0) turning up; a small box sits inside the corner.
    let corner = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0];
    let mut free = |q: &[f64]| !(q[0] > 0.9 && q[0] < 0.98 && q[1] > 0.02 && q[1] < 0.1);
    assert_eq!(
        smooth(&corner, 2, 0.2, 0, 0.01, &mut |_| true).blend_distances()[1],
        0.2
    );
    // d = 0.2 and 0.1 cut through the box; 0.05 passes.
    assert_eq!(
        smooth(&corner, 2, 0.2, 4, 0.01, &mut free).blend_distances()[1],
        0.05
    );
    assert_eq!(
        smooth(&corner, 2, 0.2, 1, 0.01, &mut free).blend_distances()[1],
        0.0
    );
    let s = smooth(&corner, 2, 0.2, 4, 0.01, &mut free);
    let dense = s.densify(0.0005);
    assert!(dense.chunks_exact(2).all(&mut free));
}

/// Samples a trajectory every `dt` and checks limits, continuity, ends and (optionally) collisions.
fn check_trajectory(
    traj: &Trajectory,
    start: &[f64],
    goal: &[f64],
    vmax: &[f64],
    amax: &[f64],
    free: &dyn Fn(&[f64]) -> bool,
) {
    let dim = traj.dim();
    let (mut q, mut qd) = (vec![0.0; dim], vec![0.0; dim]);
    let (mut q_prev, mut qd_prev) = (vec![0.0; dim], vec![0.0; dim]);
    traj.sample(0.0, &mut q, &mut qd);
    assert_eq!(q, start);
    assert!(qd.iter().all(|&v| v == 0.0));
    traj.sample(traj.duration(), &mut q, &mut qd);
    assert_eq!(q, goal);
    assert!(qd.iter().all(|&v| v == 0.0));

    let dt = 1e-4;
    let steps = (traj.duration() / dt).ceil() as usize;
    let mut peak_v_ratio: f64 = 0.0;
    traj.sample(0.0, &mut q_prev, &mut qd_prev);
    for k in 1..=steps {
        let t = (k as f64 * dt).min(traj.duration());
        let h = t - (k - 1) as f64 * dt;
        traj.sample(t, &mut q, &mut qd);
        for j in 0..dim {
            assert!(
                qd[j].abs() <= vmax[j] * (1.0 + 1e-9),
                "t = {t}: |qd[{j}]| = {} > {}",
                qd[j].abs(),
                vmax[j]
            );
            peak_v_ratio = peak_v_ratio.max(qd[j].abs() / vmax[j]);
            if h > 0.5 * dt {
                let acc = (qd[j] - qd_prev[j]) / h;
                assert!(
                    acc.abs() <= amax[j] * (1.0 + 1e-6),
                    "t = {t}: |qdd[{j}]| = {} > {}",
                    acc.abs(),
                    amax[j]
                );
                // Positions follow the velocities (no jumps): mean velocity over the step.
                let mean = 0.5 * (qd[j] + qd_prev[j]);
                let slope = (q[j] - q_prev[j]) / h;
                assert!(
                    (slope - mean).abs() <= 0.5 * amax[j] * h + 1e-9,
                    "t = {t}: jump in q[{j}]"
                );
            }
        }
        assert!(free(&q), "t = {t}: trajectory collides");
        q_prev.copy_from_slice(&q);
        qd_prev.copy_from_slice(&qd);
    }
    assert!(
        peak_v_ratio > 0.99,
        "some joint reaches its velocity limit: {peak_v_ratio}"
    );
}

#[test]
fn trajectory_respects_limits_and_passes_through_start_and_goal() {
    let scene = clutter(7);
    let vmax = [1.3, 1.3, 1.3, 1.3, 1.2, 1.2, 1.2];
    let amax = [5.0, 4.0, 4.0, 3.0, 6.0, 6.0, 6.0];
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (_, smoothed) = plan_and_smooth(
        Method::GoalDirectionalRrtConnect,
        &scene.space,
        &scene.start,
        &scene.goal,
        &budget(),
        &PostprocessOptions::default(),
        &mut rng,
        &mut |q| scene.planner_free(q),
    )
    .unwrap();
    let smoothed = smoothed.unwrap();
    assert!(smoothed.len() >= 3);
    let traj = Trajectory::new(&smoothed, &vmax, &amax).unwrap();
    check_trajectory(&traj, &scene.start, &scene.goal, &vmax, &amax, &|q| {
        scene.true_free(q)
    });

    // The same corners without blends stop at each corner: slower.
    let sharp = Trajectory::new(
        &SmoothPath::from_waypoints(smoothed.waypoints(), 7),
        &vmax,
        &amax,
    )
    .unwrap();
    check_trajectory(&sharp, &scene.start, &scene.goal, &vmax, &amax, &|q| {
        scene.true_free(q)
    });
    assert!(
        traj.duration() < sharp.duration(),
        "{} vs {}",
        traj.duration(),
        sharp.duration()
    );
}

#[test]
fn trajectory_matches_analytic_profiles() {
    // One segment along joint 0 of 2 rad, v = 1, a = 2: trapezoid 0.5 s up, 1.5 s cruise, 0.5 s down.
    let path = SmoothPath::from_waypoints(&[0.0, 0.0, 2.0, 0.0], 2);
    let traj = Trajectory::new(&path, &[1.0, 1.0], &[2.0, 2.0]).unwrap();
    assert!((traj.duration() - 2.5).abs() < 1e-12, "{}", traj.duration());
    // Diagonal: both joints move 1 rad, per-joint limits bind each: same as 1 rad on one joint.
    let diag = Trajectory::new(
        &SmoothPath::from_waypoints(&[0.0, 0.0, 1.0, 1.0], 2),
        &[1.0, 1.0],
        &[2.0, 2.0],
    )
    .unwrap();
    assert!((diag.duration() - 1.5).abs() < 1e-12, "{}", diag.duration());
    // A collinear corner is passed at speed, not stopped at.
    let straight = Trajectory::new(
        &SmoothPath::from_waypoints(&[0.0, 0.0, 1.0, 0.0, 2.0, 0.0], 2),
        &[1.0, 1.0],
        &[2.0, 2.0],
    )
    .unwrap();
    assert!(
        (straight.duration() - 2.5).abs() < 1e-12,
        "{}",
        straight.duration()
    );
    // A single point: zero duration, stays there.
    let still = Trajectory::new(
        &SmoothPath::from_waypoints(&[0.3, 0.4], 2),
        &[1.0, 1.0],
        &[1.0, 1.0],
    )
    .unwrap();
    assert_eq!(still.duration(), 0.0);
    let (mut q, mut qd) = ([0.0; 2], [1.0; 2]);
    still.sample(1.0, &mut q, &mut qd);
    assert_eq!((q, qd), ([0.3, 0.4], [0.0, 0.0]));
    // A blended right-angle corner: within limits everywhere, faster than stopping.
    let corner = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0];
    let blended = smooth(&corner, 2, 0.3, 0, 0.01, &mut |_| true);
    let t = Trajectory::new(&blended, &[1.0, 0.8], &[2.0, 1.0]).unwrap();
    check_trajectory(
        &t,
        &[0.0, 0.0],
        &[1.0, 1.0],
        &[1.0, 0.8],
        &[2.0, 1.0],
        &|_| true,
    );
    let stop = Trajectory::new(
        &SmoothPath::from_waypoints(&corner, 2),
        &[1.0, 0.8],
        &[2.0, 1.0],
    )
    .unwrap();
    assert!(t.duration() < stop.duration());
}

#[test]
fn goal_directional_with_a_sample_area_covering_the_space_is_rrt_connect() {
    // Cross-check of the two samplers: when the sample area (clipped to the bounds) is the whole space, the
    // study's planner must reduce to RRT-Connect exactly, bit for bit.
    let scene = clutter(14);
    let wide = PlannerOptions {
        sample_area_half_width: 7.0,
        ..budget()
    };
    for seed in 0..3 {
        let rc = scene.plan(Method::RrtConnect, seed, &wide);
        let gd = scene.plan(Method::GoalDirectionalRrtConnect, seed, &wide);
        assert_eq!(rc, gd, "seed {seed}");
    }
}

#[test]
fn shortcut_never_keeps_an_edge_that_only_the_coarse_check_passed() {
    // A wall 1.6 cm thick at x ∈ (0.542, 0.558), |y| < 1.5, between the points of the coarse
    // (8 × 1 cm) checks of every edge through it — e.g. (0, 0) → (1, 0) is checked at x = 7/13,
    // 8/13 coarse, at x = 0.55 fine — so only the fine check finds it. The detour around it is
    // free. Whatever the random shortcuts try, every edge returned must be free at 1 cm.
    let mut wall = |q: &[f64]| !(q[0] > 0.542 && q[0] < 0.558 && q[1].abs() < 1.5);
    let detour = [0.0, 0.0, 0.0, 2.0, 1.0, 2.0, 1.0, 0.0];
    assert!(edge_is_free(&[0.0, 0.0], &[1.0, 0.0], 0.08, &mut wall));
    assert!(!edge_is_free(
        &[0.0, 0.0],
        &[1.0, 0.0],
        RESOLUTION,
        &mut wall
    ));
    let mut restored = 0;
    for seed in 0..20 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let short = shortcut(&detour, 2, 50, RESOLUTION, &mut rng, &mut wall);
        let rows: Vec<&[f64]> = short.chunks_exact(2).collect();
        for edge in rows.windows(2) {
            assert!(
                edge_is_free(edge[0], edge[1], RESOLUTION, &mut wall),
                "seed {seed}: {short:?}"
            );
        }
        assert_eq!(&short[..2], &[0.0, 0.0]);
        assert_eq!(&short[short.len() - 2..], &[1.0, 0.0]);
        restored += usize::from(short == detour);
    }
    // The coarse check accepted the blocked edge, the fine one sent the path back round the wall.
    assert_eq!(
        restored, 20,
        "the detour is the only free path through these waypoints"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert!(shortcut(&[], 2, 10, RESOLUTION, &mut rng, &mut wall).is_empty());
}
