//! The task's state machine: drives the worker's script each physics step and advances the stages
//! when their conditions hold (the worker waits for the robot where the robot must act first).

use crate::scene::avatar::{Channels, Side, CH_LIFT, STAND_GRAB};
use crate::scene::grasp::Holder;
use crate::task::Stage;

use super::config::EnvConfig;
use super::script::{arm_of, key, left_exchange_reach, with_arm, ScriptState};
use super::state::SimState;
use super::world::World;

/// How long a new robot grasp must hold before the worker moves on (s).
pub const GRASP_SETTLE: f64 = 0.5;
/// Delay before the worker lets go in the install stage (s).
pub const RELEASE_DELAY: f64 = 0.5;
/// Largest tube speed for the installation hold to count as steady (m/s).
pub const STEADY_SPEED: f64 = 0.05;

/// Enters `next` (or finishes the episode if `stage` was the variant's last).
fn advance(state: &mut SimState, config: &EnvConfig, completed: &mut usize) {
    *completed += 1;
    if state.stage == config.task.last_stage() {
        state.status.success = true;
        state.status.done = true;
        return;
    }
    if let Some(next) = state.stage.next() {
        state.stage = next;
        state.stage_time = 0.0;
        let reference = state.script.reference;
        state.script = ScriptState::idle();
        state.script.reference = reference;
        state.metrics.stage_start_time[next.index()] = state.time;
        state.prev_potential = None;
    }
}

/// The worker's reference without tremor: where it is (or was last) heading.
fn reference(state: &SimState) -> Channels {
    state.script.reference.unwrap_or(state.avatar.target)
}

/// Starts the worker's motion from its reference to `to` (a failure is counted in the metrics'
/// warnings: from, to and duration are finite in every valid episode).
fn start(state: &mut SimState, to: Channels, duration: f64) {
    let from = reference(state);
    let started = state.script.start_motion(from, to, duration);
    state.metrics.note(started);
}

/// Drives the worker for one physics step and advances the stage machine. Returns the number of
/// stages completed during the step.
pub fn drive_worker(world: &World, state: &mut SimState, config: &EnvConfig) -> usize {
    let mut completed = 0;
    let dt = config.dt;
    let durations = state.episode.durations;
    let dur = |stage| durations.of(stage);
    let keys = state.episode.keys;
    match state.stage {
        Stage::Squat => {
            if state.script.motion.is_none() {
                start(state, keys[key::SQUAT], dur(Stage::Squat));
            }
            if state.script.motion_done() {
                state.set_hand_closed(Side::Right, true);
                if state.grasps.holds(Holder::RightHand) {
                    advance(state, config, &mut completed);
                }
            }
        }
        Stage::Grasp => {
            if state.grasps.holds(Holder::MainGripper) {
                state.script.phase_time += dt;
                if state.script.phase_time >= GRASP_SETTLE {
                    advance(state, config, &mut completed);
                }
            } else {
                state.script.phase_time = 0.0;
            }
        }
        Stage::Stand | Stage::Raise | Stage::Carry => {
            if state.script.motion.is_none() {
                let (to, d) = match state.stage {
                    Stage::Stand => (keys[key::STAND], dur(Stage::Stand)),
                    Stage::Raise => (keys[key::RAISE], dur(Stage::Raise)),
                    _ => {
                        // The right arm stays where the exchange left it.
                        let right = arm_of(&reference(state), Side::Right);
                        (
                            with_arm(keys[key::HOLD], Side::Right, right),
                            dur(Stage::Carry),
                        )
                    }
                };
                start(state, to, d);
            } else if state.script.motion_done() {
                advance(state, config, &mut completed);
            }
        }
        Stage::Exchange => match state.script.phase {
            0 => {
                if state.script.motion.is_none() {
                    let tube = state.tube;
                    let tube_model = config.tube;
                    let reach = left_exchange_reach(&world.model.avatar, &reference(state), |p| {
                        tube.axis_point(tube.closest_arc(&tube_model, p))
                    });
                    start(state, reach, 0.6 * dur(Stage::Exchange));
                } else if state.script.motion_done() {
                    state.set_hand_closed(Side::Left, true);
                    if state.grasps.holds(Holder::LeftHand) {
                        state.set_hand_closed(Side::Right, false);
                        state.script.phase = 1;
                        let lowered = arm_of(&STAND_GRAB.channels, Side::Right);
                        let down = with_arm(reference(state), Side::Right, lowered);
                        start(state, down, 0.4 * dur(Stage::Exchange));
                    }
                }
            }
            _ => {
                if state.script.motion_done() {
                    advance(state, config, &mut completed);
                }
            }
        },
        Stage::Secure => {
            if state.grasps.holds(Holder::SecondaryGripper)
                && state.grasps.holds(Holder::MainGripper)
            {
                state.script.phase_time += dt;
                if state.script.phase_time >= GRASP_SETTLE {
                    advance(state, config, &mut completed);
                }
            } else {
                state.script.phase_time = 0.0;
            }
        }
        Stage::Install => {
            state.script.phase_time += dt;
            if state.script.phase == 0 && state.script.phase_time >= RELEASE_DELAY {
                state.set_hand_closed(Side::Left, false);
                state.script.phase = 1;
                state.script.phase_time = 0.0;
            } else if state.script.phase == 1 {
                let both = state.grasps.holds(Holder::MainGripper)
                    && state.grasps.holds(Holder::SecondaryGripper);
                let steady = state.tube.linear_velocity.norm() < STEADY_SPEED;
                if !(both && steady) {
                    state.script.phase_time = state.script.phase_time.min(0.0);
                }
                if state.script.phase_time >= dur(Stage::Install) && both && steady {
                    advance(state, config, &mut completed);
                }
            }
        }
    }
    // The worker's reference for this step: the motion sample plus tremor.
    let t = state.script.motion_time;
    let (mut pos, vel, acc) = match &state.script.motion {
        Some(m) => {
            let s = m.sample(t);
            (s.pos, s.vel, s.acc)
        }
        None => (reference(state), [0.0; 7], [0.0; 7]),
    };
    state.script.reference = Some(pos);
    state.script.motion_time += dt;
    let mut shaken = pos;
    state.episode.tremor.add_to(state.time, &mut shaken);
    shaken[CH_LIFT] = pos[CH_LIFT];
    pos = shaken;
    let set = state
        .avatar
        .set_reference(&world.model.avatar, &pos, &vel, &acc);
    state.metrics.note(set);
    completed
}
