//! The SRL environment: `reset(seed, options)` and `step(action)` over the scene, the task's stage
//! machine, observation, reward and episode end (DESIGN §4).
//!
//! `step` reads like a recipe: validate the action (nothing is applied on error) → set arm commands →
//! `frame_skip` × (worker script → physics step) → failure checks → observation → reward → info.

pub mod batch;
pub mod config;
pub mod draw;
pub mod observation;
pub mod reset;
pub mod reward;
pub mod script;
pub mod snapshot;
pub mod stages;
pub mod world;

pub use config::{ControlMode, EnvConfig, Randomization, RewardWeights};
pub use observation::{ObservationLayout, SubGoals};
pub use reward::RewardTerms;
pub use world::{SimState, World};

use crate::error::{Error, Result};
use crate::model::NQ;
use crate::scene::avatar::Side;
use crate::scene::grasp::Holder;
use crate::task::poses::tracing_target;
use crate::task::Stage;

use script::{RIGHT_HAND_ARC, SECONDARY_GRIPPER_OFFSET};

/// Number of action channels: per arm 7 joints + 1 gripper.
pub const ACTION_SIZE: usize = 16;

/// Everything `step` reports besides the observation.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// Stage after the step (1-based number in `stage.number()`).
    pub stage: Stage,
    /// Whether the task variant was completed.
    pub is_success: bool,
    /// 1 if a robot–human contact happened during the step (Safety-Gymnasium style), else 0.
    pub cost: f64,
    /// Robot–human distance at the end of the step (m).
    pub min_human_distance: f64,
    /// y–z distance between the main tool centre point and the carrying hand (m; NaN outside stages 3–6).
    pub tracking_error_yz: f64,
    /// Force on the tube from each holder `[right hand, left hand, main gripper, secondary gripper]` (N, world).
    pub grasp_forces: [[f64; 3]; 4],
    /// The reward's terms.
    pub reward_terms: RewardTerms,
    /// Why the episode failed, if it did (`"human_contact"`, `"tube_dropped"`, `"main_grasp_lost"`,
    /// `"tracing_lost"`, `"secondary_grasp_lost"`, `"diverged"`).
    pub failure: Option<&'static str>,
    /// Diverged-simulation message, if the episode ended on an invalid state.
    pub error: Option<String>,
}

/// Result of one `step`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// Total reward.
    pub reward: f64,
    /// Episode ended by success or failure.
    pub terminated: bool,
    /// Episode ended by the step limit.
    pub truncated: bool,
    /// Details.
    pub info: StepInfo,
}

/// Options of `reset`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResetOptions {
    /// Start at this stage (1..=8) in a physically consistent state; default: the variant's first.
    pub stage: Option<usize>,
}

/// The environment.
#[derive(Debug, Clone)]
pub struct Env {
    config: EnvConfig,
    world: World,
    state: Option<SimState>,
    layout: ObservationLayout,
    obs: Vec<f32>,
    truncated: bool,
}

