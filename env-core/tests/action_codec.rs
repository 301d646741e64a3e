//! The action codec's round trip: over seeded random configurations, arm states and commands in each
//! control mode, decoding the encoder's channels gives the command back where one step reaches it,
//! and otherwise the command the limits leave (velocity limit, `max_joint_delta`, joint range, torque
//! limit, gripper range), continuous joints the short way round across ±π; in `ee_delta` the TCP
//! displacement comes back, or its direction shortened to the maxima. The expectations are
//! written here from docs/action.md, not taken from the codec. Last, `Env::step` applies exactly the
//! decoder.
// Per-arm, per-joint loops index several same-length arrays, as the expectations are written.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use env_core::control::differential_ik::{displaced, limit_lead, ArmFrames};
use env_core::env::action::{
    arm_channels, arm_channels_mut, wrap_angle, ActionCodec, JointCommand, ACTION_SIZE,
    CHANNELS_PER_ARM, GRIPPER_CHANNEL,
};
use env_core::env::{ControlMode, Env, EnvConfig, ResetOptions};
use env_core::model::{ArmModel, NQ};
use env_core::task::TaskVariant;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random cases per control mode.
const CASES: usize = 3000;

/// Relative error of a channel's rounding to `f32` (half an ulp at 1, with room for the f64 steps
/// around it): a decoded value may be off by this times its channel's scale.
const CHANNEL_ROUNDING: f64 = 2.0 * f32::EPSILON as f64;

/// A configuration with random control period, `max_joint_delta` and torque limits, so that either
/// the velocity limit or `max_joint_delta` binds.
fn random_config(rng: &mut ChaCha8Rng, mode: ControlMode) -> EnvConfig {
    let mut config = EnvConfig::for_task(TaskVariant::Assembly);
    config.control_mode = mode;
    config.dt = rng.random_range(0.0005..0.005);
    config.frame_skip = rng.random_range(1..=20);
    config.max_joint_delta = rng.random_range(0.001..=0.5);
    config.torque_limit = std::array::from_fn(|_| rng.random_range(0.5..60.0));
    config
}

/// An arm state: positions in range (continuous joints anywhere over several turns, often next to
/// an odd multiple of π) and joint targets near them.
struct ArmNow {
    q: [f64; NQ],
    joint_target: [f64; NQ],
}

fn random_state(rng: &mut ChaCha8Rng, arm: &ArmModel) -> ArmNow {
    let q: [f64; NQ] = std::array::from_fn(|j| {
        if arm.is_limited(j) {
            rng.random_range(arm.lower[j]..=arm.upper[j])
        } else if rng.random_bool(0.5) {
            let turn = f64::from(rng.random_range(-2..=1) * 2 + 1);
            turn * PI + rng.random_range(-0.05..0.05)
        } else {
            rng.random_range(-3.0 * PI..3.0 * PI)
        }
    });
    let joint_target = std::array::from_fn(|j| {
        (q[j] + rng.random_range(-0.2..0.2)).clamp(arm.lower[j], arm.upper[j])
    });
    ArmNow { q, joint_target }
}

/// Largest joint-target change per step: velocity limit × control period (rad).
fn velocity_step(arm: &ArmModel, config: &EnvConfig, j: usize) -> f64 {
    arm.velocity_limit[j] * config.dt * config.frame_skip as f64
}

/// Counts of the cases that exercised each outcome (each must occur, or the test proves little).
#[derive(Debug, Default)]
struct Coverage {
    reached: usize,
    velocity_limited: usize,
    delta_limited: usize,
    range_limited: usize,
    wrapped: usize,
}

#[track_caller]
/// The decoded gripper target of arm `a` is the one expected for its (commanded, expected) pair.
fn assert_gripper(case: usize, a: usize, got: f64, (_, expected): (f64, f64)) {
    assert_close(&format!("case {case} gripper {a}"), got, expected, 1.0);
}

