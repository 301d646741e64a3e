//! The environment end to end: every variant, determinism, state round trips, the tube's physics,
//! long random runs, bad input, configuration errors, control modes, clipping and the batch env.

use env_core::env::batch::BatchEnv;
use env_core::env::{
    world, ControlMode, Env, EnvConfig, Failure, ResetOptions, RewardTerms, SimState, ACTION_SIZE,
};
use env_core::scene::grasp::Holder;
use env_core::task::{Stage, TaskVariant};
use env_core::Error;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VARIANTS: [TaskVariant; 4] = [
    TaskVariant::Assembly,
    TaskVariant::Reach,
    TaskVariant::Trace,
    TaskVariant::Secure,
];
const ZERO: [f32; ACTION_SIZE] = [0.0; ACTION_SIZE];

fn env(task: TaskVariant) -> Env {
    Env::new(EnvConfig::for_task(task)).unwrap()
}

fn at(stage: usize) -> ResetOptions {
    ResetOptions { stage: Some(stage) }
}

fn random_action(rng: &mut ChaCha8Rng) -> [f32; ACTION_SIZE] {
    std::array::from_fn(|_| rng.random_range(-1.0f32..=1.0))
}

fn bits(obs: &[f32]) -> Vec<u32> {
    obs.iter().map(|v| v.to_bits()).collect()
}

fn state(env: &Env) -> SimState {
    env.state().unwrap().clone()
}

/// Replaces the env's state by `edit`ed copy, through the public JSON API.
fn edit_state(env: &mut Env, edit: impl FnOnce(&mut SimState)) {
    let mut s = state(env);
    edit(&mut s);
    let snapshot = env_core::env::snapshot::encode(env.config().task, &s).unwrap();
    env.set_state(&snapshot).unwrap();
}

#[test]
fn every_variant_resets_and_steps_from_each_of_its_stages() {
    for task in VARIANTS {
        let mut env = env(task);
        for n in task.first_stage().number()..=task.last_stage().number() {
            let obs = env.reset(3, at(n)).unwrap().to_vec();
            assert_eq!(obs.len(), env.layout().size);
            assert!(
                obs.iter().all(|v| v.is_finite()),
                "{task:?} stage {n}: non-finite observation after reset"
            );
            assert_eq!(env.state().unwrap().stage.number(), n);
            for _ in 0..20 {
                let r = env.step(&ZERO).unwrap();
                assert!(r.reward.is_finite());
                assert!(env.observation().iter().all(|v| v.is_finite()));
                if r.terminated || r.truncated {
                    break;
                }
            }
        }
        // The default start is the variant's first stage.
        env.reset(0, ResetOptions::default()).unwrap();
        assert_eq!(env.state().unwrap().stage, task.first_stage());
    }
}

/// Bug (reported): `reset(stage 8)` never finds a collision-free IK solution for the secondary arm.
#[test]

fn reset_at_install_stage() {
    for task in [TaskVariant::Assembly, TaskVariant::Secure] {
        let mut env = env(task);
        for seed in 0..5 {
            env.reset(seed, at(8)).unwrap();
            assert!(env.state().unwrap().grasps.holds(Holder::SecondaryGripper));
        }
    }
}

/// Runs `steps` seeded random actions (resetting with the next seed when an episode ends) and returns
/// every observation's bits and every reward's bits.
fn trajectory(task: TaskVariant, seed: u64, steps: usize) -> (Vec<Vec<u32>>, Vec<u64>) {
    let mut env = env(task);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xAC71);
    let mut obs = vec![bits(env.reset(seed, ResetOptions::default()).unwrap())];
    let mut rewards = Vec::new();
    let mut episode_seed = seed;
    for _ in 0..steps {
        let r = env.step(&random_action(&mut rng)).unwrap();
        rewards.push(r.reward.to_bits());
        obs.push(bits(env.observation()));
        if r.terminated || r.truncated {
            episode_seed += 1000;
            obs.push(bits(
                env.reset(episode_seed, ResetOptions::default()).unwrap(),
            ));
        }
    }
    (obs, rewards)
}

#[test]
fn same_seed_gives_bit_identical_episodes_and_different_seeds_differ() {
    for task in [TaskVariant::Assembly, TaskVariant::Trace] {
        let a = trajectory(task, 7, 500);
        let b = trajectory(task, 7, 500);
        assert!(
            a.0 == b.0,
            "{task:?}: observations differ for the same seed"
        );
        assert!(a.1 == b.1, "{task:?}: rewards differ for the same seed");
        let c = trajectory(task, 8, 500);
        assert!(
            a.0[0] != c.0[0],
            "{task:?}: seeds 7 and 8 start identically (randomisation off?)"
        );
        assert!(a.0 != c.0);
    }
}

