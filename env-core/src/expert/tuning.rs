//! The expert's numeric settings by name, so that bindings (and configuration files) can set them
//! without knowing the struct: `ExpertPolicy(env, options={"null_space_step": 0.005})`.
//!
//! A typical use is a *labelling* expert for imitation that differs from the study's defaults, e.g.
//! one that also steers the tracing arm's redundancy away from the singular zero angles
//! (`null_space_step`), which the default expert does not need on its own trajectories but a learner
//! that drifted there does.

use crate::error::{Error, Result};

use super::policy::ExpertOptions;

/// The settable fields: name and allowed range (inclusive).
const TUNABLE: [(&str, f64, f64); 9] = [
    ("velocity_scale", 0.01, 1.0),
    ("max_acceleration", 0.01, 100.0),
    ("pregrasp_height", 0.0, 0.5),
    ("descend_time", 0.05, 10.0),
    ("lookahead", 0.0, 0.5),
    ("replan_threshold", 0.0, 10.0),
    ("max_joint_jump", 0.001, 1.0),
    ("null_space_step", 0.0, 0.1),
    ("orientation_catch_up", 0.0, 0.5),
];

impl ExpertOptions {
    /// The names [`ExpertOptions::set`] accepts, with their ranges, for error messages and docs.
    pub fn tunable_names() -> String {
        TUNABLE
            .iter()
            .map(|(n, lo, hi)| format!("{n} in [{lo}, {hi}]"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Sets the numeric field `name` to `value`. Unknown names and values outside the field's range
    /// (or not finite) are an [`Error::InvalidOption`] naming the allowed ones; on error nothing
    /// changes.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        let Some(&(_, lo, hi)) = TUNABLE.iter().find(|(n, _, _)| *n == name) else {
            return Err(Error::InvalidOption {
                name: "expert option".into(),
                value: name.into(),
                allowed: Self::tunable_names(),
            });
        };
        if !(value.is_finite() && (lo..=hi).contains(&value)) {
            return Err(Error::InvalidOption {
                name: name.into(),
                value: value.to_string(),
                allowed: format!("a number in [{lo}, {hi}]"),
            });
        }
        let field = match name {
            "velocity_scale" => &mut self.velocity_scale,
            "max_acceleration" => &mut self.max_acceleration,
            "pregrasp_height" => &mut self.pregrasp_height,
            "descend_time" => &mut self.descend_time,
            "lookahead" => &mut self.lookahead,
            "replan_threshold" => &mut self.replan_threshold,
            "max_joint_jump" => &mut self.max_joint_jump,
            "null_space_step" => &mut self.null_space_step,
            _ => &mut self.orientation_catch_up,
        };
        *field = value;
        Ok(())
    }

    /// The numeric field `name` (as [`ExpertOptions::set`] names them).
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "velocity_scale" => self.velocity_scale,
            "max_acceleration" => self.max_acceleration,
            "pregrasp_height" => self.pregrasp_height,
            "descend_time" => self.descend_time,
            "lookahead" => self.lookahead,
            "replan_threshold" => self.replan_threshold,
            "max_joint_jump" => self.max_joint_jump,
            "null_space_step" => self.null_space_step,
            "orientation_catch_up" => self.orientation_catch_up,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_tunable_name_round_trips_through_set_and_get() {
        for (name, lo, hi) in TUNABLE {
            let mut o = ExpertOptions::default();
            let v = 0.5 * (lo + hi);
            o.set(name, v).unwrap();
            assert_eq!(o.get(name), Some(v), "{name}");
            // the other fields are untouched
            let d = ExpertOptions::default();
            for (other, _, _) in TUNABLE.iter().filter(|(n, _, _)| *n != name) {
                assert_eq!(o.get(other), d.get(other), "{name} changed {other}");
            }
        }
    }

    #[test]
    fn bad_names_and_values_are_rejected_without_change() {
        let mut o = ExpertOptions::default();
        let e = o.set("lookahed", 0.1).unwrap_err().to_string();
        assert!(e.contains("lookahead in"), "{e}");
        for bad in [f64::NAN, -0.1, 0.2] {
            let e = o.set("null_space_step", bad).unwrap_err().to_string();
            assert!(e.contains("null_space_step"), "{e}");
        }
        assert_eq!(o.get("null_space_step"), Some(0.0));
        assert_eq!(o.get("nope"), None);
    }
}
