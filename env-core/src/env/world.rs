//! The scene as model + data ([`World`]) and one physics step of it, written like `mj_step`:
//! worker → arm bases → grippers → grasps → tube → arms (control torque, grasp reaction, dynamics) →
//! kinematics → clocks. Contacts are checked once per environment step ([`contact_check`]).

use std::sync::Arc;

use nalgebra::{Point3, Vector3};

use crate::collision::{min_distance, PairFilter};
use crate::control::cascade_pid_unchecked;
use crate::control::differential_ik::{differential_ik_step, interpolate};
use crate::dynamics::{forward_kinematics, rnea, step_arm, ArmData, BaseMotion};
use crate::model::NQ;
use crate::scene::avatar::{avatar_geom_poses, servo_step_frames, AvatarData, GRAVITY};
use crate::scene::collision_world::{
    finger_width, tool_point, update_arm_geoms, update_world_geoms,
};
use crate::scene::grasp::{grasp_force, update_grasp, Holder};
use crate::scene::tube::{floor_contact, step_tube, TubeLoad};

use super::compliance;
use super::config::{ControlMode, EnvConfig};
use super::data::SceneData;
use super::model::SceneModel;
use super::perturbation::{disturbance, mismatch, timing};
use super::state::SimState;

/// Gripper state above which a closing gripper captures the tube.
pub const GRIPPER_CAPTURE: f64 = 0.7;
/// Gripper state below which a holding gripper lets go.
pub const GRIPPER_RELEASE: f64 = 0.5;

/// The scene: what never changes within an episode ([`SceneModel`]) and what the steps write
/// ([`SceneData`]). Not serialised: the data is recomputed from the [`SimState`].
#[derive(Debug, Clone)]
pub struct World {
    /// The constant models, shared by the clones of an env (the envs of a batch): read every physics
    /// step, so N envs touch one copy instead of N. A mismatch perturbation's episode writes its own
    /// copy (`Arc::make_mut`).
    pub model: Arc<SceneModel>,
    /// Scratch and per-step outputs.
    pub data: SceneData,
}

impl World {
    /// The world of `model`, with fresh data.
    pub(crate) fn new(model: SceneModel) -> Self {
        let data = SceneData::new(&model);
        Self {
            model: Arc::new(model),
            data,
        }
    }

    /// The moving-base description of arm `arm` (base coordinates) from the worker's torso motion.
    pub(crate) fn base_motion(&self, avatar: &AvatarData, arm: usize) -> BaseMotion {
        let side = Holder::gripper(arm).side();
        let r = self.data.world_from_base[arm].rotation;
        BaseMotion {
            gravity: r.inverse() * GRAVITY,
            angular_velocity: Vector3::zeros(),
            linear_velocity: r.inverse() * avatar.mount_lin_vel(side),
            angular_acceleration: Vector3::zeros(),
            linear_acceleration: r.inverse() * avatar.mount_lin_acc(side),
        }
    }

    /// Recomputes arm bases, forward kinematics and tool points from `state` (no time advance).
    pub(crate) fn refresh_kinematics(&mut self, state: &SimState) {
        for arm in 0..2 {
            forward_kinematics(
                &self.model.arm,
                &mut self.data.arms[arm],
                &state.arms[arm].q,
            );
        }
        self.update_bases(state);
    }

    /// Moves the arm bases with the torso and updates the tool points, reusing the arms' current
    /// forward kinematics (valid while their joints have not moved).
    pub(crate) fn update_bases(&mut self, state: &SimState) {
        let data = &mut self.data;
        for arm in 0..2 {
            data.world_from_base[arm] = state.avatar.world_from_mount(Holder::gripper(arm).side());
            data.tool[arm] = tool_point(&data.world_from_base[arm], &data.arms[arm]);
        }
    }

