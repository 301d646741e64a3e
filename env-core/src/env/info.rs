//! What `step` (and `reset`) report besides the observation: [`StepInfo`] and [`StepResult`].

use crate::scene::grasp::Holder;
use crate::task::Stage;

use super::failure::Failure;
use super::reward::RewardTerms;
use super::state::SimState;
use super::world::World;

/// Everything `step` reports besides the observation (after `reset`: the reset state, see
/// [`super::Env::info`]).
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
    /// y–z distance between the main tool centre point and the carrying hand (m; NaN outside stages
    /// 3–6 or while the main gripper does not hold).
    pub tracking_error_yz: f64,
    /// Force on the tube from each holder `[right hand, left hand, main gripper, secondary gripper]` (N, world).
    pub grasp_forces: [[f64; 3]; 4],
    /// The reward's terms.
    pub reward_terms: RewardTerms,
    /// Why the episode failed, if it did.
    pub failure: Option<Failure>,
    /// Diverged-simulation message, if the episode ended on an invalid state.
    pub error: Option<String>,
}

impl StepInfo {
    /// The info of `state` as the step that reached it left it: `cost` from the step's contact flag
    /// and its reward `terms` (a reset passes zero terms and has seen no contact); stage, success,
    /// failure and error from the episode's status. Allocation-free unless the episode diverged.
    pub(crate) fn of_state(
        world: &World,
        state: &SimState,
        tracking_error_yz: f64,
        reward_terms: RewardTerms,
    ) -> Self {
        let mut grasp_forces = [[0.0; 3]; 4];
        for h in Holder::ALL {
            if let Some(g) = state.grasps.get(h) {
                grasp_forces[h.index()] = [g.force.x, g.force.y, g.force.z];
            }
        }
        Self {
            stage: state.stage,
            is_success: state.status.success,
            cost: if world.data.contact_in_step { 1.0 } else { 0.0 },
            min_human_distance: world.data.human_distance,
            tracking_error_yz,
            grasp_forces,
            reward_terms,
            failure: state.status.failure,
            error: state.status.error.clone(),
        }
    }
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
