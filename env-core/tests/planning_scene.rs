//! The planner's fast validity check (reach culling + prepared sweep) against the exhaustive scan of
//! every active arm pair, on random and near-path configurations, several margins, with and without
//! a held tube.

use env_core::expert::benchmark::{benchmark_query, query_scene, AvatarPose};
use env_core::expert::PlanningScene;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A configuration: uniform within the joint limits (continuous joints ±π), or the start–goal segment
/// jittered, so that both free and colliding configurations and near misses occur.
fn sample(
    scene: &PlanningScene,
    start: &[f64; 14],
    goal: &[f64; 14],
    rng: &mut ChaCha8Rng,
) -> [f64; 14] {
    let mut q = [0.0; 14];
    let near_path = rng.random_bool(0.5);
    let t: f64 = rng.random();
    for k in 0..14 {
        let j = k % 7;
        let (lo, hi) = if scene.arm.is_limited(j) {
            (scene.arm.lower[j], scene.arm.upper[j])
        } else {
            (-std::f64::consts::PI, std::f64::consts::PI)
        };
        q[k] = if near_path {
            (start[k] + t * (goal[k] - start[k]) + rng.random_range(-0.3..0.3)).clamp(lo, hi)
        } else {
            rng.random_range(lo..hi)
        };
    }
    q
}

fn agree(
    scene: &mut PlanningScene,
    start: &[f64; 14],
    goal: &[f64; 14],
    seed: u64,
) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut free, mut blocked) = (0, 0);
    for i in 0..1500 {
        let q = sample(scene, start, goal, &mut rng);
        let fast = scene.is_valid(&q);
        let reference = scene.is_valid_exhaustive(&q);
        assert_eq!(
            fast, reference,
            "sample {i} (margin {}): {q:?}",
            scene.margin
        );
        if fast {
            free += 1;
        } else {
            blocked += 1;
        }
    }
    (free, blocked)
}

#[test]
fn fast_validity_check_equals_the_exhaustive_scan() {
    let (mut scene, start, goal, _) = benchmark_query().unwrap();
    for (k, margin) in [0.02, 0.0, 0.1].into_iter().enumerate() {
        scene.margin = margin;
        let (free, blocked) = agree(&mut scene, &start, &goal, k as u64);
        // Both outcomes occur (at 10 cm the arms' rest against the backpack blocks everything).
        assert!(
            margin > 0.05 || (free > 100 && blocked > 100),
            "margin {margin}: {free} free, {blocked} blocked"
        );
    }
}

#[test]
fn fast_validity_check_follows_scene_changes() {
    let (_, start, goal, obstacles) = benchmark_query().unwrap();
    let mut scene = query_scene(&obstacles, AvatarPose::Standing).unwrap();
    let _ = scene.reachable_pairs();
    // The tube moves after the sweep was prepared, then one gripper holds it.
    scene.set_tube(
        Point3::new(-0.6, 0.0, 0.9),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
    );
    agree(&mut scene, &start, &goal, 11);
    scene.set_grippers([1.0, 0.0], [true, false]);
    agree(&mut scene, &start, &goal, 12);
    scene.remove_tube();
    agree(&mut scene, &start, &goal, 13);
}

#[test]
fn fast_validity_check_follows_the_worker_moving_the_arm_bases() {
    let (_, start, goal, obstacles) = benchmark_query().unwrap();
    let mut scene = query_scene(&obstacles, AvatarPose::Standing).unwrap();
    let standing = scene.avatar_channels();
    let squatting = query_scene(&obstacles, AvatarPose::Squatting)
        .unwrap()
        .avatar_channels();
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let mut changed = 0;
    for i in 0..300 {
        // The same joint angles before and after the worker squats: the bases (and so every arm
        // geom) moved although q did not.
        let q = sample(&scene, &start, &goal, &mut rng);
        scene.set_avatar(&standing).unwrap();
        let before = scene.is_valid(&q);
        scene.set_avatar(&squatting).unwrap();
        let after = scene.is_valid(&q);
        assert_eq!(after, scene.is_valid_exhaustive(&q), "sample {i}");
        changed += usize::from(before != after);
    }
    assert!(
        changed > 10,
        "squatting changed only {changed} of 300 outcomes"
    );
}

#[test]
fn fast_validity_check_with_one_arm_held_still() {
    // The expert plans one arm at a time: the other arm's geoms are posed once and reused.
    let (mut scene, start, goal, _) = benchmark_query().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for i in 0..1500 {
        let mut q = sample(&scene, &start, &goal, &mut rng);
        q[..7].copy_from_slice(&start[..7]);
        assert_eq!(
            scene.is_valid(&q),
            scene.is_valid_exhaustive(&q),
            "sample {i}"
        );
    }
}

#[test]
fn reach_culling_drops_some_pairs() {
    let (mut scene, _, _, _) = benchmark_query().unwrap();
    let kept = scene.reachable_pairs();
    let all = scene.collision_model().pairs().len();
    assert!(kept < all, "{kept} of {all} pairs kept");
}

#[test]
fn fast_validity_check_along_fine_edges() {
    // The planner's pattern: many checks a small step apart, where the temporal-coherence bound
    // (last exact distance less the capsules' motion since) settles most near pairs. Walk straight
    // edges at the planner's resolution, with random jumps between them, and compare every point;
    // the walks must pass both free and blocked points and come near contact.
    let (mut scene, start, goal, _) = benchmark_query().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let (mut free, mut blocked) = (0, 0);
    for edge in 0..60 {
        let (a, b) = (
            sample(&scene, &start, &goal, &mut rng),
            sample(&scene, &start, &goal, &mut rng),
        );
        let span = (0..14).fold(0.0f64, |m, k| m.max((b[k] - a[k]).abs()));
        let n = (span / 0.01).ceil() as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let q: Vec<f64> = (0..14).map(|k| a[k] + t * (b[k] - a[k])).collect();
            let fast = scene.is_valid(&q);
            assert_eq!(
                fast,
                scene.is_valid_exhaustive(&q),
                "edge {edge}, point {i}/{n}"
            );
            if fast {
                free += 1;
            } else {
                blocked += 1;
            }
        }
    }
    assert!(
        free > 500 && blocked > 500,
        "{free} free, {blocked} blocked"
    );
}
