//! The worker (avatar): a kinematic humanoid of capsules, spheres and boxes that carries the two arms.
//!
//! Source of every number in this file: `shared/reference/gen3/FACTS.md` §10 (bodies §10.1, geoms §10.2,
//! joints and equality couplings §10.3, keyframes §10.4), read from the seed's MJCF
//! `supernumerary_humanoid.xml` (github.com/CROBOT974/Development-of-Trajectory-Based-Control-of-Supernumerary-
//! Robotic-Limbs-for-Assembling-Tasks, commit `bd761a6`). The data is written here from those facts; no seed
//! file is copied.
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
//! The split into files follows the model/data/algorithm pattern: this file holds the constant
//! [`AvatarModel`], its [`AvatarData`] scratch pad and the keyframes; the algorithms are free functions in
//! [`super::avatar_kinematics`] (forward kinematics, hand reach IK) and [`super::avatar_servo`] (the channel
//! servo), re-exported here.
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

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use super::avatar_kinematics::{
    avatar_frames, avatar_geom_poses, avatar_kinematics, hand_position, hand_position_jacobian,
    solve_hand_reach, solve_hand_reach_with, ReachOptions,
};
pub use super::avatar_servo::{servo_step, servo_step_frames};

/// Number of avatar position channels: lift + 3 per arm.
pub const NUM_CHANNELS: usize = 7;

/// A vector of the seven channel values, in channel order (see [`CHANNEL_NAMES`]).
pub type Channels = [f64; NUM_CHANNELS];

/// Index of the lift channel (m, slide of the torso along world z; 0 = standing, negative = squatting).
pub const CH_LIFT: usize = 0;
/// Index of the right arm's `shoulder1` channel (rad).
pub const CH_R_SHOULDER1: usize = 1;
/// Index of the right arm's `shoulder2` channel (rad).
pub const CH_R_SHOULDER2: usize = 2;
/// Index of the right arm's `elbow` channel (rad).
pub const CH_R_ELBOW: usize = 3;
/// Index of the left arm's `shoulder1` channel (rad).
pub const CH_L_SHOULDER1: usize = 4;
/// Index of the left arm's `shoulder2` channel (rad).
pub const CH_L_SHOULDER2: usize = 5;
/// Index of the left arm's `elbow` channel (rad).
pub const CH_L_ELBOW: usize = 6;

/// Channel names, in channel order.
pub const CHANNEL_NAMES: [&str; NUM_CHANNELS] = [
    "lift",
    "shoulder1_right",
    "shoulder2_right",
    "elbow_right",
    "shoulder1_left",
    "shoulder2_left",
    "elbow_left",
];

/// Standard gravity in the world frame (m/s²), used by [`AvatarData::mount_apparent_gravity`].
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// A side of the worker. The main arm is mounted on the right (−y), the secondary arm on the left (+y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The worker's right (−y): the right human arm and the main robot arm.
    Right,
    /// The worker's left (+y): the left human arm and the secondary robot arm.
    Left,
}

impl Side {
    /// The main robot arm's side.
    pub const MAIN: Side = Side::Right;
    /// The secondary robot arm's side.
    pub const SECONDARY: Side = Side::Left;
    /// Both sides, right first (the index order of every per-side array in this module).
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];

    /// 0 for right, 1 for left: the index into per-side arrays.
    pub const fn index(self) -> usize {
        match self {
            Side::Right => 0,
            Side::Left => 1,
        }
    }

    /// Channel indices of this side's human arm: `[shoulder1, shoulder2, elbow]`.
    pub const fn arm_channels(self) -> [usize; 3] {
        match self {
            Side::Right => [CH_R_SHOULDER1, CH_R_SHOULDER2, CH_R_ELBOW],
            Side::Left => [CH_L_SHOULDER1, CH_L_SHOULDER2, CH_L_ELBOW],
        }
    }
}

