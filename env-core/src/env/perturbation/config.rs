//! The perturbation option group ([`Perturbation`]): every field with its unit, the named presets
//! (`"none"`, `"mild"`, `"harsh"`) and validation. docs/perturbations.md gives the reasons for the
//! presets' magnitudes.

use serde::{Deserialize, Serialize};

use crate::env::preset_keyword::PresetKeyword;
use crate::error::{Error, Result};

/// Longest latency of the mocap stream or of the actions (env steps).
pub const MAX_LATENCY_STEPS: usize = 10;
/// Longest control-loop delay inside the physics steps (physics steps).
pub const MAX_CONTROL_DELAY: usize = 20;
/// Largest tube-length spread: the shortest tube (2.0 m of the nominal 2.5 m) still carries the
/// secondary gripper's grasp point (0.94 m from the centre) and the worker's hands.
pub const MAX_TUBE_LENGTH_SPREAD: f64 = 0.2;

/// Sensor noise, delays, external disturbances and model mismatch, each drawn from the episode's seed
/// on its own random stream. All zero (the default, preset `"none"`) leaves the episode bit-identical
/// to an environment without perturbations: nothing is drawn and nothing is changed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Perturbation {
    /// Joint encoders: standard deviation of the angle noise (rad), per joint and step.
    pub encoder_angle_noise: f64,
    /// Joint encoders: standard deviation of the velocity noise (rad/s), per joint and step.
    pub encoder_velocity_noise: f64,
    /// Tracked hands (motion capture): standard deviation of the position noise per axis (m).
    pub hand_position_noise: f64,
    /// Tracked hands: standard deviation of the velocity noise per axis (m/s).
    pub hand_velocity_noise: f64,
    /// Tracked worker (hands and channels): latency of the motion-capture frames (env steps).
    pub mocap_latency_steps: usize,
    /// Tracked worker: probability that a frame is dropped (the last delivered frame is repeated).
    pub mocap_dropout: f64,
    /// Actions reach the arms this many env steps late (until then the previous command holds).
    pub action_latency_steps: usize,
    /// The joint controllers read joint positions this many physics steps late.
    pub control_delay_substeps: usize,
    /// Force impulses on the tube: mean rate (1/s, a Poisson process at physics rate).
    pub tube_impulse_rate: f64,
    /// Force impulses on the tube: force magnitude (N), random direction, at a random point of the
    /// tube's axis.
    pub tube_impulse_force: f64,
    /// Force impulses on the tube: duration of each (s, a constant force).
    pub tube_impulse_duration: f64,
    /// Jerks of the worker's hands (a push on the hand or a sudden movement, beyond the tremor):
    /// mean rate (1/s).
    pub hand_jerk_rate: f64,
    /// Hand jerks: peak offset of each arm channel of one side (rad, random sign and 50–100 % of it).
    pub hand_jerk_amplitude: f64,
    /// Hand jerks: duration of each raised-cosine pulse (s).
    pub hand_jerk_duration: f64,
    /// Model mismatch: the tube's mass is scaled by a factor drawn from `[1 − s, 1 + s]`.
    pub tube_mass_spread: f64,
    /// Model mismatch: the tube's length is scaled by a factor drawn from `[1 − s, 1 + s]`, its
    /// mass with it (same cross-section and material); the expert plans with the nominal length.
    /// Off in every preset.
    pub tube_length_spread: f64,
    /// Model mismatch: an unmodelled payload on each gripper, drawn from `[0, max]` (kg), a weight at
    /// the tool centre point.
    pub gripper_payload: f64,
    /// Model mismatch: Coulomb friction of each joint, drawn from `[0, max]` (N·m).
    pub joint_friction: f64,
    /// Model mismatch: each joint's armature is scaled by a factor drawn from `[1 − s, 1 + s]`.
    pub armature_spread: f64,
    /// Model mismatch: each joint's PID gains are scaled by a factor drawn from `[1 − s, 1 + s]`
    /// (the expert assumes the nominal gains).
    pub pid_gain_spread: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self::NONE
    }
}

impl Perturbation {
    /// Preset names.
    pub const PRESETS: &'static str = "\"none\", \"mild\", \"harsh\"";

