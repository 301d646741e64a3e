//! The SRL environment: `reset(seed, options)` and `step(action)` over the scene, the task's stage
//! machine, observation, reward and episode end (docs/architecture.md).
//!
//! [`Env::step`] is a recipe, in this order:
//! 1. check the action (nothing is applied on error) and that the episode runs;
//! 2. set the arms' commands from the clipped action;
//! 3. `frame_skip` × (worker script and stage machine → physics step), stopping early on divergence
//!    or the episode's end;
//! 4. contacts and the worker's geoms on the final state;
//! 5. the step's measures, computed once: tracing error and sub-goals;
//! 6. failure detection, then the episode's end (terminated / truncated) and the tracing metrics;
//! 7. reward;
//! 8. observation and info.
//!
//! Public API: [`Env`] (and [`batch::BatchEnv`]) with [`EnvConfig`], [`ResetOptions`], [`StepResult`],
//! [`StepInfo`], [`Failure`] and the serialisable [`SimState`]; the scene [`World`] (= [`SceneModel`] +
//! [`SceneData`]) for drawing ([`draw`]) and inspection; the observation's [`ObservationLayout`]; and,
//! for benchmarks and tests of the step's pieces, [`stages::drive_worker`], [`world::physics_step`],
//! [`world::contact_check`], [`observation::write_observation`] and [`sub_goals`]. Everything else is
//! internal to the crate.

pub mod action;
pub mod batch;
pub mod compliance;
pub mod config;
mod data;
pub mod draw;
mod failure;
mod info;
mod model;
pub mod observation;
mod parallel_gate;
pub mod perturbation;
mod preset_keyword;
pub(crate) mod reset;
mod reward;
pub mod script;
pub mod snapshot;
pub mod stages;
mod state;
mod tracing;
pub mod worker_pool;
pub mod world;

pub use action::{wrap_angle, ACTION_SIZE};
pub use compliance::{Compliance, ComplianceArms, ComplianceState};
pub use config::{ControlMode, EnvConfig, Randomization, RewardWeights};
pub use data::SceneData;
pub use failure::Failure;
pub use info::{StepInfo, StepResult};
pub use model::SceneModel;
pub use observation::{ObservationLayout, SubGoals};
pub use perturbation::{Perturbation, PerturbationState};
pub use reward::RewardTerms;
pub use state::{EeGoal, EpisodeStatus, Metrics, SimState};
pub use tracing::{sub_goals, tracking_error_yz};
pub use world::World;

use crate::error::{Error, Result};
use crate::model::NQ;
use crate::task::Stage;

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
    info: Option<StepInfo>,
    /// Where the perturbed sensors sit in the observation.
    sensors: perturbation::SensorIndex,
    /// The configuration the physics runs on when the episode's model differs from `config`
    /// (perturbations' model mismatch); `None`: `config` itself.
    physics: Option<EnvConfig>,
}

/// What the physics steps of one env step produced.
struct Frames {
    /// Stages completed during the step.
    completed: usize,
    /// The divergence message, if the physics stopped on an invalid state.
    diverged: Option<String>,
}

