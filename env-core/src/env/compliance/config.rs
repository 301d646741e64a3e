//! The compliance option group ([`Compliance`]): the admittance law's parameters with their units,
//! the presets `"none"` and `"admittance"`, validation, and the expansion of the `compliance`
//! keyword (a preset name or a dict of fields) in a configuration override. docs/compliance.md gives
//! the reasons for the defaults.

use serde::{Deserialize, Serialize};

use crate::env::preset_keyword::PresetKeyword;
use crate::error::{Error, Result};
use crate::task::Stage;

/// Which gripper(s) yield.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ComplianceArms {
    /// The main (tracing) gripper only.
    Main,
    /// The secondary gripper only.
    Secondary,
    /// Both grippers.
    Both,
}

impl ComplianceArms {
    /// Whether arm `arm` (0 main, 1 secondary) yields.
    pub fn includes(self, arm: usize) -> bool {
        matches!(
            (self, arm),
            (Self::Both, _) | (Self::Main, 0) | (Self::Secondary, 1)
        )
    }
}

/// Admittance control of the grippers while they carry the tube: each yielding gripper's tool centre
/// point target moves by an offset `x` (world, m) that obeys `M ẍ + D ẋ + K x = F` where `F` is the
/// measured force of the tube on the gripper, low-passed, minus its slowly tracked static part (the
/// tube's weight share), minus a dead band. `enabled: false` (preset `"none"`, the default) leaves the
/// episode bit-identical to an environment without compliance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Compliance {
    /// Master switch (`false` in preset `"none"`, `true` in `"admittance"`).
    pub enabled: bool,
    /// Virtual mass `M` (kg).
    pub virtual_mass: f64,
    /// Virtual damping `D` (N·s/m).
    pub damping: f64,
    /// Virtual stiffness `K` toward the position-controlled target (N/m).
    pub stiffness: f64,
    /// Force dead band (N): deviations smaller than this are ignored, larger ones reduced by it.
    pub dead_band: f64,
    /// Time constant of the measured force's low-pass filter (s; 0: unfiltered).
    pub force_filter_time: f64,
    /// Time constant of the static-bias tracker (s): force changes slower than this are the load's
    /// own (weight share, the worker's slow moves) and are not yielded to.
    pub bias_time: f64,
    /// Largest offset of the tool centre point from its target (m).
    pub max_offset: f64,
    /// Tracing guard of the main gripper (m; 0: none): its offset bound shrinks linearly from
    /// `max_offset` to zero as its y–z tracing error grows from 0 to this, so that yielding never
    /// carries it out of `tracing_tolerance`.
    pub tracing_guard: f64,
    /// Which gripper(s) yield.
    pub arms: ComplianceArms,
    /// Along which world axes `[x, y, z]` they yield (the force's other components are ignored). The
    /// tracing error is measured in y–z, so yielding along x alone never costs tracing accuracy.
    pub axes: [bool; 3],
    /// First and last stage number (within 3..=6, the carrying stages) in which they yield.
    pub stages: [usize; 2],
}

impl Default for Compliance {
    fn default() -> Self {
        Self::NONE
    }
}

/// The first and last carrying stage (numbers).
const CARRYING: [usize; 2] = [Stage::Stand as usize + 1, Stage::Carry as usize + 1];

impl Compliance {
    /// Preset names.
    pub const PRESETS: &'static str = "\"none\", \"admittance\"";

    /// The documented admittance parameters (docs/compliance.md), switched on.
    pub const ADMITTANCE: Self = Self {
        enabled: true,
        virtual_mass: 1.0,
        damping: 60.0,
        stiffness: 400.0,
        dead_band: 1.0,
        force_filter_time: 0.005,
        bias_time: 0.2,
        max_offset: 0.02,
        tracing_guard: 0.04,
        arms: ComplianceArms::Main,
        axes: [true; 3],
        stages: CARRYING,
    };

    /// No compliance (the default): the position-controlled tracer. The parameters are those of
    /// [`Compliance::ADMITTANCE`], so that `{"preset": "none", "enabled": true}` is that preset.
    pub const NONE: Self = Self {
        enabled: false,
        ..Self::ADMITTANCE
    };