/// How a joint's value is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointDrive {
    /// The joint follows position channel `.0` (index into [`Channels`]).
    Channel(usize),
    /// The joint is a polynomial of an earlier joint, as a MuJoCo joint equality
    /// (`joint1 = c0 + c1·joint2 + c2·joint2²`).
    Coupled {
        /// Index of the source joint (`joint2`); must come before this joint in [`AvatarModel::joints`].
        source: usize,
        /// Polynomial coefficients `[c0, c1, c2]`.
        coef: [f64; 3],
    },
}

/// Joint type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Revolute joint: rotation by `q` rad about `axis` through `pos`.
    Hinge,
    /// Prismatic joint: translation by `q` m along `axis`.
    Slide,
}

/// One avatar joint (a MuJoCo `<joint>`), acting on the body it belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AvatarJoint {
    /// Name as in the seed MJCF.
    pub name: String,
    /// Index of the body it moves.
    pub body: usize,
    /// Hinge or slide.
    pub kind: JointKind,
    /// Axis in the body frame, as written in the seed (normalised on use).
    pub axis: [f64; 3],
    /// Anchor in the body frame (hinges rotate about it), m.
    pub pos: [f64; 3],
    /// Where its value comes from.
    pub drive: JointDrive,
}

/// One avatar body (a MuJoCo `<body>`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AvatarBody {
    /// Name as in the seed MJCF.
    pub name: String,
    /// Parent body index; `None` for the root (attached to the world). Parents precede children.
    pub parent: Option<usize>,
    /// Position in the parent frame, m.
    pub pos: [f64; 3],
    /// Orientation in the parent frame, quaternion (w, x, y, z), normalised on use.
    pub quat: [f64; 4],
}

impl AvatarBody {
    /// The fixed placement `parent_from_body` (before the body's joints act).
    pub fn parent_from_body(&self) -> Isometry3<f64> {
        isometry(self.pos, self.quat)
    }
}

/// Shape of a geom, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeomShape {
    /// Capsule along the geom frame's z axis, segment from `−half_length` to `+half_length`.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half the length of the axis segment, m.
        half_length: f64,
    },
    /// Sphere centred at the geom origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// Box centred at the geom origin, axes along the geom frame.
    Box {
        /// Half extents along x, y, z, m.
        half_extents: [f64; 3],
    },
}

/// What a geom stands for, so the collision module can choose its pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeomRole {
    /// Part of the human body. The robot must never touch these, including the arms and hands that the
    /// seed left out of its contacts (`seed_contact = false`).
    Human,
    /// The backpack the arm bases are bolted to.
    Bag,
    /// The seed's invisible lift rod (world-fixed, from the floor to 0.9 m between the legs); a collider in the
    /// seed, kept for completeness. Not part of the human.
    Support,
}

/// One avatar geom (a MuJoCo `<geom>`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AvatarGeom {
    /// Name as in the seed MJCF (the seed's three bag boxes are unnamed; they are named here).
    pub name: String,
    /// Index of the body it is fixed to.
    pub body: usize,
    /// Shape and size.
    pub shape: GeomShape,
    /// Position of the geom frame in the body frame, m.
    pub pos: [f64; 3],
    /// Orientation of the geom frame in the body frame, quaternion (w, x, y, z), normalised on use.
    pub quat: [f64; 4],
    /// Role (human, bag, support).
    pub role: GeomRole,
    /// Whether the seed let it collide (`contype`/`conaffinity` non-zero).
    pub seed_contact: bool,
    /// Whether the seed draws it (the lift rod has alpha 0).
    pub visible: bool,
}