    /// Updates every collision geom's pose from the current kinematics and returns the robot–human
    /// distance.
    pub(crate) fn refresh_collision(&mut self, state: &SimState, tube_radius: f64) -> f64 {
        let (model, data) = (&self.model, &mut self.data);
        for arm in 0..2 {
            let holding = state.grasps.holds(Holder::gripper(arm));
            let width = finger_width(state.gripper[arm], holding, tube_radius);
            update_arm_geoms(
                &model.collision,
                &model.geoms,
                &mut data.collision,
                arm,
                &data.world_from_base[arm],
                &data.arms[arm],
                width,
            );
            // The holding gripper's fingers and palm wrap the tube: exclude that arm–tube contact.
            if data.holding_masked[arm] != Some(holding) {
                data.holding_masked[arm] = Some(holding);
                let palm = model.geoms.arm_links[arm].last().map(|&(geom, _)| geom);
                for geom in model.geoms.fingers[arm].into_iter().chain(palm) {
                    data.collision
                        .set_pair_enabled(&model.collision, geom, model.geoms.tube, !holding)
                        .expect("arm–tube is a candidate pair of the scene's collision model");
                }
            }
        }
        update_world_geoms(
            &model.collision,
            &model.geoms,
            &mut data.collision,
            &state.avatar,
            &state.tube,
        );
        min_distance(
            &model.collision,
            &mut data.collision,
            &PairFilter::ROBOT_HUMAN,
        )
        .map_or(f64::INFINITY, |r| r.distance)
    }

    /// Holder point of `h` (world): a hand's site or a gripper's tool centre point.
    pub(crate) fn holder_point(&self, state: &SimState, h: Holder) -> Point3<f64> {
        match h.arm() {
            Some(arm) => self.data.tool[arm],
            None => state.avatar.hand(h.side()),
        }
    }
}

/// Writes the worker's geom poses (collision, drawing) from its body poses: [`physics_step`] leaves
/// them for once per environment step ([`crate::env::Env::step`] calls this after its physics steps).
pub(crate) fn refresh_worker_geoms(world: &World, state: &mut SimState) {
    avatar_geom_poses(&world.model.avatar, &mut state.avatar);
}

/// One physics step of `dt`. The worker's reference must already be set for this step. The worker's
/// geom poses are not updated: [`crate::env::Env::step`] writes them once, after its physics steps.
pub fn physics_step(world: &mut World, state: &mut SimState, config: &EnvConfig) {
    let dt = config.dt;
    // 1. Worker: servo toward the script's reference, then its kinematics.
    let servo = servo_step_frames(&world.model.avatar, &mut state.avatar, dt);
    state.metrics.note(servo);
    // 2. Arm bases ride on the torso (the arms' forward kinematics is current from the last step).
    world.update_bases(state);
    // 3. Grippers: first-order servos toward their targets.
    step_grippers(state, config);
    // 4. Grasps: capture/release, then spring–damper forces on the tube (and back on the holders).
    let mut load = TubeLoad::default();
    let force_on_tube = step_grasps(world, state, config, &mut load);
    // 5. Tube: external pushes (perturbations), floor contact, then rigid-body integration (sleeps
    //    when resting unheld).
    disturbance::push_tube(state, &config.perturbation, &config.tube, &mut load, dt);
    step_tube_body(state, config, &mut load);
    // 6. Arms: control torque, grasp reaction at the tool, forward dynamics with the moving base.
    for arm in 0..2 {
        let mut grasp_on_tube = force_on_tube[Holder::gripper(arm).index()];
        mismatch::add_payload(state, arm, &mut grasp_on_tube);
        step_one_arm(world, state, config, arm, &grasp_on_tube);
    }
    world.data.effort_in_step += normalised_effort(&world.data, config);
    // 7. Forward kinematics of the new joint positions (for the next step, contacts and observation).
    world.refresh_kinematics(state);
    timing::record_joints(state, &config.perturbation);
    // 8. Clocks.
    state.substep += 1;
    state.time += dt;
    state.stage_time += dt;
}

/// Moves each gripper toward its target (first order, time constant `gripper_time_constant`).
fn step_grippers(state: &mut SimState, config: &EnvConfig) {
    let alpha = (config.dt / config.gripper_time_constant).min(1.0);
    for arm in 0..2 {
        state.gripper[arm] += alpha * (state.gripper_target[arm] - state.gripper[arm]);
    }
}

