//! Delays: actions that reach the arms whole env steps late (communication latency; until the first
//! delayed action arrives the previous command holds), and joint controllers that read the joint
//! positions some physics steps late (a delay inside the control loop).

use crate::env::action::{apply_action, ACTION_SIZE};
use crate::env::state::SimState;
use crate::env::world::World;
use crate::model::NQ;

use super::config::Perturbation;

/// Applies `action` as `action_latency_steps` late: the action received that many steps ago, or,
/// before one has arrived, the previous command held. Without a perturbation state or latency, the
/// action itself (exactly [`apply_action`]).
pub(crate) fn apply_delayed_action(
    world: &World,
    state: &mut SimState,
    p: &Perturbation,
    action: &[f32],
) {
    let latency = p.action_latency_steps;
    let Some(ps) = state.perturbation.as_mut().filter(|_| latency > 0) else {
        apply_action(world, state, action);
        return;
    };
    let len = ps.actions.len();
    ps.actions[ps.actions_received % len].copy_from_slice(&action[..ACTION_SIZE]);
    ps.actions_received += 1;
    if ps.actions_received > latency {
        let delayed = ps.actions[(ps.actions_received - 1 - latency) % len];
        apply_action(world, state, &delayed);
    } else {
        hold_command(state);
    }
}

/// The previous command holds for the new env step: the joint targets stay (their ramp ends where it
/// is), and so do the gripper targets and torque commands.
fn hold_command(state: &mut SimState) {
    state.joint_target_prev = state.joint_target;
    state.substep = 0;
}

/// Records both arms' joint positions after a physics step (for the controllers' delayed reading).
pub(crate) fn record_joints(state: &mut SimState, p: &Perturbation) {
    if p.control_delay_substeps == 0 {
        return;
    }
    let q = [state.arms[0].q, state.arms[1].q];
    if let Some(ps) = state.perturbation.as_mut() {
        let len = ps.joint_history.len();
        if ps.joint_samples == 0 {
            // The arms were at rest before the episode: the history starts full of its first sample.
            ps.joint_history.iter_mut().for_each(|h| *h = q);
        }
        ps.joint_history[ps.joint_samples % len] = q;
        ps.joint_samples += 1;
    }
}

/// The joint positions arm `arm`'s controller reads: `control_delay_substeps` physics steps old, or
/// the true ones without a delay.
pub(crate) fn measured_joints(state: &SimState, p: &Perturbation, arm: usize) -> [f64; NQ] {
    let delay = p.control_delay_substeps;
    match &state.perturbation {
        Some(ps) if delay > 0 && ps.joint_samples > 0 => {
            let len = ps.joint_history.len();
            ps.joint_history[(ps.joint_samples + len - 1 - delay) % len][arm]
        }
        _ => state.arms[arm].q,
    }
}