impl AvatarGeom {
    /// A capsule given as MuJoCo's `fromto` (both end points in the body frame).
    pub fn capsule_fromto(
        name: &str,
        body: usize,
        radius: f64,
        from: [f64; 3],
        to: [f64; 3],
    ) -> Self {
        let a = Vector3::from(from);
        let b = Vector3::from(to);
        let d = b - a;
        let half_length = 0.5 * d.norm();
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d)
            // Antiparallel to z: MuJoCo's choice, a half turn about x.
            .unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let c = 0.5 * (a + b);
        Self {
            name: name.to_owned(),
            body,
            shape: GeomShape::Capsule {
                radius,
                half_length,
            },
            pos: [c.x, c.y, c.z],
            quat: quat_wxyz(&rot),
            role: GeomRole::Human,
            seed_contact: true,
            visible: true,
        }
    }

    /// A sphere at `pos` whose frame's z axis points along `zaxis` (MuJoCo's `zaxis`, minimal rotation).
    pub fn sphere(name: &str, body: usize, radius: f64, pos: [f64; 3], zaxis: [f64; 3]) -> Self {
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::from(zaxis))
            .unwrap_or_else(UnitQuaternion::identity);
        Self {
            name: name.to_owned(),
            body,
            shape: GeomShape::Sphere { radius },
            pos,
            quat: quat_wxyz(&rot),
            role: GeomRole::Human,
            seed_contact: true,
            visible: true,
        }
    }

    /// A box of `half_extents` at `pos`, `quat` (w, x, y, z) in the body frame, role [`GeomRole::Bag`].
    pub fn bag_box(
        name: &str,
        body: usize,
        half_extents: [f64; 3],
        pos: [f64; 3],
        quat: [f64; 4],
    ) -> Self {
        Self {
            name: name.to_owned(),
            body,
            shape: GeomShape::Box { half_extents },
            pos,
            quat,
            role: GeomRole::Bag,
            seed_contact: true,
            visible: true,
        }
    }

    /// The fixed placement `body_from_geom`.
    pub fn body_from_geom(&self) -> Isometry3<f64> {
        isometry(self.pos, self.quat)
    }

    /// For a capsule at world pose `world_from_geom`, its axis end points in the world (`None` otherwise).
    pub fn capsule_segment(
        &self,
        world_from_geom: &Isometry3<f64>,
    ) -> Option<(Point3<f64>, Point3<f64>)> {
        match self.shape {
            GeomShape::Capsule { half_length, .. } => Some((
                world_from_geom * Point3::new(0.0, 0.0, -half_length),
                world_from_geom * Point3::new(0.0, 0.0, half_length),
            )),
            _ => None,
        }
    }
}

/// Where a robot arm's base is bolted: the seed's `base_link` (main, right) and `base_link2` (secondary, left).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmMount {
    /// The seed's body name of the arm base.
    pub name: String,
    /// Index of the avatar body it is fixed to (the bag).
    pub body: usize,
    /// Position in that body's frame, m.
    pub pos: [f64; 3],
    /// Orientation in that body's frame, quaternion (w, x, y, z): Rx(±45°), base z tilted outward.
    pub quat: [f64; 4],
}

impl ArmMount {
    /// The fixed placement `body_from_mount`.
    pub fn body_from_mount(&self) -> Isometry3<f64> {
        isometry(self.pos, self.quat)
    }
}

/// One position channel and its servo (see [`servo_step`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelSpec {
    /// Channel name (see [`CHANNEL_NAMES`]).
    pub name: String,
    /// Lower position limit (m for the lift, rad for the arms).
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Servo natural frequency ω, rad/s (critically damped: stiffness ω², damping 2ω).
    pub omega: f64,
    /// Velocity limit (m/s or rad/s), symmetric.
    pub max_velocity: f64,
    /// Acceleration limit (m/s² or rad/s²), symmetric.
    pub max_acceleration: f64,
}

impl ChannelSpec {
    /// Clamps `value` into `[lower, upper]`.
    pub fn clamp(&self, value: f64) -> f64 {
        value.clamp(self.lower, self.upper)
    }
}

/// The avatar's constant description: body tree, joints, geoms, arm mounts and channels.
///
/// `Default` is the seed's avatar (FACTS.md §10). It (de)serialises with serde (see [`AvatarModel::from_json`]),
/// so the JSON form is the documented data format; [`AvatarModel::validate`] checks a loaded one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AvatarModel {
    /// Bodies, parents before children (`nbody`).
    pub bodies: Vec<AvatarBody>,
    /// Joints, in MuJoCo declaration order (`njnt`); several joints of one body compose in this order.
    pub joints: Vec<AvatarJoint>,
    /// Geoms (`ngeom`).
    pub geoms: Vec<AvatarGeom>,
    /// The seven channels, in channel order.
    pub channels: [ChannelSpec; NUM_CHANNELS],
    /// Arm mounts, `[right/main, left/secondary]`.
    pub mounts: [ArmMount; 2],
    /// Index of the torso body (it carries the bag and both arms; it moves only through the lift).
    pub torso: usize,
    /// Hand body indices `[right, left]`; the seed's sites `hand_site_r`/`hand_site_l` are at their origins.
    pub hands: [usize; 2],
}

