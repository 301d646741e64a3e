//! The task's state machine: drives the worker's script each physics step and advances the stages
//! when their conditions hold (the worker waits for the robot where the robot must act first).

use crate::scene::avatar::{Channels, CH_LIFT, STAND_GRAB};
use crate::scene::grasp::Holder;
use crate::task::Stage;

use super::config::EnvConfig;
use super::script::{key, left_exchange_reach, ScriptState};
use super::world::{SimState, World};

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
        state.metrics.stage_start_time[next as usize] = state.time;
        state.prev_potential = None;
    }
}

/// The worker's reference without tremor: where it is (or was last) heading.
fn reference(state: &SimState) -> Channels {
    state.script.reference.unwrap_or(state.avatar.target)
}

fn start(state: &mut SimState, to: Channels, duration: f64) {
    let from = reference(state);
    let _ = state.script.start_motion(from, to, duration);
}

/// Drives the worker for one physics step and advances the stage machine. Returns the number of
/// stages completed during the step.
pub fn drive_worker(world: &World, state: &mut SimState, config: &EnvConfig) -> usize {
    let mut completed = 0;
    let dt = config.dt;
    let p = &state.episode;
    let dur = p.durations;
    let keys = p.keys;
    match state.stage {
        Stage::Squat => {
            if state.script.motion.is_none() {
                start(state, keys[key::SQUAT], dur[0]);
            }
            if state.script.motion_done() {
                state.hand_closed[0] = true;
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
                    Stage::Stand => (keys[key::STAND], dur[2]),
                    Stage::Raise => (keys[key::RAISE], dur[3]),
                    _ => {
                        let mut hold = keys[key::HOLD];
                        // The right arm stays where the exchange left it.
                        hold[1..4].copy_from_slice(&reference(state)[1..4]);
                        (hold, dur[5])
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
                    let reach = left_exchange_reach(&world.avatar, &reference(state), |p| {
                        tube.axis_point(tube.closest_arc(&tube_model, p))
                    });
                    start(state, reach, 0.6 * dur[4]);
                } else if state.script.motion_done() {
                    state.hand_closed[1] = true;
                    if state.grasps.holds(Holder::LeftHand) {
                        state.hand_closed[0] = false;
                        state.script.phase = 1;
                        let mut down = reference(state);
                        down[1..4].copy_from_slice(&STAND_GRAB.channels[1..4]);
                        start(state, down, 0.4 * dur[4]);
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
                state.hand_closed[1] = false;
                state.script.phase = 1;
                state.script.phase_time = 0.0;
            } else if state.script.phase == 1 {
                let both = state.grasps.holds(Holder::MainGripper)
                    && state.grasps.holds(Holder::SecondaryGripper);
                let steady = state.tube.linear_velocity.norm() < STEADY_SPEED;
                if !(both && steady) {
                    state.script.phase_time = state.script.phase_time.min(0.0);
                }
                if state.script.phase_time >= dur[7] && both && steady {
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
    let _ = state.avatar.set_reference(&world.avatar, &pos, &vel, &acc);
    completed
}