#[test]
fn get_state_set_state_round_trip_continues_identically() {
    for (task, stage) in [
        (TaskVariant::Assembly, 1),
        (TaskVariant::Trace, 3),
        (TaskVariant::Secure, 7),
    ] {
        let mut original = env(task);
        original.reset(11, at(stage)).unwrap();
        // Right after a reset (metrics still hold +∞) the state must round-trip too.
        let fresh = original.get_state().unwrap();
        let mut restored = env(task);
        restored.set_state(&fresh).unwrap();
        assert!(
            restored.get_state().unwrap() == fresh,
            "{task:?}: state after reset does not round-trip"
        );

        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut actions = Vec::new();
        for _ in 0..150 {
            let mut a = random_action(&mut rng);
            a.iter_mut().for_each(|v| *v *= 0.05); // gentle, so the episode lasts
            a[7] = 1.0; // grippers closed: a held tube stays held
            a[15] = 1.0;
            actions.push(a);
        }
        for a in &actions[..50] {
            let r = original.step(a).unwrap();
            assert!(
                !(r.terminated || r.truncated),
                "{task:?}: episode ended before the snapshot"
            );
        }
        let snapshot = original.get_state().unwrap();
        let mut restored = env(task);
        restored.set_state(&snapshot).unwrap();
        assert!(
            bits(restored.observation()) == bits(original.observation()),
            "{task:?}: observation after set_state"
        );
        for (k, a) in actions[50..].iter().enumerate() {
            let r1 = original.step(a);
            let r2 = restored.step(a);
            match (r1, r2) {
                (Ok(r1), Ok(r2)) => {
                    assert_eq!(
                        r1.reward.to_bits(),
                        r2.reward.to_bits(),
                        "{task:?}: reward differs at step {k}"
                    );
                    assert_eq!((r1.terminated, r1.truncated), (r2.terminated, r2.truncated));
                    assert!(
                        bits(original.observation()) == bits(restored.observation()),
                        "{task:?}: obs at step {k}"
                    );
                }
                (Err(e1), Err(e2)) => assert_eq!(e1, e2),
                (r1, r2) => panic!("{task:?}: step {k}: {:?} vs {:?}", r1.err(), r2.err()),
            }
        }
        assert!(
            original.get_state().unwrap() == restored.get_state().unwrap(),
            "{task:?}: final states differ"
        );
        // Restoring into the same env rewinds it.
        original.set_state(&snapshot).unwrap();
        assert!(original.get_state().unwrap() == snapshot);
    }
}

#[test]
fn set_state_rejects_garbage_and_changes_nothing() {
    let mut env = env(TaskVariant::Reach);
    env.reset(0, ResetOptions::default()).unwrap();
    let before = env.get_state().unwrap();
    assert!(matches!(
        env.set_state("{not json"),
        Err(Error::InvalidState(_))
    ));
    assert!(matches!(env.set_state("{}"), Err(Error::InvalidState(_))));
    assert_eq!(env.get_state().unwrap(), before);
}

fn drift(a: &SimState, b: &SimState) -> f64 {
    (a.tube.position - b.tube.position).norm()
}

#[test]
fn untouched_tube_stays_still() {
    // Assembly stage 1, first second: the worker squats, the tube lies on the floor unheld.
    let mut env = env(TaskVariant::Assembly);
    env.reset(2, at(1)).unwrap();
    let start = state(&env);
    assert_eq!(start.grasps.count(), 0);
    for _ in 0..50 {
        env.step(&ZERO).unwrap();
        assert_eq!(env.state().unwrap().grasps.count(), 0);
    }
    assert!(drift(&start, env.state().unwrap()) < 1e-3);

    // Reach start with the right hand's grasp removed and its hand open: nobody can hold the tube
    // (zero action = gripper target 0.5, below the capture threshold). 10 s, asleep and awake.
    for asleep in [true, false] {
        let mut env = env_reach_unheld(asleep);
        let start = state(&env);
        for _ in 0..500 {
            let r = env.step(&ZERO).unwrap();
            assert!(!r.terminated, "ended: {:?}", r.info.failure);
            assert_eq!(env.state().unwrap().grasps.count(), 0);
        }
        let end = state(&env);
        assert!(
            drift(&start, &end) < 1e-3,
            "asleep = {asleep}: tube drifted {} m",
            drift(&start, &end)
        );
        assert!(end.tube.asleep, "a resting unheld tube should fall asleep");
    }
}

fn env_reach_unheld(asleep: bool) -> Env {
    let mut env = env(TaskVariant::Reach);
    env.reset(4, ResetOptions::default()).unwrap();
    edit_state(&mut env, |s| {
        s.grasps.clear();
        s.hand_closed = [false; 2];
        s.tube.asleep = asleep;
    });
    env
}

