//! Environment configuration: every constructor argument, with defaults, validation and a list of
//! allowed values for error messages.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::NQ;
use crate::scene::grasp::GraspModel;
use crate::scene::tube::TubeModel;
use crate::task::TaskVariant;

use super::compliance::{expand_compliance, Compliance};
use super::perturbation::{expand_preset, Perturbation};

/// How the 16 action channels drive the arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlMode {
    /// Channel × torque limit is the joint torque (the original study's interface).
    Torque,
    /// Channel × `max_joint_delta` changes the joint target each step; the cascade PID tracks it.
    JointDelta,
    /// Channel maps affinely onto the joint range (continuous joints: ±π) as an absolute target.
    JointPosition,
    /// Task space: per arm a TCP displacement (translation, rotation vector; world axes) ×
    /// `max_ee_delta` and an elbow swivel × `max_ee_swivel` per step, turned into joint targets by
    /// differential IK at physics rate; the cascade PID tracks them.
    EeDelta,
}

impl ControlMode {
    /// Allowed names.
    pub const NAMES: &'static str = "\"torque\", \"joint_delta\", \"joint_position\", \"ee_delta\"";

    /// Parses a control mode name.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "torque" => Ok(Self::Torque),
            "joint_delta" => Ok(Self::JointDelta),
            "joint_position" => Ok(Self::JointPosition),
            "ee_delta" => Ok(Self::EeDelta),
            _ => Err(Error::InvalidOption {
                name: "control_mode".into(),
                value: format!("{s:?}"),
                allowed: Self::NAMES.into(),
            }),
        }
    }
    /// The mode's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Torque => "torque",
            Self::JointDelta => "joint_delta",
            Self::JointPosition => "joint_position",
            Self::EeDelta => "ee_delta",
        }
    }
}

/// Per-episode randomisation ranges (all drawn from the environment's seeded RNG at reset).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Randomization {
    /// Master switch; `false` gives the nominal episode every time.
    pub enabled: bool,
    /// Stage durations are scaled by a factor drawn from `[1 − d, 1 + d]`.
    pub duration_spread: f64,
    /// Squat depth (lift channel, m below standing) drawn from `[min, max]`.
    pub squat_depth: [f64; 2],
    /// Tube start offset along x and y (± m) around the nominal position beside the right hand.
    pub tube_offset: [f64; 2],
    /// Perturbation of the avatar's arm key poses (± rad per channel): varies the hand paths.
    pub hand_path_spread: f64,
    /// Tremor amplitude at the shoulders/elbows (rad), drawn from `[0, max]`.
    pub tremor: f64,
}

impl Default for Randomization {
    fn default() -> Self {
        Self {
            enabled: true,
            duration_spread: 0.2,
            squat_depth: [0.64, 0.70],
            tube_offset: [0.03, 0.02],
            hand_path_spread: 0.08,
            tremor: 0.004,
        }
    }
}

/// Reward weights (every term is reported in `info["reward_terms"]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights {
    /// Per metre of progress toward the active arm's sub-goal (potential difference).
    pub progress: f64,
    /// Per metre of y–z tracing error in stages 3–6 (per step).
    pub tracking: f64,
    /// Per radian of tube tilt (per step, while the tube is lifted).
    pub tilt: f64,
    /// Per unit of normalised effort `mean((τ/τ_max)²)` (per step).
    pub effort: f64,
    /// Per robot–human contact step.
    pub contact: f64,
    /// Once per completed stage.
    pub stage: f64,
    /// Once on success.
    pub success: f64,
    /// Once when the tube is lost: dropped, a grasp lost, or the hand no longer traced.
    pub drop: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            progress: 10.0,
            tracking: 5.0,
            tilt: 0.5,
            effort: 0.01,
            contact: 1.0,
            stage: 5.0,
            success: 50.0,
            drop: 20.0,
        }
    }
}

