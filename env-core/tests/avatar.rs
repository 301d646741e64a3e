//! Avatar tests: the data file (it loads, and each kind of bad input gives its named error), the geometry
//! check (forward kinematics of the seed scene at its keyframes against the numbers in docs/avatar.md), leg
//! couplings, servo, reach IK, motion primitives, and that the
//! per-step functions do not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use env_core::scene::avatar::*;
use env_core::scene::motion::{min_jerk_profile, MinJerk, Tremor, TremorConfig};
use env_core::Error;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---- counting allocator (per thread, so parallel tests do not disturb each other) -----------------------

struct Counting;
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(|c| c.get());
    f();
    ALLOCS.with(|c| c.get()) - before
}

// ---- helpers ------------------------------------------------------------------------------------------

fn at(key: &AvatarKeyframe) -> (AvatarModel, AvatarData) {
    let model = AvatarModel::default();
    let data = AvatarData::at_keyframe(&model, key).expect("keyframe in range");
    (model, data)
}

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// `got` matches a value printed with `decimals` decimals (each axis within half a unit of the last digit,
/// plus 1 µm).
fn assert_rounded(what: &str, got: Point3<f64>, printed: Point3<f64>, decimals: i32) {
    let tol = 0.5 * 10f64.powi(-decimals) + 1e-6;
    let d = got - printed;
    assert!(
        d.amax() <= tol,
        "{what}: got {got:?}, expected {printed:?} (±{tol}), off by {d:?}"
    );
}

fn assert_near(what: &str, got: Point3<f64>, want: Point3<f64>, tol: f64) {
    let d = (got - want).norm();
    assert!(
        d <= tol,
        "{what}: got {got:?}, expected {want:?}, distance {d} > {tol}"
    );
}

fn assert_json_near(a: &serde_json::Value, b: &serde_json::Value) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-15 * x.abs().max(1.0), "{x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().zip(y).for_each(|(x, y)| assert_json_near(x, y));
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().for_each(|(k, v)| assert_json_near(v, &y[k]));
        }
        _ => assert_eq!(a, b),
    }
}

fn mount_pos(d: &AvatarData, side: Side) -> Point3<f64> {
    Point3::from(d.world_from_mount(side).translation.vector)
}

// ---- geometry check (docs/avatar.md) -----------------------------------------------------------------

#[test]
fn geometry_stand_grab_mounts_and_hanging_hands() {
    let (model, d) = at(&STAND_GRAB);
    // Arm bases (the seed's main_site / slave_site).
    assert_near(
        "main base",
        mount_pos(&d, Side::Right),
        p(-0.29, -0.06, 1.092),
        1e-9,
    );
    assert_near(
        "secondary base",
        mount_pos(&d, Side::Left),
        p(-0.29, 0.06, 1.092),
        1e-9,
    );
    // Torso at its body position, no rotation.
    let torso = d.world_from_torso(&model);
    assert_near(
        "torso",
        Point3::from(torso.translation.vector),
        p(-0.1, 0.0, 1.202),
        1e-12,
    );
    assert!(torso.rotation.angle() < 1e-12);
    // Hands. The right hand is (0.1275, −0.2343, 0.7470): the documented (0.128, −0.234, 0.077) at `down`,
    // 0.67 m higher. The documented rounded "(0.13, ∓0.24, 0.75)" is exact to its digits for the left hand
    // (0.1311, 0.2446, 0.7500) but 5.7 mm off in y for the right one: the two arms' keyframes differ
    // (shoulder1 0.60 vs 0.58), so the hands are not mirror images; the distance is 6.9 mm.
    assert_rounded(
        "right hand",
        d.hand(Side::Right),
        p(0.128, -0.234, 0.747),
        3,
    );
    assert_rounded("left hand", d.hand(Side::Left), p(0.13, 0.24, 0.75), 2);
    assert_rounded(
        "left hand (3 dp)",
        d.hand(Side::Left),
        p(0.131, 0.245, 0.750),
        3,
    );
    assert_near(
        "right hand vs the documented rounded value",
        d.hand(Side::Right),
        p(0.13, -0.24, 0.75),
        0.007,
    );
}

