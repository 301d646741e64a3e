//! The simulation state and one physics step of the whole scene, written like `mj_step`:
//! worker → arm bases → kinematics → grippers → grasps → tube → arm control → arm dynamics → contacts.

use nalgebra::{Isometry3, Point3, Vector3};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::collision::{min_distance, CollisionData, CollisionModel, PairFilter};
use crate::control::{cascade_pid_unchecked, CascadePidGains, CascadePidState};
use crate::dynamics::{
    forward_kinematics, rnea, step_arm, ArmData, ArmState, BaseMotion, StepParams,
};
use crate::model::{ArmModel, NQ};
use crate::scene::avatar::{
    avatar_geom_poses, servo_step_frames, AvatarData, AvatarModel, Side, GRAVITY,
};
use crate::scene::collision_world::{
    finger_width, tool_point, update_arm_geoms, update_world_geoms, SceneGeoms,
};
use crate::scene::grasp::{grasp_force, update_grasp, Grasps, Holder};
use crate::scene::tube::{floor_contact, step_tube, TubeLoad, TubeState};
use crate::task::Stage;

use super::config::{ControlMode, EnvConfig};
use super::script::{EpisodeParams, ScriptState};

/// Gripper state above which a closing gripper captures the tube.
pub const GRIPPER_CAPTURE: f64 = 0.7;
/// Gripper state below which a holding gripper lets go.
pub const GRIPPER_RELEASE: f64 = 0.5;

/// Outcome flags of the episode so far.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeStatus {
    /// The episode has ended (terminated or truncated).
    pub done: bool,
    /// The task variant's last stage was completed.
    pub success: bool,
    /// Why the episode failed, if it did (e.g. `"tube_dropped"`, `"human_contact"`, `"diverged"`).
    pub failure: Option<std::borrow::Cow<'static, str>>,
    /// Diverged simulation message, if any.
    pub error: Option<String>,
}

/// Running measures of the episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Largest y–z distance between the main tool centre point and the carrying hand in stages 3–6 (m).
    pub max_tracking_error_yz: f64,
    /// Sum of squared y–z tracing errors and their count (for the RMS).
    pub tracking_sq_sum: f64,
    /// Number of tracing samples.
    pub tracking_samples: usize,
    /// Physics steps with robot–human contact.
    pub contact_steps: usize,
    /// Smallest robot–human distance seen (m; +∞ before the first step, written as JSON `null`).
    #[serde(with = "inf_as_null")]
    pub min_human_distance: f64,
    /// Time at which each stage started (s; negative if not reached).
    pub stage_start_time: [f64; 8],
}

impl Default for Metrics {
    fn default() -> Self {
        Self {
            max_tracking_error_yz: 0.0,
            tracking_sq_sum: 0.0,
            tracking_samples: 0,
            contact_steps: 0,
            min_human_distance: f64::INFINITY,
            stage_start_time: [-1.0; 8],
        }
    }
}

/// Serde for an `f64` that may be +∞ (JSON has no infinity; serde_json writes it as `null` and then
/// refuses to read that back): written as `null`, read back as +∞.
mod inf_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
        if v.is_finite() {
            v.serialize(s)
        } else {
            None::<f64>.serialize(s)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// Everything that changes during an episode; `get_state`/`set_state` serialise exactly this.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    /// Simulated time (s).
    pub time: f64,
    /// Environment steps taken in this episode.
    pub steps: usize,
    /// Joint state of the arms `[main, secondary]`.
    pub arms: [ArmState; 2],
    /// Gripper states in [0, 1] (0 open, 1 closed).
    pub gripper: [f64; 2],
    /// Gripper targets in [0, 1].
    pub gripper_target: [f64; 2],
    /// Joint targets of the cascade PID (joint modes), as commanded for the end of this env step.
    pub joint_target: [[f64; NQ]; 2],
    /// Joint targets at the start of this env step: within the step the PID's target ramps linearly
    /// from these to `joint_target`, and the ramp's rate is fed forward to its velocity loop.
    pub joint_target_prev: [[f64; NQ]; 2],
    /// Physics steps taken in the current env step.
    pub substep: usize,
    /// Torque commands in torque mode (N·m).
    pub torque_command: [[f64; NQ]; 2],
    /// Cascade PID states.
    pub pid: [CascadePidState; 2],
    /// The worker.
    pub avatar: AvatarData,
    /// Whether each hand is closed `[right, left]`.
    pub hand_closed: [bool; 2],
    /// The worker's script.
    pub script: ScriptState,
    /// The tube.
    pub tube: TubeState,
    /// Active grasps.
    pub grasps: Grasps,
    /// Holder points at the previous physics step (for holder velocities).
    pub holder_prev: [Point3<f64>; 4],
    /// Current stage.
    pub stage: Stage,
    /// Time in the current stage (s).
    pub stage_time: f64,
    /// The episode's randomised parameters.
    pub episode: EpisodeParams,
    /// The environment's RNG (ChaCha8, seeded at reset).
    pub rng: ChaCha8Rng,
    /// Outcome flags.
    pub status: EpisodeStatus,
    /// Measures.
    pub metrics: Metrics,
    /// Reward potential at the last step (negative distance to the sub-goal).
    pub prev_potential: Option<f64>,
    /// Whether the tube has been lifted off the floor in this episode.
    pub lifted: bool,
}

