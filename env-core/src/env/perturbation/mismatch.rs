//! Model mismatch: the plant of one episode differs from the nominal model that the configuration
//! (and so the expert) describes. The tube's mass and length are scaled (in the physics' copy of the
//! configuration, the length also in the world's collision model; a longer tube of the same
//! cross-section weighs more, so its mass follows its length); each gripper carries an unmodelled
//! payload (a weight at its tool centre point); each joint has Coulomb friction (smoothed over
//! ±[`FRICTION_SMOOTHING`]); the joints' armature and the joint controllers' gains are scaled per
//! joint (in the world's model, from the nominal values each reset, so no episode inherits
//! another's).

use nalgebra::Vector3;

use crate::control::CascadePidGains;
use crate::env::config::EnvConfig;
use crate::env::state::SimState;
use crate::env::world::World;
use crate::model::NQ;
use crate::scene::avatar::GRAVITY;
use crate::scene::collision_world::tube_shape;
use crate::scene::tube::TubeModel;

/// Joint speed over which the Coulomb friction ramps up (tanh; rad/s): smooth enough that the
/// explicit joint integration stays stable at the largest allowed friction.
pub const FRICTION_SMOOTHING: f64 = 0.05;

/// The episode's tube: `config`'s with the drawn length and mass factors (the length's factor
/// scales the mass too).
pub(crate) fn episode_tube(config: &EnvConfig, state: &SimState) -> TubeModel {
    let mut tube = config.tube;
    if let Some(ps) = &state.perturbation {
        let m = &ps.mismatch;
        tube.length *= m.tube_length_factor;
        tube.mass *= m.tube_mass_factor * m.tube_length_factor;
    }
    tube
}

/// The configuration the physics runs on: `config` with the episode's tube; `None` when the
/// episode's tube is the nominal one (the physics then runs on `config` itself).
pub(crate) fn physics_config(config: &EnvConfig, state: &SimState) -> Option<EnvConfig> {
    let tube = episode_tube(config, state);
    (tube != config.tube).then(|| EnvConfig {
        tube,
        ..config.clone()
    })
}

/// Writes the episode's armature, PID gains and tube length into the world's model, from the
/// nominal ones of `config`. Without a mismatch in the configuration the model is left as built.
pub(crate) fn apply_to_model(world: &mut World, config: &EnvConfig, state: &SimState) {
    if !config.perturbation.has_mismatch() {
        return;
    }
    let (armature, gains) = match &state.perturbation {
        Some(ps) => (ps.mismatch.armature_factor, ps.mismatch.pid_gain_factor),
        None => ([1.0; NQ], [1.0; NQ]),
    };
    let model = std::sync::Arc::make_mut(&mut world.model);
    for j in 0..NQ {
        model.step_params.armature[j] = config.armature[j] * armature[j];
    }
    let mut pid = CascadePidGains::gen3_500hz();
    for loop_gains in [
        &mut pid.kp_pos,
        &mut pid.ki_pos,
        &mut pid.kd_pos,
        &mut pid.kp_vel,
        &mut pid.ki_vel,
        &mut pid.kd_vel,
    ] {
        for (g, f) in loop_gains.iter_mut().zip(gains) {
            *g *= f;
        }
    }
    model.pid_gains = pid;
    let tube = model.geoms.tube;
    let shape = tube_shape(&episode_tube(config, state));
    if model.collision.geoms()[tube].shape != shape {
        model
            .collision
            .set_shape(tube, shape)
            .expect("a valid configuration's tube is a valid capsule");
        world
            .data
            .collision
            .shape_changed(&model.collision, tube)
            .expect("the tube is a geom of the scene's collision model");
    }
}

/// Adds the weight of gripper `arm`'s payload to the force its grasp puts on the tube as the arm
/// feels it (the arm feels `−force_on_tube`, so the payload's weight enters with a minus sign).
pub(crate) fn add_payload(state: &SimState, arm: usize, force_on_tube: &mut Vector3<f64>) {
    if let Some(ps) = &state.perturbation {
        let m = ps.mismatch.payload[arm];
        if m > 0.0 {
            *force_on_tube -= GRAVITY * m;
        }
    }
}

/// Subtracts arm `arm`'s joint friction from its drive torque.
pub(crate) fn add_joint_friction(state: &SimState, arm: usize, tau: &mut [f64; NQ]) {
    if let Some(ps) = &state.perturbation {
        let qd = &state.arms[arm].qd;
        for j in 0..NQ {
            let f = ps.mismatch.friction[arm][j];
            if f > 0.0 {
                tau[j] -= f * (qd[j] / FRICTION_SMOOTHING).tanh();
            }
        }
    }
}