#[test]
fn released_tube_falls_and_comes_to_rest_on_the_floor() {
    let mut env = env(TaskVariant::Assembly);
    env.reset(0, at(4)).unwrap();
    let radius = env.config().tube.radius;
    let z0 = env.state().unwrap().tube.position.z;
    assert!(z0 > 0.5, "stage 4 should start with the tube lifted");
    edit_state(&mut env, |s| {
        s.grasps.clear();
        s.hand_closed = [false; 2];
        s.gripper = [0.0; 2];
        s.gripper_target = [0.0; 2];
    });
    let mut open = ZERO;
    open[7] = -1.0;
    open[15] = -1.0;
    let r = env.step(&open).unwrap();
    assert!(r.terminated);
    assert_eq!(r.info.failure, Some(Failure::TubeDropped));
    assert_eq!(r.info.reward_terms.drop, -env.config().reward.drop);
    let s = state(&env);
    assert!(s.tube.position.z < z0, "the tube did not start falling");
    assert!(s.tube.linear_velocity.z < 0.0);
    // The episode has ended; follow the fall with the physics step itself.
    let mut w = env.world().clone();
    let mut st = s;
    let mut lowest = f64::INFINITY;
    for _ in 0..1500 {
        world::physics_step(&mut w, &mut st, env.config());
        lowest = lowest.min(st.tube.position.z);
        assert_eq!(st.grasps.count(), 0);
    }
    assert!(
        lowest > 0.0,
        "the tube's axis went below the floor: {lowest}"
    );
    assert!(
        (st.tube.position.z - radius).abs() < 2e-3,
        "rest height {} (radius {radius})",
        st.tube.position.z
    );
    assert!(st.tube.asleep && st.tube.linear_velocity.norm() == 0.0);
}

#[test]
fn pulling_the_gripper_off_the_hand_costs_the_drop_penalty() {
    let mut env = env(TaskVariant::Trace);
    env.reset(3, ResetOptions::default()).unwrap();
    // Swing the main arm's shoulder at full rate: the gripper leaves the carrying hand.
    let mut swing = ZERO;
    swing[1] = 1.0;
    for _ in 0..400 {
        let r = env.step(&swing).unwrap();
        if r.terminated {
            let reason = r
                .info
                .failure
                .expect("terminated without success or failure");
            assert!(
                matches!(
                    reason,
                    Failure::TracingLost | Failure::MainGraspLost | Failure::TubeDropped
                ),
                "{reason}"
            );
            assert_eq!(r.info.reward_terms.drop, -env.config().reward.drop);
            return;
        }
        assert_eq!(r.info.reward_terms.drop, 0.0);
    }
    panic!("swinging the main arm never lost the hand");
}

#[test]
fn a_waiting_worker_holds_still_up_to_its_tremor() {
    // Reach-v0: the worker squats holding the tube and waits for the robot, which does nothing here.
    // The tremor (≈ 3 mm at the hand) must oscillate about the pose, not add up into a drift.
    use env_core::scene::avatar::Side;
    for seed in 0..5 {
        let mut env = env(TaskVariant::Reach);
        env.reset(seed, ResetOptions::default()).unwrap();
        let start = state(&env).avatar.hand(Side::Right);
        let mut largest = 0.0f64;
        for _ in 0..250 {
            let r = env.step(&ZERO).unwrap();
            largest = largest.max((state(&env).avatar.hand(Side::Right) - start).norm());
            assert!(!r.terminated, "seed {seed}: {:?}", r.info.failure);
        }
        assert!(
            largest < 6e-3,
            "seed {seed}: the waiting hand moved {largest} m"
        );
    }
}

#[test]
fn two_holders_lift_the_tube_and_report_grasp_forces() {
    // Zero action: the worker drags the passive arm along; disable the tracing failure for this test.
    let mut config = EnvConfig::for_task(TaskVariant::Trace);
    config.tracing_tolerance = 10.0;
    let mut env = Env::new(config).unwrap();
    env.reset(0, ResetOptions::default()).unwrap();
    let s0 = state(&env);
    assert!(
        s0.grasps.holds(Holder::RightHand)
            && s0.grasps.holds(Holder::MainGripper)
            && s0.grasps.count() == 2
    );
    let z0 = s0.tube.position.z;
    let mass = env.config().tube.mass;
    let mut last = None;
    for k in 0..400 {
        let r = env.step(&ZERO).unwrap();
        assert!(!r.terminated, "step {k}: {:?}", r.info.failure);
        let s = env.state().unwrap();
        assert_eq!(s.grasps.count(), 2, "step {k}");
        let f = r.info.grasp_forces;
        for h in [Holder::RightHand, Holder::MainGripper] {
            let n = f[h as usize].iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(n > 0.1, "step {k}: {h:?} holds but reports force {n}");
        }
        assert_eq!(f[Holder::LeftHand as usize], [0.0; 3]);
        assert_eq!(f[Holder::SecondaryGripper as usize], [0.0; 3]);
        if s.stage == Stage::Raise {
            last = Some(r);
            break;
        }
    }
    let r = last.expect("the worker did not stand up within 8 s");
    let s = env.state().unwrap();
    assert!(
        s.tube.position.z > z0 + 0.5,
        "tube lifted only to {}",
        s.tube.position.z
    );
    assert!(s.tube.tilt() < 0.3, "tilt {}", s.tube.tilt());
    // Standing still at the end of the stand motion, the holders carry the tube's weight.
    let lift: f64 = r.info.grasp_forces.iter().map(|f| f[2]).sum();
    let weight = mass * 9.81;
    assert!(
        (lift - weight).abs() < 0.25 * weight,
        "vertical grasp force {lift} N vs weight {weight} N"
    );
}