/// Constant parts and scratch buffers of the world (not serialised).
#[derive(Debug, Clone)]
pub struct World {
    /// The arm model (both arms are Gen3).
    pub arm: ArmModel,
    /// The avatar model.
    pub avatar: AvatarModel,
    /// The collision model.
    pub collision: CollisionModel,
    /// Geom indices.
    pub geoms: SceneGeoms,
    /// Arm step parameters from the config.
    pub step_params: StepParams,
    /// Cascade PID gains.
    pub pid_gains: CascadePidGains,
    /// Per-arm scratch.
    pub arm_data: [ArmData; 2],
    /// Collision scratch.
    pub collision_data: CollisionData,
    /// World pose of each arm base (updated each physics step).
    pub world_from_base: [Isometry3<f64>; 2],
    /// Tool centre points (world).
    pub tool: [Point3<f64>; 2],
    /// Robot–human distance at the last physics step.
    pub human_distance: f64,
    /// Whether robot and human were in contact at any physics step of the last env step.
    pub contact_in_step: bool,
    /// Sum over the last env step of the normalised effort.
    pub effort_in_step: f64,
    /// Whether the arm–tube pairs of each gripper are currently masked as holding (None: unknown).
    pub holding_masked: [Option<bool>; 2],
}

/// Default cascade PID gains for the Gen3 at 500 Hz (tuned on the closed-loop tracing task).
pub fn default_pid_gains() -> CascadePidGains {
    let big = [0usize, 1, 2, 3];
    let mut g = CascadePidGains::uniform(NQ, 25.0, 2.0, 0.0, 60.0, 20.0, 0.0, 0.9, 0.1, 0.5);
    for i in 0..NQ {
        if !big.contains(&i) {
            g.kp_vel[i] = 12.0;
            g.ki_vel[i] = 4.0;
        }
    }
    g
}

/// Arm index → avatar side.
pub fn arm_side(arm: usize) -> Side {
    if arm == 0 {
        Side::MAIN
    } else {
        Side::SECONDARY
    }
}

impl World {
    /// The moving-base description of arm `arm` (base coordinates) from the avatar's torso motion.
    pub fn base_motion(&self, avatar: &AvatarData, arm: usize) -> BaseMotion {
        let side = arm_side(arm);
        let r = self.world_from_base[arm].rotation;
        BaseMotion {
            gravity: r.inverse() * GRAVITY,
            angular_velocity: Vector3::zeros(),
            linear_velocity: r.inverse() * avatar.mount_lin_vel(side),
            angular_acceleration: Vector3::zeros(),
            linear_acceleration: r.inverse() * avatar.mount_lin_acc(side),
        }
    }

    /// Recomputes arm bases, forward kinematics and tool points from `state` (no time advance).
    pub fn refresh_kinematics(&mut self, state: &SimState) {
        for arm in 0..2 {
            forward_kinematics(&self.arm, &mut self.arm_data[arm], &state.arms[arm].q);
        }
        self.update_bases(state);
    }

    /// Moves the arm bases with the torso and updates the tool points, reusing the arms' current
    /// forward kinematics (valid while their joints have not moved).
    pub fn update_bases(&mut self, state: &SimState) {
        for arm in 0..2 {
            self.world_from_base[arm] = state.avatar.world_from_mount(arm_side(arm));
            self.tool[arm] = tool_point(&self.world_from_base[arm], &self.arm_data[arm]);
        }
    }

