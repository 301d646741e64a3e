//! The tracing task's geometry, read from the state: which hand carries the tube, where the main
//! gripper should be (its sub-goal), and how far it is from there (docs/stages.md, docs/reward.md).

use crate::scene::grasp::Holder;
use crate::task::poses::tracing_target;
use crate::task::Stage;

use super::observation::SubGoals;
use super::script::{MAIN_GRIPPER_OFFSET, RIGHT_HAND_ARC, SECONDARY_GRIPPER_OFFSET};
use super::state::SimState;
use super::world::World;

/// The carrying hand in stages 3–8: the left once it holds and the right has let go.
pub(crate) fn carrying_hand(state: &SimState) -> Holder {
    if state.grasps.holds(Holder::LeftHand) && !state.grasps.holds(Holder::RightHand) {
        Holder::LeftHand
    } else {
        Holder::RightHand
    }
}

/// The main gripper's tracing offset along x behind the carrying hand (m): the two anchors' distance
/// along the tube (1 m for the right hand).
pub(crate) fn tracing_offset(state: &SimState, hand: Holder) -> f64 {
    let hand_arc = state.grasps.get(hand).map_or(RIGHT_HAND_ARC, |g| g.arc);
    let main_arc = state
        .grasps
        .get(Holder::MainGripper)
        .map_or(hand_arc - MAIN_GRIPPER_OFFSET, |g| g.arc);
    hand_arc - main_arc
}

/// y–z distance between the main tool centre point and the carrying hand in stages 3–6 while the main
/// gripper holds; NaN otherwise.
pub fn tracking_error_yz(world: &World, state: &SimState) -> f64 {
    if !(state.stage.is_tracing() && state.grasps.holds(Holder::MainGripper)) {
        return f64::NAN;
    }
    let hand = state.avatar.hand(carrying_hand(state).side());
    let tool = world.data.tool[0];
    ((tool.y - hand.y).powi(2) + (tool.z - hand.z).powi(2)).sqrt()
}

/// The current sub-goals (docs/observation.md): the main arm's grasp point or tracing target and the
/// secondary arm's grasp point on the tube's front part.
pub fn sub_goals(state: &SimState) -> SubGoals {
    let tube = &state.tube;
    let main = if state.grasps.holds(Holder::MainGripper) {
        let hand = carrying_hand(state);
        tracing_target(&state.avatar.hand(hand.side()), tracing_offset(state, hand))
    } else {
        tube.axis_point(RIGHT_HAND_ARC - MAIN_GRIPPER_OFFSET)
    };
    let left_arc = state.grasps.get(Holder::LeftHand).map(|g| g.arc);
    let secondary = match (state.grasps.get(Holder::SecondaryGripper), left_arc) {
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
