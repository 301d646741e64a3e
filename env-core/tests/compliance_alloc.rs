//! With admittance on both grippers and tube pushes, `Env::step` still allocates nothing after
//! `reset`: the admittance state is fixed-size and its least-squares step lives on the stack. Proven
//! with a counting global allocator (its own test binary, as `env_alloc.rs`).

use env_core::env::{Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::task::TaskVariant;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{allocations, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn yielding_steps_allocate_nothing() {
    for task in [TaskVariant::Trace, TaskVariant::Assembly] {
        let json = r#"{"compliance": {"arms": "both"}, "perturbation": {"tube_impulse_rate": 5.0,
            "tube_impulse_force": 20.0, "tube_impulse_duration": 0.1}}"#;
        let mut env = Env::new(EnvConfig::from_overrides(task, json).unwrap()).unwrap();
        env.reset(7, ResetOptions::default()).unwrap();
        let mut action = [0.0f32; ACTION_SIZE];
        action[7] = 1.0; // the main gripper stays closed
        let (allocations, steps) = allocations(|| {
            let mut steps = 0;
            for _ in 0..300 {
                let r = env.step(&action).unwrap();
                steps += 1;
                if r.terminated || r.truncated {
                    break;
                }
            }
            steps
        });
        assert_eq!(
            allocations, 0,
            "{task:?}: {allocations} allocations in {steps} steps"
        );
        assert!(steps > 10, "{task:?}: only {steps} steps");
    }
}
