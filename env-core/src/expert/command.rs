//! The expert's joint and gripper targets turned into the action, by the inverse of the environment's
//! action mapping ([`ActionCodec`](crate::env::action::ActionCodec)). In the joint modes the targets
//! are encoded directly; in torque mode the expert runs the study's cascade PID on them itself, with
//! the RNEA feed-forward of gravity and of the lift's motion, and encodes its torques.

use nalgebra::Vector3;

use crate::control::cascade_pid;
use crate::control::differential_ik::{pose_error, swivel_of, ArmFrames};
use crate::dynamics::{rnea, BaseMotion};
use crate::env::action::{arm_channels_mut, ActionCodec, GRIPPER_CHANNEL};
use crate::env::config::ControlMode;
use crate::model::NQ;
use crate::scene::avatar::GRAVITY;

use super::observed::Observed;
use super::policy::{unwrap_to, Expert};

impl Expert {
    /// Writes the 16 action channels that command the current targets, given observation `o`.
    pub(super) fn compose(&mut self, o: &Observed, action: &mut [f32]) {
        let lift_acc = (o.channel_velocities[0] - self.prev_lift_velocity) / self.control_dt;
        for a in 0..2 {
            let ch = arm_channels_mut(action, a);
            ch[GRIPPER_CHANNEL] = ActionCodec::encode_gripper(self.gripper[a]);
            match self.codec.mode() {
                ControlMode::JointDelta => {
                    self.codec
                        .encode_joint_delta(&self.targets[a], &o.joint_target[a], ch);
                }
                ControlMode::JointPosition => {
                    self.codec.encode_joint_position(&self.targets[a], ch);
                }
                ControlMode::EeDelta => self.encode_ee_delta(o, a, ch),
                ControlMode::Torque => {
                    let q = unwrap_to(&self.targets[a], &o.q[a], |j| self.scene.arm.is_limited(j));
                    let r = self.scene.world_from_base(a).rotation.inverse();
                    let base = BaseMotion {
                        linear_velocity: r * Vector3::new(0.0, 0.0, o.channel_velocities[0]),
                        linear_acceleration: r * Vector3::new(0.0, 0.0, lift_acc),
                        ..BaseMotion::fixed(r * GRAVITY)
                    };
                    let ff = *rnea(
                        &self.scene.arm,
                        &mut self.arm_data,
                        &q,
                        &o.qd[a],
                        &[0.0; NQ],
                        &base,
                    );
                    let mut tau = [0.0; NQ];
                    let _ = cascade_pid(
                        &self.pid_gains,
                        &mut self.pid[a],
                        &self.targets[a],
                        None,
                        &q,
                        self.control_dt,
                        Some(&ff),
                        self.codec.torque_limit(),
                        &mut tau,
                    );
                    self.codec.encode_torque(&tau, ch);
                }
            }
        }
    }

    /// `ee_delta` mode: channels 0–6 of arm `a` that move the TCP of the observed joint targets to the
    /// TCP of the expert's targets, with the elbow swivel between them.
    fn encode_ee_delta(&self, o: &Observed, a: usize, ch: &mut [f32]) {
        let arm = &self.scene.arm;
        let current = ArmFrames::new(arm, &o.joint_target[a]);
        let wanted = ArmFrames::new(arm, &self.targets[a]).tool;
        let e = pose_error(&wanted, &current.tool);
        let world_from_base = self.scene.world_from_base(a).rotation;
        let translation = world_from_base * e.fixed_rows::<3>(0);
        let rotation = world_from_base * e.fixed_rows::<3>(3);
        let dq: [f64; NQ] = std::array::from_fn(|j| self.targets[a][j] - o.joint_target[a][j]);
        let swivel = swivel_of(&current, &dq);
        self.codec
            .encode_ee_delta(&translation, &rotation, swivel, ch);
    }
}
