//! The expert acts in every control mode: its encoding of its joint targets and the environment's
//! decoding make a round trip (docs/expert.md#action-composition). Per mode, over the first 150
//! steps of a Reach episode (the approach: planned motion, then the descent):
//! - `joint_delta`, `joint_position`: the env's new joint targets are the expert's wherever one step
//!   reaches them, else the step's limit toward them;
//! - `ee_delta`: the TCP of the env's new joint targets is the TCP of the expert's (within 1 mm,
//!   0.01 rad) wherever the step's displacement is within half the maxima;
//! - `torque` (at `frame_skip` 1, where the expert's own PID runs at physics rate): the env applies
//!   exactly the decoded torques and the joints track the expert's targets.

use env_core::control::differential_ik::{pose_error, ArmFrames};
use env_core::env::action::{arm_channels, ActionCodec, JointCommand};
use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions, ACTION_SIZE};
use env_core::expert::{Expert, ExpertOptions};
use env_core::model::NQ;
use env_core::task::TaskVariant;

/// Runs the expert for `steps` steps in `mode`, calling `check(env_before, env_after, expert)` after
/// each step.
fn with_expert(
    mode: ControlMode,
    frame_skip: usize,
    steps: usize,
    mut check: impl FnMut(&Env, &Env, &Expert, &[f32; ACTION_SIZE]),
) {
    let mut config = EnvConfig::for_task(TaskVariant::Reach);
    config.control_mode = mode;
    config.frame_skip = frame_skip;
    let mut env = Env::new(config.clone()).unwrap();
    let mut expert = Expert::new(&config, ExpertOptions::default()).unwrap();
    env.reset(10_001, ResetOptions::default()).unwrap();
    let mut action = [0.0f32; ACTION_SIZE];
    for _ in 0..steps {
        expert.act(env.observation(), &mut action);
        let before = env.clone();
        let r = env.step(&action).unwrap();
        check(&before, &env, &expert, &action);
        if r.terminated || r.truncated {
            break;
        }
    }
}

#[test]
fn joint_modes_reach_the_experts_targets() {
    for mode in [ControlMode::JointDelta, ControlMode::JointPosition] {
        let mut reached = 0;
        with_expert(mode, 10, 150, |before, after, expert, _| {
            let config = after.config();
            let arm = &after.world().model.arm;
            let period = config.dt * config.frame_skip as f64;
            let (b, s) = (before.state().unwrap(), after.state().unwrap());
            for a in 0..2 {
                for j in 0..NQ {
                    let mut want = expert.targets()[a][j];
                    if mode == ControlMode::JointPosition && !arm.is_limited(j) {
                        // An absolute angle: the turn nearest the joint's position.
                        let q = b.arms[a].q[j];
                        want = q + env_core::env::wrap_angle(want - q);
                    }
                    let from = b.joint_target[a][j];
                    let mut step = arm.velocity_limit[j] * period;
                    if mode == ControlMode::JointDelta {
                        step = step.min(config.max_joint_delta);
                    }
                    let expected = from + (want - from).clamp(-step, step);
                    let got = s.joint_target[a][j];
                    // Joint position channels are f32: their rounding times the range.
                    assert!(
                        (got - expected).abs() < 1e-5,
                        "{mode:?} arm {a} J{j}: {got} vs {expected}"
                    );
                    reached += usize::from((want - from).abs() <= step);
                }
            }
        });
        assert!(
            reached > 1000,
            "{mode:?}: only {reached} joint steps reached the target"
        );
    }
}

#[test]
fn ee_delta_reaches_the_experts_tcp() {
    let mut checked = 0;
    with_expert(
        ControlMode::EeDelta,
        10,
        150,
        |before, after, expert, action| {
            let arm = &after.world().model.arm;
            let [t, r] = after.config().max_ee_delta;
            for a in 0..2 {
                let ch = arm_channels(action, a);
                if ch[..3].iter().any(|u| u.abs() > 0.5) || ch[3..6].iter().any(|u| u.abs() > 0.5) {
                    continue;
                }
                let wanted = ArmFrames::new(arm, &expert.targets()[a]).tool;
                let got = ArmFrames::new(arm, &after.state().unwrap().joint_target[a]).tool;
                let e = pose_error(&wanted, &got);
                let (et, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
                assert!(
                    et < 1e-3 && er < 1e-2,
                    "arm {a}: off by {et} m, {er} rad ({t}, {r})"
                );
                let moved = before.state().unwrap().joint_target[a] != expert.targets()[a];
                checked += usize::from(moved);
            }
        },
    );
    assert!(checked > 50, "only {checked} moving steps checked");
}

#[test]
fn torque_mode_applies_the_experts_torques() {
    let mut worst: f64 = 0.0;
    with_expert(
        ControlMode::Torque,
        1,
        1500,
        |before, after, expert, action| {
            let codec = ActionCodec::new(&after.world().model.arm, after.config());
            let (b, s) = (before.state().unwrap(), after.state().unwrap());
            for a in 0..2 {
                let command =
                    codec.decode_arm(arm_channels(action, a), &b.arms[a].q, &b.joint_target[a]);
                let JointCommand::Torque(tau) = command.joints else {
                    panic!("torque mode decodes torques");
                };
                assert_eq!(s.torque_command[a], tau);
                for j in 0..NQ {
                    let d = env_core::env::wrap_angle(s.arms[a].q[j] - expert.targets()[a][j]);
                    worst = worst.max(d.abs());
                }
            }
        },
    );
    assert!(
        worst < 0.1,
        "the joints lag the expert's targets by up to {worst} rad"
    );
}