impl Env {
    /// Builds an environment (validating the configuration).
    pub fn new(config: EnvConfig) -> Result<Self> {
        config.validate()?;
        let world = World::new(SceneModel::build(&config)?);
        let layout = ObservationLayout::new();
        let obs = vec![0.0; layout.size];
        let sensors = perturbation::SensorIndex::new(&layout);
        Ok(Self {
            config,
            world,
            state: None,
            layout,
            obs,
            info: None,
            sensors,
            physics: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The scene: constant models and the data the steps write.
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

    /// The info of the last `reset`, `step` or `set_state` (`None` before the first reset). After a
    /// reset or `set_state` it describes that state: its stage, success, failure and error, the
    /// robot–human distance, tracing error and grasp forces, with cost 0 and zero reward terms.
    pub fn info(&self) -> Option<&StepInfo> {
        self.info.as_ref()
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
        let mut state = reset::initial_state(&mut self.world, &self.config, seed, stage)?;
        let size = self.layout.size;
        perturbation::start_episode(&mut self.world, &self.config, &mut state, seed, size);
        self.physics = perturbation::mismatch::physics_config(&self.config, &state);
        self.start_from(state);
        if let Some(state) = self.state.as_mut() {
            perturbation::sensing::observe(
                &self.sensors,
                &self.config.perturbation,
                state,
                &mut self.obs,
            );
        }
        Ok(&self.obs)
    }

    /// Whether the episode has ended (a `step` now is an error).
    pub fn is_done(&self) -> bool {
        self.state.as_ref().is_none_or(|s| s.status.done)
    }

    /// Advances one environment step (`frame_skip` physics steps), in the order of the module docs.
    ///
    /// # Errors
    /// [`Error::WrongLength`] / [`Error::NonFinite`] for a bad action (nothing is changed);
    /// [`Error::InvalidCall`] before `reset` or after the episode ended.
    pub fn step(&mut self, action: &[f32]) -> Result<StepResult> {
        // 1. Check the action and that the episode runs.
        check_action(action)?;
        let state = running_state(&mut self.state)?;
        let (config, world) = (&self.config, &mut self.world);
        let physics = self.physics.as_ref().unwrap_or(config);
        // 2. Commands from the clipped action (as late as the perturbations' action latency says).
        perturbation::timing::apply_delayed_action(world, state, &config.perturbation, action);
        // 3. Physics, with the worker's script and the stage machine at physics rate.
        let frames = simulate_frames(world, state, physics);
        // 4. Contacts (unless diverged) and the worker's geoms, on the final state.
        finish_frames(world, state, config, frames.diverged.is_none());
        // 5. The step's measures, once for failure, reward, observation and info.
        let tracking = tracking_error_yz(world, state);
        let goals = sub_goals(state);
        // 6. Failure, the episode's end, the tracing metrics.
        let (data, diverged) = (&world.data, frames.diverged.is_some());
        let failure = failure::detect_failure(data, state, config, diverged, tracking);
        let (terminated, truncated) = end_episode(state, config, failure, frames.diverged);
        state.metrics.record_tracking(tracking);
        // 7. Reward.
        let terms = reward::compute(
            data,
            state,
            config,
            &goals,
            frames.completed,
            tracking,
            failure,
        );
        // 8. Observation and info.
        write_observation(world, state, &goals, &mut self.obs);
        perturbation::sensing::observe(&self.sensors, &config.perturbation, state, &mut self.obs);
        let info = StepInfo::of_state(world, state, tracking, terms);
        self.info = Some(info.clone());
        Ok(StepResult {
            reward: terms.total(),
            terminated,
            truncated,
            info,
        })
    }

    /// Makes `state` current: fresh per-step outputs, its observation and its info.
    fn start_from(&mut self, state: SimState) {
        self.world.data.clear_step_outputs();
        write_observation(&self.world, &state, &sub_goals(&state), &mut self.obs);
        let tracking = tracking_error_yz(&self.world, &state);
        let info = StepInfo::of_state(&self.world, &state, tracking, RewardTerms::default());
        self.info = Some(info);
        self.state = Some(state);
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
        if state.avatar.world_from_geom.len() != self.world.model.avatar.geoms.len()
            || state.pid.iter().any(|p| p.n_joints() != NQ)
        {
            return Err(Error::InvalidState(
                "state does not match this environment's model".into(),
            ));
        }
        world::check_state(&state).map_err(Error::InvalidState)?;
        compliance::check_restored(&self.config.compliance, &state)?;
        perturbation::restore(&mut self.world, &self.config, &state, self.layout.size)?;
        self.physics = perturbation::mismatch::physics_config(&self.config, &state);
        self.world.refresh_kinematics(&state);
        self.world.data.human_distance = self
            .world
            .refresh_collision(&state, self.config.tube.radius);
        self.start_from(state);
        if let Some(state) = &self.state {
            perturbation::sensing::restore_observation(state, &mut self.obs);
        }
        Ok(())
    }
}

/// Checks an action's length and values.
fn check_action(action: &[f32]) -> Result<()> {
    if action.len() != ACTION_SIZE {
        return Err(Error::WrongLength {
            name: "action",
            got: action.len(),
            expected: ACTION_SIZE,
        });
    }
    match action.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            name: "action",
            index,
        }),
        None => Ok(()),
    }
}

/// The state of a running episode, or why `step` cannot be called now.
fn running_state(state: &mut Option<SimState>) -> Result<&mut SimState> {
    match state {
        None => Err(Error::InvalidCall("step() called before reset()".into())),
        Some(s) if s.status.done => Err(Error::InvalidCall(
            "step() called after the episode ended; call reset()".into(),
        )),
        Some(s) => Ok(s),
    }
}

/// `frame_skip` × (worker script and stage machine → physics step), stopping early on divergence or
/// the episode's end; then counts the env step.
fn simulate_frames(world: &mut World, state: &mut SimState, config: &EnvConfig) -> Frames {
    world.data.clear_step_outputs();
    let mut frames = Frames {
        completed: 0,
        diverged: None,
    };
    for _ in 0..config.frame_skip {
        frames.completed += stages::drive_worker(world, state, config);
        perturbation::disturbance::jerk_hands(world, state, &config.perturbation, config.dt);
        world::physics_step(world, state, config);
        if let Err(e) = world::check_state(state) {
            frames.diverged = Some(e);
            break;
        }
        if state.status.done {
            break;
        }
    }
    state.steps += 1;
    frames
}

/// The worker's geoms, then (on a valid state) the contacts, once per env step.
fn finish_frames(world: &mut World, state: &mut SimState, config: &EnvConfig, valid: bool) {
    world::refresh_worker_geoms(world, state);
    if valid {
        world::contact_check(world, state, config);
    }
}

/// Records the step's `failure` (and divergence message) in the status and decides the episode's
/// end: `(terminated, truncated)`.
fn end_episode(
    state: &mut SimState,
    config: &EnvConfig,
    failure: Option<Failure>,
    diverged: Option<String>,
) -> (bool, bool) {
    if let Some(e) = diverged {
        state.status.error = Some(Error::Diverged(e).to_string());
    }
    if let Some(f) = failure {
        state.status.failure = Some(f);
        state.status.done = true;
    }
    let terminated = state.status.done;
    let truncated = !terminated && state.steps >= config.max_episode_steps;
    if truncated {
        state.status.done = true;
    }
    (terminated, truncated)
}

/// Writes the observation of `state` with its sub-goals into `obs`.
fn write_observation(world: &World, state: &SimState, goals: &SubGoals, obs: &mut [f32]) {
    let nominal = state.episode.durations.of(state.stage);
    observation::write_observation(world, state, goals, nominal, obs);
}