#[test]
fn long_random_run_has_no_error_and_no_nan() {
    let total = if cfg!(debug_assertions) {
        3_000
    } else {
        100_000
    };
    let modes = [
        ControlMode::JointDelta,
        ControlMode::JointPosition,
        ControlMode::Torque,
    ];
    let mut envs: Vec<Env> = VARIANTS
        .iter()
        .flat_map(|&t| {
            modes.map(|m| {
                let mut c = EnvConfig::for_task(t);
                c.control_mode = m;
                Env::new(c).unwrap()
            })
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut steps, mut episodes, mut diverged, mut k) = (0usize, 0usize, 0usize, 0usize);
    while steps < total {
        let env = &mut envs[k % 12];
        k += 1;
        let obs = env.reset(k as u64, ResetOptions::default()).unwrap();
        assert!(obs.iter().all(|v| v.is_finite()));
        episodes += 1;
        loop {
            let r = env.step(&random_action(&mut rng)).unwrap();
            steps += 1;
            assert!(r.reward.is_finite(), "non-finite reward");
            assert!(r.info.reward_terms.values().iter().all(|v| v.is_finite()));
            assert!(
                env.observation().iter().all(|v| v.is_finite()),
                "non-finite observation"
            );
            if r.info.error.is_some() {
                diverged += 1;
            }
            if r.terminated || r.truncated || steps >= total {
                let warnings = env.state().unwrap().metrics.warnings;
                assert_eq!(warnings, 0, "skipped step-path errors");
                break;
            }
        }
    }
    assert_eq!(diverged, 0, "{diverged} of {episodes} episodes diverged");
    assert!(episodes > 1);
}

#[test]
fn reset_reports_a_fresh_info_of_the_reset_state() {
    let mut env = env(TaskVariant::Assembly);
    assert!(env.info().is_none());
    for (n, tracing) in [(1, false), (3, true), (7, false)] {
        env.reset(2, at(n)).unwrap();
        let s = state(&env);
        let info = env.info().expect("an info after reset").clone();
        assert_eq!(info.stage.number(), n);
        assert!(!info.is_success && info.failure.is_none() && info.error.is_none());
        assert_eq!(
            (info.cost, info.reward_terms),
            (0.0, RewardTerms::default())
        );
        assert_eq!(info.min_human_distance, env.world().data.human_distance);
        assert!(info.min_human_distance.is_finite() && info.min_human_distance > 0.0);
        assert_eq!(info.tracking_error_yz.is_finite(), tracing, "stage {n}");
        for h in Holder::ALL {
            let expected = s
                .grasps
                .get(h)
                .map_or([0.0; 3], |g| [g.force.x, g.force.y, g.force.z]);
            assert_eq!(info.grasp_forces[h.index()], expected);
        }
        // A step replaces it with the step's own info.
        let r = env.step(&ZERO).unwrap();
        assert_eq!(
            format!("{:?}", env.info().unwrap()),
            format!("{:?}", r.info)
        );
    }
}

#[test]
fn failures_have_their_snake_case_names_everywhere() {
    let names = [
        "diverged",
        "human_contact",
        "tube_dropped",
        "main_grasp_lost",
        "tracing_lost",
        "secondary_grasp_lost",
    ];
    for (f, name) in Failure::ALL.into_iter().zip(names) {
        assert_eq!((f.as_str(), f.to_string()), (name, name.to_string()));
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(json, format!("\"{name}\""));
        assert_eq!(serde_json::from_str::<Failure>(&json).unwrap(), f);
        let loses = !matches!(f, Failure::Diverged | Failure::HumanContact);
        assert_eq!(f.loses_tube(), loses, "{name}");
    }
    // The state JSON holds the name, and reads it back.
    let mut env = env(TaskVariant::Reach);
    env.reset(0, ResetOptions::default()).unwrap();
    let mut s = state(&env);
    s.status.failure = Some(Failure::TracingLost);
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"failure\":\"tracing_lost\""), "{json}");
    assert!(
        !json.contains("warnings"),
        "a zero warning count is not written"
    );
    let snapshot = env_core::env::snapshot::encode(env.config().task, &s).unwrap();
    env.set_state(&snapshot).unwrap();
    assert_eq!(state(&env).status.failure, Some(Failure::TracingLost));
}