#[test]
fn geometry_mount_axes_tilt_45_degrees_outward() {
    let (_, d) = at(&STAND_GRAB);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let z_main = d.world_from_mount(Side::MAIN).rotation * Vector3::z();
    let z_sec = d.world_from_mount(Side::SECONDARY).rotation * Vector3::z();
    assert!(
        (z_main - Vector3::new(0.0, -s, s)).norm() < 1e-12,
        "{z_main:?}"
    );
    assert!(
        (z_sec - Vector3::new(0.0, s, s)).norm() < 1e-12,
        "{z_sec:?}"
    );
    // First arm joint at base + R·(0, 0, 0.15643) = torso (−0.19, ∓0.1706, 0.0006).
    let j1 = d.world_from_mount(Side::MAIN) * p(0.0, 0.0, 0.15643);
    assert_near(
        "main joint 1",
        j1,
        p(-0.1 - 0.19, -0.1706, 1.202 + 0.0006),
        1e-4,
    );
}

#[test]
fn geometry_down_squat_reaches_the_floor() {
    let (model, d) = at(&DOWN);
    assert_near(
        "main base",
        mount_pos(&d, Side::Right),
        p(-0.29, -0.06, 0.422),
        1e-9,
    );
    assert_near(
        "secondary base",
        mount_pos(&d, Side::Left),
        p(-0.29, 0.06, 0.422),
        1e-9,
    );
    assert_rounded(
        "right hand",
        d.hand(Side::Right),
        p(0.128, -0.234, 0.077),
        3,
    );
    // The main grasp point 1 m behind the hand on a floor tube is ≈ 0.7 m from the main base.
    let grasp = p(-0.87, -0.23, 0.05);
    let reach = (grasp - mount_pos(&d, Side::MAIN)).norm();
    assert!(
        (reach - 0.7).abs() < 0.02,
        "grasp point {reach} m from the main base"
    );
    // Leg couplings: hip = 2.5·lift, knee = 2.8·hip + 0.7·hip², left = right.
    let j = |n: &str| d.joint_q[model.joint_index(n).expect(n)];
    let hip = 2.5 * -0.67;
    let knee = 2.8 * hip + 0.7 * hip * hip;
    for n in ["hip_y_right", "hip_y_left"] {
        assert!((j(n) - -1.675).abs() < 1e-12, "{n} = {}", j(n));
    }
    for n in ["knee_right", "knee_left"] {
        assert!(
            (j(n) - knee).abs() < 1e-12 && (j(n) - -2.7260625).abs() < 1e-12,
            "{n} = {}",
            j(n)
        );
    }
    assert!((j("body_lift") - -0.67).abs() < 1e-15);
}

#[test]
fn geometry_stand_holdup_right_hand_above_head() {
    let (_, d) = at(&STAND_HOLDUP);
    assert_rounded("right hand", d.hand(Side::Right), p(0.33, 0.02, 1.63), 2);
    assert_near(
        "right hand",
        d.hand(Side::Right),
        p(0.33, 0.02, 1.63),
        0.006,
    );
}

#[test]
fn geometry_stand_holdup2_left_hand_and_secondary_target() {
    let (_, d) = at(&STAND_HOLDUP2);
    assert_rounded("left hand", d.hand(Side::Left), p(0.19, 0.09, 1.32), 2);
    assert_near("left hand", d.hand(Side::Left), p(0.19, 0.09, 1.32), 0.005);
    // Right arm down as in stand_grab.
    assert_rounded(
        "right hand",
        d.hand(Side::Right),
        p(0.128, -0.234, 0.747),
        3,
    );
    // The secondary arm's target, 0.19 m in front of the left hand, is ≈ 0.7 m from its base.
    let target = d.hand(Side::Left) + Vector3::new(0.19, 0.0, 0.0);
    let reach = (target - mount_pos(&d, Side::SECONDARY)).norm();
    assert!(
        (reach - 0.7).abs() < 0.02,
        "secondary target {reach} m from its base"
    );
}

