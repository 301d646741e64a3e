//! [`AvatarData`]: everything about the avatar that changes during an episode (channel state and the
//! world poses computed from it), with the setters that check their input and the per-side accessors the
//! arms' moving-base dynamics read.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::keyframes::AvatarKeyframe;
use super::kinematics::avatar_kinematics;
use super::model::{AvatarModel, Channels, Side, NUM_CHANNELS};
#[cfg(doc)]
use super::servo::servo_step;
use crate::error::{Error, Result};

/// Everything about the avatar that changes during an episode, sized once from an [`AvatarModel`].
///
/// Channel state (`q`, `qd`, `qdd`, `target`) is advanced by [`servo_step`]; poses are written by
/// [`avatar_kinematics`] (which `servo_step` calls). All poses are in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AvatarData {
    /// Channel positions (m, rad).
    pub q: Channels,
    /// Channel velocities.
    pub qd: Channels,
    /// Channel accelerations of the last servo step.
    pub qdd: Channels,
    /// Channel position targets, always inside the channel ranges.
    pub target: Channels,
    /// Reference velocities fed forward by the servo (0 for a set-point; see [`AvatarData::set_reference`]).
    pub target_vel: Channels,
    /// Reference accelerations fed forward by the servo.
    pub target_acc: Channels,
    /// Joint values, coupled legs included (`njnt`).
    pub joint_q: Vec<f64>,
    /// World pose of every body (`nbody`).
    pub world_from_body: Vec<Isometry3<f64>>,
    /// World pose of every geom frame (`ngeom`).
    pub world_from_geom: Vec<Isometry3<f64>>,
    /// Hand site positions `[hand_site_r, hand_site_l]` (the hand body origins).
    pub hand_pos: [Point3<f64>; 2],
    /// World pose of each robot arm base, `[right/main, left/secondary]`.
    pub world_from_mount: [Isometry3<f64>; 2],
    /// Torso linear velocity in the world (m/s). Its angular velocity is zero (it only slides).
    pub torso_lin_vel: Vector3<f64>,
    /// Torso linear acceleration in the world (m/s²). Its angular acceleration is zero.
    pub torso_lin_acc: Vector3<f64>,
}

impl AvatarData {
    /// Data for `model` with every channel at rest at 0 (clamped into its range), kinematics computed.
    pub fn new(model: &AvatarModel) -> Self {
        let q = model.channels.each_ref().map(|c| c.clamp(0.0));
        let mut data = Self {
            q,
            qd: [0.0; NUM_CHANNELS],
            qdd: [0.0; NUM_CHANNELS],
            target: q,
            target_vel: [0.0; NUM_CHANNELS],
            target_acc: [0.0; NUM_CHANNELS],
            joint_q: vec![0.0; model.joints.len()],
            world_from_body: vec![Isometry3::identity(); model.bodies.len()],
            world_from_geom: vec![Isometry3::identity(); model.geoms.len()],
            hand_pos: [Point3::origin(); 2],
            world_from_mount: [Isometry3::identity(); 2],
            torso_lin_vel: Vector3::zeros(),
            torso_lin_acc: Vector3::zeros(),
        };
        avatar_kinematics(model, &mut data);
        data
    }

    /// Data at keyframe `key` (at rest, targets = positions), kinematics computed.
    ///
    /// # Errors
    /// As [`AvatarData::set_state`].
    pub fn at_keyframe(model: &AvatarModel, key: &AvatarKeyframe) -> Result<Self> {
        let mut data = Self::new(model);
        data.set_state(model, &key.channels)?;
        Ok(data)
    }

    /// Puts the avatar at rest at channel positions `q` (targets = `q`, velocities and accelerations 0)
    /// and recomputes the kinematics.
    ///
    /// # Errors
    /// [`Error::WrongLength`] / [`Error::NonFinite`] for a bad `q`; [`Error::JointOutOfRange`] (with the
    /// channel index as `joint`) when a value is outside its channel's range.
    pub fn set_state(&mut self, model: &AvatarModel, q: &[f64]) -> Result<()> {
        crate::error::check_finite("q", q, NUM_CHANNELS)?;
        for (i, (c, &v)) in model.channels.iter().zip(q).enumerate() {
            if v < c.lower || v > c.upper {
                return Err(Error::JointOutOfRange {
                    joint: i,
                    value: v,
                    lower: c.lower,
                    upper: c.upper,
                });
            }
        }
        self.q.copy_from_slice(q);
        self.target.copy_from_slice(q);
        self.target_vel = [0.0; NUM_CHANNELS];
        self.target_acc = [0.0; NUM_CHANNELS];
        self.qd = [0.0; NUM_CHANNELS];
        self.qdd = [0.0; NUM_CHANNELS];
        avatar_kinematics(model, self);
        Ok(())
    }

