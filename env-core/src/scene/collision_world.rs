//! The scene's collision world: both arms' link capsules and fingers, the avatar, the tube and the
//! floor, assembled into one [`CollisionModel`], and the per-step pose update.
//!
//! Groups: arms (`MainArm`, `SecondaryArm`), the human (`Avatar`), the backpack (`Obstacle`: bolted to
//! the worker, not part of the human), `Tube`, `Floor`. Pairs: arm–arm, arm–human, arm–backpack,
//! arm–tube, arm–floor, tube–human. Contacts are events: they are reported, not resolved.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::collision::{CollisionData, CollisionModel, GeomDesc, Group, Shape};
use crate::dynamics::ArmData;
use crate::error::Result;
use crate::model::ArmModel;
use crate::scene::avatar::{AvatarData, AvatarModel, GeomRole, GeomShape};
use crate::scene::tube::{TubeModel, TubeState};

/// Finger capsule radius (m).
pub const FINGER_RADIUS: f64 = 0.01;
/// Finger capsule extent along the tool z axis, from the palm to the tool centre point (m).
pub const FINGER_Z: [f64; 2] = [-0.075, 0.0];
/// Finger centre spacing when fully open (m).
pub const FINGER_OPEN_WIDTH: f64 = 0.11;
/// Finger centre spacing when fully closed on nothing (m).
pub const FINGER_CLOSED_WIDTH: f64 = 0.022;

/// Finger centre spacing for a gripper state `g` in [0, 1], stopped by a held tube of radius `tube_radius`.
pub fn finger_width(g: f64, holding: bool, tube_radius: f64) -> f64 {
    let w = FINGER_OPEN_WIDTH - g.clamp(0.0, 1.0) * (FINGER_OPEN_WIDTH - FINGER_CLOSED_WIDTH);
    if holding {
        w.max(2.0 * (tube_radius + FINGER_RADIUS))
    } else {
        w
    }
}

/// Pose of a capsule along local z whose segment runs from `a` to `b`, and its half length.
pub fn capsule_between(a: &Vector3<f64>, b: &Vector3<f64>) -> (Isometry3<f64>, f64) {
    let d = b - a;
    let len = d.norm();
    let rot = if len > 1e-12 {
        UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        })
    } else {
        UnitQuaternion::identity()
    };
    (
        Isometry3::from_parts(Translation3::from((a + b) * 0.5), rot),
        0.5 * len,
    )
}

/// Indices of the scene's geoms in the collision model.
#[derive(Debug, Clone)]
pub struct SceneGeoms {
    /// Per arm: (geom index, arm frame index) of each link capsule.
    pub arm_links: [Vec<(usize, usize)>; 2],
    /// Per arm: the two finger geoms.
    pub fingers: [[usize; 2]; 2],
    /// (geom index, avatar geom index) of each avatar geom.
    pub avatar: Vec<(usize, usize)>,
    /// The tube geom.
    pub tube: usize,
    /// The floor geom.
    pub floor: usize,
    /// Number of geoms belonging to each arm (links + fingers), for masking.
    pub per_arm: usize,
    /// The extra obstacles' geom indices.
    pub obstacles: std::ops::Range<usize>,
}

/// Builds the scene's collision model.
pub fn build_collision_world(
    arm: &ArmModel,
    avatar: &AvatarModel,
    tube: &TubeModel,
) -> Result<(CollisionModel, SceneGeoms)> {
    build_collision_world_with(arm, avatar, tube, &[])
}