#[test]
fn keyframes_by_name_and_legs_straight_when_standing() {
    assert_eq!(keyframe("new_stand_grab"), Some(&STAND_GRAB));
    assert_eq!(keyframe("down"), Some(&DOWN));
    assert_eq!(keyframe("stand"), None);
    let (model, d) = at(&STAND_GRAB);
    for n in ["hip_y_right", "knee_right", "hip_y_left", "knee_left"] {
        assert_eq!(d.joint_q[model.joint_index(n).unwrap()], 0.0);
    }
}

#[test]
fn set_state_and_targets_check_their_input() {
    let model = AvatarModel::default();
    let mut d = AvatarData::new(&model);
    let mut q = STAND_GRAB.channels;
    q[CH_LIFT] = -0.9;
    assert!(matches!(
        d.set_state(&model, &q),
        Err(Error::JointOutOfRange { joint: 0, .. })
    ));
    assert!(matches!(
        d.set_state(&model, &q[..3]),
        Err(Error::WrongLength { .. })
    ));
    q[CH_LIFT] = f64::NAN;
    assert!(matches!(
        d.set_targets(&model, &q),
        Err(Error::NonFinite { index: 0, .. })
    ));
    d.set_targets(&model, &[5.0, 9.0, -9.0, 9.0, 0.0, 0.0, -9.0])
        .unwrap();
    assert_eq!(d.target, [0.0, 3.0, -4.25, 1.25, 0.0, 0.0, -2.5]);
}

#[test]
fn data_round_trips_through_serde() {
    let model = AvatarModel::default();
    let data = AvatarData::at_keyframe(&model, &DOWN).unwrap();
    let back: AvatarData = serde_json::from_str(&serde_json::to_string(&data).unwrap()).unwrap();
    assert_eq!(back, data);
}

// ---- servo ----------------------------------------------------------------------------------------------

/// Runs the servo from `from` to `to` for `seconds` at `dt` and checks limits, overshoot and convergence.
fn check_step_response(from: &AvatarKeyframe, to: &Channels, dt: f64, seconds: f64) {
    let model = AvatarModel::default();
    let mut d = AvatarData::at_keyframe(&model, from).unwrap();
    d.set_targets(&model, to).unwrap();
    let start = d.q;
    let mut worst_overshoot = [0.0f64; NUM_CHANNELS];
    let mut prev_acc = d.torso_lin_acc;
    let mut max_torso_jump = 0.0f64;
    let steps = (seconds / dt).round() as usize;
    for _ in 0..steps {
        servo_step(&model, &mut d, dt).unwrap();
        for (i, c) in model.channels.iter().enumerate() {
            assert!(
                d.qd[i].abs() <= c.max_velocity + 1e-12,
                "{}: v = {}",
                c.name,
                d.qd[i]
            );
            assert!(
                d.qdd[i].abs() <= c.max_acceleration + 1e-9,
                "{}: a = {}",
                c.name,
                d.qdd[i]
            );
            assert!(d.q[i] >= c.lower && d.q[i] <= c.upper);
            let span = (to[i] - start[i]).abs();
            if span > 0.0 {
                let past = (d.q[i] - to[i]) * (to[i] - start[i]).signum();
                worst_overshoot[i] = worst_overshoot[i].max(past / span);
            }
        }
        // The arm bases move with the torso: velocity and acceleration along world z only.
        assert_eq!(
            d.mount_lin_vel(Side::MAIN),
            Vector3::new(0.0, 0.0, d.qd[CH_LIFT])
        );
        assert_eq!(
            d.mount_lin_acc(Side::SECONDARY),
            Vector3::new(0.0, 0.0, d.qdd[CH_LIFT])
        );
        max_torso_jump = max_torso_jump.max((d.torso_lin_acc - prev_acc).norm());
        prev_acc = d.torso_lin_acc;
    }
    for (i, c) in model.channels.iter().enumerate() {
        assert!(
            worst_overshoot[i] <= 0.01,
            "{}: overshoot {:.4} %",
            c.name,
            100.0 * worst_overshoot[i]
        );
        assert!(
            (d.q[i] - to[i]).abs() < 1e-4,
            "{}: {} not at {} after {seconds} s",
            c.name,
            d.q[i],
            to[i]
        );
    }
    assert!(max_torso_jump <= model.channels[CH_LIFT].max_acceleration + 1e-9);
}