    /// Sets set-point targets (reference velocity and acceleration zero), clamped into the channel ranges
    /// (the behaviour script may add tremor on top of a target at a range limit). Allocation-free.
    ///
    /// # Errors
    /// [`Error::WrongLength`] / [`Error::NonFinite`]; the targets are unchanged then.
    pub fn set_targets(&mut self, model: &AvatarModel, targets: &[f64]) -> Result<()> {
        crate::error::check_finite("targets", targets, NUM_CHANNELS)?;
        for ((t, c), &v) in self.target.iter_mut().zip(&model.channels).zip(targets) {
            *t = c.clamp(v);
        }
        self.target_vel = [0.0; NUM_CHANNELS];
        self.target_acc = [0.0; NUM_CHANNELS];
        Ok(())
    }

    /// Sets a moving reference: position, velocity and acceleration (e.g. a
    /// [`MinJerk`](crate::scene::motion::MinJerk) sample), which the servo tracks without lag. A position outside its
    /// range is clamped, and that channel's feed-forward set to zero. Allocation-free.
    ///
    /// # Errors
    /// [`Error::WrongLength`] / [`Error::NonFinite`]; the reference is unchanged then.
    pub fn set_reference(
        &mut self,
        model: &AvatarModel,
        pos: &[f64],
        vel: &[f64],
        acc: &[f64],
    ) -> Result<()> {
        crate::error::check_finite("pos", pos, NUM_CHANNELS)?;
        crate::error::check_finite("vel", vel, NUM_CHANNELS)?;
        crate::error::check_finite("acc", acc, NUM_CHANNELS)?;
        for (i, c) in model.channels.iter().enumerate() {
            let inside = pos[i] >= c.lower && pos[i] <= c.upper;
            self.target[i] = c.clamp(pos[i]);
            self.target_vel[i] = if inside { vel[i] } else { 0.0 };
            self.target_acc[i] = if inside { acc[i] } else { 0.0 };
        }
        Ok(())
    }

    /// World position of `side`'s hand site (`hand_site_r` / `hand_site_l`).
    pub fn hand(&self, side: Side) -> Point3<f64> {
        self.hand_pos[side.index()]
    }

    /// World pose of the torso body.
    pub fn world_from_torso(&self, model: &AvatarModel) -> Isometry3<f64> {
        self.world_from_body[model.torso]
    }

    /// World pose of `side`'s robot arm base (the seed's `base_link` / `base_link2`, sites `main_site` /
    /// `slave_site`).
    pub fn world_from_mount(&self, side: Side) -> Isometry3<f64> {
        self.world_from_mount[side.index()]
    }

    /// Linear velocity of `side`'s arm base origin in the world (m/s); equal to the torso's, which only slides.
    pub fn mount_lin_vel(&self, _side: Side) -> Vector3<f64> {
        self.torso_lin_vel
    }

    /// Linear acceleration of `side`'s arm base origin in the world (m/s²).
    pub fn mount_lin_acc(&self, _side: Side) -> Vector3<f64> {
        self.torso_lin_acc
    }

    /// Angular velocity of the arm bases in the world (rad/s): zero, the torso does not rotate.
    pub fn mount_ang_vel(&self, _side: Side) -> Vector3<f64> {
        Vector3::zeros()
    }

    /// Angular acceleration of the arm bases in the world (rad/s²): zero.
    pub fn mount_ang_acc(&self, _side: Side) -> Vector3<f64> {
        Vector3::zeros()
    }

    /// Apparent gravity `g − a_base` in `side`'s base frame (m/s²): what a fixed-base dynamics algorithm
    /// (RNEA/ABA with the base acceleration folded into gravity) should use for the arm on this mount.
    /// Exact here because the base does not rotate.
    pub fn mount_apparent_gravity(&self, side: Side, gravity_world: &Vector3<f64>) -> Vector3<f64> {
        let world_from_mount = self.world_from_mount(side);
        world_from_mount
            .rotation
            .inverse_transform_vector(&(gravity_world - self.mount_lin_acc(side)))
    }
}
