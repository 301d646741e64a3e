//! One expert episode to its end, for the integration tests that run the expert and look at each step
//! or only at the outcome (`compliance.rs`, `ee_delta.rs`, `ee_delta_measure.rs`, `expert_tracer.rs`,
//! `perturbation_measure.rs`):
//!
//! ```ignore
//! #[path = "support/expert_episode.rs"]
//! mod expert_episode;
//! use expert_episode::expert_episode;
//! ```

use env_core::env::{Env, ResetOptions, StepResult, ACTION_SIZE};
use env_core::expert::Expert;

/// Resets `expert` and `env` (to `seed`), then steps `env` with `expert`'s actions until the episode
/// terminates or truncates, calling `each(env, expert, result)` after every step (the expert's targets
/// are those of the action just applied).
pub fn expert_episode(
    env: &mut Env,
    expert: &mut Expert,
    seed: u64,
    mut each: impl FnMut(&Env, &Expert, &StepResult),
) {
    expert.reset();
    env.reset(seed, ResetOptions::default()).unwrap();
    let mut action = [0.0f32; ACTION_SIZE];
    loop {
        expert.act(env.observation(), &mut action);
        let r = env.step(&action).unwrap();
        each(env, expert, &r);
        if r.terminated || r.truncated {
            break;
        }
    }
}