/// Builds the scene's collision model with extra world-fixed obstacles (group `Obstacle`), whose
/// world poses the caller sets once.
pub fn build_collision_world_with(
    arm: &ArmModel,
    avatar: &AvatarModel,
    tube: &TubeModel,
    obstacles: &[GeomDesc],
) -> Result<(CollisionModel, SceneGeoms)> {
    let mut geoms = Vec::new();
    let mut arm_links: [Vec<(usize, usize)>; 2] = [Vec::new(), Vec::new()];
    let mut fingers = [[0; 2]; 2];
    let mut excluded = Vec::new();
    let mut bag = Vec::new();
    let mut avatar_geoms = Vec::new();
    for (gi, g) in avatar.geoms.iter().enumerate() {
        let group = match g.role {
            GeomRole::Human => Group::Avatar,
            GeomRole::Bag => Group::Obstacle,
            GeomRole::Support => continue,
        };
        let shape = match g.shape {
            GeomShape::Capsule {
                radius,
                half_length,
            } => Shape::Capsule {
                half_length,
                radius,
            },
            GeomShape::Sphere { radius } => Shape::Sphere { radius },
            GeomShape::Box { half_extents } => Shape::Cuboid {
                half_extents: Vector3::from(half_extents),
            },
        };
        if group == Group::Obstacle {
            bag.push(geoms.len());
        }
        avatar_geoms.push((geoms.len(), gi));
        geoms.push(GeomDesc::new(format!("avatar/{}", g.name), group, shape));
    }
    let per_arm = arm.capsules.len() + 2;
    for (side, group) in [(0usize, Group::MainArm), (1, Group::SecondaryArm)] {
        let prefix = if side == 0 { "main" } else { "secondary" };
        for (k, c) in arm.capsules.iter().enumerate() {
            let (offset, half_length) = capsule_between(&c.a, &c.b);
            let index = geoms.len();
            // The base and shoulder are bolted to (and sit against) the backpack.
            if c.frame <= 1 {
                for &b in &bag {
                    excluded.push((index, b));
                }
            }
            arm_links[side].push((index, c.frame));
            geoms.push(
                GeomDesc::new(
                    format!("{prefix}/capsule_{k}"),
                    group,
                    Shape::Capsule {
                        half_length,
                        radius: c.radius,
                    },
                )
                .with_offset(offset),
            );
        }
        for (f, name) in ["finger_a", "finger_b"].iter().enumerate() {
            fingers[side][f] = geoms.len();
            let half_length = 0.5 * (FINGER_Z[1] - FINGER_Z[0]);
            geoms.push(GeomDesc::new(
                format!("{prefix}/{name}"),
                group,
                Shape::Capsule {
                    half_length,
                    radius: FINGER_RADIUS,
                },
            ));
        }
    }
    let tube_index = geoms.len();
    geoms.push(GeomDesc::new("tube", Group::Tube, tube_shape(tube)));
    let floor = geoms.len();
    geoms.push(GeomDesc::new("floor", Group::Floor, Shape::HalfSpace));
    let first_obstacle = geoms.len();
    for o in obstacles {
        geoms.push(GeomDesc {
            group: Group::Obstacle,
            ..o.clone()
        });
    }
    let rules = [
        (Group::MainArm, Group::SecondaryArm),
        (Group::MainArm, Group::Avatar),
        (Group::SecondaryArm, Group::Avatar),
        (Group::MainArm, Group::Obstacle),
        (Group::SecondaryArm, Group::Obstacle),
        (Group::MainArm, Group::Tube),
        (Group::SecondaryArm, Group::Tube),
        (Group::MainArm, Group::Floor),
        (Group::SecondaryArm, Group::Floor),
        (Group::Tube, Group::Avatar),
    ];
    let model = CollisionModel::with_rules(geoms, &rules, &excluded)?;
    Ok((
        model,
        SceneGeoms {
            arm_links,
            fingers,
            avatar: avatar_geoms,
            tube: tube_index,
            floor,
            per_arm,
            obstacles: first_obstacle..first_obstacle + obstacles.len(),
        },
    ))
}

/// The tube's collision shape: a capsule along its axis, as long as `tube` (for a tube of another
/// length, as a mismatch draws, the same function gives the shape to swap in).
pub fn tube_shape(tube: &TubeModel) -> Shape {
    Shape::Capsule {
        half_length: 0.5 * tube.length,
        radius: tube.radius,
    }
}

/// Tube capsule pose: the capsule's z along the tube's x axis.
pub fn tube_geom_pose(tube: &TubeState) -> Isometry3<f64> {
    let z_to_x = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    Isometry3::from_parts(
        Translation3::from(tube.position.coords),
        tube.orientation * z_to_x,
    )
}

/// The geom indices of a [`SceneGeoms`] are those of the model built with it.
const BUILT_TOGETHER: &str = "SceneGeoms index of the collision model it was built with";

/// Writes the world pose of one arm's geoms (links and fingers) from its forward kinematics.
///
/// # Panics
/// If `geoms` was not built with `model` (by [`build_collision_world`]): its indices are then not
/// the model's geoms.
pub fn update_arm_geoms(
    model: &CollisionModel,
    geoms: &SceneGeoms,
    data: &mut CollisionData,
    side: usize,
    world_from_base: &Isometry3<f64>,
    arm_data: &ArmData,
    finger_width: f64,
) {
    for &(gi, frame) in &geoms.arm_links[side] {
        let link = Isometry3::from_parts(
            Translation3::from(arm_data.base_p_link[frame]),
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
                arm_data.base_r_link[frame],
            )),
        );
        let pose = world_from_base * link * model.geoms()[gi].frame_from_geom;
        data.set_world_from_geom(model, gi, &pose)
            .expect(BUILT_TOGETHER);
    }
    let tool = world_from_base * arm_data.base_from_tool;
    let mid = 0.5 * (FINGER_Z[0] + FINGER_Z[1]);
    for (f, sign) in [(0usize, 1.0), (1, -1.0)] {
        let offset = Isometry3::translation(0.0, sign * 0.5 * finger_width, mid);
        data.set_world_from_geom(model, geoms.fingers[side][f], &(tool * offset))
            .expect(BUILT_TOGETHER);
    }
}

/// Writes the avatar's, tube's and floor's geom poses.
///
/// # Panics
/// If `geoms` was not built with `model` (as [`update_arm_geoms`]).
pub fn update_world_geoms(
    model: &CollisionModel,
    geoms: &SceneGeoms,
    data: &mut CollisionData,
    avatar: &AvatarData,
    tube: &TubeState,
) {
    for &(gi, ai) in &geoms.avatar {
        data.set_world_from_geom(model, gi, &avatar.world_from_geom[ai])
            .expect(BUILT_TOGETHER);
    }
    data.set_world_from_geom(model, geoms.tube, &tube_geom_pose(tube))
        .expect(BUILT_TOGETHER);
    data.set_world_from_geom(model, geoms.floor, &Isometry3::identity())
        .expect(BUILT_TOGETHER);
}

/// World point of a tool centre point.
pub fn tool_point(world_from_base: &Isometry3<f64>, arm_data: &ArmData) -> Point3<f64> {
    world_from_base * Point3::from(arm_data.base_from_tool.translation.vector)
}
