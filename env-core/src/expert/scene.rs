//! The expert's planning scene: its own copy of the collision world, posed from the observation
//! (worker's channels, tube pose, grasp flags), and the 14-D validity check the planners call.

use nalgebra::{Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};

use crate::collision::{
    any_within, CollisionData, CollisionModel, GeomDesc, MarginSweep, PairFilter,
};
use crate::dynamics::{forward_kinematics, link_frames_in, ArmData};
use crate::error::Result;
use crate::model::{ArmModel, NQ};
use crate::scene::avatar::{AvatarData, AvatarModel, Channels, Side};
use crate::scene::collision_world::{
    build_collision_world_with, finger_width, update_arm_geoms, update_world_geoms, SceneGeoms,
    FINGER_OPEN_WIDTH, FINGER_Z,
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
    /// Per geom: which arm it belongs to and the radius about that arm's base that holds it in every
    /// configuration (`None` for the world's geoms).
    arm_reach: Vec<Option<(usize, f64)>>,
    /// The pairs [`PlanningScene::is_valid`] tests (the active arm pairs that some configuration can
    /// bring within the margin), prepared for the margin; `None`: to be rebuilt (the scene changed).
    sweep: Option<MarginSweep>,
    /// Per arm: the joint angles and finger width its capsules are placed in the sweep at (NaN: not
    /// placed). An arm that does not move between checks (the expert plans one arm at a time) is not
    /// placed again.
    posed: [([f64; NQ], f64); 2],
    /// Rotation of the tool frame in the bracelet frame (a model constant, as a matrix).
    tool_rotation: Matrix3<f64>,
    /// Margin used by [`PlanningScene::is_valid`] (m).
    pub margin: f64,
    /// Number of validity checks made.
    pub checks: usize,
}

/// The pose-cache value of an arm whose geoms must be posed at the next check.
const UNPOSED: ([f64; NQ], f64) = ([f64::NAN; NQ], f64::NAN);