#[test]
fn bad_actions_are_rejected_and_change_nothing() {
    let mut env = env(TaskVariant::Reach);
    env.reset(1, ResetOptions::default()).unwrap();
    env.step(&ZERO).unwrap();
    let before = env.get_state().unwrap();
    let obs = bits(env.observation());
    assert_eq!(
        env.step(&[0.0; 15]),
        Err(Error::WrongLength {
            name: "action",
            got: 15,
            expected: 16
        })
    );
    assert_eq!(
        env.step(&[0.0; 17]),
        Err(Error::WrongLength {
            name: "action",
            got: 17,
            expected: 16
        })
    );
    assert!(matches!(env.step(&[]), Err(Error::WrongLength { .. })));
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut a = ZERO;
        a[3] = bad;
        assert_eq!(
            env.step(&a),
            Err(Error::NonFinite {
                name: "action",
                index: 3
            })
        );
    }
    assert_eq!(env.get_state().unwrap(), before);
    assert_eq!(bits(env.observation()), obs);
}

#[test]
fn step_before_reset_or_after_the_end_is_an_invalid_call() {
    let mut config = EnvConfig::for_task(TaskVariant::Reach);
    config.max_episode_steps = 3;
    let mut env = Env::new(config).unwrap();
    assert!(matches!(env.step(&ZERO), Err(Error::InvalidCall(_))));
    assert!(matches!(env.get_state(), Err(Error::InvalidCall(_))));
    env.reset(0, ResetOptions::default()).unwrap();
    for k in 0..3 {
        let r = env.step(&ZERO).unwrap();
        assert_eq!(r.truncated, k == 2);
        assert!(!r.terminated);
    }
    assert!(env.is_done());
    let before = env.get_state().unwrap();
    match env.step(&ZERO) {
        Err(Error::InvalidCall(msg)) => assert!(msg.contains("reset"), "{msg}"),
        other => panic!("expected InvalidCall, got {other:?}"),
    }
    assert_eq!(env.get_state().unwrap(), before);
    env.reset(0, ResetOptions::default()).unwrap();
    env.step(&ZERO).unwrap();
}

#[test]
fn reset_with_a_stage_outside_the_variant_names_the_allowed_values() {
    for (task, stage, allowed) in [
        (TaskVariant::Assembly, 0, "1..=8"),
        (TaskVariant::Assembly, 9, "1..=8"),
        (TaskVariant::Reach, 3, "2..=2"),
        (TaskVariant::Trace, 7, "3..=6"),
        (TaskVariant::Trace, 2, "3..=6"),
        (TaskVariant::Secure, 1, "7..=8"),
    ] {
        let mut env = env(task);
        match env.reset(0, at(stage)) {
            Err(e @ Error::InvalidOption { .. }) => {
                let Error::InvalidOption {
                    name,
                    value,
                    allowed: a,
                } = &e
                else {
                    unreachable!()
                };
                assert_eq!(
                    (name.as_str(), value.as_str(), a.as_str()),
                    ("stage", stage.to_string().as_str(), allowed)
                );
                assert!(e.to_string().contains(allowed), "{e}");
            }
            other => panic!(
                "{task:?} stage {stage}: expected InvalidOption, got {:?}",
                other.err()
            ),
        }
        assert!(
            env.state().is_none(),
            "a failed reset must not start an episode"
        );
    }
}

#[test]
fn invalid_configs_name_the_field() {
    type Edit = fn(&mut EnvConfig);
    let cases: [(&str, Edit); 12] = [
        ("frame_skip", |c| c.frame_skip = 0),
        ("frame_skip", |c| c.frame_skip = 100_000),
        ("dt", |c| c.dt = 0.0),
        ("dt", |c| c.dt = f64::NAN),
        ("max_episode_steps", |c| c.max_episode_steps = 0),
        ("max_joint_delta", |c| c.max_joint_delta = -0.1),
        ("joint_damping", |c| c.joint_damping[2] = -1.0),
        ("armature", |c| c.armature[0] = f64::NAN),
        ("torque_limit", |c| c.torque_limit[6] = 0.0),
        ("gripper_time_constant", |c| c.gripper_time_constant = 0.0),
        ("contact_margin", |c| c.contact_margin = -0.01),
        ("tube", |c| c.tube.radius = -0.02),
    ];
    for (field, edit) in cases {
        let mut config = EnvConfig::for_task(TaskVariant::Assembly);
        edit(&mut config);
        match Env::new(config) {
            Err(e @ Error::InvalidOption { .. }) => {
                let Error::InvalidOption { name, .. } = &e else {
                    unreachable!()
                };
                assert_eq!(name, field);
                assert!(e.to_string().contains(field), "{e}");
            }
            other => panic!("{field}: expected InvalidOption, got {:?}", other.err()),
        }
    }
    let mut config = EnvConfig::for_task(TaskVariant::Assembly);
    config.randomization.squat_depth = [0.7, 0.6];
    assert!(
        matches!(Env::new(config), Err(Error::InvalidOption { name, .. }) if name == "randomization.squat_depth")
    );
}

