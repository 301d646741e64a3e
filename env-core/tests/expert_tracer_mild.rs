//! The hand tracer under the "mild" perturbation preset (docs/perturbations.md, docs/expert.md#tracer):
//! on `Trace-v0` seed 10036 a hand jerk made the tracer's targets reverse the wrist at ≈ 110 rad/s² and
//! the arm lagged them (20.2 mm largest y–z error before the acceleration bound); on seed 10049 the
//! left hand stood 19.8 mm from the right when the carrying hand switched (20.4 mm before the tracer
//! met it halfway). Both must stay clearly below 20 mm. On `Assembly-v0` seed 10011 a jerk in stage 2,
//! while the main gripper held and the arm held still, took the error to 18.9 mm before tracing began
//! (20.2 mm in all): the arm now traces from there once the hand is 1 cm off.

use env_core::env::{Env, EnvConfig};
use env_core::expert::{Expert, ExpertOptions};
use env_core::task::TaskVariant;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

/// Runs the expert on `task` under "mild", seed `seed`: (success, largest y–z error in m).
fn mild_episode(task: TaskVariant, seed: u64) -> (bool, f64) {
    let config = EnvConfig::from_overrides(task, r#"{"perturbation": "mild"}"#).unwrap();
    let mut env = Env::new(config.clone()).unwrap();
    let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
    expert_episode(&mut env, &mut expert, seed, |_, _, _| {});
    let st = env.state().unwrap();
    (st.status.success, st.metrics.max_tracking_error_yz)
}

#[test]
fn a_jerk_and_the_hand_exchange_stay_below_18_mm_under_mild() {
    for seed in [10036, 10049] {
        let (success, error) = mild_episode(TaskVariant::Trace, seed);
        assert!(success, "seed {seed} lost ({:.1} mm)", error * 1e3);
        assert!(
            error < 0.018,
            "seed {seed}: largest y–z error {:.1} mm",
            error * 1e3
        );
    }
}

#[test]
fn a_jerk_while_grasping_is_traced_before_the_stand() {
    let (success, error) = mild_episode(TaskVariant::Assembly, 10011);
    assert!(success, "lost ({:.1} mm)", error * 1e3);
    assert!(error < 0.019, "largest y–z error {:.1} mm", error * 1e3);
}
