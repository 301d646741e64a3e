//! Everything that changes during an episode ([`SimState`]: what `get_state`/`set_state` serialise),
//! with the episode's outcome flags and running measures.

use nalgebra::{Isometry3, Point3};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::CascadePidState;
use crate::dynamics::ArmState;
use crate::model::NQ;
use crate::scene::avatar::{AvatarData, Side};
use crate::scene::grasp::Grasps;
use crate::scene::tube::TubeState;
use crate::task::Stage;

use super::compliance::ComplianceState;
use super::failure::Failure;
use super::perturbation::PerturbationState;
use super::script::{EpisodeParams, ScriptState};

/// Outcome flags of the episode so far.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeStatus {
    /// The episode has ended (terminated or truncated).
    pub done: bool,
    /// The task variant's last stage was completed.
    pub success: bool,
    /// Why the episode failed, if it did (serialised as its name, e.g. `"tube_dropped"`).
    pub failure: Option<Failure>,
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
    /// Time at which each stage started (s; negative if not reached), indexed by [`Stage::index`].
    pub stage_start_time: [f64; 8],
    /// Calls on the step path that returned an error and were skipped (the worker's servo, script
    /// motions and reference). Their inputs are validated and finite in every valid episode, so this
    /// stays 0; a non-zero count flags a bug. Written to the state JSON only when non-zero.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub warnings: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Metrics {
    /// Counts `result` in [`Metrics::warnings`] if it is an error (allocation-free on success).
    pub(crate) fn note<E>(&mut self, result: std::result::Result<(), E>) {
        if result.is_err() {
            self.warnings += 1;
        }
    }

    /// Adds one tracing sample (skipped when NaN: outside stages 3–6 or the main gripper not holding).
    pub(crate) fn record_tracking(&mut self, tracking_error_yz: f64) {
        if tracking_error_yz.is_finite() {
            self.max_tracking_error_yz = self.max_tracking_error_yz.max(tracking_error_yz);
            self.tracking_sq_sum += tracking_error_yz * tracking_error_yz;
            self.tracking_samples += 1;
        }
    }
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
            warnings: 0,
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
    /// Whether each hand is closed, indexed by [`Side::index`] (`[right, left]`).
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
    /// `ee_delta` mode: each arm's TCP goal of the current env step (`None` before the first step,
    /// and in the other modes, where it is not written to the state JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ee_goal: Option<[EeGoal; 2]>,
    /// The perturbations' state (`None` without perturbations; then absent from the JSON, so states
    /// written before perturbations existed load unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<PerturbationState>,
    /// The grippers' admittance state (`None` without compliance; then absent from the JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance: Option<ComplianceState>,
}

/// One arm's task-space goal of an env step in `ee_delta` mode (arm base frame): within the step the
/// desired TCP pose moves from `start` to `goal` as the joint modes' targets ramp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EeGoal {
    /// The TCP pose of the joint targets when the step began (the reference pose).
    pub start: Isometry3<f64>,
    /// The commanded TCP pose at the end of the step (after the lead limit).
    pub goal: Isometry3<f64>,
    /// Commanded elbow swivel rate (rad/s) over the step.
    pub swivel_rate: f64,
}

impl SimState {
    /// Closes (`true`) or opens the worker's `side` hand; its grasp follows in the next physics step.
    pub(crate) fn set_hand_closed(&mut self, side: Side, closed: bool) {
        self.hand_closed[side.index()] = closed;
    }
}