impl AvatarModel {
    /// Deepest body chain [`AvatarModel::validate`] accepts (root to leaf).
    pub const MAX_DEPTH: usize = 16;

    /// Parses a model from JSON and validates it.
    pub fn from_json(text: &str) -> Result<Self> {
        let model: Self = serde_json::from_str(text).map_err(|e| Error::InvalidModel {
            field: "avatar".into(),
            reason: e.to_string(),
        })?;
        model.validate()?;
        Ok(model)
    }

    /// Serialises the model to pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("AvatarModel serialises")
    }

    /// Index of the body called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the geom called `name`.
    pub fn geom_index(&self, name: &str) -> Option<usize> {
        self.geoms.iter().position(|g| g.name == name)
    }

    /// The mount of `side`'s robot arm.
    pub fn mount(&self, side: Side) -> &ArmMount {
        &self.mounts[side.index()]
    }

    /// Channel limits as `(lower, upper)` arrays.
    pub fn channel_limits(&self) -> (Channels, Channels) {
        (
            self.channels.each_ref().map(|c| c.lower),
            self.channels.each_ref().map(|c| c.upper),
        )
    }

    /// Checks indices, ordering, axes, quaternions, sizes and channel specs.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] naming the first offending field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: String, reason: &str| {
            Err(Error::InvalidModel {
                field,
                reason: reason.to_owned(),
            })
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for (i, b) in self.bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                if p >= i {
                    return bad(
                        format!("bodies[{i}].parent"),
                        "parent must precede the body",
                    );
                }
            }
            if !finite(&b.pos) || !finite(&b.quat) || norm(&b.quat) < 1e-9 {
                return bad(
                    format!("bodies[{i}]"),
                    "pos/quat must be finite, quat non-zero",
                );
            }
        }
        for i in 0..self.bodies.len() {
            let (mut depth, mut at) = (1, i);
            while let Some(p) = self.bodies[at].parent {
                depth += 1;
                at = p;
            }
            if depth > Self::MAX_DEPTH {
                return bad(
                    format!("bodies[{i}]"),
                    "body chain deeper than AvatarModel::MAX_DEPTH",
                );
            }
        }
        let mut last_body = 0;
        for (i, j) in self.joints.iter().enumerate() {
            if j.body >= self.bodies.len() {
                return bad(format!("joints[{i}].body"), "index out of range");
            }
            if j.body < last_body {
                return bad(
                    format!("joints[{i}].body"),
                    "joints must be grouped in body order",
                );
            }
            last_body = j.body;
            if !finite(&j.axis) || norm(&j.axis) < 1e-9 || !finite(&j.pos) {
                return bad(
                    format!("joints[{i}].axis"),
                    "axis must be finite and non-zero, pos finite",
                );
            }
            match j.drive {
                JointDrive::Channel(c) if c >= NUM_CHANNELS => {
                    return bad(format!("joints[{i}].drive"), "channel index out of range")
                }
                JointDrive::Coupled { source, coef } if source >= i || !finite(&coef) => {
                    return bad(
                        format!("joints[{i}].drive"),
                        "source must be an earlier joint, coef finite",
                    )
                }
                _ => {}
            }
        }
        for (i, g) in self.geoms.iter().enumerate() {
            if g.body >= self.bodies.len() {
                return bad(format!("geoms[{i}].body"), "index out of range");
            }
            let size_ok = match g.shape {
                GeomShape::Capsule {
                    radius,
                    half_length,
                } => radius > 0.0 && half_length >= 0.0,
                GeomShape::Sphere { radius } => radius > 0.0,
                GeomShape::Box { half_extents } => half_extents.iter().all(|&h| h > 0.0),
            };
            if !size_ok || !finite(&g.pos) || !finite(&g.quat) || norm(&g.quat) < 1e-9 {
                return bad(
                    format!("geoms[{i}]"),
                    "sizes must be positive, pos/quat finite",
                );
            }
        }
        for (i, c) in self.channels.iter().enumerate() {
            let ok = c.lower.is_finite()
                && c.upper.is_finite()
                && c.lower <= c.upper
                && c.omega > 0.0
                && c.max_velocity > 0.0
                && c.max_acceleration > 0.0;
            if !ok {
                return bad(
                    format!("channels[{i}]"),
                    "need lower <= upper and positive omega/limits",
                );
            }
        }
        for (i, m) in self.mounts.iter().enumerate() {
            if m.body >= self.bodies.len()
                || !finite(&m.pos)
                || !finite(&m.quat)
                || norm(&m.quat) < 1e-9
            {
                return bad(
                    format!("mounts[{i}]"),
                    "body out of range or pos/quat invalid",
                );
            }
        }
        if self.torso >= self.bodies.len() || self.hands.iter().any(|&h| h >= self.bodies.len()) {
            return bad("torso/hands".into(), "body index out of range");
        }
        // The torso (and so the bag and arm bases) must move through the lift slide alone, so the mount
        // velocity/acceleration are `axis · lift_dot` / `axis · lift_ddot`.
        let moves = |b: usize| self.joints.iter().filter(move |j| j.body == b);
        let mut at = self.bodies[self.torso].parent;
        while let Some(b) = at {
            if moves(b).next().is_some() {
                return bad(
                    format!("bodies[{b}]"),
                    "an ancestor of the torso must not have joints",
                );
            }
            at = self.bodies[b].parent;
        }
        let torso_joints: Vec<_> = moves(self.torso).collect();
        if torso_joints.len() != 1
            || torso_joints[0].kind != JointKind::Slide
            || torso_joints[0].drive != JointDrive::Channel(CH_LIFT)
        {
            return bad(
                "torso".into(),
                "the torso must have exactly one slide joint driven by the lift",
            );
        }
        for (i, &m) in self.mounts.iter().map(|m| &m.body).enumerate() {
            let mut at = Some(m);
            while let Some(b) = at {
                if b == self.torso {
                    break;
                }
                if moves(b).next().is_some() {
                    return bad(
                        format!("mounts[{i}].body"),
                        "bodies between torso and mount must be rigid",
                    );
                }
                at = self.bodies[b].parent;
            }
            if at.is_none() {
                return bad(format!("mounts[{i}].body"), "mount must ride on the torso");
            }
        }
        Ok(())
    }
}