    /// Updates every collision geom's pose from the current kinematics and returns the robot–human distance.
    pub fn refresh_collision(&mut self, state: &SimState, tube_radius: f64) -> f64 {
        for arm in 0..2 {
            let holding = state.grasps.holds(if arm == 0 {
                Holder::MainGripper
            } else {
                Holder::SecondaryGripper
            });
            let width = finger_width(state.gripper[arm], holding, tube_radius);
            update_arm_geoms(
                &self.collision,
                &self.geoms,
                &mut self.collision_data,
                arm,
                &self.world_from_base[arm],
                &self.arm_data[arm],
                width,
            );
            // The holding gripper's fingers and palm wrap the tube: exclude that arm–tube contact.
            if self.holding_masked[arm] != Some(holding) {
                self.holding_masked[arm] = Some(holding);
                for &f in &self.geoms.fingers[arm] {
                    let _ = self.collision_data.set_pair_enabled(
                        &self.collision,
                        f,
                        self.geoms.tube,
                        !holding,
                    );
                }
                if let Some(&(palm, _)) = self.geoms.arm_links[arm].last() {
                    let _ = self.collision_data.set_pair_enabled(
                        &self.collision,
                        palm,
                        self.geoms.tube,
                        !holding,
                    );
                }
            }
        }
        update_world_geoms(
            &self.collision,
            &self.geoms,
            &mut self.collision_data,
            &state.avatar,
            &state.tube,
        );
        min_distance(
            &self.collision,
            &mut self.collision_data,
            &PairFilter::ROBOT_HUMAN,
        )
        .map_or(f64::INFINITY, |r| r.distance)
    }
}

/// Holder point of `h` (world).
pub fn holder_point(world: &World, state: &SimState, h: Holder) -> Point3<f64> {
    match h {
        Holder::RightHand => state.avatar.hand(Side::Right),
        Holder::LeftHand => state.avatar.hand(Side::Left),
        Holder::MainGripper => world.tool[0],
        Holder::SecondaryGripper => world.tool[1],
    }
}

/// Writes the worker's geom poses (collision, drawing) from its body poses: [`physics_step`] leaves
/// them for once per environment step ([`crate::env::Env::step`] calls this after its physics steps).
pub fn refresh_worker_geoms(world: &World, state: &mut SimState) {
    avatar_geom_poses(&world.avatar, &mut state.avatar);
}