impl Env {
    /// Builds an environment (validating the configuration).
    pub fn new(config: EnvConfig) -> Result<Self> {
        config.validate()?;
        let world = reset::build_world(&config)?;
        let layout = ObservationLayout::new();
        let obs = vec![0.0; layout.size];
        Ok(Self {
            config,
            world,
            state: None,
            layout,
            obs,
            truncated: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The constant world (models and scratch).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The observation layout.
    pub fn layout(&self) -> &ObservationLayout {
        &self.layout
    }

    /// The current state, if reset.
    pub fn state(&self) -> Option<&SimState> {
        self.state.as_ref()
    }

    /// The last observation.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// Starts an episode from `seed`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for a stage outside 1..=8 or outside the variant's stages.
    pub fn reset(&mut self, seed: u64, options: ResetOptions) -> Result<&[f32]> {
        let stage = match options.stage {
            None => self.config.task.first_stage(),
            Some(n) => {
                let s = Stage::from_number(n).filter(|s| {
                    *s >= self.config.task.first_stage() && *s <= self.config.task.last_stage()
                });
                s.ok_or_else(|| Error::InvalidOption {
                    name: "stage".into(),
                    value: n.to_string(),
                    allowed: format!(
                        "{}..={}",
                        self.config.task.first_stage().number(),
                        self.config.task.last_stage().number()
                    ),
                })?
            }
        };
        let state = reset::initial_state(&mut self.world, &self.config, seed, stage)?;
        self.state = Some(state);
        self.truncated = false;
        self.refresh_observation();
        Ok(&self.obs)
    }

    /// Whether the episode has ended (a `step` now is an error).
    pub fn is_done(&self) -> bool {
        self.state.as_ref().is_none_or(|s| s.status.done)
    }

    /// Advances one environment step (`frame_skip` physics steps).
    ///
    /// # Errors
    /// [`Error::WrongLength`] / [`Error::NonFinite`] for a bad action (nothing is changed);
    /// [`Error::InvalidCall`] before `reset` or after the episode ended.
    pub fn step(&mut self, action: &[f32]) -> Result<StepResult> {
        if action.len() != ACTION_SIZE {
            return Err(Error::WrongLength {
                name: "action",
                got: action.len(),
                expected: ACTION_SIZE,
            });
        }
        if let Some(index) = action.iter().position(|a| !a.is_finite()) {
            return Err(Error::NonFinite {
                name: "action",
                index,
            });
        }
        let Some(state) = self.state.as_mut() else {
            return Err(Error::InvalidCall("step() called before reset()".into()));
        };
        if state.status.done {
            return Err(Error::InvalidCall(
                "step() called after the episode ended; call reset()".into(),
            ));
        }
        let config = &self.config;
        let world = &mut self.world;
        // 1. Commands from the clipped action.
        apply_action(world, state, config, action);
        // 2. Physics, with the worker's script and the stage machine at physics rate.
        world.contact_in_step = false;
        world.effort_in_step = 0.0;
        let mut completed = 0;
        let mut error = None;
        for _ in 0..config.frame_skip {
            completed += stages::drive_worker(world, state, config);
            world::physics_step(world, state, config);
            if let Err(e) = world::check_state(state) {
                error = Some(e);
                break;
            }
            if state.status.done {
                break;
            }
        }
        state.steps += 1;
        world::refresh_worker_geoms(world, state);
        if error.is_none() {
            world::contact_check(world, state, config);
        }
        // 3. Failures.
        let mut failure: Option<&'static str> = None;
        if let Some(e) = &error {
            failure = Some("diverged");
            state.status.error = Some(Error::Diverged(e.clone()).to_string());
        } else if !state.status.success {
            if world.contact_in_step && config.terminate_on_contact {
                failure = Some("human_contact");
            } else if state.lifted && state.grasps.count() == 0 {
                failure = Some("tube_dropped");
            } else if state.stage >= Stage::Stand && !state.grasps.holds(Holder::MainGripper) {
                failure = Some("main_grasp_lost");
            } else if tracking_error_yz(world, state) > config.tracing_tolerance {
                // The worker carries the tube; a gripper that does not follow the hand is dragged along.
                failure = Some("tracing_lost");
            } else if state.stage == Stage::Install
                && state.script.phase >= 1
                && !state.grasps.holds(Holder::SecondaryGripper)
            {
                failure = Some("secondary_grasp_lost");
            }
        }
        if let Some(reason) = failure {
            // A borrowed static string: ending an episode allocates nothing either.
            state.status.failure = Some(std::borrow::Cow::Borrowed(reason));
            state.status.done = true;
        }
        let terminated = state.status.done;
        let truncated = !terminated && state.steps >= config.max_episode_steps;
        if truncated {
            state.status.done = true;
        }
        // 4. Tracing measure (stages 3–6, main gripper holding).
        let tracking = tracking_error_yz(world, state);
        if tracking.is_finite() {
            let m = &mut state.metrics;
            m.max_tracking_error_yz = m.max_tracking_error_yz.max(tracking);
            m.tracking_sq_sum += tracking * tracking;
            m.tracking_samples += 1;
        }
        // 5. Reward.
        let goals = sub_goals(world, state, config);
        let terms = reward::compute(world, state, config, &goals, completed, tracking, failure);
        self.truncated = truncated;
        let mut grasp_forces = [[0.0; 3]; 4];
        for h in Holder::ALL {
            if let Some(g) = state.grasps.slots[h as usize] {
                grasp_forces[h as usize] = [g.force.x, g.force.y, g.force.z];
            }
        }
        let info = StepInfo {
            stage: state.stage,
            is_success: state.status.success,
            cost: if world.contact_in_step { 1.0 } else { 0.0 },
            min_human_distance: world.human_distance,
            tracking_error_yz: tracking,
            grasp_forces,
            reward_terms: terms,
            failure,
            error: state.status.error.clone(),
        };
        self.refresh_observation();
        Ok(StepResult {
            reward: terms.total(),
            terminated,
            truncated,
            info,
        })
    }

    fn refresh_observation(&mut self) {
        if let Some(state) = self.state.as_ref() {
            let goals = sub_goals(&self.world, state, &self.config);
            let nominal = state.episode.durations[state.stage as usize];
            observation::write_observation(&self.world, state, &goals, nominal, &mut self.obs);
        }
    }

    /// The whole simulation state as a JSON [`snapshot`], for resuming, inspecting or resetting to it.
    ///
    /// # Errors
    /// [`Error::InvalidCall`] before `reset`.
    pub fn get_state(&self) -> Result<String> {
        let state = self
            .state
            .as_ref()
            .ok_or_else(|| Error::InvalidCall("get_state() called before reset()".into()))?;
        snapshot::encode(self.config.task, state)
    }

    /// Restores a state produced by [`Env::get_state`] (bit-exact: the episode continues identically).
    ///
    /// # Errors
    /// [`Error::InvalidState`] if the JSON is not a [`snapshot`] of this task variant and format
    /// version, is corrupted or does not fit the model; nothing changes then.
    pub fn set_state(&mut self, json: &str) -> Result<()> {
        let state = snapshot::decode(self.config.task, json)?;
        if state.avatar.world_from_geom.len() != self.world.avatar.geoms.len()
            || state.pid.iter().any(|p| p.n_joints() != NQ)
        {
            return Err(Error::InvalidState(
                "state does not match this environment's model".into(),
            ));
        }
        world::check_state(&state).map_err(Error::InvalidState)?;
        self.world.refresh_kinematics(&state);
        self.world.human_distance = self
            .world
            .refresh_collision(&state, self.config.tube.radius);
        self.state = Some(state);
        self.refresh_observation();
        Ok(())
    }
}

/// Sets gripper targets and joint targets / torques from a (validated) action, clipped to [−1, 1].
fn apply_action(world: &World, state: &mut SimState, config: &EnvConfig, action: &[f32]) {
    let arm = &world.arm;
    // The joint targets move no faster than the joints' velocity limits (Kinova's controller does the same).
    let control_dt = config.dt * config.frame_skip as f64;
    let max_step: [f64; NQ] = std::array::from_fn(|j| arm.velocity_limit[j] * control_dt);
    state.joint_target_prev = state.joint_target;
    state.substep = 0;
    for a in 0..2 {
        let ch = &action[8 * a..8 * a + 8];
        let clip = |x: f32| f64::from(x.clamp(-1.0, 1.0));
        state.gripper_target[a] = 0.5 * (clip(ch[7]) + 1.0);
        for j in 0..NQ {
            let u = clip(ch[j]);
            match config.control_mode {
                ControlMode::Torque => state.torque_command[a][j] = u * config.torque_limit[j],
                ControlMode::JointDelta => {
                    let step = (u * config.max_joint_delta).clamp(-max_step[j], max_step[j]);
                    let t = state.joint_target[a][j] + step;
                    state.joint_target[a][j] = t.clamp(arm.lower[j], arm.upper[j]);
                }
                ControlMode::JointPosition => {
                    let q = state.arms[a].q[j];
                    let goal = if arm.is_limited(j) {
                        arm.lower[j] + 0.5 * (u + 1.0) * (arm.upper[j] - arm.lower[j])
                    } else {
                        // Continuous joint: the target nearest to the current position.
                        q + wrap_angle(u * std::f64::consts::PI - q)
                    };
                    let from = state.joint_target[a][j];
                    state.joint_target[a][j] =
                        from + (goal - from).clamp(-max_step[j], max_step[j]);
                }
            }
        }
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}

/// The carrying hand in stages 3–8: the left once it holds and the right has let go.
pub fn carrying_hand(state: &SimState) -> Holder {
    if state.grasps.holds(Holder::LeftHand) && !state.grasps.holds(Holder::RightHand) {
        Holder::LeftHand
    } else {
        Holder::RightHand
    }
}

/// The main gripper's tracing offset along x behind the carrying hand (m): the two anchors' distance
/// along the tube (1 m for the right hand).
pub fn tracing_offset(state: &SimState, hand: Holder) -> f64 {
    let hand_arc = state.grasps.slots[hand as usize].map_or(RIGHT_HAND_ARC, |g| g.arc);
    let main_arc = state.grasps.slots[Holder::MainGripper as usize]
        .map_or(hand_arc - script::MAIN_GRIPPER_OFFSET, |g| g.arc);
    hand_arc - main_arc
}

fn hand_side(h: Holder) -> Side {
    if h == Holder::LeftHand {
        Side::Left
    } else {
        Side::Right
    }
}

/// y–z distance between the main tool centre point and the carrying hand in stages 3–6 while the main
/// gripper holds; NaN otherwise.
pub fn tracking_error_yz(world: &World, state: &SimState) -> f64 {
    if !(state.stage.is_tracing() && state.grasps.holds(Holder::MainGripper)) {
        return f64::NAN;
    }
    let hand = state.avatar.hand(hand_side(carrying_hand(state)));
    let tool = world.tool[0];
    ((tool.y - hand.y).powi(2) + (tool.z - hand.z).powi(2)).sqrt()
}

/// The current sub-goals (DESIGN §4): the main arm's grasp point or tracing target and the secondary
/// arm's grasp point on the tube's front part.
pub fn sub_goals(_world: &World, state: &SimState, _config: &EnvConfig) -> SubGoals {
    let tube = &state.tube;
    let main = if state.grasps.holds(Holder::MainGripper) {
        let hand = carrying_hand(state);
        tracing_target(
            &state.avatar.hand(hand_side(hand)),
            tracing_offset(state, hand),
        )
    } else {
        tube.axis_point(RIGHT_HAND_ARC - script::MAIN_GRIPPER_OFFSET)
    };
    let left_arc = state.grasps.slots[Holder::LeftHand as usize].map(|g| g.arc);
    let secondary = match (
        state.grasps.slots[Holder::SecondaryGripper as usize],
        left_arc,
    ) {
        (Some(g), _) => tube.axis_point(g.arc),
        (None, Some(arc)) => tube.axis_point(arc + SECONDARY_GRIPPER_OFFSET),
        (None, None) => tube.axis_point(RIGHT_HAND_ARC + SECONDARY_GRIPPER_OFFSET),
    };
    SubGoals {
        main,
        secondary,
        active: [state.stage <= Stage::Carry, state.stage >= Stage::Secure],
    }
}
