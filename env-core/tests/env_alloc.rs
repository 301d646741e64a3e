//! After `reset`, `Env::step` allocates nothing (docs/architecture.md), proven with a counting global
//! allocator.
//! The pieces of the step are checked one by one too, so a regression names the call that allocates.

use env_core::env::{
    observation, stages, sub_goals, world, ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE,
};
use env_core::task::TaskVariant;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn joint_delta(task: TaskVariant) -> Env {
    let mut config = EnvConfig::for_task(task);
    config.control_mode = ControlMode::JointDelta;
    Env::new(config).unwrap()
}

/// Small random actions with the grippers closed: episodes last, stages advance where the worker leads.
fn actions(n: usize) -> Vec<[f32; ACTION_SIZE]> {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    (0..n)
        .map(|_| {
            let mut a: [f32; ACTION_SIZE] = std::array::from_fn(|_| rng.random_range(-0.05..0.05));
            a[7] = 1.0;
            a[15] = 1.0;
            a
        })
        .collect()
}

#[test]
fn env_step_in_joint_delta_mode_allocates_nothing() {
    let acts = actions(200);
    for (task, stage) in [
        (TaskVariant::Assembly, 1),
        (TaskVariant::Trace, 3),
        (TaskVariant::Trace, 5),
        (TaskVariant::Secure, 7),
    ] {
        let mut env = joint_delta(task);
        env.reset(1, ResetOptions { stage: Some(stage) }).unwrap();
        let mut total = 0;
        let mut steps = 0;
        for a in &acts {
            let (n, r) = allocations(|| env.step(a).map(|r| r.terminated || r.truncated));
            total += n;
            steps += 1;
            if r.unwrap() {
                break;
            }
        }
        assert_eq!(
            total, 0,
            "{task:?} from stage {stage}: {total} allocations in {steps} steps"
        );
    }
}

#[test]
fn pieces_of_the_step_allocate_nothing() {
    let mut env = joint_delta(TaskVariant::Trace);
    env.reset(1, ResetOptions::default()).unwrap();
    env.step(&[0.0; ACTION_SIZE]).unwrap();
    let config = env.config().clone();
    let mut w = env.world().clone();
    let mut s = env.state().unwrap().clone();
    let mut obs = vec![0.0f32; env.layout().size];
    let (mut drive, mut physics, mut contact, mut goals_obs) = (0, 0, 0, 0);
    for _ in 0..200 {
        for _ in 0..config.frame_skip {
            drive += allocations(|| stages::drive_worker(&w, &mut s, &config)).0;
            physics += allocations(|| world::physics_step(&mut w, &mut s, &config)).0;
        }
        contact += allocations(|| world::contact_check(&mut w, &mut s, &config)).0;
        goals_obs += allocations(|| {
            let goals = sub_goals(&s);
            let nominal = s.episode.durations.of(s.stage);
            observation::write_observation(&w, &s, &goals, nominal, &mut obs);
        })
        .0;
    }
    assert_eq!(
        (drive, physics, contact, goals_obs),
        (0, 0, 0, 0),
        "(drive_worker, physics_step, contact_check, observation)"
    );
}

#[test]
fn the_counter_sees_allocations() {
    let (n, v) = allocations(|| vec![1u8; 64]);
    assert!(n >= 1 && v.len() == 64);
}
