//! The avatar's constant description, [`AvatarModel`], and its parts: bodies, joints, geoms, arm mounts
//! and channels, with the channel indices and the [`Side`] of the worker.
//!
//! All cross-references are indices (resolved from names by `load.rs`); [`AvatarModel::validate`]
//! (`validate.rs`) states the invariants the algorithms rely on.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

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
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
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
    /// A capsule given as MuJoCo's `fromto` (both end points in the body frame); role [`GeomRole::Human`],
    /// colliding and visible.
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

    /// A sphere at `pos` whose frame's z axis points along `zaxis` (MuJoCo's `zaxis`, minimal rotation); role
    /// [`GeomRole::Human`], colliding and visible.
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
#[derive(Debug, Clone, PartialEq)]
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

/// One position channel and its servo (see [`servo_step`](super::servo_step)).
#[derive(Debug, Clone, PartialEq)]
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
/// `Default` is the seed's avatar, read from the embedded `env-core/data/avatar.json`
/// ([`AVATAR_JSON`](super::AVATAR_JSON)); [`AvatarModel::from_json`] reads another file of that form
/// ([`AvatarSpec`](super::AvatarSpec)), and [`AvatarModel::validate`] checks a model built or changed in
/// code.
#[derive(Debug, Clone, PartialEq)]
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
}

/// Isometry from a position and a (w, x, y, z) quaternion (normalised here).
pub(super) fn isometry(pos: [f64; 3], quat: [f64; 4]) -> Isometry3<f64> {
    let [w, x, y, z] = quat;
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    Isometry3::from_parts(Translation3::new(pos[0], pos[1], pos[2]), rot)
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Normalised joint axis (validated non-zero).
pub(super) fn unit_axis(axis: [f64; 3]) -> Unit<Vector3<f64>> {
    Unit::new_normalize(Vector3::from(axis))
}
