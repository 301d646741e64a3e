//! The worker (avatar): a kinematic humanoid of capsules, spheres and boxes that carries the two arms.
//!
//! The model is data: `env-core/data/avatar.json`, written from the seed's MJCF `supernumerary_humanoid.xml`
//! (github.com/CROBOT974/Development-of-Trajectory-Based-Control-of-Supernumerary-Robotic-Limbs-for-
//! Assembling-Tasks, commit `bd761a6`; no seed file is copied), embedded at compile time and checked on
//! load. docs/avatar.md lists its bodies, geoms, joints, channels and keyframes with their sources.
//!
//! # Conventions (MuJoCo's, so the numbers read as in the seed)
//! - World: x forward (the worker faces +x), y left, z up, floor z = 0, SI units, radians.
//! - Every body has a fixed placement in its parent (`pos`, `quat` = w, x, y, z). Its joints act after that
//!   placement, in declaration order: `world_from_body = world_from_parent · parent_from_body · J1(q1) · J2(q2)…`,
//!   where a hinge `J(q)` rotates by `q` about its `axis` (body frame, normalised on use) through its anchor
//!   `pos`, and a slide translates by `q·axis`.
//! - Capsules lie along their geom frame's z axis, from `−half_length` to `+half_length` (MuJoCo's `fromto`
//!   is converted to that form by [`AvatarGeom::capsule_fromto`]).
//!
//! # Channels
//! Seven position channels drive the avatar ([`NUM_CHANNELS`]): `lift`, then per arm `shoulder1`, `shoulder2`,
//! `elbow` (right arm first). The legs have no channel: like the seed's `<equality>` constraints they follow
//! the lift through [`JointDrive::Coupled`] polynomials (hip = 2.5·lift, knee = 2.8·hip + 0.7·hip², left =
//! right).
//!
//! # Files
//! The split follows the model/data/algorithm pattern: [`AvatarModel`] and its parts are constant
//! (`model.rs`), read from JSON (`load.rs`) and checked (`validate.rs`); [`AvatarData`] is the per-episode
//! state (`data.rs`); the algorithms are free functions over both: forward kinematics and hand reach IK
//! (`kinematics.rs`), the channel servo (`servo.rs`). The named postures are in `keyframes.rs`.
//!
//! # Example
//! ```
//! use env_core::scene::avatar::{servo_step, AvatarData, AvatarModel, Side, DOWN, STAND_GRAB};
//!
//! let model = AvatarModel::default();
//! let mut data = AvatarData::at_keyframe(&model, &STAND_GRAB)?;
//! let base = data.world_from_mount(Side::MAIN).translation.vector;
//! assert!((base - nalgebra::Vector3::new(-0.29, -0.06, 1.092)).norm() < 1e-9);
//!
//! data.set_targets(&model, &DOWN.channels)?; // squat
//! for _ in 0..2500 {
//!     servo_step(&model, &mut data, 0.002)?;
//! }
//! assert!((data.world_from_mount(Side::MAIN).translation.z - 0.422).abs() < 1e-4);
//! assert!((data.hand(Side::Right).z - 0.077).abs() < 1e-3);
//! # Ok::<(), env_core::Error>(())
//! ```

mod data;
mod keyframes;
mod kinematics;
mod load;
mod model;
mod servo;
mod validate;

use nalgebra::Vector3;

use crate::dynamics::base::STANDARD_GRAVITY;

pub use data::AvatarData;
pub use keyframes::{
    keyframe, AvatarKeyframe, DOWN, KEYFRAMES, STAND_GRAB, STAND_HOLDUP, STAND_HOLDUP2,
};
pub use kinematics::{
    avatar_frames, avatar_geom_poses, avatar_kinematics, hand_position, hand_position_jacobian,
    solve_hand_reach, solve_hand_reach_with, ReachOptions,
};
pub use load::{
    ActuatorSpec, AvatarSpec, BodySpec, CouplingSpec, GeomShapeSpec, GeomSpec, JointSpec,
    MountSpec, PerSide, AVATAR_JSON,
};
pub use model::{
    ArmMount, AvatarBody, AvatarGeom, AvatarJoint, AvatarModel, ChannelSpec, Channels, GeomRole,
    GeomShape, JointDrive, JointKind, Side, CHANNEL_NAMES, CH_LIFT, CH_L_ELBOW, CH_L_SHOULDER1,
    CH_L_SHOULDER2, CH_R_ELBOW, CH_R_SHOULDER1, CH_R_SHOULDER2, NUM_CHANNELS,
};
pub use servo::{servo_step, servo_step_frames};
pub use validate::QUATERNION_NORM_TOLERANCE;

/// Gravity in the world frame (m/s²), [`STANDARD_GRAVITY`] as a vector; used by
/// [`AvatarData::mount_apparent_gravity`].
pub const GRAVITY: Vector3<f64> = Vector3::new(
    STANDARD_GRAVITY[0],
    STANDARD_GRAVITY[1],
    STANDARD_GRAVITY[2],
);