    /// No perturbation (the default).
    pub const NONE: Self = Self {
        encoder_angle_noise: 0.0,
        encoder_velocity_noise: 0.0,
        hand_position_noise: 0.0,
        hand_velocity_noise: 0.0,
        mocap_latency_steps: 0,
        mocap_dropout: 0.0,
        action_latency_steps: 0,
        control_delay_substeps: 0,
        tube_impulse_rate: 0.0,
        tube_impulse_force: 0.0,
        tube_impulse_duration: 0.0,
        hand_jerk_rate: 0.0,
        hand_jerk_amplitude: 0.0,
        hand_jerk_duration: 0.0,
        tube_mass_spread: 0.0,
        tube_length_spread: 0.0,
        gripper_payload: 0.0,
        joint_friction: 0.0,
        armature_spread: 0.0,
        pid_gain_spread: 0.0,
    };

    /// A real prototype's sensors and plant: optical motion capture, the Gen3's encoders, one step of
    /// communication latency, rare small bumps, a few per cent of model error.
    pub const MILD: Self = Self {
        encoder_angle_noise: 2e-4,
        encoder_velocity_noise: 5e-3,
        hand_position_noise: 1e-3,
        hand_velocity_noise: 0.01,
        mocap_latency_steps: 1,
        mocap_dropout: 0.01,
        action_latency_steps: 1,
        control_delay_substeps: 1,
        tube_impulse_rate: 0.1,
        tube_impulse_force: 5.0,
        tube_impulse_duration: 0.1,
        hand_jerk_rate: 0.05,
        hand_jerk_amplitude: 0.05,
        hand_jerk_duration: 0.3,
        tube_mass_spread: 0.05,
        tube_length_spread: 0.0,
        gripper_payload: 0.1,
        joint_friction: 0.3,
        armature_spread: 0.1,
        pid_gain_spread: 0.05,
    };

    /// A stress test: a poor tracker, several steps of latency, frequent strong pushes and jerks,
    /// large model error.
    pub const HARSH: Self = Self {
        encoder_angle_noise: 2e-3,
        encoder_velocity_noise: 0.05,
        hand_position_noise: 5e-3,
        hand_velocity_noise: 0.05,
        mocap_latency_steps: 3,
        mocap_dropout: 0.1,
        action_latency_steps: 2,
        control_delay_substeps: 3,
        tube_impulse_rate: 0.2,
        tube_impulse_force: 20.0,
        tube_impulse_duration: 0.2,
        hand_jerk_rate: 0.2,
        hand_jerk_amplitude: 0.15,
        hand_jerk_duration: 0.2,
        tube_mass_spread: 0.2,
        tube_length_spread: 0.0,
        gripper_payload: 0.5,
        joint_friction: 1.5,
        armature_spread: 0.3,
        pid_gain_spread: 0.2,
    };

