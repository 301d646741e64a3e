//! The staged, dense reward; every term is reported separately.

use crate::scene::grasp::Holder;

use super::config::EnvConfig;
use super::data::SceneData;
use super::failure::Failure;
use super::observation::SubGoals;
use super::state::SimState;

/// The reward's terms for one step (already weighted; their sum is the reward).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTerms {
    /// Progress toward the active arm's sub-goal (potential difference).
    pub progress: f64,
    /// Tracing error penalty (stages 3–6).
    pub tracking: f64,
    /// Tube tilt penalty (once lifted).
    pub tilt: f64,
    /// Effort penalty.
    pub effort: f64,
    /// Robot–human contact penalty.
    pub contact: f64,
    /// Stage completion bonus.
    pub stage: f64,
    /// Success bonus.
    pub success: f64,
    /// Penalty for losing the tube (every failure whose [`Failure::loses_tube`] holds).
    pub drop: f64,
}

impl RewardTerms {
    /// Term names, in the order of [`RewardTerms::values`].
    pub const NAMES: [&'static str; 8] = [
        "progress", "tracking", "tilt", "effort", "contact", "stage", "success", "drop",
    ];

    /// Term values in the order of [`RewardTerms::NAMES`].
    pub fn values(&self) -> [f64; 8] {
        [
            self.progress,
            self.tracking,
            self.tilt,
            self.effort,
            self.contact,
            self.stage,
            self.success,
            self.drop,
        ]
    }

    /// The reward.
    pub fn total(&self) -> f64 {
        self.values().iter().sum()
    }
}

/// Computes the step's reward terms and updates the progress potential in `state`.
pub(crate) fn compute(
    data: &SceneData,
    state: &mut SimState,
    config: &EnvConfig,
    goals: &SubGoals,
    stages_completed: usize,
    tracking_error: f64,
    failure: Option<Failure>,
) -> RewardTerms {
    let w = &config.reward;
    // Potential: minus the distance of the active arm's tool to its sub-goal, while it is not yet holding.
    let potential = if goals.active[0] && !state.grasps.holds(Holder::MainGripper) {
        Some(-(data.tool[0] - goals.main).norm())
    } else if goals.active[1] && !state.grasps.holds(Holder::SecondaryGripper) {
        Some(-(data.tool[1] - goals.secondary).norm())
    } else {
        None
    };
    let progress = match (potential, state.prev_potential) {
        (Some(now), Some(before)) => w.progress * (now - before),
        _ => 0.0,
    };
    state.prev_potential = potential;
    RewardTerms {
        progress,
        tracking: if tracking_error.is_finite() {
            -w.tracking * tracking_error
        } else {
            0.0
        },
        tilt: if state.lifted {
            -w.tilt * state.tube.tilt()
        } else {
            0.0
        },
        effort: -w.effort * data.effort_in_step / config.frame_skip as f64,
        contact: if data.contact_in_step {
            -w.contact
        } else {
            0.0
        },
        stage: w.stage * stages_completed as f64,
        success: if state.status.success && stages_completed > 0 {
            w.success
        } else {
            0.0
        },
        drop: if failure.is_some_and(Failure::loses_tube) {
            -w.drop
        } else {
            0.0
        },
    }
}
