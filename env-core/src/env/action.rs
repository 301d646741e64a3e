//! The action codec (docs/action.md): how the 16 action channels map onto the arms' commands, in both
//! directions, from one set of constants.
//!
//! Per arm 8 channels, main arm first: 7 joint channels, then the gripper channel. Every channel is
//! clipped to [−1, 1] before it is read. By control mode the joint channels are
//! - `joint_delta`: a change of the joint target, channel × `max_joint_delta`;
//! - `joint_position`: an absolute target, affine on the joint range (continuous joints: ±π, taken
//!   nearest to the joint's current position);
//! - `torque`: a joint torque, channel × the torque limit;
//! - `ee_delta`: task space: channels 0–2 a TCP translation × `max_ee_delta[0]`, 3–5 a rotation
//!   vector × `max_ee_delta[1]` (both world axes), 6 an elbow swivel × `max_ee_swivel`, applied to the
//!   TCP pose of the current joint targets; differential IK turns the goal into joint targets at
//!   physics rate (`control/differential_ik.rs`, `world.rs`).
//!
//! In both joint modes the target moves at most the joint's velocity limit × the control period per
//! step (Kinova's controller does the same), and in `joint_delta` mode it stays in the joint range.
//! The gripper channel maps [−1, 1] onto the gripper target [0, 1] (open … closed).
//!
//! The decoder ([`ActionCodec::decode_arm`]) is what the environment's `step` applies; the encoders
//! are its inverses, which the expert uses to command what it wants: decoding an encoded command gives
//! the command back where one step can reach it, and the clipped, rate-limited one otherwise (tested
//! in `tests/action_codec.rs`).

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::config::{ControlMode, EnvConfig};
use super::state::{EeGoal, SimState};
use super::world::World;
use crate::control::differential_ik::{displaced, limit_lead, ArmFrames};
use crate::model::{ArmModel, NQ};

/// Channels per arm: 7 joints + 1 gripper.
pub const CHANNELS_PER_ARM: usize = NQ + 1;

/// Index of the gripper channel within an arm's channels.
pub const GRIPPER_CHANNEL: usize = NQ;

/// Number of action channels: per arm 7 joints + 1 gripper.
pub const ACTION_SIZE: usize = 2 * CHANNELS_PER_ARM;

/// `ee_delta` mode: index of the elbow swivel channel (0–2 translation, 3–5 rotation).
pub const SWIVEL_CHANNEL: usize = 6;

/// `ee_delta` mode: the step's TCP goal stays within this many maximum steps of the measured TCP pose
/// (position within this × `max_ee_delta[0]`, orientation within this × `max_ee_delta[1]`): an
/// obstructed arm does not wind up a goal far ahead of it.
pub const EE_LEAD_STEPS: f64 = 3.0;

pub use crate::math::wrap_angle;

/// The channels of arm `arm` (0 main, 1 secondary) within a whole action.
pub fn arm_channels(action: &[f32], arm: usize) -> &[f32] {
    &action[CHANNELS_PER_ARM * arm..CHANNELS_PER_ARM * (arm + 1)]
}

/// The channels of arm `arm` (0 main, 1 secondary) within a whole action, to write.
pub fn arm_channels_mut(action: &mut [f32], arm: usize) -> &mut [f32] {
    &mut action[CHANNELS_PER_ARM * arm..CHANNELS_PER_ARM * (arm + 1)]
}

/// What an arm's joint channels command, by control mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointCommand {
    /// New joint targets of the cascade PID (`joint_delta`, `joint_position`; rad, unwrapped).
    Target([f64; NQ]),
    /// Joint torques (`torque`; N·m).
    Torque([f64; NQ]),
    /// A TCP displacement for this step (`ee_delta`): world axes, applied to the TCP pose of the
    /// current joint targets.
    TcpDelta {
        /// Translation (m).
        translation: Vector3<f64>,
        /// Rotation vector (rad), about the TCP.
        rotation: Vector3<f64>,
        /// Elbow swivel (rad, `differential_ik::swivel_direction`'s sign).
        swivel: f64,
    },
}

/// What one arm's 8 channels command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmCommand {
    /// The joints' command.
    pub joints: JointCommand,
    /// Gripper target in [0, 1] (0 open, 1 closed).
    pub gripper_target: f64,
}

/// The constants of the mapping between channels and commands, for one arm model and configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionCodec {
    mode: ControlMode,
    max_joint_delta: f64,
    /// Largest joint-target change per step: velocity limit × control period (rad).
    max_step: [f64; NQ],
    /// Joint ranges (±∞ for continuous joints).
    lower: [f64; NQ],
    upper: [f64; NQ],
    torque_limit: [f64; NQ],
    /// `ee_delta`: largest translation (m) and rotation (rad) per step and channel.
    max_ee_delta: [f64; 2],
    /// `ee_delta`: largest elbow swivel per step (rad).
    max_ee_swivel: f64,
    /// The control period `dt · frame_skip` (s).
    control_dt: f64,
}

/// A channel clipped to [−1, 1].
fn clip(x: f32) -> f64 {
    f64::from(x.clamp(-1.0, 1.0))
}