#[test]
fn servo_converges_without_overshoot_and_within_limits() {
    for dt in [0.002, 0.005, 0.02] {
        // Squat with the arms raised: large steps, velocity- and acceleration-limited.
        let mut to = STAND_HOLDUP.channels;
        to[CH_LIFT] = DOWN.channels[CH_LIFT];
        check_step_response(&STAND_GRAB, &to, dt, 8.0);
        // Stand up (the lift target sits on its upper limit).
        check_step_response(&DOWN, &STAND_GRAB.channels, dt, 8.0);
        // Small steps: the linear, unsaturated regime.
        let mut small = STAND_GRAB.channels;
        small[CH_LIFT] -= 0.01;
        small.iter_mut().skip(1).for_each(|q| *q += 0.02);
        check_step_response(&STAND_GRAB, &small, dt, 3.0);
    }
}

#[test]
fn servo_follows_a_min_jerk_reference_smoothly() {
    let model = AvatarModel::default();
    let seg = MinJerk::new(STAND_GRAB.channels, DOWN.channels, 3.0).unwrap();
    let dt = 0.002;
    for feed_forward in [true, false] {
        let mut d = AvatarData::at_keyframe(&model, &STAND_GRAB).unwrap();
        let mut prev = d.torso_lin_acc.z;
        let (mut max_jump, mut max_err) = (0.0f64, 0.0f64);
        for k in 1..=2500 {
            let r = seg.sample(k as f64 * dt);
            if feed_forward {
                d.set_reference(&model, &r.pos, &r.vel, &r.acc).unwrap();
            } else {
                d.set_targets(&model, &r.pos).unwrap();
            }
            servo_step(&model, &mut d, dt).unwrap();
            max_jump = max_jump.max((d.torso_lin_acc.z - prev).abs());
            prev = d.torso_lin_acc.z;
            max_err = max_err.max((d.q[CH_LIFT] - r.pos[CH_LIFT]).abs());
        }
        // Continuous acceleration: its per-step change is far below the limit.
        assert!(
            max_jump < 0.02,
            "torso acceleration jumps by {max_jump} m/s² in one step"
        );
        assert!((d.q[CH_LIFT] - -0.67).abs() < 1e-3);
        if feed_forward {
            assert!(max_err < 2e-3, "lift lags the reference by {max_err} m");
        } else {
            // A set-point servo lags a ramp by 2·v/ω: 2 · 0.42 / 6 = 0.14 m at the peak squat speed.
            assert!((0.1..0.15).contains(&max_err), "lift lag {max_err} m");
        }
        println!("min-jerk squat, feed-forward {feed_forward}: lag {max_err:.2e} m, accel step {max_jump:.2e}");
    }
    let mut d = AvatarData::new(&model);
    assert!(servo_step(&model, &mut d, 0.0).is_err());
    assert!(d
        .set_reference(&model, &[0.0; 7], &[f64::NAN; 7], &[0.0; 7])
        .is_err());
}

#[test]
fn apparent_gravity_in_the_base_frame() {
    let (model, mut d) = at(&STAND_GRAB);
    let g = d.mount_apparent_gravity(Side::MAIN, &GRAVITY);
    // Base z is tilted 45° outward: gravity has equal −z and −y (towards the worker's midline) parts.
    let s = 9.81 * std::f64::consts::FRAC_1_SQRT_2;
    assert!((g - Vector3::new(0.0, -s, -s)).norm() < 1e-9, "{g:?}");
    // Accelerating downwards at 2 m/s² lightens the arm.
    d.qdd[CH_LIFT] = -2.0;
    avatar_kinematics(&model, &mut d);
    let g = d.mount_apparent_gravity(Side::MAIN, &GRAVITY);
    assert!((g.norm() - 7.81).abs() < 1e-9);
    assert_eq!(d.mount_ang_vel(Side::MAIN), Vector3::zeros());
    assert_eq!(d.mount_ang_acc(Side::SECONDARY), Vector3::zeros());
}