    /// The preset called `name`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] naming the allowed presets.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(Self::NONE),
            "admittance" => Ok(Self::ADMITTANCE),
            _ => Err(Error::InvalidOption {
                name: "compliance".into(),
                value: format!("{name:?}"),
                allowed: Self::PRESETS.into(),
            }),
        }
    }

    /// Whether the compliance is switched on (else nothing is computed or stored).
    pub fn is_active(&self) -> bool {
        self.enabled
    }

    /// Whether the grippers yield in stage `stage`.
    pub fn in_stage(&self, stage: Stage) -> bool {
        (self.stages[0]..=self.stages[1]).contains(&stage.number())
    }

    /// Checks every field, naming the first invalid one (`compliance.<field>`) and its range.
    ///
    /// # Errors
    /// [`Error::InvalidOption`].
    pub fn validate(&self) -> Result<()> {
        // (name, value, lower bound, lower bound included, upper bound, unit)
        let reals: [(&str, f64, f64, bool, f64, &str); 8] = [
            ("virtual_mass", self.virtual_mass, 0.0, false, 100.0, "kg"),
            ("damping", self.damping, 0.0, true, 1e4, "N·s/m"),
            ("stiffness", self.stiffness, 0.0, false, 1e5, "N/m"),
            ("dead_band", self.dead_band, 0.0, true, 100.0, "N"),
            (
                "force_filter_time",
                self.force_filter_time,
                0.0,
                true,
                1.0,
                "s",
            ),
            ("bias_time", self.bias_time, 0.0, false, 100.0, "s"),
            ("max_offset", self.max_offset, 0.0, false, 0.1, "m"),
            ("tracing_guard", self.tracing_guard, 0.0, true, 1.0, "m"),
        ];
        for (name, value, low, closed, high, unit) in reals {
            let above = if closed { value >= low } else { value > low };
            if !(value.is_finite() && above && value <= high) {
                let bracket = if closed { '[' } else { '(' };
                return Err(invalid(
                    name,
                    value.to_string(),
                    format!("{bracket}{low}, {high}] {unit}"),
                ));
            }
        }
        if self.axes == [false; 3] {
            return Err(invalid(
                "axes",
                format!("{:?}", self.axes),
                "[x, y, z] flags with at least one true".into(),
            ));
        }
        let [first, last] = self.stages;
        if !(CARRYING[0] <= first && first <= last && last <= CARRYING[1]) {
            return Err(invalid(
                "stages",
                format!("{:?}", self.stages),
                format!(
                    "[first, last] stage numbers with {} <= first <= last <= {}",
                    CARRYING[0], CARRYING[1]
                ),
            ));
        }
        Ok(())
    }
}

fn invalid(field: &str, value: String, allowed: String) -> Error {
    Error::InvalidOption {
        name: format!("compliance.{field}"),
        value,
        allowed,
    }
}

/// Whether `v` is an array of `len` values that each pass `kind`.
fn array_of(v: &serde_json::Value, len: usize, kind: fn(&serde_json::Value) -> bool) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() == len && a.iter().all(kind))
}

/// Expands the `compliance` keyword of a configuration override: `"compliance": "admittance"` or
/// `"compliance": {"preset": "none", <fields>}` becomes the preset's fields with the given ones over
/// them. A field object without `"preset"` sits over `"admittance"` (asking for its parameters asks
/// for the admittance).
///
/// # Errors
/// [`Error::InvalidOption`] for an unknown preset or field, a non-string preset, a field of the wrong
/// type, or a value that is neither a preset name nor an object.
pub fn expand_compliance(overrides: &mut serde_json::Value) -> Result<()> {
    let keyword = PresetKeyword {
        key: "compliance",
        default_preset: "admittance",
        presets: Compliance::PRESETS,
        preset: Compliance::preset,
    };
    keyword.expand(overrides, |k, default, v| match default {
        serde_json::Value::Bool(_) => v.is_boolean().then_some(()).ok_or("true or false"),
        serde_json::Value::Number(_) => v.is_number().then_some(()).ok_or("a number"),
        serde_json::Value::String(_) => v
            .as_str()
            .is_some_and(|s| ["main", "secondary", "both"].contains(&s))
            .then_some(())
            .ok_or("\"main\", \"secondary\" or \"both\""),
        _ if k == "axes" => array_of(v, 3, serde_json::Value::is_boolean)
            .then_some(())
            .ok_or("[x, y, z] flags (true or false)"),
        _ => array_of(v, 2, serde_json::Value::is_u64)
            .then_some(())
            .ok_or("[first, last] stage numbers (integers)"),
    })
}