#[test]
fn each_control_mode_runs_and_drives_the_arms() {
    let mut finals = Vec::new();
    for mode in [
        ControlMode::Torque,
        ControlMode::JointDelta,
        ControlMode::JointPosition,
    ] {
        let mut config = EnvConfig::for_task(TaskVariant::Reach);
        config.control_mode = mode;
        let mut env = Env::new(config).unwrap();
        env.reset(0, ResetOptions::default()).unwrap();
        let q0 = state(&env).arms[0].q;
        let target0 = state(&env).joint_target[0];
        let mut a = ZERO;
        a[0] = 0.5; // main arm J1
        for _ in 0..25 {
            let r = env.step(&a).unwrap();
            assert!(r.reward.is_finite() && env.observation().iter().all(|v| v.is_finite()));
            if r.terminated || r.truncated {
                break;
            }
        }
        let s = state(&env);
        match mode {
            ControlMode::Torque => {
                assert_eq!(s.torque_command[0][0], 0.5 * env.config().torque_limit[0]);
                assert_eq!(s.torque_command[0][1], 0.0);
            }
            ControlMode::JointDelta => {
                let expected = target0[0] + 25.0 * 0.5 * env.config().max_joint_delta;
                assert!(
                    (s.joint_target[0][0] - expected).abs() < 1e-9,
                    "{} vs {expected}",
                    s.joint_target[0][0]
                );
                assert!(s.arms[0].q[0] > q0[0] + 0.1, "J1 did not follow its target");
            }
            ControlMode::JointPosition => {
                // Limited J2: channel 0 maps to the middle of its range; the target moves there at
                // the joint's velocity limit.
                let arm = &env.world().model.arm;
                let mid = 0.5 * (arm.lower[1] + arm.upper[1]);
                let step = arm.velocity_limit[1] * env.config().dt * env.config().frame_skip as f64;
                let expected = target0[1]
                    + (25.0 * step).min((mid - target0[1]).abs()) * (mid - target0[1]).signum();
                assert!(
                    (s.joint_target[0][1] - expected).abs() < 1e-9,
                    "{} vs {expected}",
                    s.joint_target[0][1]
                );
            }
            ControlMode::EeDelta => unreachable!("not in this list: tests/ee_delta.rs tests it"),
        }
        finals.push(bits(env.observation()));
    }
    assert!(finals[0] != finals[1] && finals[1] != finals[2] && finals[0] != finals[2]);
}

#[test]
fn out_of_range_actions_are_clipped() {
    for mode in [
        ControlMode::Torque,
        ControlMode::JointDelta,
        ControlMode::JointPosition,
    ] {
        let mut config = EnvConfig::for_task(TaskVariant::Assembly);
        config.control_mode = mode;
        let mut a = Env::new(config.clone()).unwrap();
        let mut b = Env::new(config).unwrap();
        a.reset(9, ResetOptions::default()).unwrap();
        b.reset(9, ResetOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for k in 0..60 {
            let unit: [f32; ACTION_SIZE] =
                std::array::from_fn(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 });
            let big = unit.map(|v| v * 5.0);
            let (ra, rb) = (a.step(&unit), b.step(&big));
            match (ra, rb) {
                (Ok(ra), Ok(rb)) => {
                    assert_eq!(
                        ra.reward.to_bits(),
                        rb.reward.to_bits(),
                        "{mode:?} step {k}"
                    );
                    assert!(
                        bits(a.observation()) == bits(b.observation()),
                        "{mode:?} step {k}"
                    );
                    if ra.terminated || ra.truncated {
                        break;
                    }
                }
                (ra, rb) => panic!("{mode:?} step {k}: {:?} vs {:?}", ra.err(), rb.err()),
            }
        }
        assert!(a.get_state().unwrap() == b.get_state().unwrap());
    }
}

/// Compares a batch run with N single envs, step for step, resetting finished envs with new seeds.
fn batch_matches_singles(n: usize, threads: usize) {
    let mut config = EnvConfig::for_task(TaskVariant::Assembly);
    config.max_episode_steps = 17; // exercise reset_one
    config_batch_matches_singles(config, n, threads);
}