// ---- reach IK -----------------------------------------------------------------------------------------

#[test]
fn hand_fk_matches_full_kinematics_and_jacobian_matches_finite_differences() {
    let model = AvatarModel::default();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let mut q = [0.0; NUM_CHANNELS];
        for (v, c) in q.iter_mut().zip(&model.channels) {
            *v = rng.random_range(c.lower..=c.upper);
        }
        let mut d = AvatarData::new(&model);
        d.set_state(&model, &q).unwrap();
        for side in Side::BOTH {
            let ch = side.arm_channels();
            let qa = [q[ch[0]], q[ch[1]], q[ch[2]]];
            let (pos, jac) = hand_position_jacobian(&model, q[CH_LIFT], side, qa);
            assert_near("hand FK", pos, d.hand(side), 1e-12);
            let h = 1e-6;
            for k in 0..3 {
                let (mut qp, mut qm) = (qa, qa);
                qp[k] += h;
                qm[k] -= h;
                let fd = (hand_position(&model, q[CH_LIFT], side, qp)
                    - hand_position(&model, q[CH_LIFT], side, qm))
                    / (2.0 * h);
                assert!(
                    (fd - jac.column(k)).norm() < 1e-7,
                    "column {k}: {fd:?} vs {:?}",
                    jac.column(k)
                );
            }
        }
    }
}

#[test]
fn reach_ik_round_trip() {
    let model = AvatarModel::default();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut worst = 0.0f64;
    for trial in 0..300 {
        let side = Side::BOTH[trial % 2];
        let lift = rng.random_range(-0.75..=0.0);
        let ch = side.arm_channels();
        let q_true: [f64; 3] = std::array::from_fn(|k| {
            let c = &model.channels[ch[k]];
            rng.random_range(c.lower..=c.upper)
        });
        let target = hand_position(&model, lift, side, q_true);
        let q_init: [f64; 3] = std::array::from_fn(|k| q_true[k] + rng.random_range(-0.4..=0.4));
        let (q, residual) = solve_hand_reach(&model, lift, side, target, q_init);
        let check = (hand_position(&model, lift, side, q) - target).norm();
        assert!((check - residual).abs() < 1e-12);
        assert!(
            residual < 1e-3,
            "trial {trial}: residual {residual} m (q_true {q_true:?}, q {q:?})"
        );
        for k in 0..3 {
            let c = &model.channels[ch[k]];
            assert!(q[k] >= c.lower && q[k] <= c.upper);
        }
        worst = worst.max(residual);
    }
    println!("reach IK round trip: worst residual {worst:.2e} m");
}

#[test]
fn reach_ik_moves_the_hand_between_keyframes() {
    // From the hanging pose to the stand_holdup2 left hand (the "hold" pose), starting nearby.
    let (model, d) = at(&STAND_HOLDUP2);
    let target = d.hand(Side::Left) + Vector3::new(0.0, 0.0, 0.05);
    let (q, res) = solve_hand_reach(&model, 0.0, Side::Left, target, [0.209, 0.209, 0.2]);
    assert!(res < 1e-4, "residual {res}");
    assert_near(
        "reached",
        hand_position(&model, 0.0, Side::Left, q),
        target,
        1e-4,
    );
    // Out of reach: best effort, positive residual, in range.
    let (q, res) = solve_hand_reach(
        &model,
        0.0,
        Side::Right,
        p(2.0, 0.0, 1.0),
        [0.6, -0.52, -1.05],
    );
    assert!(res > 1.0 && q.iter().all(|v| v.is_finite()));
    let (_, res) = solve_hand_reach(
        &model,
        0.0,
        Side::Right,
        p(f64::NAN, 0.0, 1.0),
        [0.6, -0.52, -1.05],
    );
    assert_eq!(res, f64::INFINITY);
}