/// Whether holder `h` is closed on the tube: a hand as the script says; a gripper above the capture
/// threshold (while commanded closed) to grasp, and until it opens below the release threshold.
fn holder_closed(state: &SimState, h: Holder) -> bool {
    match h.arm() {
        None => state.hand_closed[h.side().index()],
        Some(arm) if state.grasps.holds(h) => state.gripper[arm] >= GRIPPER_RELEASE,
        Some(arm) => state.gripper[arm] >= GRIPPER_CAPTURE && state.gripper_target[arm] >= 0.5,
    }
}

/// Updates every holder's grasp (capture/release) and adds its spring–damper force to the tube's
/// `load`. Returns the force on the tube from each holder (the holder feels the opposite).
fn step_grasps(
    world: &World,
    state: &mut SimState,
    config: &EnvConfig,
    load: &mut TubeLoad,
) -> [Vector3<f64>; 4] {
    let mut force_on_tube = [Vector3::zeros(); 4];
    for h in Holder::ALL {
        let i = h.index();
        let p = world.holder_point(state, h);
        let closed = holder_closed(state, h);
        let slot = &mut state.grasps.slots[i];
        update_grasp(
            &config.grasp,
            &config.tube,
            &state.tube,
            slot,
            &p,
            closed,
            h.is_hand(),
        );
        let v = (p - state.holder_prev[i]) / config.dt;
        force_on_tube[i] = grasp_force(&config.grasp, h, &state.tube, slot, &p, &v, load);
        state.holder_prev[i] = p;
    }
    force_on_tube
}

/// Integrates the tube under its grasps' `load`, gravity and the floor; marks it lifted once it
/// clears the floor by 5 cm.
fn step_tube_body(state: &mut SimState, config: &EnvConfig, load: &mut TubeLoad) {
    let held = state.grasps.count() > 0;
    let on_floor = floor_contact(&config.tube, &state.tube, load);
    step_tube(
        &config.tube,
        &mut state.tube,
        load,
        &GRAVITY,
        held,
        on_floor,
        config.dt,
    );
    if state.tube.position.z > config.tube.radius + 0.05 {
        state.lifted = true;
    }
}

/// One arm's physics step: its control torque, the reaction of its grasp (`force_on_tube`, world)
/// at the tool centre point, then forward dynamics with the moving base and semi-implicit Euler.
fn step_one_arm(
    world: &mut World,
    state: &mut SimState,
    config: &EnvConfig,
    arm: usize,
    force_on_tube: &Vector3<f64>,
) {
    let base = world.base_motion(&state.avatar, arm);
    let (model, data) = (&world.model, &mut world.data);
    let arm_data = &mut data.arms[arm];
    arm_data.clear_external();
    let world_from_base = &data.world_from_base[arm];
    let mut tau = arm_control_torque(model, arm_data, world_from_base, state, config, arm, &base);
    mismatch::add_joint_friction(state, arm, &mut tau);
    apply_grasp_reaction(arm_data, world_from_base, force_on_tube);
    let params = &model.step_params;
    step_arm(
        &model.arm,
        arm_data,
        &mut state.arms[arm],
        &tau,
        &base,
        params,
        config.dt,
    );
}

/// The arm's control torque: the direct command in torque mode; else the cascade PID on the ramped
/// joint target, with the ramp's rate as velocity feed-forward and (optionally) the gravity torque.
/// With compliance the target (and rate) first yields to the grasp force ([`compliance`]).
fn arm_control_torque(
    model: &SceneModel,
    arm_data: &mut ArmData,
    world_from_base: &nalgebra::Isometry3<f64>,
    state: &mut SimState,
    config: &EnvConfig,
    arm: usize,
    base: &BaseMotion,
) -> [f64; NQ] {
    if config.control_mode == ControlMode::Torque {
        return state.torque_command[arm];
    }
    let joints = &state.arms[arm];
    let gravity = config.gravity_feedforward.then(|| {
        *rnea(
            &model.arm, arm_data, &joints.q, &joints.qd, &[0.0; NQ], base,
        )
    });
    let (mut target, mut rate) = match (config.control_mode, state.ee_goal) {
        (ControlMode::EeDelta, Some(goals)) => ee_target(model, state, config, arm, &goals[arm]),
        _ => ramped_target(state, config, arm),
    };
    compliance::yield_target(
        &model.arm,
        world_from_base,
        &arm_data.base_from_tool,
        config,
        state,
        arm,
        &mut target,
        &mut rate,
    );
    let measured = timing::measured_joints(state, &config.perturbation, arm);
    let mut tau = [0.0; NQ];
    // The simulator's own fixed-size, finite buffers: no entry checks each physics step.
    cascade_pid_unchecked(
        &model.pid_gains,
        &mut state.pid[arm],
        &target,
        Some(&rate),
        &measured,
        config.dt,
        gravity.as_ref().map(|g| &g[..]),
        &config.torque_limit,
        &mut tau,
    );
    tau
}