/// Every outcome the property covers happened often enough to count as tested.
fn assert_each_seen(coverage: &Coverage, outcomes: &[(&str, usize)]) {
    for (name, n) in outcomes {
        assert!(*n > 100, "only {n} {name} cases: {coverage:?}");
    }
}

fn assert_close(what: &str, got: f64, expected: f64, scale: f64) {
    let tolerance = CHANNEL_ROUNDING * scale + 1e-12;
    assert!(
        (got - expected).abs() <= tolerance,
        "{what}: decoded {got}, expected {expected} (off by {:e}, tolerance {tolerance:e})",
        (got - expected).abs()
    );
}

/// Encodes `targets` for both arms in a joint mode, decodes them, and returns the decoded targets.
fn round_trip_targets(
    codec: &ActionCodec,
    states: &[ArmNow; 2],
    targets: &[[f64; NQ]; 2],
    grippers: [f64; 2],
) -> ([[f64; NQ]; 2], [f64; 2]) {
    let mut action = [f32::NAN; ACTION_SIZE];
    for a in 0..2 {
        let ch = arm_channels_mut(&mut action, a);
        assert_eq!(ch.len(), CHANNELS_PER_ARM);
        match codec.mode() {
            ControlMode::JointDelta => {
                codec.encode_joint_delta(&targets[a], &states[a].joint_target, ch)
            }
            ControlMode::JointPosition => codec.encode_joint_position(&targets[a], ch),
            ControlMode::Torque | ControlMode::EeDelta => unreachable!("a joint mode"),
        }
        ch[GRIPPER_CHANNEL] = ActionCodec::encode_gripper(grippers[a]);
    }
    assert!(action.iter().all(|x| x.is_finite()), "every channel set");
    let mut out = ([[0.0; NQ]; 2], [0.0; 2]);
    for a in 0..2 {
        let command = codec.decode_arm(
            arm_channels(&action, a),
            &states[a].q,
            &states[a].joint_target,
        );
        let JointCommand::Target(t) = command.joints else {
            panic!("{:?} decodes to joint targets", codec.mode());
        };
        (out.0[a], out.1[a]) = (t, command.gripper_target);
    }
    out
}

/// A gripper target, out of [0, 1] a quarter of the time, and its expected decoding.
fn random_gripper(rng: &mut ChaCha8Rng, coverage: &mut Coverage) -> (f64, f64) {
    let g: f64 = if rng.random_bool(0.25) {
        rng.random_range(-0.5..1.5)
    } else {
        rng.random_range(0.0..=1.0)
    };
    let expected = g.clamp(0.0, 1.0);
    if expected != g {
        coverage.range_limited += 1;
    }
    (g, expected)
}

#[test]
fn joint_delta_round_trip_reaches_or_limits_the_target() {
    let arm = ArmModel::gen3();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut coverage = Coverage::default();
    for case in 0..CASES {
        let config = random_config(&mut rng, ControlMode::JointDelta);
        let codec = ActionCodec::new(&arm, &config);
        let states = [random_state(&mut rng, &arm), random_state(&mut rng, &arm)];
        let mut targets = [[0.0; NQ]; 2];
        let mut expected = [[0.0; NQ]; 2];
        for a in 0..2 {
            let from = &states[a].joint_target;
            for j in 0..NQ {
                let reach = config.max_joint_delta.min(velocity_step(&arm, &config, j));
                let (lo, hi) = (arm.lower[j], arm.upper[j]);
                if rng.random_bool(0.5) {
                    // Within one step and the range: reached.
                    let t = (from[j] + rng.random_range(-0.999..0.999) * reach).clamp(lo, hi);
                    (targets[a][j], expected[a][j]) = (t, t);
                    coverage.reached += 1;
                } else {
                    let t = from[j] + rng.random_range(-3.0..3.0);
                    let stepped = from[j] + (t - from[j]).clamp(-reach, reach);
                    (targets[a][j], expected[a][j]) = (t, stepped.clamp(lo, hi));
                    if (t - from[j]).abs() > reach {
                        if reach < config.max_joint_delta {
                            coverage.velocity_limited += 1;
                        } else {
                            coverage.delta_limited += 1;
                        }
                    }
                    if stepped != stepped.clamp(lo, hi) {
                        coverage.range_limited += 1;
                    }
                }
            }
        }
        let grippers = [
            random_gripper(&mut rng, &mut coverage),
            random_gripper(&mut rng, &mut coverage),
        ];
        let (got, got_gripper) =
            round_trip_targets(&codec, &states, &targets, [grippers[0].0, grippers[1].0]);
        for a in 0..2 {
            for j in 0..NQ {
                let what = format!("case {case} arm {a} joint {j} (target {})", targets[a][j]);
                assert_close(&what, got[a][j], expected[a][j], config.max_joint_delta);
            }
            assert_gripper(case, a, got_gripper[a], grippers[a]);
        }
    }
    assert_each_seen(
        &coverage,
        &[
            ("reached", coverage.reached),
            ("velocity-limited", coverage.velocity_limited),
            ("delta-limited", coverage.delta_limited),
            ("range-limited", coverage.range_limited),
        ],
    );
}