// ---- motion primitives ------------------------------------------------------------------------------------

#[test]
fn min_jerk_boundary_conditions() {
    assert_eq!(min_jerk_profile(0.0), (0.0, 0.0, 0.0));
    let (s, ds, dds) = min_jerk_profile(1.0);
    assert!((s - 1.0).abs() < 1e-15 && ds.abs() < 1e-15 && dds.abs() < 1e-12);
    let (s, ds, dds) = min_jerk_profile(0.5);
    assert!((s - 0.5).abs() < 1e-15 && (ds - 1.875).abs() < 1e-12 && dds.abs() < 1e-12);

    let seg = MinJerk::new(STAND_GRAB.channels, STAND_HOLDUP.channels, 2.0).unwrap();
    let a = seg.sample(0.0);
    let b = seg.sample(2.0);
    assert_eq!(a.pos, STAND_GRAB.channels);
    for i in 0..NUM_CHANNELS {
        assert!((b.pos[i] - STAND_HOLDUP.channels[i]).abs() < 1e-14);
        for v in [a.vel[i], a.acc[i], b.vel[i], b.acc[i]] {
            assert!(v.abs() < 1e-12);
        }
    }
    // Held outside [0, T].
    assert_eq!(seg.sample(-1.0).pos, STAND_GRAB.channels);
    assert_eq!(seg.sample(5.0).pos, seg.sample(2.0).pos);
    assert!(seg.is_done(2.0) && !seg.is_done(1.9));
    // Velocity and acceleration are the derivatives of position.
    let h = 1e-5;
    for t in [0.3, 0.9, 1.4] {
        let (m, c, pl) = (seg.sample(t - h), seg.sample(t), seg.sample(t + h));
        for i in 1..NUM_CHANNELS {
            assert!(((pl.pos[i] - m.pos[i]) / (2.0 * h) - c.vel[i]).abs() < 1e-7);
            assert!(((pl.vel[i] - m.vel[i]) / (2.0 * h) - c.acc[i]).abs() < 1e-6);
        }
    }
    assert!(MinJerk::new(STAND_GRAB.channels, DOWN.channels, 0.0).is_err());
}

#[test]
fn tremor_is_deterministic_per_seed_and_bounded() {
    let cfg = TremorConfig::default();
    let a = Tremor::new(&mut ChaCha8Rng::seed_from_u64(3), &cfg).unwrap();
    let b = Tremor::new(&mut ChaCha8Rng::seed_from_u64(3), &cfg).unwrap();
    let c = Tremor::new(&mut ChaCha8Rng::seed_from_u64(4), &cfg).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.components.len(), 18);
    assert!(a
        .components
        .iter()
        .all(|k| (4.0..=10.0).contains(&k.freq_hz) && k.channel != CH_LIFT));
    let back: Tremor = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
    assert_json_near(
        &serde_json::to_value(&back).unwrap(),
        &serde_json::to_value(&a).unwrap(),
    );
    assert!(Tremor::new(
        &mut ChaCha8Rng::seed_from_u64(3),
        &TremorConfig {
            components: 0,
            ..cfg
        }
    )
    .is_err());

    // Hand excursion around stand_grab over 3 s: about the configured 1.5 mm.
    let model = AvatarModel::default();
    let mut worst = [0.0f64; 2];
    for k in 0..3000 {
        let t = k as f64 * 0.001;
        let off = a.offsets(t);
        assert_eq!(off, b.offsets(t));
        assert_eq!(off[CH_LIFT], 0.0);
        assert!(off.iter().all(|v| v.abs() <= cfg.amplitude_rad + 1e-15));
        let mut q = STAND_GRAB.channels;
        a.add_to(t, &mut q);
        for side in Side::BOTH {
            let ch = side.arm_channels();
            let base = hand_position(
                &model,
                0.0,
                side,
                [
                    STAND_GRAB.channels[ch[0]],
                    STAND_GRAB.channels[ch[1]],
                    STAND_GRAB.channels[ch[2]],
                ],
            );
            let moved = hand_position(&model, 0.0, side, [q[ch[0]], q[ch[1]], q[ch[2]]]);
            worst[side.index()] = worst[side.index()].max((moved - base).norm());
        }
    }
    println!(
        "tremor peak hand excursion (1.5 mm config): right {:.2} mm, left {:.2} mm",
        worst[0] * 1e3,
        worst[1] * 1e3
    );
    for w in worst {
        assert!((0.0005..=0.003).contains(&w), "hand excursion {w} m");
    }
}