impl Default for AvatarModel {
    /// The seed's avatar (FACTS.md §10.1–§10.3).
    fn default() -> Self {
        seed_avatar()
    }
}

/// Quaternion (w, x, y, z) of a rotation by `deg` degrees about x.
fn rx_deg(deg: f64) -> [f64; 4] {
    let h = 0.5 * deg.to_radians();
    [h.cos(), h.sin(), 0.0, 0.0]
}

const IDENTITY: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

fn seed_avatar() -> AvatarModel {
    // --- bodies (§10.1) -------------------------------------------------------------------------------
    let body = |name: &str, parent: Option<usize>, pos: [f64; 3]| AvatarBody {
        name: name.to_owned(),
        parent,
        pos,
        quat: IDENTITY,
    };
    let bodies = vec![
        body("bodylift", None, [0.0, 0.0, 0.0]),                // 0
        body("torso", Some(0), [-0.1, 0.0, 1.202]),             // 1
        body("head", Some(1), [0.0, 0.0, 0.19]),                // 2
        body("waist_lower", Some(1), [-0.01, 0.0, -0.24]),      // 3
        body("pelvis", Some(3), [0.0, 0.0, -0.105]),            // 4
        body("thigh_right", Some(4), [0.0, -0.1, -0.04]),       // 5
        body("shin_right", Some(5), [0.0, 0.01, -0.4]),         // 6
        body("thigh_left", Some(4), [0.0, 0.1, -0.04]),         // 7
        body("shin_left", Some(7), [0.0, -0.01, -0.4]),         // 8
        body("upper_arm_right", Some(1), [0.0, -0.17, 0.06]),   // 9
        body("lower_arm_right", Some(9), [0.18, -0.18, -0.18]), // 10
        body("hand_right", Some(10), [0.18, 0.18, 0.18]),       // 11
        body("upper_arm_left", Some(1), [0.0, 0.17, 0.06]),     // 12
        body("lower_arm_left", Some(12), [0.18, 0.18, -0.18]),  // 13
        body("hand_left", Some(13), [0.18, -0.18, 0.18]),       // 14
        body("bag", Some(1), [0.0, 0.0, 0.0]),                  // 15
    ];

    // --- joints (§10.3), declaration order ----------------------------------------------------------
    let joint = |name: &str,
                 body: usize,
                 kind: JointKind,
                 axis: [f64; 3],
                 pos: [f64; 3],
                 drive: JointDrive| {
        AvatarJoint {
            name: name.to_owned(),
            body,
            kind,
            axis,
            pos,
            drive,
        }
    };
    use JointDrive::{Channel, Coupled};
    use JointKind::{Hinge, Slide};
    let o = [0.0; 3];
    let knee_pos = [0.0, 0.0, 0.02];
    let joints = vec![
        joint("body_lift", 1, Slide, [0.0, 0.0, 1.0], o, Channel(CH_LIFT)), // 0
        // Equalities: hip_y_right = 2.5·body_lift; knee_right = 2.8·hip + 0.7·hip²; left = right.
        joint(
            "hip_y_right",
            5,
            Hinge,
            [0.0, 1.0, 0.0],
            o,
            Coupled {
                source: 0,
                coef: [0.0, 2.5, 0.0],
            },
        ), // 1
        joint(
            "knee_right",
            6,
            Hinge,
            [0.0, -1.0, 0.0],
            knee_pos,
            Coupled {
                source: 1,
                coef: [0.0, 2.8, 0.7],
            },
        ), // 2
        joint(
            "hip_y_left",
            7,
            Hinge,
            [0.0, 1.0, 0.0],
            o,
            Coupled {
                source: 1,
                coef: [0.0, 1.0, 0.0],
            },
        ), // 3
        joint(
            "knee_left",
            8,
            Hinge,
            [0.0, -1.0, 0.0],
            knee_pos,
            Coupled {
                source: 2,
                coef: [0.0, 1.0, 0.0],
            },
        ), // 4
        joint(
            "shoulder1_right",
            9,
            Hinge,
            [2.0, 1.0, 1.0],
            o,
            Channel(CH_R_SHOULDER1),
        ),
        joint(
            "shoulder2_right",
            9,
            Hinge,
            [0.0, -1.0, 1.0],
            o,
            Channel(CH_R_SHOULDER2),
        ),
        joint(
            "elbow_right",
            10,
            Hinge,
            [0.0, -1.0, 1.0],
            o,
            Channel(CH_R_ELBOW),
        ),
        joint(
            "shoulder1_left",
            12,
            Hinge,
            [-2.0, 1.0, -1.0],
            o,
            Channel(CH_L_SHOULDER1),
        ),
        joint(
            "shoulder2_left",
            12,
            Hinge,
            [0.0, -1.0, -1.0],
            o,
            Channel(CH_L_SHOULDER2),
        ),
        joint(
            "elbow_left",
            13,
            Hinge,
            [0.0, -1.0, -1.0],
            o,
            Channel(CH_L_ELBOW),
        ),
    ];

    // --- geoms (§10.2) ---------------------------------------------------------------------------------
    let cap = AvatarGeom::capsule_fromto;
    let mut lift = cap("lift", 0, 0.01, [0.0, 0.0, 0.0], [0.0, 0.0, 0.9]);
    lift.role = GeomRole::Support;
    lift.visible = false;
    let no_contact = |mut g: AvatarGeom| {
        g.seed_contact = false;
        g
    };
    let q45 = 0.923_88_f64;
    let s45 = 0.382_68_f64;
    let geoms = vec![
        lift,
        cap("torso", 1, 0.07, [0.0, -0.07, 0.0], [0.0, 0.07, 0.0]),
        cap(
            "waist_upper",
            1,
            0.06,
            [-0.01, -0.06, -0.12],
            [-0.01, 0.06, -0.12],
        ),
        AvatarGeom::sphere("head", 2, 0.09, o, [0.0, 0.0, 1.0]),
        cap("waist_lower", 3, 0.055, [0.0, -0.06, 0.0], [0.0, 0.06, 0.0]),
        cap("butt", 4, 0.09, [-0.02, -0.07, 0.0], [-0.02, 0.07, 0.0]),
        cap("thigh_right", 5, 0.06, o, [0.0, 0.01, -0.34]),
        cap("shin_right", 6, 0.049, o, [0.0, 0.0, -0.3]),
        cap("thigh_left", 7, 0.06, o, [0.0, -0.01, -0.34]),
        cap("shin_left", 8, 0.049, o, [0.0, 0.0, -0.3]),
        no_contact(cap("upper_arm_right", 9, 0.04, o, [0.16, -0.16, -0.16])),
        no_contact(cap(
            "lower_arm_right",
            10,
            0.031,
            [0.01, 0.01, 0.01],
            [0.17, 0.17, 0.17],
        )),
        no_contact(AvatarGeom::sphere(
            "hand_right",
            11,
            0.04,
            o,
            [1.0, 1.0, 1.0],
        )),
        no_contact(cap("upper_arm_left", 12, 0.04, o, [0.16, 0.16, -0.16])),
        no_contact(cap(
            "lower_arm_left",
            13,
            0.031,
            [0.01, -0.01, 0.01],
            [0.17, -0.17, 0.17],
        )),
        no_contact(AvatarGeom::sphere(
            "hand_left",
            14,
            0.04,
            o,
            [1.0, -1.0, 1.0],
        )),
        AvatarGeom::bag_box(
            "bag_back",
            15,
            [0.01, 0.15, 0.1],
            [-0.1, 0.0, -0.1],
            IDENTITY,
        ),
        AvatarGeom::bag_box(
            "bag_plate_right",
            15,
            [0.08, 0.09, 0.01],
            [-0.17, -0.06, -0.12],
            [q45, s45, 0.0, 0.0],
        ),
        AvatarGeom::bag_box(
            "bag_plate_left",
            15,
            [0.08, 0.09, 0.01],
            [-0.17, 0.06, -0.12],
            [q45, -s45, 0.0, 0.0],
        ),
    ];

    // --- arm mounts (§10.1): bases in the bag (= torso) frame, rotated ±45° about x ----------------------
    let mounts = [
        ArmMount {
            name: "base_link".into(),
            body: 15,
            pos: [-0.19, -0.06, -0.11],
            quat: rx_deg(45.0),
        },
        ArmMount {
            name: "base_link2".into(),
            body: 15,
            pos: [-0.19, 0.06, -0.11],
            quat: rx_deg(-45.0),
        },
    ];

    // --- channels ----------------------------------------------------------------------------------------
    // Ranges: arms as the seed's joint ranges (§10.3). The seed's lift slide has no range; here
    // [−0.75, 0]: 0 is standing with straight legs, and the coupled knee (2.8·h + 0.7·h², h = 2.5·lift)
    // stays inside the seed's intended −160°…2° (written in degrees, read as radians, §11.11) down to
    // lift −0.7586, so −0.75 (knees −159.6°, hips −107.4°) is the deepest squat; the seed squats to −0.67.
    // Servo: natural frequency ω, human-like velocity limits; acceleration limits ≥ 0.37·ω·v_max, the peak
    // deceleration a critically damped servo asks for when it leaves the velocity limit, so that
    // deceleration is never clipped (no overshoot).
    let ch = |name: &str, lower: f64, upper: f64, omega: f64, v: f64, a: f64| ChannelSpec {
        name: name.to_owned(),
        lower,
        upper,
        omega,
        max_velocity: v,
        max_acceleration: a,
    };
    let shoulder = |name: &str| ch(name, -4.25, 3.0, 8.0, 1.5, 8.0);
    let elbow = |name: &str| ch(name, -2.5, 1.25, 8.0, 1.5, 8.0);
    let channels = [
        ch(CHANNEL_NAMES[0], -0.75, 0.0, 6.0, 0.5, 2.0),
        shoulder(CHANNEL_NAMES[1]),
        shoulder(CHANNEL_NAMES[2]),
        elbow(CHANNEL_NAMES[3]),
        shoulder(CHANNEL_NAMES[4]),
        shoulder(CHANNEL_NAMES[5]),
        elbow(CHANNEL_NAMES[6]),
    ];

    AvatarModel {
        bodies,
        joints,
        geoms,
        channels,
        mounts,
        torso: 1,
        hands: [11, 14],
    }
}