#[test]
fn joint_position_round_trip_reaches_or_limits_the_target() {
    let arm = ArmModel::gen3();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut coverage = Coverage::default();
    for case in 0..CASES {
        let config = random_config(&mut rng, ControlMode::JointPosition);
        let codec = ActionCodec::new(&arm, &config);
        let states = [random_state(&mut rng, &arm), random_state(&mut rng, &arm)];
        let mut targets = [[0.0; NQ]; 2];
        let mut expected = [[0.0; NQ]; 2];
        for a in 0..2 {
            let ArmNow {
                q,
                joint_target: from,
            } = &states[a];
            for j in 0..NQ {
                let reach = velocity_step(&arm, &config, j);
                let limited = arm.is_limited(j);
                let t = if rng.random_bool(0.5) {
                    // Within one step (and the range): reached.
                    let t = from[j] + rng.random_range(-0.999..0.999) * reach;
                    let t = t.clamp(arm.lower[j], arm.upper[j]);
                    (targets[a][j], expected[a][j]) = (t, t);
                    coverage.reached += 1;
                    continue;
                } else if limited {
                    rng.random_range(arm.lower[j] - 1.0..arm.upper[j] + 1.0)
                } else {
                    // Any turn of any angle, away from the half-turn where "nearest" is a tie.
                    let mut t = rng.random_range(-4.0 * PI..4.0 * PI);
                    if wrap_angle(t - q[j]).abs() > PI - 1e-4 {
                        t += 0.01;
                    }
                    t
                };
                // The goal a position channel names: clipped to the range, or the turn of the
                // angle nearest to the joint's position.
                let goal = if limited {
                    let goal = t.clamp(arm.lower[j], arm.upper[j]);
                    coverage.range_limited += usize::from(goal != t);
                    goal
                } else {
                    let goal = q[j] + wrap_angle(t - q[j]);
                    coverage.wrapped += usize::from((goal - t).abs() > 1.0);
                    goal
                };
                coverage.velocity_limited += usize::from((goal - from[j]).abs() > reach);
                targets[a][j] = t;
                expected[a][j] = from[j] + (goal - from[j]).clamp(-reach, reach);
            }
        }
        let grippers = [
            random_gripper(&mut rng, &mut coverage),
            random_gripper(&mut rng, &mut coverage),
        ];
        let (got, got_gripper) =
            round_trip_targets(&codec, &states, &targets, [grippers[0].0, grippers[1].0]);
        for a in 0..2 {
            for j in 0..NQ {
                // A channel spans the joint's range (continuous joints: ±π) over [−1, 1].
                let scale = if arm.is_limited(j) {
                    0.5 * (arm.upper[j] - arm.lower[j])
                } else {
                    PI
                };
                let what = format!(
                    "case {case} arm {a} joint {j} (target {}, q {})",
                    targets[a][j], states[a].q[j]
                );
                assert_close(&what, got[a][j], expected[a][j], scale);
            }
            assert_gripper(case, a, got_gripper[a], grippers[a]);
        }
    }
    assert_each_seen(
        &coverage,
        &[
            ("reached", coverage.reached),
            ("velocity-limited", coverage.velocity_limited),
            ("range-limited", coverage.range_limited),
            ("wrapped across ±π", coverage.wrapped),
        ],
    );
}

