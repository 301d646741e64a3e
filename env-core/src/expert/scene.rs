//! The expert's planning scene: its own copy of the collision world, posed from the observation
//! (worker's channels, tube pose, grasp flags), and the 14-D validity check the planners call.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use crate::collision::{
    any_within, CollisionData, CollisionModel, GeomDesc, GroupMask, PairFilter,
};
use crate::dynamics::{forward_kinematics, ArmData};
use crate::error::Result;
use crate::model::{ArmModel, NQ};
use crate::scene::avatar::{AvatarData, AvatarModel, Channels, Side};
use crate::scene::collision_world::{
    build_collision_world_with, finger_width, update_arm_geoms, update_world_geoms, SceneGeoms,
};
use crate::scene::tube::{TubeModel, TubeState};

/// Safety margin of the planner's validity check (m): every arm geom keeps this far from the human,
/// the backpack, the other arm, the tube and the floor.
pub const PLANNING_MARGIN: f64 = 0.02;

/// A scene the planner checks configurations against.
#[derive(Debug, Clone)]
pub struct PlanningScene {
    /// Arm model.
    pub arm: ArmModel,
    /// Avatar model.
    pub avatar: AvatarModel,
    /// Tube model.
    pub tube_model: TubeModel,
    collision: CollisionModel,
    geoms: SceneGeoms,
    data: CollisionData,
    arm_data: [ArmData; 2],
    avatar_data: AvatarData,
    world_from_base: [Isometry3<f64>; 2],
    tube: TubeState,
    gripper: [f64; 2],
    holding: [bool; 2],
    /// Margin used by [`PlanningScene::is_valid`] (m).
    pub margin: f64,
    /// Number of validity checks made.
    pub checks: usize,
}

impl PlanningScene {
    /// A scene with the default models and extra world-fixed `obstacles` (geoms posed by their
    /// `frame_from_geom`, taken as world poses).
    pub fn new(tube_model: TubeModel, obstacles: &[GeomDesc]) -> Result<Self> {
        let arm = ArmModel::gen3();
        let avatar = AvatarModel::default();
        let (collision, geoms) = build_collision_world_with(&arm, &avatar, &tube_model, obstacles)?;
        let mut data = CollisionData::new(&collision);
        for (k, gi) in geoms.obstacles.clone().enumerate() {
            let _ = data.set_world_from_geom(&collision, gi, &obstacles[k].frame_from_geom);
        }
        let avatar_data = AvatarData::new(&avatar);
        let mut s = Self {
            arm_data: [ArmData::new(&arm), ArmData::new(&arm)],
            arm,
            avatar,
            tube_model,
            collision,
            geoms,
            data,
            avatar_data,
            world_from_base: [Isometry3::identity(); 2],
            tube: TubeState::at_rest(Point3::new(0.0, 0.0, -10.0)),
            gripper: [0.0; 2],
            holding: [false; 2],
            margin: PLANNING_MARGIN,
            checks: 0,
        };
        s.set_avatar(&s.avatar_data.q.clone())?;
        Ok(s)
    }

    /// Poses the worker at channel positions `channels`.
    pub fn set_avatar(&mut self, channels: &Channels) -> Result<()> {
        self.avatar_data.set_state(&self.avatar, channels)?;
        for (arm, side) in [(0, Side::MAIN), (1, Side::SECONDARY)] {
            self.world_from_base[arm] = self.avatar_data.world_from_mount(side);
        }
        update_world_geoms(
            &self.collision,
            &self.geoms,
            &mut self.data,
            &self.avatar_data,
            &self.tube,
        );
        Ok(())
    }

    /// Places the tube (an obstacle, except for the gripper that holds it).
    pub fn set_tube(&mut self, position: Point3<f64>, orientation: UnitQuaternion<f64>) {
        self.tube = TubeState {
            position,
            orientation,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            asleep: true,
        };
        update_world_geoms(
            &self.collision,
            &self.geoms,
            &mut self.data,
            &self.avatar_data,
            &self.tube,
        );
    }

    /// Removes the tube from the scene.
    pub fn remove_tube(&mut self) {
        self.set_tube(Point3::new(0.0, 0.0, -10.0), UnitQuaternion::identity());
    }

    /// Sets each gripper's opening state and whether it holds the tube (a holding gripper's fingers
    /// and palm do not collide with the tube).
    pub fn set_grippers(&mut self, gripper: [f64; 2], holding: [bool; 2]) {
        self.gripper = gripper;
        if self.holding != holding {
            self.holding = holding;
            for arm in 0..2 {
                for &f in &self.geoms.fingers[arm] {
                    let _ = self.data.set_pair_enabled(
                        &self.collision,
                        f,
                        self.geoms.tube,
                        !holding[arm],
                    );
                }
                if let Some(&(palm, _)) = self.geoms.arm_links[arm].last() {
                    let _ = self.data.set_pair_enabled(
                        &self.collision,
                        palm,
                        self.geoms.tube,
                        !holding[arm],
                    );
                }
            }
        }
    }

    /// World pose of arm `arm`'s base.
    pub fn world_from_base(&self, arm: usize) -> Isometry3<f64> {
        self.world_from_base[arm]
    }

    /// Whether the dual-arm configuration `q` (14: main then secondary) keeps `margin` from everything.
    pub fn is_valid(&mut self, q: &[f64]) -> bool {
        self.checks += 1;
        for arm in 0..2 {
            let qa: &[f64; NQ] = q[arm * NQ..(arm + 1) * NQ]
                .try_into()
                .expect("14-D configuration");
            forward_kinematics(&self.arm, &mut self.arm_data[arm], qa);
            let w = finger_width(self.gripper[arm], self.holding[arm], self.tube_model.radius);
            update_arm_geoms(
                &self.collision,
                &self.geoms,
                &mut self.data,
                arm,
                &self.world_from_base[arm],
                &self.arm_data[arm],
                w,
            );
        }
        let filter = PairFilter {
            a: GroupMask::ARMS,
            b: GroupMask::ALL,
        };
        any_within(&self.collision, &mut self.data, self.margin, &filter).is_none()
    }

    /// The names of the first pair of geoms closer than the margin at `q`, if any (why `q` is invalid).
    pub fn first_collision(&mut self, q: &[f64]) -> Option<(String, String)> {
        if self.is_valid(q) {
            return None;
        }
        let filter = PairFilter {
            a: GroupMask::ARMS,
            b: GroupMask::ALL,
        };
        let (a, b) = any_within(&self.collision, &mut self.data, self.margin, &filter)?;
        let g = self.collision.geoms();
        Some((g[a].name.clone(), g[b].name.clone()))
    }

    /// Whether `q` is valid and within the joint limits.
    pub fn is_valid_within_limits(&mut self, q: &[f64]) -> bool {
        let inside =
            (0..2 * NQ).all(|k| q[k] >= self.arm.lower[k % NQ] && q[k] <= self.arm.upper[k % NQ]);
        inside && self.is_valid(q)
    }
}
