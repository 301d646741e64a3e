//! The `ee_delta` control mode (docs/action.md#ee_delta-task-space-control): commanded TCP
//! displacements and rotations are followed, the swivel turns the elbow, a zero action holds, limits
//! hold under saturated random actions, bad values raise and change nothing, snapshots continue
//! bit-identically, the batch env runs it, and the expert succeeds in it.

use env_core::control::differential_ik::ArmFrames;
use env_core::env::action::SWIVEL_CHANNEL;
use env_core::env::batch::BatchEnv;
use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::expert::{Expert, ExpertOptions};
use env_core::math::rotation_vector;
use env_core::task::TaskVariant;
use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

const ZERO: [f32; ACTION_SIZE] = [0.0; ACTION_SIZE];

fn ee_config(task: TaskVariant) -> EnvConfig {
    let mut config = EnvConfig::for_task(task);
    config.control_mode = ControlMode::EeDelta;
    config
}

/// A Reach env (stage 2: the worker squats still) without randomisation, reset.
fn reach_env() -> Env {
    let mut config = ee_config(TaskVariant::Reach);
    config.randomization.enabled = false;
    let mut env = Env::new(config).unwrap();
    env.reset(0, ResetOptions::default()).unwrap();
    env
}

/// The measured TCP pose of arm `a` in the world.
fn tcp(env: &Env, a: usize) -> Isometry3<f64> {
    let data = &env.world().data;
    data.world_from_base[a] * data.arms[a].base_from_tool
}

/// Steps `env` `n` times with `action`, asserting that the episode runs on.
fn run(env: &mut Env, action: &[f32; ACTION_SIZE], n: usize) {
    for _ in 0..n {
        let r = env.step(action).unwrap();
        assert!(!r.terminated && !r.truncated, "episode ended: {:?}", r.info);
    }
}

/// A Reach env (no randomisation) with the main arm away from its folded pose and limits: the
/// expert's first 110 steps (toward its pre-grasp pose above the tube), then 10 steps holding.
fn posed_env() -> Env {
    let mut env = reach_env();
    let mut expert = Expert::new(env.config(), ExpertOptions::default()).unwrap();
    let mut action = ZERO;
    for _ in 0..110 {
        expert.act(env.observation(), &mut action);
        env.step(&action).unwrap();
    }
    run(&mut env, &ZERO, 10);
    env
}

/// The measured TCP's translation and rotation vector (world) from `before` to `after`.
fn displacement(before: &Isometry3<f64>, after: &Isometry3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        after.translation.vector - before.translation.vector,
        rotation_vector(&(after.rotation * before.rotation.inverse())),
    )
}

/// Commands `fraction` × the maximum on `channel` (0–2 translation, 3–5 rotation) of the main arm
/// for 5 steps, then holds for 5; returns the commanded and the measured (translation, rotation).
fn follow(channel: usize, fraction: f32) -> ([Vector3<f64>; 2], [Vector3<f64>; 2]) {
    let mut env = posed_env();
    let [t, r] = env.config().max_ee_delta;
    let before = tcp(&env, 0);
    let mut action = ZERO;
    action[channel] = fraction;
    run(&mut env, &action, 5);
    run(&mut env, &ZERO, 5);
    let mut commanded = [Vector3::zeros(); 2];
    let (kind, k) = (channel / 3, channel % 3);
    commanded[kind][k] = 5.0 * f64::from(fraction) * [t, r][kind];
    let (dt, dr) = displacement(&before, &tcp(&env, 0));
    (commanded, [dt, dr])
}

/// An unobstructed commanded TCP translation along each world axis, either way, moves the measured
/// TCP by it within 10 % over 5 steps (then 5 steps holding), and hardly turns it.
#[test]
fn commanded_translation_is_followed() {
    for channel in 0..3 {
        // 0.25 × 0.02 m per 0.02 s step = 0.25 m/s: within the joint velocity limits here (0.4 m/s
        // along x would ask 1.8 rad/s of J4, limit 1.40; the TCP then moves slower, on its path).
        for fraction in [-0.25, 0.25] {
            let (commanded, measured) = follow(channel, fraction);
            let error = (measured[0] - commanded[0]).norm();
            let what = format!("channel {channel} × {fraction}: measured {measured:?}");
            assert!(error <= 0.1 * commanded[0].norm(), "{what}");
            assert!(measured[1].norm() < 0.02, "{what}");
        }
    }
}