#[test]
fn torque_round_trip_reaches_or_limits_the_torque() {
    let arm = ArmModel::gen3();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut coverage = Coverage::default();
    for case in 0..CASES {
        let config = random_config(&mut rng, ControlMode::Torque);
        let codec = ActionCodec::new(&arm, &config);
        let states = [random_state(&mut rng, &arm), random_state(&mut rng, &arm)];
        let limit = config.torque_limit;
        let mut action = [f32::NAN; ACTION_SIZE];
        let mut torques = [[0.0; NQ]; 2];
        let mut grippers = [(0.0, 0.0); 2];
        for a in 0..2 {
            torques[a] = std::array::from_fn(|j| rng.random_range(-1.5..1.5) * limit[j]);
            let ch = arm_channels_mut(&mut action, a);
            codec.encode_torque(&torques[a], ch);
            grippers[a] = random_gripper(&mut rng, &mut coverage);
            ch[GRIPPER_CHANNEL] = ActionCodec::encode_gripper(grippers[a].0);
        }
        for a in 0..2 {
            let command = codec.decode_arm(
                arm_channels(&action, a),
                &states[a].q,
                &states[a].joint_target,
            );
            let JointCommand::Torque(got) = command.joints else {
                panic!("torque mode decodes to torques");
            };
            for j in 0..NQ {
                let expected = torques[a][j].clamp(-limit[j], limit[j]);
                if expected == torques[a][j] {
                    coverage.reached += 1;
                } else {
                    coverage.range_limited += 1;
                }
                let what = format!("case {case} arm {a} joint {j} (torque {})", torques[a][j]);
                assert_close(&what, got[j], expected, limit[j]);
            }
            let what = format!("case {case} gripper {a}");
            assert_close(&what, command.gripper_target, grippers[a].1, 1.0);
        }
    }
    assert!(
        coverage.reached > 100 && coverage.range_limited > 100,
        "{coverage:?}"
    );
}