/// The PID's joint target within the env step, ramping linearly from `joint_target_prev` to
/// `joint_target`, and the ramp's rate (0 once it has arrived).
fn ramped_target(state: &SimState, config: &EnvConfig, arm: usize) -> ([f64; NQ], [f64; NQ]) {
    let span = config.frame_skip as f64;
    let alpha = ((state.substep + 1) as f64 / span).min(1.0);
    let mut target = [0.0; NQ];
    let mut rate = [0.0; NQ];
    for j in 0..NQ {
        let (from, to) = (state.joint_target_prev[arm][j], state.joint_target[arm][j]);
        target[j] = from + alpha * (to - from);
        rate[j] = if state.substep < config.frame_skip {
            (to - from) / (span * config.dt)
        } else {
            0.0
        };
    }
    (target, rate)
}

/// `ee_delta` mode: one differential-IK step of arm `arm`'s joint targets toward the desired TCP pose
/// of this physics step (ramping from the goal's start to its end over the env step), stored as the
/// new `joint_target`; returns it and its rate (the velocity feed-forward).
fn ee_target(
    model: &SceneModel,
    state: &mut SimState,
    config: &EnvConfig,
    arm: usize,
    goal: &super::state::EeGoal,
) -> ([f64; NQ], [f64; NQ]) {
    let alpha = ((state.substep + 1) as f64 / config.frame_skip as f64).min(1.0);
    let desired = interpolate(&goal.start, &goal.goal, alpha);
    let max_step: [f64; NQ] = std::array::from_fn(|j| model.arm.velocity_limit[j] * config.dt);
    let from = state.joint_target[arm];
    let swivel_rate = if state.substep < config.frame_skip {
        goal.swivel_rate
    } else {
        0.0
    };
    let to = differential_ik_step(
        &model.arm,
        &from,
        &desired,
        swivel_rate,
        config.dt,
        &max_step,
    );
    state.joint_target[arm] = to;
    (to, std::array::from_fn(|j| (to[j] - from[j]) / config.dt))
}

/// Applies the reaction of the arm's grasp, `−force_on_tube` (world), at its tool centre point.
fn apply_grasp_reaction(
    arm_data: &mut ArmData,
    world_from_base: &nalgebra::Isometry3<f64>,
    force_on_tube: &Vector3<f64>,
) {
    let reaction = -force_on_tube;
    if reaction != Vector3::zeros() {
        let r_inv = world_from_base.rotation.inverse();
        let tcp_base = arm_data.base_from_tool.translation.vector;
        arm_data.set_bracelet_wrench(&(r_inv * reaction), &tcp_base, &Vector3::zeros());
    }
}

/// Both arms' squared applied torques relative to their limits, averaged over the joints.
fn normalised_effort(data: &SceneData, config: &EnvConfig) -> f64 {
    let mut effort = 0.0;
    for arm_data in &data.arms {
        for (tau, limit) in arm_data.tau.iter().zip(&config.torque_limit) {
            let u = tau / limit;
            effort += u * u;
        }
    }
    effort / (2 * NQ) as f64
}

/// Contacts (events, not resolved): the robot–human distance on the current kinematics. Evaluated
/// once per environment step, on its final state.
pub fn contact_check(world: &mut World, state: &mut SimState, config: &EnvConfig) {
    let d = world.refresh_collision(state, config.tube.radius);
    world.data.human_distance = d;
    state.metrics.min_human_distance = state.metrics.min_human_distance.min(d);
    if d < config.contact_margin {
        state.metrics.contact_steps += 1;
        world.data.contact_in_step = true;
    }
}

/// Checks the state for divergence (non-finite or absurd values).
pub(crate) fn check_state(state: &SimState) -> Result<(), String> {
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