/// An unobstructed commanded TCP rotation about each world axis, either way, turns the measured TCP
/// by it within 10 % over 5 steps (then 5 steps holding), and hardly moves it.
#[test]
fn commanded_rotation_is_followed() {
    for channel in 3..6 {
        // 0.3 × 0.06 rad per step = 0.9 rad/s.
        for fraction in [-0.3, 0.3] {
            let (commanded, measured) = follow(channel, fraction);
            let error = (measured[1] - commanded[1]).norm();
            let what = format!("channel {channel} × {fraction}: measured {measured:?}");
            assert!(error <= 0.1 * commanded[1].norm(), "{what}");
            assert!(measured[0].norm() < 0.005, "{what}");
        }
    }
}

/// A zero action holds: over 100 steps the TCP of the joint targets stays where it was (the
/// reference is the targets' own pose: only the null-space term's second-order residual, ≈ 14 µm,
/// moves it) and the measured TCP with it.
#[test]
fn zero_action_holds() {
    let mut env = posed_env();
    let model = env.world().model.arm.clone();
    let target_tcp = |env: &Env| ArmFrames::new(&model, &env.state().unwrap().joint_target[0]).tool;
    let (before, measured_before) = (target_tcp(&env), tcp(&env, 0));
    run(&mut env, &ZERO, 100);
    let (dt, dr) = displacement(&before, &target_tcp(&env));
    assert!(
        dt.norm() < 1e-4 && dr.norm() < 1e-3,
        "targets' TCP drifted {dt:?} {dr:?}"
    );
    let (dt, dr) = displacement(&measured_before, &tcp(&env, 0));
    assert!(
        dt.norm() < 1e-3 && dr.norm() < 1e-2,
        "measured TCP drifted {dt:?} {dr:?}"
    );
}

/// Saturated random actions (every channel ±1, held for 1–20 steps) for 10 000 steps, episodes
/// reset as they end: no NaN, the joint targets inside the joint ranges and moving at most the
/// velocity limit per step, the joints in range.
#[test]
fn limits_hold_under_saturated_random_actions() {
    let mut config = ee_config(TaskVariant::Reach);
    config.terminate_on_contact = false;
    let mut env = Env::new(config.clone()).unwrap();
    let arm = env.world().model.arm.clone();
    let period = config.dt * config.frame_skip as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    env.reset(0, ResetOptions::default()).unwrap();
    let mut action = ZERO;
    let (mut worst_excess, mut resets) = (0.0f64, 0);
    for step in 0..10_000 {
        if step % rng.random_range(1..=20) == 0 {
            action = std::array::from_fn(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 });
        }
        let before = env.state().unwrap().joint_target;
        let r = env.step(&action).unwrap();
        assert!(r.info.error.is_none(), "step {step}: {:?}", r.info.error);
        assert!(
            env.observation().iter().all(|v| v.is_finite()),
            "step {step}"
        );
        let s = env.state().unwrap();
        for (a, before) in before.iter().enumerate() {
            for (j, before) in before.iter().enumerate() {
                let (t, q) = (s.joint_target[a][j], s.arms[a].q[j]);
                assert!(
                    t >= arm.lower[j] && t <= arm.upper[j],
                    "step {step} arm {a} J{j}: {t}"
                );
                let moved = (t - before).abs();
                let limit = arm.velocity_limit[j] * period;
                assert!(
                    moved <= limit * (1.0 + 1e-9),
                    "step {step} arm {a} J{j}: {moved} > {limit}"
                );
                worst_excess = worst_excess.max(arm.lower[j] - q).max(q - arm.upper[j]);
            }
        }
        if r.terminated || r.truncated {
            env.reset(step as u64, ResetOptions::default()).unwrap();
            resets += 1;
        }
    }
    println!("resets {resets}, worst joint excess over its range {worst_excess:e} rad");
    assert!(
        worst_excess < 0.01,
        "a joint left its range by {worst_excess} rad"
    );
}

