//! Perturbations (docs/perturbations.md): sensor noise, delays, external disturbances and model
//! mismatch, seeded, documented and off by default.
//!
//! - [`config`]: the option group [`Perturbation`] (units, presets `"none"`/`"mild"`/`"harsh"`,
//!   validation);
//! - [`state`]: what they carry from step to step ([`PerturbationState`], in the serialised state);
//! - `sensing.rs`: encoder noise, and the tracked worker's noise, latency and dropped frames;
//! - `timing.rs`: action latency and the control-loop delay;
//! - `disturbance.rs`: force pulses on the tube and jerks of the worker's hands;
//! - `mismatch.rs`: tube mass and length, gripper payloads, joint friction, armature and PID gains.
//!
//! They draw from their own random stream, seeded from the episode's seed, so the scene's draws are
//! unchanged; with every field zero there is no perturbation state at all and the environment steps
//! exactly as without this module. The hooks sit in the step recipe ([`crate::env::Env::step`]) and
//! the physics step ([`crate::env::world::physics_step`]); the true state is what failure, reward
//! and info read, the observation what a controller sees.

pub mod config;
pub(crate) mod disturbance;
pub(crate) mod mismatch;
pub(crate) mod sensing;
pub mod state;
pub(crate) mod timing;

pub use config::{expand_preset, Perturbation};
pub use sensing::SensorIndex;
pub use state::PerturbationState;

use crate::error::{Error, Result};

use super::config::EnvConfig;
use super::state::SimState;
use super::world::World;

/// Starts the perturbations of episode `seed` on its fresh `state`: draws the model mismatch, writes
/// it into the world's model and primes the delay lines. Nothing happens for an inactive option group.
pub(crate) fn start_episode(
    world: &mut World,
    config: &EnvConfig,
    state: &mut SimState,
    seed: u64,
    observation_size: usize,
) {
    state.perturbation = PerturbationState::start(&config.perturbation, seed, observation_size);
    mismatch::apply_to_model(world, config, state);
    timing::record_joints(state, &config.perturbation);
}

/// Checks that a restored `state` carries the perturbation state `config` needs, then writes its
/// model mismatch into the world's model.
///
/// # Errors
/// [`Error::InvalidState`] when the state lacks a needed perturbation state, has one it should not,
/// or one whose delay lines do not fit the configuration.
pub(crate) fn restore(
    world: &mut World,
    config: &EnvConfig,
    state: &SimState,
    observation_size: usize,
) -> Result<()> {
    let p = &config.perturbation;
    let fits = match &state.perturbation {
        None => !p.is_active(),
        Some(ps) => p.is_active() && ps.fits(p, observation_size),
    };
    if !fits {
        return Err(Error::InvalidState(
            "the state's perturbation state does not match this environment's perturbation".into(),
        ));
    }
    mismatch::apply_to_model(world, config, state);
    Ok(())
}
