//! After `reset`, `Env::step` in `ee_delta` mode allocates nothing either (the differential IK keeps
//! its link frames and matrices on the stack), proven with a counting global allocator as in
//! `tests/env_alloc.rs`: each test binary has its own allocator.

use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::task::TaskVariant;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn env_step_in_ee_delta_mode_allocates_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // Every channel in use, the swivel included; grippers closed so that stages advance.
    let acts: Vec<[f32; ACTION_SIZE]> = (0..200)
        .map(|_| {
            let mut a: [f32; ACTION_SIZE] = std::array::from_fn(|_| rng.random_range(-0.3..0.3));
            a[7] = 1.0;
            a[15] = 1.0;
            a
        })
        .collect();
    for (task, stage) in [(TaskVariant::Reach, 2), (TaskVariant::Trace, 3)] {
        let mut config = EnvConfig::for_task(task);
        config.control_mode = ControlMode::EeDelta;
        let mut env = Env::new(config).unwrap();
        env.reset(1, ResetOptions { stage: Some(stage) }).unwrap();
        // The first step creates nothing either: the goals live in an `Option` inside the state.
        let (mut total, mut steps) = (0, 0);
        for a in &acts {
            let (n, r) = allocations(|| env.step(a).map(|r| r.terminated || r.truncated));
            total += n;
            steps += 1;
            if r.unwrap() {
                break;
            }
        }
        assert!(
            steps > 10,
            "{task:?}: the episode ended after {steps} steps"
        );
        assert_eq!(total, 0, "{task:?}: {total} allocations in {steps} steps");
    }
}

#[test]
fn the_counter_sees_allocations() {
    let (n, v) = allocations(|| vec![1u8; 64]);
    assert!(n >= 1 && v.len() == 64);
}
