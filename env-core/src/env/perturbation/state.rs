//! What the perturbations carry from step to step ([`PerturbationState`], part of the serialised
//! [`crate::env::SimState`]): their own random stream, the episode's drawn model mismatch, the delay
//! lines and the disturbances in progress.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::action::ACTION_SIZE;
use crate::model::NQ;
use crate::scene::avatar::NUM_CHANNELS;

use super::config::Perturbation;

/// Numbers in one motion-capture frame: hand positions (6), hand velocities (6), the worker's
/// channels and their velocities (2 × 7).
pub const MOCAP_FRAME: usize = 12 + 2 * NUM_CHANNELS;

/// Mixed into the episode's seed for the perturbations' stream (distinct from the scene's streams).
const STREAM: u64 = 0x0BAD_CAFE_F00D_D00D;

/// The model mismatch of one episode, drawn at reset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mismatch {
    /// Factor on the tube's mass.
    pub tube_mass_factor: f64,
    /// Payload on each gripper `[main, secondary]` (kg).
    pub payload: [f64; 2],
    /// Coulomb friction per arm and joint (N·m).
    pub friction: [[f64; NQ]; 2],
    /// Factor on each joint's armature (both arms).
    pub armature_factor: [f64; NQ],
    /// Factor on each joint's PID gains (both arms).
    pub pid_gain_factor: [f64; NQ],
    /// Factor on the tube's length (and with it its mass). Absent from snapshots written before it
    /// existed, which had none: 1.
    #[serde(default = "unit_factor")]
    pub tube_length_factor: f64,
}

fn unit_factor() -> f64 {
    1.0
}

/// A force pulse on the tube in progress.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TubePush {
    /// Force (world, N).
    pub force: [f64; 3],
    /// Where along the tube's axis it acts (m from the centre).
    pub arc: f64,
    /// Time left (s).
    pub remaining: f64,
}

/// A hand jerk in progress: a raised-cosine offset of one side's arm channels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandJerk {
    /// Peak offset per worker channel (rad; zero except the jerking side's arm channels).
    pub peak: [f64; NUM_CHANNELS],
    /// Time since it started (s).
    pub elapsed: f64,
}

/// The perturbations' state within an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerturbationState {
    /// The perturbations' own random stream (seeded from the episode's seed at reset).
    pub rng: ChaCha8Rng,
    /// The episode's model mismatch.
    pub mismatch: Mismatch,
    /// The last actions received, oldest first overwritten (a ring of `action_latency_steps + 1`).
    pub actions: Vec<[f32; ACTION_SIZE]>,
    /// Actions received so far (until `action_latency_steps` have been, the previous command holds).
    pub actions_received: usize,
    /// Joint positions of both arms at the last physics steps (a ring of `control_delay_substeps + 1`).
    pub joint_history: Vec<[[f64; NQ]; 2]>,
    /// Physics steps recorded in `joint_history`.
    pub joint_samples: usize,
    /// Motion-capture frames as measured (noise included), newest last (a ring of
    /// `mocap_latency_steps + 1`).
    pub mocap: Vec<[f32; MOCAP_FRAME]>,
    /// Frames measured so far.
    pub mocap_frames: usize,
    /// The frame last delivered to the observation (repeated on a dropout).
    pub mocap_delivered: Option<[f32; MOCAP_FRAME]>,
    /// The tube push in progress.
    pub tube_push: Option<TubePush>,
    /// The hand jerk in progress.
    pub hand_jerk: Option<HandJerk>,
    /// The last observation as delivered (restored as is by `set_state`, so nothing is redrawn).
    pub observation: Vec<f32>,
}

/// A standard normal sample (Box–Muller; two uniforms, one output, so the draws per call are fixed).
pub(crate) fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A factor drawn from `[1 − spread, 1 + spread]` (1 when the spread is 0, without drawing).
fn factor(rng: &mut ChaCha8Rng, spread: f64) -> f64 {
    if spread > 0.0 {
        rng.random_range(1.0 - spread..=1.0 + spread)
    } else {
        1.0
    }
}

/// A value drawn from `[0, max]` (0 when `max` is 0, without drawing).
fn up_to(rng: &mut ChaCha8Rng, max: f64) -> f64 {
    if max > 0.0 {
        rng.random_range(0.0..=max)
    } else {
        0.0
    }
}

impl PerturbationState {
    /// The state at the start of episode `seed`: the model mismatch drawn, the delay lines empty.
    /// `None` when `p` is inactive (nothing drawn: the episode is the unperturbed one).
    pub fn start(p: &Perturbation, seed: u64, observation_size: usize) -> Option<Self> {
        if !p.is_active() {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ STREAM);
        let tube_mass_factor = factor(&mut rng, p.tube_mass_spread);
        let payload = [
            up_to(&mut rng, p.gripper_payload),
            up_to(&mut rng, p.gripper_payload),
        ];
        let mut friction = [[0.0; NQ]; 2];
        for arm in &mut friction {
            for f in arm.iter_mut() {
                *f = up_to(&mut rng, p.joint_friction);
            }
        }
        let armature_factor = std::array::from_fn(|_| factor(&mut rng, p.armature_spread));
        let pid_gain_factor = std::array::from_fn(|_| factor(&mut rng, p.pid_gain_spread));
        // Drawn last, so that the draws above stay those of a configuration without it.
        let tube_length_factor = factor(&mut rng, p.tube_length_spread);
        Some(Self {
            rng,
            mismatch: Mismatch {
                tube_mass_factor,
                payload,
                friction,
                armature_factor,
                pid_gain_factor,
                tube_length_factor,
            },
            actions: vec![[0.0; ACTION_SIZE]; p.action_latency_steps + 1],
            actions_received: 0,
            joint_history: vec![[[0.0; NQ]; 2]; p.control_delay_substeps + 1],
            joint_samples: 0,
            mocap: vec![[0.0; MOCAP_FRAME]; p.mocap_latency_steps + 1],
            mocap_frames: 0,
            mocap_delivered: None,
            tube_push: None,
            hand_jerk: None,
            observation: vec![0.0; observation_size],
        })
    }

    /// Whether the delay lines fit `p` (a restored state must come from the same configuration).
    pub fn fits(&self, p: &Perturbation, observation_size: usize) -> bool {
        self.actions.len() == p.action_latency_steps + 1
            && self.joint_history.len() == p.control_delay_substeps + 1
            && self.mocap.len() == p.mocap_latency_steps + 1
            && self.observation.len() == observation_size
    }
}