// ---- allocation-free step ------------------------------------------------------------------------------------

#[test]
fn per_step_functions_do_not_allocate() {
    let model = AvatarModel::default();
    let mut d = AvatarData::at_keyframe(&model, &STAND_GRAB).unwrap();
    let seg = MinJerk::new(STAND_GRAB.channels, DOWN.channels, 2.0).unwrap();
    let tremor = Tremor::new(&mut ChaCha8Rng::seed_from_u64(1), &TremorConfig::default()).unwrap();
    let n = allocations_in(|| {
        for k in 0..100 {
            let t = k as f64 * 0.01;
            let mut target = seg.sample(t).pos;
            tremor.add_to(t, &mut target);
            d.set_targets(&model, &target).unwrap();
            let r = seg.sample(t);
            d.set_reference(&model, &r.pos, &r.vel, &r.acc).unwrap();
            servo_step(&model, &mut d, 0.01).unwrap();
            avatar_kinematics(&model, &mut d);
            let _ = tremor.offsets(t);
            let _ = solve_hand_reach(
                &model,
                d.q[CH_LIFT],
                Side::Right,
                p(0.2, -0.2, 0.5),
                [0.6, -0.52, -1.05],
            );
            let _ = d.mount_apparent_gravity(Side::MAIN, &GRAVITY);
        }
    });
    assert_eq!(n, 0, "{n} allocations in the step");
}

// ---- per-step frames ------------------------------------------------------------------------------------

/// `avatar_frames` (every physics step) poses only the bodies the physics reads: with every other body's
/// pose garbage, the hands, mounts and torso come out bit-identical to the full kinematics, and
/// `avatar_geom_poses` (once per env step) then completes every body and geom, bit-identical too.
#[test]
fn per_step_frames_need_only_their_bodies_and_the_geom_pass_completes_the_rest() {
    let model = AvatarModel::default();
    // The bodies off the chains to the hands, the torso and the mounts (docs/avatar.md's tree).
    let skipped: Vec<usize> = [
        "head",
        "waist_lower",
        "pelvis",
        "thigh_right",
        "shin_right",
        "thigh_left",
        "shin_left",
    ]
    .map(|name| model.body_index(name).unwrap())
    .to_vec();
    let garbage = nalgebra::Isometry3::translation(f64::NAN, 0.0, 0.0);
    for from in KEYFRAMES {
        for to in KEYFRAMES {
            let mut full = AvatarData::at_keyframe(&model, &from).unwrap();
            full.set_targets(&model, &to.channels).unwrap();
            let mut split = full.clone();
            for _ in 0..50 {
                servo_step(&model, &mut full, 0.002).unwrap();
                for &b in &skipped {
                    split.world_from_body[b] = garbage;
                }
                servo_step_frames(&model, &mut split, 0.002).unwrap();
                assert_eq!(split.hand_pos, full.hand_pos);
                assert_eq!(split.world_from_mount, full.world_from_mount);
                assert_eq!(
                    split.world_from_torso(&model),
                    full.world_from_torso(&model)
                );
                assert_eq!(split.torso_lin_vel, full.torso_lin_vel);
                assert_eq!(split.torso_lin_acc, full.torso_lin_acc);
                avatar_geom_poses(&model, &mut split);
                assert_eq!(split.world_from_body, full.world_from_body);
                assert_eq!(split.world_from_geom, full.world_from_geom);
            }
        }
    }
}