impl ActionCodec {
    /// The codec of environments built with `config` over arm model `arm`.
    pub fn new(arm: &ArmModel, config: &EnvConfig) -> Self {
        let control_dt = config.dt * config.frame_skip as f64;
        Self {
            mode: config.control_mode,
            max_joint_delta: config.max_joint_delta,
            max_step: std::array::from_fn(|j| arm.velocity_limit[j] * control_dt),
            lower: arm.lower,
            upper: arm.upper,
            torque_limit: config.torque_limit,
            max_ee_delta: config.max_ee_delta,
            max_ee_swivel: config.max_ee_swivel,
            control_dt,
        }
    }

    /// `ee_delta` mode: largest translation (m) and rotation (rad) per step and channel.
    pub fn max_ee_delta(&self) -> [f64; 2] {
        self.max_ee_delta
    }

    /// `ee_delta` mode: largest elbow swivel per step (rad).
    pub fn max_ee_swivel(&self) -> f64 {
        self.max_ee_swivel
    }

    /// The control period `dt · frame_skip` (s).
    pub fn control_dt(&self) -> f64 {
        self.control_dt
    }

    /// The control mode the joint channels are read in.
    pub fn mode(&self) -> ControlMode {
        self.mode
    }

    /// Torque limits (N·m): a torque channel of ±1 commands these.
    pub fn torque_limit(&self) -> &[f64; NQ] {
        &self.torque_limit
    }

    /// Largest change of a joint target in one step (rad): the velocity limit × the control period.
    pub fn max_step(&self) -> &[f64; NQ] {
        &self.max_step
    }

    fn is_limited(&self, j: usize) -> bool {
        self.lower[j].is_finite()
    }

    /// Decodes one arm's channels (see [`arm_channels`]; at least [`CHANNELS_PER_ARM`], finite) given
    /// its joint positions `q` and its current joint targets.
    pub fn decode_arm(
        &self,
        channels: &[f32],
        q: &[f64; NQ],
        joint_target: &[f64; NQ],
    ) -> ArmCommand {
        let joints = match self.mode {
            ControlMode::Torque => JointCommand::Torque(self.decode_torque(channels)),
            ControlMode::JointDelta => {
                JointCommand::Target(self.decode_joint_delta(channels, joint_target))
            }
            ControlMode::JointPosition => {
                JointCommand::Target(self.decode_joint_position(channels, q, joint_target))
            }
            ControlMode::EeDelta => self.decode_ee_delta(channels),
        };
        ArmCommand {
            joints,
            gripper_target: Self::decode_gripper(channels[GRIPPER_CHANNEL]),
        }
    }

    /// The gripper target (in [0, 1]) of a gripper channel.
    pub fn decode_gripper(channel: f32) -> f64 {
        0.5 * (clip(channel) + 1.0)
    }

    /// The gripper channel that commands gripper target `target` (0 open, 1 closed).
    pub fn encode_gripper(target: f64) -> f32 {
        (2.0 * target - 1.0) as f32
    }

    /// `joint_delta` mode: the new joint targets, `joint_target` moved by channel × `max_joint_delta`,
    /// at most the velocity-limited step, and kept in the joint ranges.
    pub fn decode_joint_delta(&self, channels: &[f32], joint_target: &[f64; NQ]) -> [f64; NQ] {
        std::array::from_fn(|j| {
            let u = clip(channels[j]);
            let step = (u * self.max_joint_delta).clamp(-self.max_step[j], self.max_step[j]);
            let t = joint_target[j] + step;
            t.clamp(self.lower[j], self.upper[j])
        })
    }

    /// `joint_delta` mode: the joint channels (into `out[..7]`) that move the joint targets from
    /// `joint_target` toward `target` (as far as one step goes).
    pub fn encode_joint_delta(
        &self,
        target: &[f64; NQ],
        joint_target: &[f64; NQ],
        out: &mut [f32],
    ) {
        for j in 0..NQ {
            out[j] = ((target[j] - joint_target[j]) / self.max_joint_delta).clamp(-1.0, 1.0) as f32;
        }
    }

    /// `joint_position` mode: the new joint targets, the channels' absolute targets approached from
    /// `joint_target` by at most the velocity-limited step. A continuous joint's channel × π names an
    /// angle; its target is that angle's turn nearest to the joint's position `q`.
    pub fn decode_joint_position(
        &self,
        channels: &[f32],
        q: &[f64; NQ],
        joint_target: &[f64; NQ],
    ) -> [f64; NQ] {
        std::array::from_fn(|j| {
            let u = clip(channels[j]);
            let goal = if self.is_limited(j) {
                self.lower[j] + 0.5 * (u + 1.0) * (self.upper[j] - self.lower[j])
            } else {
                // Continuous joint: the target nearest to the current position.
                q[j] + wrap_angle(u * PI - q[j])
            };
            let from = joint_target[j];
            from + (goal - from).clamp(-self.max_step[j], self.max_step[j])
        })
    }