/// The environment's complete configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvConfig {
    /// Which stages the episode covers.
    pub task: TaskVariant,
    /// How actions drive the arms.
    pub control_mode: ControlMode,
    /// Physics steps per environment step.
    pub frame_skip: usize,
    /// Physics time step (s).
    pub dt: f64,
    /// Episode step limit (truncation).
    pub max_episode_steps: usize,
    /// Maximum joint-target change per step in `joint_delta` mode (rad).
    pub max_joint_delta: f64,
    /// Add gravity (and base-acceleration) feed-forward from RNEA to the cascade PID torque.
    pub gravity_feedforward: bool,
    /// Torque limits (N·m); defaults from the model (39 / 9).
    pub torque_limit: [f64; NQ],
    /// Joint armature (kg·m²), a documented addition to the rigid-body model (rotor inertia).
    pub armature: [f64; NQ],
    /// Viscous joint damping (N·m·s/rad).
    pub joint_damping: [f64; NQ],
    /// Gripper servo time constant (s).
    pub gripper_time_constant: f64,
    /// End the episode on robot–human contact.
    pub terminate_on_contact: bool,
    /// Distance below which robot and human are in contact (m).
    pub contact_margin: f64,
    /// Largest y–z distance between the main gripper and the carrying hand in stages 3–6 before the
    /// episode fails with `tracing_lost` (m).
    pub tracing_tolerance: f64,
    /// Randomisation ranges.
    pub randomization: Randomization,
    /// Reward weights.
    pub reward: RewardWeights,
    /// The tube.
    pub tube: TubeModel,
    /// Grasp parameters.
    pub grasp: GraspModel,
    /// Largest TCP displacement per step in `ee_delta` mode, `[translation (m), rotation (rad)]`,
    /// per channel (each of the 3 + 3 channels × its maximum).
    #[serde(default = "default_max_ee_delta")]
    pub max_ee_delta: [f64; 2],
    /// Largest elbow swivel per step in `ee_delta` mode (rad; channel 6 × this).
    #[serde(default = "default_max_ee_swivel")]
    pub max_ee_swivel: f64,
    /// Sensor noise, delays, disturbances and model mismatch (docs/perturbations.md); none by default.
    #[serde(default)]
    pub perturbation: Perturbation,
    /// Admittance control of the carrying grippers (docs/compliance.md); off by default.
    #[serde(default)]
    pub compliance: Compliance,
}

/// Default of [`EnvConfig::max_ee_delta`] (measured on the expert,
/// docs/action.md#ee_delta-task-space-control).
pub const DEFAULT_MAX_EE_DELTA: [f64; 2] = [0.02, 0.06];
/// Default of [`EnvConfig::max_ee_swivel`] (rad per step).
pub const DEFAULT_MAX_EE_SWIVEL: f64 = 0.04;

fn default_max_ee_delta() -> [f64; 2] {
    DEFAULT_MAX_EE_DELTA
}

fn default_max_ee_swivel() -> f64 {
    DEFAULT_MAX_EE_SWIVEL
}

impl EnvConfig {
    /// Defaults for a task variant.
    pub fn for_task(task: TaskVariant) -> Self {
        Self {
            task,
            control_mode: ControlMode::JointDelta,
            frame_skip: 10,
            dt: 0.002,
            max_episode_steps: task.default_max_episode_steps(),
            max_joint_delta: 0.05,
            gravity_feedforward: true,
            torque_limit: [39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0],
            armature: [0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0.1],
            joint_damping: [0.5; NQ],
            gripper_time_constant: 0.1,
            terminate_on_contact: true,
            contact_margin: 0.0,
            tracing_tolerance: 0.05,
            randomization: Randomization::default(),
            reward: RewardWeights::default(),
            tube: TubeModel::default(),
            grasp: GraspModel::default(),
            max_ee_delta: DEFAULT_MAX_EE_DELTA,
            max_ee_swivel: DEFAULT_MAX_EE_SWIVEL,
            perturbation: Perturbation::NONE,
            compliance: Compliance::NONE,
        }
    }