    /// The preset called `name`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the allowed presets.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(Self::NONE),
            "mild" => Ok(Self::MILD),
            "harsh" => Ok(Self::HARSH),
            _ => Err(Error::InvalidOption {
                name: "perturbation".into(),
                value: format!("{name:?}"),
                allowed: Self::PRESETS.into(),
            }),
        }
    }

    /// Whether any perturbation is switched on (else nothing is drawn or changed).
    pub fn is_active(&self) -> bool {
        *self != Self::NONE
    }

    /// Whether observations are perturbed (noise, latency or dropouts).
    pub fn perturbs_sensing(&self) -> bool {
        self.encoder_angle_noise > 0.0
            || self.encoder_velocity_noise > 0.0
            || self.hand_position_noise > 0.0
            || self.hand_velocity_noise > 0.0
            || self.mocap_latency_steps > 0
            || self.mocap_dropout > 0.0
    }

    /// Whether the plant differs from the nominal model.
    pub fn has_mismatch(&self) -> bool {
        self.tube_mass_spread > 0.0
            || self.tube_length_spread > 0.0
            || self.gripper_payload > 0.0
            || self.joint_friction > 0.0
            || self.armature_spread > 0.0
            || self.pid_gain_spread > 0.0
    }

    /// Checks every field, naming the first invalid one (`perturbation.<field>`) and its range.
    ///
    /// # Errors
    /// [`Error::InvalidOption`].
    pub fn validate(&self) -> Result<()> {
        let reals: [(&str, f64, f64, &str); 17] = [
            ("encoder_angle_noise", self.encoder_angle_noise, 0.05, "rad"),
            (
                "encoder_velocity_noise",
                self.encoder_velocity_noise,
                1.0,
                "rad/s",
            ),
            ("hand_position_noise", self.hand_position_noise, 0.05, "m"),
            ("hand_velocity_noise", self.hand_velocity_noise, 1.0, "m/s"),
            ("mocap_dropout", self.mocap_dropout, 0.9, "(a probability)"),
            ("tube_impulse_rate", self.tube_impulse_rate, 10.0, "1/s"),
            ("tube_impulse_force", self.tube_impulse_force, 200.0, "N"),
            (
                "tube_impulse_duration",
                self.tube_impulse_duration,
                2.0,
                "s",
            ),
            ("hand_jerk_rate", self.hand_jerk_rate, 10.0, "1/s"),
            ("hand_jerk_amplitude", self.hand_jerk_amplitude, 0.5, "rad"),
            ("hand_jerk_duration", self.hand_jerk_duration, 2.0, "s"),
            (
                "tube_mass_spread",
                self.tube_mass_spread,
                0.5,
                "(a fraction)",
            ),
            (
                "tube_length_spread",
                self.tube_length_spread,
                MAX_TUBE_LENGTH_SPREAD,
                "(a fraction)",
            ),
            ("gripper_payload", self.gripper_payload, 5.0, "kg"),
            ("joint_friction", self.joint_friction, 5.0, "N·m"),
            ("armature_spread", self.armature_spread, 0.5, "(a fraction)"),
            ("pid_gain_spread", self.pid_gain_spread, 0.5, "(a fraction)"),
        ];
        for (name, value, max, unit) in reals {
            if !(value.is_finite() && (0.0..=max).contains(&value)) {
                return Err(invalid(
                    name,
                    value.to_string(),
                    format!("[0, {max}] {unit}"),
                ));
            }
        }
        let counts = [
            (
                "mocap_latency_steps",
                self.mocap_latency_steps,
                MAX_LATENCY_STEPS,
            ),
            (
                "action_latency_steps",
                self.action_latency_steps,
                MAX_LATENCY_STEPS,
            ),
            (
                "control_delay_substeps",
                self.control_delay_substeps,
                MAX_CONTROL_DELAY,
            ),
        ];
        for (name, value, max) in counts {
            if value > max {
                return Err(invalid(
                    name,
                    value.to_string(),
                    format!("an integer in 0..={max}"),
                ));
            }
        }
        // A pulse needs a duration, or its rate would switch on nothing.
        for (name, rate, duration) in [
            (
                "tube_impulse_duration",
                self.tube_impulse_rate,
                self.tube_impulse_duration,
            ),
            (
                "hand_jerk_duration",
                self.hand_jerk_rate,
                self.hand_jerk_duration,
            ),
        ] {
            if rate > 0.0 && duration <= 0.0 {
                return Err(invalid(
                    name,
                    duration.to_string(),
                    "> 0 s when its rate is > 0".into(),
                ));
            }
        }
        Ok(())
    }
}

fn invalid(field: &str, value: String, allowed: String) -> Error {
    Error::InvalidOption {
        name: format!("perturbation.{field}"),
        value,
        allowed,
    }
}

/// Expands a preset in a configuration override: `"perturbation": "mild"` or
/// `"perturbation": {"preset": "mild", <fields>}` becomes the preset's fields with the given ones
/// over them (a field object without `"preset"` sits over `"none"`).
///
/// # Errors
/// [`Error::InvalidOption`] for an unknown preset, a non-string preset or a value that is neither a
/// preset name nor an object.
pub fn expand_preset(overrides: &mut serde_json::Value) -> Result<()> {
    let keyword = PresetKeyword {
        key: "perturbation",
        default_preset: "none",
        presets: Perturbation::PRESETS,
        preset: Perturbation::preset,
    };
    // Counts must be whole non-negative numbers, the rest numbers.
    keyword.expand(overrides, |_, default, v| {
        let whole = default.is_u64();
        if v.is_u64() || (!whole && v.is_number()) {
            Ok(())
        } else if whole {
            Err("an integer >= 0")
        } else {
            Err("a number")
        }
    })
}