// ------------------------------------------------------------------------------------------------------
// Keyframes (§10.4)
// ------------------------------------------------------------------------------------------------------

/// A named avatar posture: the seven channel values (the legs follow from the lift).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AvatarKeyframe {
    /// The seed's key name without its `new_` prefix.
    pub name: &'static str,
    /// Channel values, in channel order.
    pub channels: Channels,
}

/// Seed key `stand_grab` (FACTS §10.4 #0): standing, both arms hanging (the initial pose).
pub const STAND_GRAB: AvatarKeyframe = AvatarKeyframe {
    name: "stand_grab",
    channels: [0.0, 0.60, -0.52, -1.05, 0.58, -0.52, -1.05],
};
/// Seed key `stand_holdup` (#1): standing, both arms raised.
pub const STAND_HOLDUP: AvatarKeyframe = AvatarKeyframe {
    name: "stand_holdup",
    channels: [0.0, -2.1, 1.01, -1.3, -1.84, 0.98, -1.3],
};
/// Seed key `stand_holdup2` (#2): standing, right arm down, left arm raised ("stand, hold the tube").
pub const STAND_HOLDUP2: AvatarKeyframe = AvatarKeyframe {
    name: "stand_holdup2",
    channels: [0.0, 0.60, -0.52, -1.05, 0.209, 0.209, 0.2],
};
/// Seed key `down` (#3): squatting (lift −0.67), arms hanging as in [`STAND_GRAB`]. The seed's key stores legs
/// −1.7/−2.8; the equality couplings give −1.675/−2.7265, which is what this model uses.
pub const DOWN: AvatarKeyframe = AvatarKeyframe {
    name: "down",
    channels: [-0.67, 0.60, -0.52, -1.05, 0.58, -0.52, -1.05],
};