    /// Checks every field, naming the first invalid one and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: String, allowed: &str| {
            Err(Error::InvalidOption {
                name: name.into(),
                value,
                allowed: allowed.into(),
            })
        };
        if self.frame_skip == 0 || self.frame_skip > 1000 {
            return bad(
                "frame_skip",
                self.frame_skip.to_string(),
                "an integer in 1..=1000",
            );
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.01) {
            return bad("dt", self.dt.to_string(), "a time step in (0, 0.01] s");
        }
        if self.max_episode_steps == 0 {
            return bad("max_episode_steps", "0".into(), "an integer >= 1");
        }
        if !(self.max_joint_delta.is_finite()
            && self.max_joint_delta > 0.0
            && self.max_joint_delta <= 0.5)
        {
            return bad(
                "max_joint_delta",
                self.max_joint_delta.to_string(),
                "(0, 0.5] rad",
            );
        }
        if !self
            .max_ee_delta
            .iter()
            .zip([1.0, 1.0])
            .all(|(x, max)| x.is_finite() && *x > 0.0 && *x <= max)
        {
            return bad(
                "max_ee_delta",
                format!("{:?}", self.max_ee_delta),
                "(translation_m, rotation_rad), each finite, in (0, 1]",
            );
        }
        if !(self.max_ee_swivel.is_finite()
            && self.max_ee_swivel > 0.0
            && self.max_ee_swivel <= 1.0)
        {
            return bad(
                "max_ee_swivel",
                self.max_ee_swivel.to_string(),
                "(0, 1] rad",
            );
        }
        for (name, v) in [
            ("torque_limit", &self.torque_limit),
            ("armature", &self.armature),
            ("joint_damping", &self.joint_damping),
        ] {
            if v.iter().any(|x| !x.is_finite() || *x < 0.0)
                || (name == "torque_limit" && v.iter().any(|x| *x <= 0.0))
            {
                return bad(
                    name,
                    format!("{v:?}"),
                    "7 finite values >= 0 (torque limits > 0)",
                );
            }
        }
        if !(self.gripper_time_constant.is_finite() && self.gripper_time_constant > 0.0) {
            return bad(
                "gripper_time_constant",
                self.gripper_time_constant.to_string(),
                "> 0 s",
            );
        }
        if !(self.tracing_tolerance.is_finite() && self.tracing_tolerance > 0.0) {
            return bad(
                "tracing_tolerance",
                self.tracing_tolerance.to_string(),
                "> 0 m",
            );
        }
        if !(self.contact_margin.is_finite() && self.contact_margin >= 0.0) {
            return bad("contact_margin", self.contact_margin.to_string(), ">= 0 m");
        }
        let r = &self.randomization;
        if !(0.0..=0.5).contains(&r.duration_spread) {
            return bad(
                "randomization.duration_spread",
                r.duration_spread.to_string(),
                "[0, 0.5]",
            );
        }
        if !(r.squat_depth[0] <= r.squat_depth[1]
            && r.squat_depth[0] >= 0.55
            && r.squat_depth[1] <= 0.72)
        {
            return bad(
                "randomization.squat_depth",
                format!("{:?}", r.squat_depth),
                "[min, max] within [0.55, 0.72] m",
            );
        }
        if !(r.tube_offset.iter().all(|v| (0.0..=0.05).contains(v))) {
            return bad(
                "randomization.tube_offset",
                format!("{:?}", r.tube_offset),
                "two values in [0, 0.05] m",
            );
        }
        if !(0.0..=0.2).contains(&r.hand_path_spread) {
            return bad(
                "randomization.hand_path_spread",
                r.hand_path_spread.to_string(),
                "[0, 0.2] rad",
            );
        }
        if !(0.0..=0.02).contains(&r.tremor) {
            return bad(
                "randomization.tremor",
                r.tremor.to_string(),
                "[0, 0.02] rad",
            );
        }
        self.tube.validate().map_err(|e| Error::InvalidOption {
            name: "tube".into(),
            value: e,
            allowed: "positive sizes and mass".into(),
        })?;
        self.perturbation.validate()?;
        self.compliance.validate()?;
        Ok(())
    }
}

fn merge(path: &str, base: &mut serde_json::Value, over: &serde_json::Value) -> Result<()> {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                let name = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match b.get_mut(k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(&name, slot, v)?,
                    Some(slot) => *slot = v.clone(),
                    None => {
                        let mut allowed: Vec<&str> = b.keys().map(|s| s.as_str()).collect();
                        allowed.sort_unstable();
                        return Err(Error::InvalidOption {
                            name: name.clone(),
                            value: "(unknown option)".into(),
                            allowed: allowed.join(", "),
                        });
                    }
                }
            }
            Ok(())
        }
        (slot, v) => {
            *slot = v.clone();
            Ok(())
        }
    }
}

impl EnvConfig {
    /// The defaults of `task` with the fields of the JSON object `overrides` replaced (nested objects
    /// merge field by field), validated. Unknown fields are an error listing the allowed ones.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the field for unknown fields, wrongly typed values or values that
    /// fail [`EnvConfig::validate`].
    pub fn from_overrides(task: TaskVariant, overrides: &str) -> Result<Self> {
        let mut over: serde_json::Value =
            serde_json::from_str(overrides).map_err(|e| Error::InvalidOption {
                name: "overrides".into(),
                value: e.to_string(),
                allowed: "a JSON object".into(),
            })?;
        expand_preset(&mut over)?;
        expand_compliance(&mut over)?;
        let mut base = serde_json::to_value(Self::for_task(task)).expect("config serialises");
        merge("", &mut base, &over)?;
        let config: Self = serde_json::from_value(base).map_err(|e| Error::InvalidOption {
            name: "config".into(),
            value: e.to_string(),
            allowed: "values of the documented types (see EnvConfig)".into(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// The configuration as JSON (all fields, for documentation and `env.unwrapped.config`).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("config serialises")
    }
}