/// [`batch_matches_singles`] for any configuration.
fn config_batch_matches_singles(config: EnvConfig, n: usize, threads: usize) {
    let mut batch = BatchEnv::new(config.clone(), n, threads).unwrap();
    let mut singles: Vec<Env> = (0..n).map(|_| Env::new(config.clone()).unwrap()).collect();
    let seed = 100;
    batch.reset_all(seed).unwrap();
    let obs_size = batch.obs_size();
    let mut obs = vec![0.0f32; n * obs_size];
    batch.write_observations(&mut obs).unwrap();
    for (i, env) in singles.iter_mut().enumerate() {
        let o = env.reset(seed + i as u64, ResetOptions::default()).unwrap();
        assert!(
            bits(o) == bits(&obs[i * obs_size..(i + 1) * obs_size]),
            "N={n} threads={threads}: reset obs of env {i}"
        );
    }
    let mut rngs: Vec<ChaCha8Rng> = (0..n)
        .map(|i| ChaCha8Rng::seed_from_u64(i as u64))
        .collect();
    let (mut reward, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
    for k in 0..40 {
        let actions: Vec<f32> = rngs.iter_mut().flat_map(random_action).collect();
        batch
            .step(&actions, &mut obs, &mut reward, &mut term, &mut trunc)
            .unwrap();
        for (i, env) in singles.iter_mut().enumerate() {
            let r = env
                .step(&actions[i * ACTION_SIZE..(i + 1) * ACTION_SIZE])
                .unwrap();
            let ctx = format!("N={n} threads={threads} step {k} env {i}");
            assert_eq!(r.reward.to_bits(), reward[i].to_bits(), "{ctx}: reward");
            assert_eq!(
                (r.terminated, r.truncated),
                (term[i], trunc[i]),
                "{ctx}: flags"
            );
            assert!(
                bits(env.observation()) == bits(&obs[i * obs_size..(i + 1) * obs_size]),
                "{ctx}: obs"
            );
            // Debug text compares NaN fields (tracking error outside stages 3–6) as equal.
            assert_eq!(
                format!("{:?}", r.info),
                format!("{:?}", batch.info(i).unwrap()),
                "{ctx}: info"
            );
            if r.terminated || r.truncated {
                let s = 10_000 + (k * n + i) as u64;
                let o = env.reset(s, ResetOptions::default()).unwrap().to_vec();
                assert!(
                    bits(batch.reset_one(i, s).unwrap()) == bits(&o),
                    "{ctx}: reset_one"
                );
                assert_eq!(
                    format!("{:?}", env.info()),
                    format!("{:?}", batch.info(i)),
                    "{ctx}: reset info"
                );
            }
        }
    }
    for (i, env) in singles.iter().enumerate() {
        assert!(
            env.get_state().unwrap() == batch.env(i).get_state().unwrap(),
            "N={n} threads={threads}: final state {i}"
        );
    }
}

/// The envs of a batch share one scene model; a model-mismatch episode writes its own copy (armature
/// and PID gains drawn per episode), so every env still equals a single env of its seed.
#[test]
fn batch_env_with_model_mismatch_equals_single_envs() {
    let json = r#"{"max_episode_steps": 17, "perturbation": {"armature_spread": 0.3, "pid_gain_spread": 0.2, "tube_length_spread": 0.2}}"#;
    let config = EnvConfig::from_overrides(TaskVariant::Assembly, json).unwrap();
    for threads in [1, 2] {
        config_batch_matches_singles(config.clone(), 3, threads);
    }
    // The envs do run on different plants: each its own armature, none the nominal one.
    let mut batch = BatchEnv::new(config.clone(), 3, 1).unwrap();
    batch.reset_all(5).unwrap();
    let armature = |i: usize| batch.env(i).world().model.step_params.armature;
    assert!(armature(0) != armature(1) && armature(1) != armature(2));
    assert!((0..3).all(|i| armature(i) != config.armature));
}

#[test]
fn batch_env_equals_single_envs() {
    // 4 threads for 3 envs: more threads than envs (and than this machine's cores).
    for n in [1, 3, 8] {
        for threads in [1, 2, 4] {
            batch_matches_singles(n, threads);
        }
    }
}

#[test]
fn batch_env_validates_the_whole_batch_first() {
    let config = EnvConfig::for_task(TaskVariant::Reach);
    assert!(
        matches!(BatchEnv::new(config.clone(), 0, 1), Err(Error::InvalidOption { name, .. }) if name == "num_envs")
    );
    assert!(
        matches!(BatchEnv::new(config.clone(), 2, 0), Err(Error::InvalidOption { name, .. }) if name == "threads")
    );
    let mut bad = config.clone();
    bad.frame_skip = 0;
    assert!(
        matches!(BatchEnv::new(bad, 2, 1), Err(Error::InvalidOption { name, .. }) if name == "frame_skip")
    );

    let n = 4;
    let mut batch = BatchEnv::new(config, n, 2).unwrap();
    let m = batch.obs_size();
    let (mut obs, mut rew, mut te, mut tr) = (
        vec![0.0f32; n * m],
        vec![0.0; n],
        vec![false; n],
        vec![false; n],
    );
    let actions = vec![0.0f32; n * ACTION_SIZE];
    // Never reset.
    assert!(
        matches!(batch.step(&actions, &mut obs, &mut rew, &mut te, &mut tr), Err(Error::InvalidCall(m)) if m.contains("env 0"))
    );
    batch.reset_all(5).unwrap();
    let snapshot = |b: &BatchEnv| {
        b.envs()
            .iter()
            .map(|e| e.get_state().unwrap())
            .collect::<Vec<_>>()
    };
    let before = snapshot(&batch);
    let err = batch.step(
        &actions[..n * ACTION_SIZE - 1],
        &mut obs,
        &mut rew,
        &mut te,
        &mut tr,
    );
    assert_eq!(
        err,
        Err(Error::WrongLength {
            name: "actions",
            got: n * ACTION_SIZE - 1,
            expected: n * ACTION_SIZE
        })
    );
    let err = batch.step(&actions, &mut obs[1..], &mut rew, &mut te, &mut tr);
    assert!(matches!(
        err,
        Err(Error::WrongLength {
            name: "obs_out",
            ..
        })
    ));
    let err = batch.step(&actions, &mut obs, &mut rew[1..], &mut te, &mut tr);
    assert!(matches!(
        err,
        Err(Error::WrongLength {
            name: "reward_out",
            ..
        })
    ));
    let err = batch.step(&actions, &mut obs, &mut rew, &mut te[1..], &mut tr);
    assert!(matches!(
        err,
        Err(Error::WrongLength {
            name: "terminated_out",
            ..
        })
    ));
    let err = batch.step(&actions, &mut obs, &mut rew, &mut te, &mut tr[1..]);
    assert!(matches!(
        err,
        Err(Error::WrongLength {
            name: "truncated_out",
            ..
        })
    ));
    let mut nan = actions.clone();
    nan[2 * ACTION_SIZE + 5] = f32::NAN;
    assert_eq!(
        batch.step(&nan, &mut obs, &mut rew, &mut te, &mut tr),
        Err(Error::NonFinite {
            name: "actions row",
            index: 2
        })
    );
    assert!(
        snapshot(&batch) == before,
        "a rejected batch step changed an env"
    );
    // Every env still reports the info of its reset.
    assert!(batch
        .infos()
        .all(|i| i.is_some_and(|i| i.reward_terms == RewardTerms::default())));

    // An env whose episode ended blocks the whole batch until it is reset.
    let mut config = EnvConfig::for_task(TaskVariant::Reach);
    config.max_episode_steps = 1;
    let mut batch = BatchEnv::new(config, n, 2).unwrap();
    batch.reset_all(5).unwrap();
    batch
        .step(&actions, &mut obs, &mut rew, &mut te, &mut tr)
        .unwrap();
    assert!(tr.iter().all(|t| *t));
    for i in [0, 1, 3] {
        batch.reset_one(i, 50 + i as u64).unwrap();
    }
    let before = snapshot(&batch);
    match batch.step(&actions, &mut obs, &mut rew, &mut te, &mut tr) {
        Err(Error::InvalidCall(msg)) => assert!(msg.contains("env 2"), "{msg}"),
        other => panic!("expected InvalidCall, got {other:?}"),
    }
    assert!(snapshot(&batch) == before);
    assert!(matches!(
        batch.reset_one(4, 0),
        Err(Error::InvalidOption { .. })
    ));
    batch.reset_one(2, 52).unwrap();
    batch
        .step(&actions, &mut obs, &mut rew, &mut te, &mut tr)
        .unwrap();
}

/// Seeds whose first 60 IK restarts found no collision-free placement of an arm (found by SB3 runs
/// drawing random 64-bit seeds): reset still builds a valid start state for them (a zero action
/// neither fails nor ends the episode), and it is a deterministic function of the seed.
#[test]
fn rare_seeds_without_an_early_placement_still_reset() {
    for seed in [2_981_598_667_457_195_737u64, 718_357_061_418_477_312] {
        let mut a = env(TaskVariant::Secure);
        a.reset(seed, ResetOptions::default())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let mut b = env(TaskVariant::Secure);
        b.reset(seed, ResetOptions::default()).unwrap();
        assert_eq!(bits(a.observation()), bits(b.observation()));
        let r = a.step(&ZERO).unwrap();
        assert!(!r.terminated, "seed {seed}: {:?}", r.info.failure);
    }
}