    /// `joint_position` mode: the joint channels (into `out[..7]`) naming absolute targets `target`
    /// (outside a joint's range: beyond ±1, which the decoder clips to the range).
    pub fn encode_joint_position(&self, target: &[f64; NQ], out: &mut [f32]) {
        for j in 0..NQ {
            let t = target[j];
            out[j] = if self.is_limited(j) {
                (2.0 * (t - self.lower[j]) / (self.upper[j] - self.lower[j]) - 1.0) as f32
            } else {
                (wrap_angle(t) / PI) as f32
            };
        }
    }

    /// `ee_delta` mode: the TCP displacement (world axes) and swivel of channels 0–6, each channel
    /// × its maximum.
    pub fn decode_ee_delta(&self, channels: &[f32]) -> JointCommand {
        let [t, r] = self.max_ee_delta;
        JointCommand::TcpDelta {
            translation: Vector3::from_fn(|k, _| clip(channels[k]) * t),
            rotation: Vector3::from_fn(|k, _| clip(channels[3 + k]) * r),
            swivel: clip(channels[SWIVEL_CHANNEL]) * self.max_ee_swivel,
        }
    }

    /// `ee_delta` mode: channels 0–6 (into `out[..7]`) commanding the TCP displacement
    /// `translation` (m) and `rotation` (rotation vector, rad), both world axes, and the elbow swivel
    /// `swivel` (rad). A vector longer than one step reaches is scaled down whole (its direction
    /// kept, unlike the decoder's per-channel clip); the swivel is clipped.
    pub fn encode_ee_delta(
        &self,
        translation: &Vector3<f64>,
        rotation: &Vector3<f64>,
        swivel: f64,
        out: &mut [f32],
    ) {
        let [t, r] = self.max_ee_delta;
        for (offset, v, max) in [(0, translation, t), (3, rotation, r)] {
            let u = v / max;
            let u = if u.amax() > 1.0 { u / u.amax() } else { u };
            for k in 0..3 {
                out[offset + k] = u[k] as f32;
            }
        }
        out[SWIVEL_CHANNEL] = (swivel / self.max_ee_swivel).clamp(-1.0, 1.0) as f32;
    }

    /// `torque` mode: the joint torques, channel × torque limit.
    pub fn decode_torque(&self, channels: &[f32]) -> [f64; NQ] {
        std::array::from_fn(|j| clip(channels[j]) * self.torque_limit[j])
    }

    /// `torque` mode: the joint channels (into `out[..7]`) commanding `torque`, clipped to the
    /// torque limits.
    pub fn encode_torque(&self, torque: &[f64; NQ], out: &mut [f32]) {
        for j in 0..NQ {
            out[j] = (torque[j] / self.torque_limit[j]).clamp(-1.0, 1.0) as f32;
        }
    }
}

/// Sets gripper targets and joint targets / torques / TCP goals from a (validated: [`ACTION_SIZE`]
/// finite channels) action, and starts the step's joint-target ramp from the previous targets.
pub fn apply_action(world: &World, state: &mut SimState, action: &[f32]) {
    let codec = &world.model.codec;
    state.joint_target_prev = state.joint_target;
    state.substep = 0;
    let mut goals = [None; 2];
    for a in 0..2 {
        let command = codec.decode_arm(
            arm_channels(action, a),
            &state.arms[a].q,
            &state.joint_target[a],
        );
        state.gripper_target[a] = command.gripper_target;
        match command.joints {
            JointCommand::Target(t) => state.joint_target[a] = t,
            JointCommand::Torque(t) => state.torque_command[a] = t,
            JointCommand::TcpDelta {
                translation,
                rotation,
                swivel,
            } => {
                let goal = ee_goal(world, state, a, &translation, &rotation, swivel);
                goals[a] = Some(goal);
            }
        }
    }
    // Written after both arms are decoded, so each slot holds its own arm's goal.
    if let [Some(main), Some(secondary)] = goals {
        state.ee_goal = Some([main, secondary]);
    }
}

/// `ee_delta` mode: arm `a`'s goal for this step, the reference pose (the TCP of its joint targets,
/// which the observation holds, so the action's meaning depends on observed state only) displaced by
/// `translation` / `rotation` (world axes), kept within [`EE_LEAD_STEPS`] steps of the measured TCP.
fn ee_goal(
    world: &World,
    state: &SimState,
    a: usize,
    translation: &Vector3<f64>,
    rotation: &Vector3<f64>,
    swivel: f64,
) -> EeGoal {
    let codec = &world.model.codec;
    // Not the last goal: that would make the action's meaning depend on a state the policy cannot see.
    let start = ArmFrames::new(&world.model.arm, &state.joint_target[a]).tool;
    let base_from_world = world.data.world_from_base[a].rotation.inverse();
    let goal = displaced(
        &start,
        &(base_from_world * translation),
        &(base_from_world * rotation),
    );
    let measured = ArmFrames::new(&world.model.arm, &state.arms[a].q).tool;
    let [t, r] = codec.max_ee_delta();
    let goal = limit_lead(&goal, &measured, EE_LEAD_STEPS * t, EE_LEAD_STEPS * r);
    EeGoal {
        start,
        goal,
        swivel_rate: swivel / codec.control_dt(),
    }
}
