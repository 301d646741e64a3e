//! External disturbances, started at random (Poisson processes at physics rate, one at a time per
//! kind): constant force pulses on the tube at a random point of its axis, and jerks of the worker's
//! hands, raised-cosine offsets of one side's shoulder and elbow channels on top of the script's
//! reference and tremor. The worker is position-servoed, so a push on a hand shows as such an offset.

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::Rng;

use crate::env::state::SimState;
use crate::env::world::World;
use crate::scene::avatar::{Side, NUM_CHANNELS};
use crate::scene::tube::{TubeLoad, TubeModel};

use super::config::Perturbation;
use super::state::{gauss, HandJerk, TubePush};

/// Adds the hand jerk in progress (starting one at random) to the worker's servo reference set for
/// this physics step. Nothing happens without a perturbation state or a jerk rate.
pub(crate) fn jerk_hands(world: &World, state: &mut SimState, p: &Perturbation, dt: f64) {
    if p.hand_jerk_rate <= 0.0 {
        return;
    }
    let (avatar, Some(ps)) = (&mut state.avatar, state.perturbation.as_mut()) else {
        return;
    };
    if ps.hand_jerk.is_none() && ps.rng.random::<f64>() < p.hand_jerk_rate * dt {
        let side = if ps.rng.random::<bool>() {
            Side::Right
        } else {
            Side::Left
        };
        let mut peak = [0.0; NUM_CHANNELS];
        for c in side.arm_channels() {
            let sign = if ps.rng.random::<bool>() { 1.0 } else { -1.0 };
            peak[c] = sign * p.hand_jerk_amplitude * ps.rng.random_range(0.5..=1.0);
        }
        ps.hand_jerk = Some(HandJerk { peak, elapsed: 0.0 });
    }
    let Some(jerk) = ps.hand_jerk.as_mut() else {
        return;
    };
    let s = jerk.elapsed / p.hand_jerk_duration;
    let shape = 0.5 * (1.0 - (2.0 * PI * s).cos());
    let rate = PI / p.hand_jerk_duration * (2.0 * PI * s).sin();
    for (c, channel) in world.model.avatar.channels.iter().enumerate() {
        if jerk.peak[c] != 0.0 {
            avatar.target[c] = channel.clamp(avatar.target[c] + jerk.peak[c] * shape);
            avatar.target_vel[c] += jerk.peak[c] * rate;
        }
    }
    jerk.elapsed += dt;
    if jerk.elapsed >= p.hand_jerk_duration {
        ps.hand_jerk = None;
    }
}

/// Adds the tube push in progress (starting one at random) to the tube's `load`. Nothing happens
/// without a perturbation state or an impulse rate.
pub(crate) fn push_tube(
    state: &mut SimState,
    p: &Perturbation,
    tube_model: &TubeModel,
    load: &mut TubeLoad,
    dt: f64,
) {
    if p.tube_impulse_rate <= 0.0 {
        return;
    }
    let (tube, Some(ps)) = (&state.tube, state.perturbation.as_mut()) else {
        return;
    };
    if ps.tube_push.is_none() && ps.rng.random::<f64>() < p.tube_impulse_rate * dt {
        let mut direction =
            Vector3::new(gauss(&mut ps.rng), gauss(&mut ps.rng), gauss(&mut ps.rng));
        if direction.norm() < 1e-9 {
            direction = Vector3::z();
        }
        let force = direction.normalize() * p.tube_impulse_force;
        let half = 0.45 * tube_model.length;
        ps.tube_push = Some(TubePush {
            force: [force.x, force.y, force.z],
            arc: ps.rng.random_range(-half..=half),
            remaining: p.tube_impulse_duration,
        });
    }
    let Some(push) = ps.tube_push.as_mut() else {
        return;
    };
    let force = Vector3::from(push.force);
    load.add_at(tube, &force, &tube.axis_point(push.arc));
    push.remaining -= dt;
    if push.remaining <= 0.0 {
        ps.tube_push = None;
    }
}