/// All keyframes, in the seed's order.
pub const KEYFRAMES: [AvatarKeyframe; 4] = [STAND_GRAB, STAND_HOLDUP, STAND_HOLDUP2, DOWN];

/// The keyframe called `name` (with or without the seed's `new_` prefix).
pub fn keyframe(name: &str) -> Option<&'static AvatarKeyframe> {
    let name = name.strip_prefix("new_").unwrap_or(name);
    KEYFRAMES.iter().find(|k| k.name == name)
}

// ------------------------------------------------------------------------------------------------------
// Data
// ------------------------------------------------------------------------------------------------------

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
    /// [`MinJerk`](super::motion::MinJerk) sample), which the servo tracks without lag. A position outside its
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

// ------------------------------------------------------------------------------------------------------
// Small helpers
// ------------------------------------------------------------------------------------------------------

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Isometry from a position and a (w, x, y, z) quaternion (normalised here).
pub(crate) fn isometry(pos: [f64; 3], quat: [f64; 4]) -> Isometry3<f64> {
    let [w, x, y, z] = quat;
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    Isometry3::from_parts(Translation3::new(pos[0], pos[1], pos[2]), rot)
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Normalised joint axis (validated non-zero).
pub(crate) fn unit_axis(axis: [f64; 3]) -> Unit<Vector3<f64>> {
    Unit::new_normalize(Vector3::from(axis))
}