/// `Env::step` commands the arms exactly as the codec decodes the action, in every mode.
#[test]
fn env_step_applies_the_decoder() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for mode in [
        ControlMode::JointDelta,
        ControlMode::JointPosition,
        ControlMode::Torque,
        ControlMode::EeDelta,
    ] {
        let mut config = EnvConfig::for_task(TaskVariant::Assembly);
        config.control_mode = mode;
        let mut env = Env::new(config.clone()).unwrap();
        env.reset(5, ResetOptions::default()).unwrap();
        let codec = ActionCodec::new(&env.world().model.arm, &config);
        let arm_model = env.world().model.arm.clone();
        for step in 0..10 {
            let action: [f32; ACTION_SIZE] =
                std::array::from_fn(|_| rng.random_range(-1.2f32..=1.2));
            let before = env.state().unwrap().clone();
            let world_from_base = env.world().data.world_from_base;
            env.step(&action).unwrap();
            let after = env.state().unwrap();
            for a in 0..2 {
                let command = codec.decode_arm(
                    arm_channels(&action, a),
                    &before.arms[a].q,
                    &before.joint_target[a],
                );
                let what = format!("{mode:?} step {step} arm {a}");
                assert_eq!(after.gripper_target[a], command.gripper_target, "{what}");
                assert_eq!(after.joint_target_prev[a], before.joint_target[a], "{what}");
                match command.joints {
                    JointCommand::Target(t) => {
                        assert_eq!(after.joint_target[a], t, "{what}");
                        assert_eq!(after.torque_command[a], before.torque_command[a], "{what}");
                    }
                    JointCommand::Torque(t) => {
                        assert_eq!(after.torque_command[a], t, "{what}");
                        assert_eq!(after.joint_target[a], before.joint_target[a], "{what}");
                    }
                    JointCommand::TcpDelta {
                        translation,
                        rotation,
                        swivel,
                    } => {
                        // The goal: the targets' TCP displaced (world axes into base axes), then
                        // kept within the lead of the measured TCP (docs/action.md, ee_delta).
                        // The reference: the targets' TCP (observed state only).
                        let start = ArmFrames::new(&arm_model, &before.joint_target[a]).tool;
                        let to_base = world_from_base[a].rotation.inverse();
                        let wanted =
                            displaced(&start, &(to_base * translation), &(to_base * rotation));
                        let measured = ArmFrames::new(&arm_model, &before.arms[a].q).tool;
                        let [t, r] = config.max_ee_delta;
                        let goal = limit_lead(&wanted, &measured, 3.0 * t, 3.0 * r);
                        let got = after.ee_goal.expect("ee_delta writes its goals")[a];
                        assert_eq!(got.start, start, "{what}");
                        assert_eq!(got.goal, goal, "{what}");
                        let period = config.dt * config.frame_skip as f64;
                        assert_eq!(got.swivel_rate, swivel / period, "{what}");
                        assert_eq!(after.torque_command[a], before.torque_command[a], "{what}");
                    }
                }
            }
            if env.is_done() {
                break;
            }
        }
    }
}

/// `ee_delta`: a TCP displacement and swivel within one step's maxima decode back to themselves; a
/// longer translation or rotation decodes to the same direction, shortened until its largest
/// component is the maximum; the swivel clips.
#[test]
fn ee_delta_round_trip_keeps_the_direction() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut inside, mut scaled) = (0, 0);
    for case in 0..CASES {
        let mut config = random_config(&mut rng, ControlMode::EeDelta);
        config.max_ee_delta = [rng.random_range(0.001..=0.1), rng.random_range(0.01..=0.5)];
        config.max_ee_swivel = rng.random_range(0.01..=0.5);
        let codec = ActionCodec::new(&ArmModel::gen3(), &config);
        let [t_max, r_max] = config.max_ee_delta;
        let span = rng.random_range(0.2..3.0);
        let t = Vector3::from_fn(|_, _| rng.random_range(-span..span) * t_max);
        let r = Vector3::from_fn(|_, _| rng.random_range(-span..span) * r_max);
        let swivel = rng.random_range(-span..span) * config.max_ee_swivel;
        let mut ch = [f32::NAN; CHANNELS_PER_ARM];
        codec.encode_ee_delta(&t, &r, swivel, &mut ch);
        ch[GRIPPER_CHANNEL] = 0.0;
        let JointCommand::TcpDelta {
            translation,
            rotation,
            swivel: got_swivel,
        } = codec.decode_arm(&ch, &[0.0; NQ], &[0.0; NQ]).joints
        else {
            panic!("ee_delta decodes to a TCP displacement");
        };
        for (what, sent, got, max) in [
            ("translation", t, translation, t_max),
            ("rotation", r, rotation, r_max),
        ] {
            let largest = sent.amax() / max;
            let expected = if largest > 1.0 { sent / largest } else { sent };
            inside += usize::from(largest <= 1.0);
            scaled += usize::from(largest > 1.0);
            for k in 0..3 {
                assert_close(&format!("case {case} {what} {k}"), got[k], expected[k], max);
            }
        }
        let s_max = config.max_ee_swivel;
        assert_close(
            &format!("case {case} swivel"),
            got_swivel,
            swivel.clamp(-s_max, s_max),
            s_max,
        );
    }
    assert!(
        inside > 100 && scaled > 100,
        "inside {inside}, scaled {scaled}"
    );
}
