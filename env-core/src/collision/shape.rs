//! Collision primitives, the groups geoms belong to, and the description of one geom.
//!
//! Conventions follow parry3d (`Capsule::new_z`, `Ball`, `Cuboid`, `HalfSpace`): every shape is centred
//! on its own frame's origin, a capsule's core segment lies on the local z axis, and a half-space is the
//! solid `{p : p_z ≤ 0}` below the local xy plane (outward normal +z), so the floor is a `HalfSpace` geom
//! at the identity pose and free space is `z ≥ 0`.

use std::ops::BitOr;

use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A collision primitive in its own (geom) frame. Lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// Capsule: the points within `radius` of the core segment from `(0, 0, −half_length)` to
    /// `(0, 0, +half_length)`. Total length `2·(half_length + radius)`.
    Capsule {
        /// Half the length of the core segment (≥ 0; 0 makes a sphere).
        half_length: f64,
        /// Radius of the swept sphere (≥ 0; 0 makes a segment).
        radius: f64,
    },
    /// Sphere centred on the geom frame's origin.
    Sphere {
        /// Radius (≥ 0).
        radius: f64,
    },
    /// Box centred on the origin, edges along the local axes.
    Cuboid {
        /// Half side lengths along local x, y, z (each ≥ 0).
        half_extents: Vector3<f64>,
    },
    /// Half-space `{p : p_z ≤ 0}` in the geom frame (outward normal local +z). Infinite: its bounding
    /// sphere is infinite and its pairs are always evaluated exactly (the exact test is as cheap).
    HalfSpace,
}

impl Shape {
    /// Radius of the smallest sphere about the geom frame's origin that contains the shape
    /// (`f64::INFINITY` for a half-space).
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Capsule {
                half_length,
                radius,
            } => half_length + radius,
            Shape::Sphere { radius } => radius,
            Shape::Cuboid { half_extents } => half_extents.norm(),
            Shape::HalfSpace => f64::INFINITY,
        }
    }

    /// Checks that every dimension is finite and non-negative; `field` names the shape in the error
    /// (e.g. `geoms[3].shape`).
    pub fn validate(&self, field: &str) -> Result<()> {
        let check = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidModel {
                    field: format!("{field}.{name}"),
                    reason: format!("must be finite and >= 0, got {v}"),
                })
            }
        };
        match *self {
            Shape::Capsule {
                half_length,
                radius,
            } => {
                check("half_length", half_length)?;
                check("radius", radius)
            }
            Shape::Sphere { radius } => check("radius", radius),
            Shape::Cuboid { half_extents } => {
                check("half_extents.x", half_extents.x)?;
                check("half_extents.y", half_extents.y)?;
                check("half_extents.z", half_extents.z)
            }
            Shape::HalfSpace => Ok(()),
        }
    }
}

/// What a geom belongs to. The candidate pairs are generated from rules over groups
/// (see [`DEFAULT_PAIR_RULES`](super::DEFAULT_PAIR_RULES)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Group {
    /// Links and gripper of the main (right) arm.
    MainArm,
    /// Links and gripper of the secondary (left) arm.
    SecondaryArm,
    /// The human avatar's capsules, spheres and boxes (the backpack included).
    Avatar,
    /// The tube being installed.
    Tube,
    /// The floor half-space.
    Floor,
    /// Extra obstacles, e.g. the planner's keep-out boxes.
    Obstacle,
}

impl Group {
    /// Every group, in declaration order.
    pub const ALL: [Group; 6] = [
        Group::MainArm,
        Group::SecondaryArm,
        Group::Avatar,
        Group::Tube,
        Group::Floor,
        Group::Obstacle,
    ];

    /// The one-group mask of this group.
    pub const fn mask(self) -> GroupMask {
        GroupMask(1 << self as u8)
    }
}

/// A set of [`Group`]s as a bit mask (bit `g as u8`). Combine with `|`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct GroupMask(pub u8);

impl GroupMask {
    /// No group.
    pub const NONE: GroupMask = GroupMask(0);
    /// Every group.
    pub const ALL: GroupMask = GroupMask(0b11_1111);
    /// The main arm.
    pub const MAIN_ARM: GroupMask = Group::MainArm.mask();
    /// The secondary arm.
    pub const SECONDARY_ARM: GroupMask = Group::SecondaryArm.mask();
    /// Both arms (the robot).
    pub const ARMS: GroupMask = GroupMask(Group::MainArm.mask().0 | Group::SecondaryArm.mask().0);
    /// The avatar (the human).
    pub const AVATAR: GroupMask = Group::Avatar.mask();
    /// The tube.
    pub const TUBE: GroupMask = Group::Tube.mask();
    /// The floor.
    pub const FLOOR: GroupMask = Group::Floor.mask();
    /// The obstacles.
    pub const OBSTACLE: GroupMask = Group::Obstacle.mask();

    /// Whether `group` is in the set.
    pub const fn contains(self, group: Group) -> bool {
        self.0 & group.mask().0 != 0
    }
}

impl BitOr for GroupMask {
    type Output = GroupMask;
    fn bitor(self, rhs: GroupMask) -> GroupMask {
        GroupMask(self.0 | rhs.0)
    }
}

impl From<Group> for GroupMask {
    fn from(group: Group) -> GroupMask {
        group.mask()
    }
}

/// Description of one geom: a shape rigidly attached to a frame the caller moves every step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeomDesc {
    /// Unique name, e.g. `main/link_3` or `avatar/head`.
    pub name: String,
    /// Group, which decides the candidate pairs.
    pub group: Group,
    /// The primitive, in the geom frame.
    pub shape: Shape,
    /// Pose of the geom in the frame it is attached to (identity when the geom sits on the frame).
    pub frame_from_geom: Isometry3<f64>,
}

impl GeomDesc {
    /// A geom sitting on its frame (`frame_from_geom` = identity).
    pub fn new(name: impl Into<String>, group: Group, shape: Shape) -> Self {
        Self {
            name: name.into(),
            group,
            shape,
            frame_from_geom: Isometry3::identity(),
        }
    }

    /// The same geom, offset by `frame_from_geom` in its frame.
    pub fn with_offset(mut self, frame_from_geom: Isometry3<f64>) -> Self {
        self.frame_from_geom = frame_from_geom;
        self
    }
}
