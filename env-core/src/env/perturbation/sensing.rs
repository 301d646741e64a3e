//! Perturbed sensing: what the observation shows instead of the true state. Joint encoders get
//! Gaussian angle and velocity noise; the tracked worker (a motion-capture stream: hand positions and
//! velocities, the worker's channels) gets Gaussian noise on the hands, a latency of whole env steps
//! and dropped frames (the tracker repeats its last frame). The main arm's tracing target
//! (`goal/main`) is computed from the tracked hand, so it moves with the carrying hand's measurement
//! error. Everything else in the observation (tool poses, tube, grasps, stage, joint targets) stays
//! exact. The true state is never touched.

use crate::env::observation::{ObservationLayout, CONTINUOUS, LIMITED};
use crate::env::state::SimState;
use crate::env::tracing::carrying_hand;
use crate::model::NQ;
use crate::scene::avatar::NUM_CHANNELS;
use crate::scene::grasp::Holder;

use super::config::Perturbation;
use super::state::{gauss, MOCAP_FRAME};

/// Offsets of the observation fields that sensing perturbs, resolved once from the layout.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorIndex {
    /// Per arm: `q_sincos`, `q_limited`, `qd`.
    arm: [[usize; 3]; 2],
    /// `avatar/hand_pos`, `avatar/hand_vel`, `avatar/channels`, `avatar/channel_velocities`.
    mocap: [usize; 4],
    /// `goal/main`.
    goal_main: usize,
}

impl SensorIndex {
    /// The offsets in `layout` (0 for a field the layout lacks, which a layout of this crate never does).
    pub fn new(layout: &ObservationLayout) -> Self {
        let at = |name: &str| layout.field(name).map_or(0, |f| f.start);
        let arm = |p: &str| {
            [
                at(&format!("{p}/q_sincos")),
                at(&format!("{p}/q_limited")),
                at(&format!("{p}/qd")),
            ]
        };
        Self {
            arm: [arm("main"), arm("secondary")],
            mocap: [
                at("avatar/hand_pos"),
                at("avatar/hand_vel"),
                at("avatar/channels"),
                at("avatar/channel_velocities"),
            ],
            goal_main: at("goal/main"),
        }
    }
}

/// Sizes of the mocap frame's parts, in the order of [`SensorIndex::mocap`].
const MOCAP_PARTS: [usize; 4] = [6, 6, NUM_CHANNELS, NUM_CHANNELS];

/// Replaces the true sensor readings in `obs` (written from `state` just before) by the perturbed
/// ones, and keeps the delivered observation in the state. Allocation-free; nothing happens without
/// a perturbation state.
pub(crate) fn observe(
    index: &SensorIndex,
    p: &Perturbation,
    state: &mut SimState,
    obs: &mut [f32],
) {
    let carrying = carrying_hand(state).side().index();
    let tracing = state.grasps.holds(Holder::MainGripper);
    let (arms, Some(ps)) = (&state.arms, state.perturbation.as_mut()) else {
        return;
    };
    let rng = &mut ps.rng;
    // Joint encoders.
    for (arm, at) in index.arm.iter().enumerate() {
        let [sincos, limited, qd] = *at;
        if p.encoder_angle_noise > 0.0 {
            let mut q = arms[arm].q;
            for v in q.iter_mut() {
                *v += p.encoder_angle_noise * gauss(rng);
            }
            for (k, &j) in CONTINUOUS.iter().enumerate() {
                obs[sincos + 2 * k] = q[j].sin() as f32;
                obs[sincos + 2 * k + 1] = q[j].cos() as f32;
            }
            for (k, &j) in LIMITED.iter().enumerate() {
                obs[limited + k] = q[j] as f32;
            }
        }
        if p.encoder_velocity_noise > 0.0 {
            for j in 0..NQ {
                let v = arms[arm].qd[j] + p.encoder_velocity_noise * gauss(rng);
                obs[qd + j] = v as f32;
            }
        }
    }
    // The tracked worker: measure a frame, then deliver the one `mocap_latency_steps` old.
    if p.hand_position_noise > 0.0
        || p.hand_velocity_noise > 0.0
        || p.mocap_latency_steps > 0
        || p.mocap_dropout > 0.0
    {
        let mut frame = [0.0f32; MOCAP_FRAME];
        read_frame(index, obs, &mut frame);
        let true_hand = [
            frame[3 * carrying],
            frame[3 * carrying + 1],
            frame[3 * carrying + 2],
        ];
        for (i, v) in frame.iter_mut().take(12).enumerate() {
            let sd = if i < 6 {
                p.hand_position_noise
            } else {
                p.hand_velocity_noise
            };
            if sd > 0.0 {
                *v = (f64::from(*v) + sd * gauss(rng)) as f32;
            }
        }
        let len = ps.mocap.len();
        if ps.mocap_frames == 0 {
            // The tracker's first frame stands for the ones before it.
            ps.mocap.iter_mut().for_each(|f| *f = frame);
        }
        ps.mocap[ps.mocap_frames % len] = frame;
        ps.mocap_frames += 1;
        let delayed = ps.mocap[(ps.mocap_frames + len - 1 - p.mocap_latency_steps) % len];
        let dropped = p.mocap_dropout > 0.0 && rand::Rng::random::<f64>(rng) < p.mocap_dropout;
        let delivered = match ps.mocap_delivered {
            Some(last) if dropped => last,
            _ => delayed,
        };
        ps.mocap_delivered = Some(delivered);
        write_frame(index, &delivered, obs);
        if tracing {
            for (axis, truth) in true_hand.iter().enumerate() {
                let error = delivered[3 * carrying + axis] - truth;
                obs[index.goal_main + axis] += error;
            }
        }
    }
    ps.observation.copy_from_slice(obs);
}

/// Copies the mocap fields of `obs` into `frame`.
fn read_frame(index: &SensorIndex, obs: &[f32], frame: &mut [f32; MOCAP_FRAME]) {
    let mut k = 0;
    for (start, len) in index.mocap.iter().zip(MOCAP_PARTS) {
        frame[k..k + len].copy_from_slice(&obs[*start..start + len]);
        k += len;
    }
}

/// Writes `frame` into the mocap fields of `obs`.
fn write_frame(index: &SensorIndex, frame: &[f32; MOCAP_FRAME], obs: &mut [f32]) {
    let mut k = 0;
    for (start, len) in index.mocap.iter().zip(MOCAP_PARTS) {
        obs[*start..start + len].copy_from_slice(&frame[k..k + len]);
        k += len;
    }
}

/// After `set_state`: the observation as it was delivered (nothing is redrawn, so the restored
/// episode continues identically). Nothing happens without a perturbation state.
pub(crate) fn restore_observation(state: &SimState, obs: &mut [f32]) {
    if let Some(ps) = &state.perturbation {
        if ps.observation.len() == obs.len() {
            obs.copy_from_slice(&ps.observation);
        }
    }
}