/// The swivel channel turns the elbow about the shoulder–wrist line, counter-clockwise about the
/// shoulder → wrist direction for +1, by channel × `max_ee_swivel` per step, without moving the TCP.
#[test]
fn swivel_turns_the_elbow_and_holds_the_tcp() {
    for sign in [-1.0f32, 1.0] {
        let mut env = posed_env();
        let model = env.world().model.arm.clone();
        let frames = |env: &Env| ArmFrames::new(&model, &env.state().unwrap().joint_target[0]);
        let before = frames(&env);
        let mut action = ZERO;
        action[SWIVEL_CHANNEL] = 0.5 * sign;
        run(&mut env, &action, 5);
        let after = frames(&env);
        let (dt, dr) = displacement(&before.tool, &after.tool);
        assert!(
            dt.norm() < 1e-4 && dr.norm() < 1e-3,
            "TCP moved {dt:?} {dr:?}"
        );
        // Signed angle of the elbow about the shoulder (J2) → wrist (J6) line.
        let elbow_perp = |f: &ArmFrames| {
            let axis = (f.origin[6] - f.origin[2]).normalize();
            let r = f.origin[4] - f.origin[2];
            (axis, r - axis * r.dot(&axis))
        };
        let ((axis, r0), (_, r1)) = (elbow_perp(&before), elbow_perp(&after));
        let angle = axis.dot(&r0.cross(&r1)).atan2(r0.dot(&r1));
        let commanded = 5.0 * 0.5 * f64::from(sign) * env.config().max_ee_swivel;
        assert!(
            (angle - commanded).abs() <= 0.1 * commanded.abs(),
            "swivel {angle} rad, commanded {commanded}"
        );
    }
}