/// One physics step of `dt`. The worker's reference must already be set for this step. The worker's
/// geom poses are not updated (see [`refresh_worker_geoms`]).
pub fn physics_step(world: &mut World, state: &mut SimState, config: &EnvConfig) {
    let dt = config.dt;
    // 1. Worker: servo toward the script's reference, then its kinematics.
    let _ = servo_step_frames(&world.avatar, &mut state.avatar, dt);
    // 2. Arm bases ride on the torso (the arms' forward kinematics is current from the last step).
    world.update_bases(state);
    // 3. Grippers: first-order servos toward their targets.
    let alpha = (dt / config.gripper_time_constant).min(1.0);
    for arm in 0..2 {
        state.gripper[arm] += alpha * (state.gripper_target[arm] - state.gripper[arm]);
    }
    // 4. Grasps: capture/release from each holder's closing state, then spring–damper forces.
    let mut load = TubeLoad::default();
    let mut holder_force = [Vector3::zeros(); 4];
    for h in Holder::ALL {
        let i = h as usize;
        let p = holder_point(world, state, h);
        let closed = match h {
            Holder::RightHand => state.hand_closed[0],
            Holder::LeftHand => state.hand_closed[1],
            Holder::MainGripper | Holder::SecondaryGripper => {
                let arm = i - 2;
                if state.grasps.holds(h) {
                    state.gripper[arm] >= GRIPPER_RELEASE
                } else {
                    state.gripper[arm] >= GRIPPER_CAPTURE && state.gripper_target[arm] >= 0.5
                }
            }
        };
        update_grasp(
            &config.grasp,
            &config.tube,
            &state.tube,
            &mut state.grasps.slots[i],
            &p,
            closed,
            matches!(h, Holder::RightHand | Holder::LeftHand),
        );
        let v = (p - state.holder_prev[i]) / dt;
        holder_force[i] = grasp_force(
            &config.grasp,
            h,
            &state.tube,
            &mut state.grasps.slots[i],
            &p,
            &v,
            &mut load,
        );
        state.holder_prev[i] = p;
    }
    // 5. Tube: floor contact, then rigid-body integration (sleeps when resting unheld).
    let held = state.grasps.count() > 0;
    let on_floor = floor_contact(&config.tube, &state.tube, &mut load);
    step_tube(
        &config.tube,
        &mut state.tube,
        &load,
        &GRAVITY,
        held,
        on_floor,
        dt,
    );
    if state.tube.position.z > config.tube.radius + 0.05 {
        state.lifted = true;
    }
    // 6. Arms: control torque (cascade PID + feed-forward, or direct torque), grasp reaction at the
    //    tool centre point, forward dynamics with the moving base, semi-implicit Euler.
    let mut effort = 0.0;
    for arm in 0..2 {
        let base = world.base_motion(&state.avatar, arm);
        let data = &mut world.arm_data[arm];
        data.clear_external();
        let mut tau = [0.0; NQ];
        match config.control_mode {
            ControlMode::Torque => tau = state.torque_command[arm],
            ControlMode::JointDelta | ControlMode::JointPosition => {
                let ff = if config.gravity_feedforward {
                    Some(*rnea(
                        &world.arm,
                        data,
                        &state.arms[arm].q,
                        &state.arms[arm].qd,
                        &[0.0; NQ],
                        &base,
                    ))
                } else {
                    None
                };
                // The target ramps over the env step; its rate is the velocity feed-forward.
                let span = config.frame_skip as f64;
                let alpha = ((state.substep + 1) as f64 / span).min(1.0);
                let mut target = [0.0; NQ];
                let mut rate = [0.0; NQ];
                for j in 0..NQ {
                    let (from, to) = (state.joint_target_prev[arm][j], state.joint_target[arm][j]);
                    target[j] = from + alpha * (to - from);
                    rate[j] = if state.substep < config.frame_skip {
                        (to - from) / (span * dt)
                    } else {
                        0.0
                    };
                }
                // The simulator's own fixed-size, finite buffers: no entry checks each physics step.
                cascade_pid_unchecked(
                    &world.pid_gains,
                    &mut state.pid[arm],
                    &target,
                    Some(&rate),
                    &state.arms[arm].q,
                    dt,
                    ff.as_ref().map(|f| &f[..]),
                    &config.torque_limit,
                    &mut tau,
                );
            }
        }
        let reaction = -holder_force[2 + arm];
        if reaction != Vector3::zeros() {
            let r_inv = world.world_from_base[arm].rotation.inverse();
            let tcp_base = data.base_from_tool.translation.vector;
            data.set_bracelet_wrench(&(r_inv * reaction), &tcp_base, &Vector3::zeros());
        }
        step_arm(
            &world.arm,
            data,
            &mut state.arms[arm],
            &tau,
            &base,
            &world.step_params,
            dt,
        );
        for i in 0..NQ {
            let u = data.tau[i] / config.torque_limit[i];
            effort += u * u;
        }
    }
    world.effort_in_step += effort / (2 * NQ) as f64;
    // 7. Forward kinematics of the new joint positions (for the next step, contacts and observation).
    world.refresh_kinematics(state);
    state.substep += 1;
    state.time += dt;
    state.stage_time += dt;
}

/// Contacts (events, not resolved): the robot–human distance on the current kinematics. Evaluated
/// once per environment step, on its final state.
pub fn contact_check(world: &mut World, state: &mut SimState, config: &EnvConfig) {
    let d = world.refresh_collision(state, config.tube.radius);
    world.human_distance = d;
    state.metrics.min_human_distance = state.metrics.min_human_distance.min(d);
    if d < config.contact_margin {
        state.metrics.contact_steps += 1;
        world.contact_in_step = true;
    }
}

/// Checks the state for divergence (non-finite or absurd values).
pub fn check_state(state: &SimState) -> Result<(), String> {
    for (a, arm) in state.arms.iter().enumerate() {
        for i in 0..NQ {
            if !arm.q[i].is_finite() || !arm.qd[i].is_finite() || arm.qd[i].abs() > 200.0 {
                return Err(format!(
                    "arm {a} joint {i}: q = {}, qd = {}",
                    arm.q[i], arm.qd[i]
                ));
            }
        }
    }
    let t = &state.tube;
    if !(t.position.coords.iter().all(|v| v.is_finite())
        && t.linear_velocity.norm() < 100.0
        && t.angular_velocity.norm() < 500.0)
    {
        return Err(format!(
            "tube state invalid: position {:?}, speed {}",
            t.position,
            t.linear_velocity.norm()
        ));
    }
    Ok(())
}
