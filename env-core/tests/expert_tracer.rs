//! The hand tracer near the shoulder singularity (docs/expert.md#hand-tracer): on `Trace-v0` seed
//! 10097 the raise takes J2 through zero while the orientation schedule cannot be followed smoothly;
//! the free-orientation IK solution there swung the wrist faster than J6 turns (targets 0.056 rad a
//! step against 0.024) and the episode was lost at 55.8 mm. The tracer's joint targets must never
//! move faster than the joints, and the gripper must stay on the hand.

use env_core::env::{Env, EnvConfig};
use env_core::expert::{Expert, ExpertOptions};
use env_core::model::{ArmModel, NQ};
use env_core::task::TaskVariant;

#[path = "support/expert_episode.rs"]
mod expert_episode;
use expert_episode::expert_episode;

/// Runs the expert on `Trace-v0` seed `seed`; returns (success, largest y–z error in m, largest
/// tracing step of the main arm's targets as a fraction of its velocity-limited step).
fn trace_episode(seed: u64) -> (bool, f64, f64) {
    let config = EnvConfig::for_task(TaskVariant::Trace);
    let control_dt = config.dt * config.frame_skip as f64;
    let max_step = ArmModel::gen3().velocity_limit.map(|v| v * control_dt);
    let mut env = Env::new(config.clone()).unwrap();
    let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
    let mut previous: Option<[f64; NQ]> = None;
    let mut largest: f64 = 0.0;
    expert_episode(&mut env, &mut expert, seed, |_, expert, r| {
        let targets = expert.targets()[0];
        // Only while the main gripper traces (the error is defined): the approach is planned.
        if r.info.tracking_error_yz.is_finite() {
            if let Some(p) = previous {
                for j in 0..NQ {
                    largest = largest.max((targets[j] - p[j]).abs() / max_step[j]);
                }
            }
            previous = Some(targets);
        } else {
            previous = None;
        }
    });
    let st = env.state().unwrap();
    (st.status.success, st.metrics.max_tracking_error_yz, largest)
}

#[test]
fn the_tracer_stays_on_the_hand_through_the_shoulder_singularity() {
    let (success, error, step) = trace_episode(10097);
    assert!(
        success,
        "seed 10097 lost (largest y–z error {:.1} mm)",
        error * 1e3
    );
    assert!(error < 0.010, "largest y–z error {:.1} mm", error * 1e3);
    assert!(
        step <= 1.0 + 1e-9,
        "a target moved {step:.2} × its velocity limit"
    );
}

#[test]
fn tracing_targets_never_outrun_the_joint_velocity_limits() {
    for seed in [10000, 10004, 10049, 10096, 10099] {
        let (success, error, step) = trace_episode(seed);
        assert!(success, "seed {seed} lost ({:.1} mm)", error * 1e3);
        assert!(
            step <= 1.0 + 1e-9,
            "seed {seed}: a target moved {step:.2} × its velocity limit"
        );
    }
}