/// Bad values raise and change nothing: a NaN or wrongly sized action (the state is unchanged), and
/// `max_ee_delta` / `max_ee_swivel` outside their ranges (the error names the field).
#[test]
fn bad_values_raise_and_change_nothing() {
    let mut env = reach_env();
    env.step(&ZERO).unwrap();
    let before = env.get_state().unwrap();
    let mut action = ZERO;
    action[3] = f32::NAN;
    assert!(env.step(&action).is_err());
    assert!(env.step(&ZERO[..15]).is_err());
    assert_eq!(
        env.get_state().unwrap(),
        before,
        "a refused action changed the state"
    );
    for (overrides, field) in [
        (r#"{"max_ee_delta": [0.0, 0.1]}"#, "max_ee_delta"),
        (r#"{"max_ee_delta": [0.02, -0.1]}"#, "max_ee_delta"),
        (r#"{"max_ee_delta": [2.0, 0.1]}"#, "max_ee_delta"),
        (r#"{"max_ee_swivel": 0.0}"#, "max_ee_swivel"),
        (r#"{"control_mode": "ee"}"#, "config"),
    ] {
        let e = EnvConfig::from_overrides(TaskVariant::Reach, overrides).unwrap_err();
        assert!(e.to_string().contains(field), "{overrides}: {e}");
    }
    let e = env_core::env::ControlMode::parse("ee")
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"ee_delta\""), "{e}");
}

/// A snapshot taken mid-episode in `ee_delta` continues bit-identically.
#[test]
fn snapshot_continues_identically() {
    let mut env = reach_env();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut random =
        || -> [f32; ACTION_SIZE] { std::array::from_fn(|_| rng.random_range(-1.0..=1.0)) };
    for _ in 0..20 {
        env.step(&random()).unwrap();
    }
    let snapshot = env.get_state().unwrap();
    let actions: Vec<_> = (0..30).map(|_| random()).collect();
    let mut copy = Env::new(env.config().clone()).unwrap();
    copy.set_state(&snapshot).unwrap();
    for (k, a) in actions.iter().enumerate() {
        let (r1, r2) = (env.step(a).unwrap(), copy.step(a).unwrap());
        assert_eq!(r1.reward.to_bits(), r2.reward.to_bits(), "step {k}");
        let bits = |e: &Env| {
            e.observation()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&env), bits(&copy), "step {k}");
    }
    assert_eq!(env.get_state().unwrap(), copy.get_state().unwrap());
}

/// The batch env runs `ee_delta` and steps each env exactly as a single env does.
#[test]
fn batch_env_runs_ee_delta() {
    let config = ee_config(TaskVariant::Reach);
    let mut batch = BatchEnv::new(config.clone(), 2, 1).unwrap();
    batch.reset_all(4).unwrap();
    let mut single = Env::new(config).unwrap();
    let first_seed_obs = batch.env(0).observation().to_vec();
    single.reset(4, ResetOptions::default()).unwrap();
    assert_eq!(
        single.observation(),
        &first_seed_obs[..],
        "batch env 0 resets with seed 4"
    );
    let size = batch.obs_size();
    let (mut obs, mut reward) = (vec![0.0; 2 * size], [0.0; 2]);
    let (mut terminated, mut truncated) = ([false; 2], [false; 2]);
    let mut action = [0.0f32; 2 * ACTION_SIZE];
    action[0] = 0.3;
    action[ACTION_SIZE + 4] = -0.3;
    for _ in 0..10 {
        batch
            .step(
                &action,
                &mut obs,
                &mut reward,
                &mut terminated,
                &mut truncated,
            )
            .unwrap();
        single.step(&action[..ACTION_SIZE]).unwrap();
        assert_eq!(&obs[..size], single.observation());
    }
}

/// The expert succeeds in `ee_delta` (one seed per id here; docs/action.md has 35 episodes).
#[test]
fn expert_succeeds_in_ee_delta() {
    for task in [TaskVariant::Reach, TaskVariant::Trace, TaskVariant::Secure] {
        let config = ee_config(task);
        let mut env = Env::new(config.clone()).unwrap();
        let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
        expert_episode(&mut env, &mut expert, 10_000, |_, _, _| {});
        let s = env.state().unwrap();
        assert!(s.status.success, "{task:?}: {:?}", s.status.failure);
        assert!(
            s.metrics.max_tracking_error_yz <= 0.02,
            "{task:?}: {:?}",
            s.metrics
        );
    }
}

/// The swivel direction, over random configurations: the TCP stands still to first order
/// (`J n_ψ = 0`), the elbow turns at +1 rad per unit about the shoulder → wrist line (checked by
/// finite differences of the forward kinematics), and it is continuous (a nearby configuration gives
/// a nearby direction).
#[test]
fn swivel_direction_is_a_unit_swivel_null_motion() {
    use env_core::control::differential_ik::swivel_direction;
    let model = env_core::model::ArmModel::gen3();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    // The elbow's angle about the line of the configuration `at` (fixed while the joints move: ψ̇
    // is the instantaneous rate about the current shoulder–wrist line).
    let elbow_angle = |f: &ArmFrames, at: &ArmFrames| {
        let axis = (at.origin[6] - at.origin[2]).normalize();
        let r0 = at.origin[4] - at.origin[2];
        let reference = r0 - axis * r0.dot(&axis);
        let r = f.origin[4] - f.origin[2];
        let perp = r - axis * r.dot(&axis);
        axis.dot(&reference.cross(&perp))
            .atan2(reference.dot(&perp))
    };
    let (mut defined, mut worst) = (0, 0.0f64);
    for case in 0..500 {
        let q: [f64; 7] = std::array::from_fn(|j| {
            let (lo, hi) = (model.lower[j].max(-3.0), model.upper[j].min(3.0));
            rng.random_range(lo..hi)
        });
        let f = ArmFrames::new(&model, &q);
        let Some(n) = swivel_direction(&f) else {
            continue;
        };
        defined += 1;
        assert!(
            (f.jacobian * n).amax() < 1e-9 * n.amax().max(1.0),
            "case {case}"
        );
        let eps = 1e-6;
        let moved: [f64; 7] = std::array::from_fn(|j| q[j] + eps * n[j]);
        let g = ArmFrames::new(&model, &moved);
        let swivel = elbow_angle(&g, &f) - elbow_angle(&f, &f);
        let rate_error = (swivel / eps - 1.0).abs();
        worst = worst.max(rate_error);
        assert!(
            rate_error < 1e-3,
            "case {case}: {} rad per unit",
            swivel / eps
        );
        let (dt, _) = displacement(&f.tool, &g.tool);
        assert!(
            dt.norm() < 1e-9 * n.amax().max(1.0),
            "case {case}: TCP moved {dt:?}"
        );
        let near: [f64; 7] = std::array::from_fn(|j| q[j] + 1e-7);
        let m = swivel_direction(&ArmFrames::new(&model, &near)).unwrap();
        assert!(
            (m - n).amax() < 1e-4 * n.amax().max(1.0),
            "case {case}: jumps"
        );
    }
    assert!(
        defined > 400,
        "defined in only {defined} of 500 configurations"
    );
}