/// Per geom, the arm it belongs to and a radius about that arm's base within which the geom stays
/// whatever the joint angles: the sum of the joint offsets up to its link (the triangle inequality on
/// the kinematic chain), plus the geom's offset on the link and its bounding radius.
fn arm_reach(
    arm: &ArmModel,
    collision: &CollisionModel,
    geoms: &SceneGeoms,
) -> Vec<Option<(usize, f64)>> {
    let mut chain = [0.0; NQ + 1];
    for i in 0..NQ {
        chain[i + 1] = chain[i] + arm.joint_placement[i].r.norm();
    }
    let tool = chain[NQ] + arm.bracelet_from_tool.translation.vector.norm();
    let finger_offset = (0.5 * FINGER_OPEN_WIDTH).hypot(0.5 * (FINGER_Z[0] + FINGER_Z[1]));
    let mut reach = vec![None; collision.geoms().len()];
    for side in 0..2 {
        for &(g, frame) in &geoms.arm_links[side] {
            let offset = collision.geoms()[g]
                .frame_from_geom
                .translation
                .vector
                .norm();
            reach[g] = Some((side, chain[frame] + offset + collision.geom_bound_radius(g)));
        }
        for &g in &geoms.fingers[side] {
            reach[g] = Some((side, tool + finger_offset + collision.geom_bound_radius(g)));
        }
    }
    reach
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
        let arm_reach = arm_reach(&arm, &collision, &geoms);
        let tool_rotation = arm
            .bracelet_from_tool
            .rotation
            .to_rotation_matrix()
            .into_inner();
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
            arm_reach,
            sweep: None,
            posed: [UNPOSED; 2],
            tool_rotation,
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
        self.sweep = None;
        // The arm bases ride on the worker: re-pose both arms at the next check.
        self.posed = [UNPOSED; 2];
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
        self.sweep = None;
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
            self.sweep = None;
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

    /// The scene's collision model.
    pub fn collision_model(&self) -> &CollisionModel {
        &self.collision
    }

    /// Number of pairs the validity check currently tests (after dropping those out of reach).
    pub fn reachable_pairs(&mut self) -> usize {
        self.prepare_sweep();
        self.sweep.as_ref().map_or(0, MarginSweep::len)
    }

    /// The worker's channel positions the scene is posed at.
    pub fn avatar_channels(&self) -> Channels {
        self.avatar_data.q
    }

    /// World pose of arm `arm`'s base.
    pub fn world_from_base(&self, arm: usize) -> Isometry3<f64> {
        self.world_from_base[arm]
    }

    /// Whether the dual-arm configuration `q` (14: main then secondary) keeps `margin` from everything.
    pub fn is_valid(&mut self, q: &[f64]) -> bool {
        self.checks += 1;
        self.prepare_sweep();
        self.place_capsules(q);
        let sweep = self.sweep.as_mut().expect("prepared");
        sweep.any_within(&self.collision, &self.data).is_none()
    }

    /// [`PlanningScene::is_valid`] without the reach culling, the prepared sweep, its capsule
    /// placement and its pose cache: both arms posed afresh in the collision data by the general
    /// pose setters, every active arm pair scanned by [`any_within`]. The reference the fast check
    /// is tested against.
    pub fn is_valid_exhaustive(&mut self, q: &[f64]) -> bool {
        self.pose_arms(q);
        any_within(
            &self.collision,
            &mut self.data,
            self.margin,
            &PairFilter::ROBOT_ALL,
        )
        .is_none()
    }

    /// Places both arms' geoms in the collision data at the dual-arm configuration `q` (14): the
    /// general path (isometries, every geom), for the reference scan and the collision report.
    fn pose_arms(&mut self, q: &[f64]) {
        for arm in 0..2 {
            let qa: &[f64; NQ] = q[arm * NQ..(arm + 1) * NQ]
                .try_into()
                .expect("14-D configuration");
            let w = finger_width(self.gripper[arm], self.holding[arm], self.tube_model.radius);
            forward_kinematics(&self.arm, &mut self.arm_data[arm], qa);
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
    }

    /// Gives the sweep every moving capsule's world segment at `q` (14), straight from the link
    /// frames of forward kinematics. An arm whose joints and finger width are those it was placed at
    /// last is left as it is.
    fn place_capsules(&mut self, q: &[f64]) {
        let sweep = self.sweep.as_mut().expect("prepared");
        for arm in 0..2 {
            let qa: &[f64; NQ] = q[arm * NQ..(arm + 1) * NQ]
                .try_into()
                .expect("14-D configuration");
            let w = finger_width(self.gripper[arm], self.holding[arm], self.tube_model.radius);
            if self.posed[arm] == (*qa, w) {
                continue;
            }
            self.posed[arm] = (*qa, w);
            let base = &self.world_from_base[arm];
            let (mut r, mut p) = ([Matrix3::zeros(); NQ + 1], [Vector3::zeros(); NQ + 1]);
            link_frames_in(
                &self.arm,
                qa,
                &base.rotation.to_rotation_matrix().into_inner(),
                &base.translation.vector,
                &mut r,
                &mut p,
            );
            for (&(g, frame), c) in self.geoms.arm_links[arm].iter().zip(&self.arm.capsules) {
                let (r, p) = (&r[frame], &p[frame]);
                sweep.set_segment(g, r * c.a + p, r * c.b + p);
            }
            let tool = &self.arm.bracelet_from_tool;
            let tool_p = r[NQ] * tool.translation.vector + p[NQ];
            let tool_r = r[NQ] * self.tool_rotation;
            for (f, sign) in [(0usize, 1.0), (1, -1.0)] {
                let y = sign * 0.5 * w;
                let (a, b) = (
                    Vector3::new(0.0, y, FINGER_Z[0]),
                    Vector3::new(0.0, y, FINGER_Z[1]),
                );
                sweep.set_segment(
                    self.geoms.fingers[arm][f],
                    tool_r * a + tool_p,
                    tool_r * b + tool_p,
                );
            }
        }
    }

    /// Rebuilds the prepared pair sweep when the scene or the margin changed.
    fn prepare_sweep(&mut self) {
        if self
            .sweep
            .as_ref()
            .is_none_or(|s| s.margin() != self.margin)
        {
            let pairs = self.reachable_pairs_list();
            let reach = &self.arm_reach;
            let sweep = MarginSweep::new(&self.collision, &self.data, &pairs, self.margin, |g| {
                reach[g].is_some()
            })
            .expect("the arms' geoms are capsules");
            self.sweep = Some(sweep);
            // A new sweep holds no segments yet: place both arms at the next check.
            self.posed = [UNPOSED; 2];
        }
    }

    /// Rebuilds the list of pairs the validity check tests: every active pair between an arm and
    /// anything (the other arm, the worker, backpack, tube, floor, obstacles), less those that no
    /// configuration can bring within the margin — the world geom (or, for two arm geoms, the other
    /// arm's reach) lies beyond the geom's reach about its arm's base. Exact: drops nothing that could
    /// collide.
    fn reachable_pairs_list(&self) -> Vec<u32> {
        let filter = PairFilter::ROBOT_ALL;
        let base = |arm: usize| self.world_from_base[arm].translation.vector;
        let mut reachable = Vec::new();
        for (p, pair) in self.collision.pairs().iter().enumerate() {
            if !self.data.pair_active(p) || !filter.selects(pair) {
                continue;
            }
            let (a, b) = (pair.geom_a, pair.geom_b);
            let keep = match (self.arm_reach[a], self.arm_reach[b]) {
                (Some((sa, ra)), Some((sb, rb))) => {
                    (base(sa) - base(sb)).norm() < ra + rb + self.margin
                }
                (Some((side, reach)), None) | (None, Some((side, reach))) => {
                    let world = if self.arm_reach[a].is_some() { b } else { a };
                    world == self.geoms.floor
                        || (self.data.world_from_geom(world).translation.vector - base(side)).norm()
                            < reach + self.collision.geom_bound_radius(world) + self.margin
                }
                (None, None) => false,
            };
            if keep {
                reachable.push(p as u32);
            }
        }
        reachable
    }

    /// The names of the first pair of geoms closer than the margin at `q`, if any (why `q` is invalid).
    pub fn first_collision(&mut self, q: &[f64]) -> Option<(String, String)> {
        if self.is_valid(q) {
            return None;
        }
        self.pose_arms(q);
        let (a, b) = any_within(
            &self.collision,
            &mut self.data,
            self.margin,
            &PairFilter::ROBOT_ALL,
        )?;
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
