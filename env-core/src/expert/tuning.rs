//! The expert's numeric settings by name, so that bindings (and configuration files) can set them
//! without knowing the struct: `ExpertPolicy(env, options={"null_space_step": 0.005})`.
//!
//! A typical use is a *labelling* expert for imitation that differs from the study's defaults, e.g.
//! one that also steers the tracing arm's redundancy away from the singular zero angles
//! (`null_space_step`), which the default expert does not need on its own trajectories but a learner
//! that drifted there does.

use crate::error::{Error, Result};

use super::policy::ExpertOptions;

/// A settable field: its name, allowed range (inclusive) and where it lives.
struct Tunable {
    name: &'static str,
    low: f64,
    high: f64,
    field: fn(&mut ExpertOptions) -> &mut f64,
}

/// A table row (keeps the table one line per field).
const fn tunable(
    name: &'static str,
    low: f64,
    high: f64,
    field: fn(&mut ExpertOptions) -> &mut f64,
) -> Tunable {
    Tunable {
        name,
        low,
        high,
        field,
    }
}

/// The settable fields, one row each (the only list of them).
const TUNABLE: [Tunable; 9] = [
    tunable("velocity_scale", 0.01, 1.0, |o| &mut o.velocity_scale),
    tunable("max_acceleration", 0.01, 100.0, |o| &mut o.max_acceleration),
    tunable("pregrasp_height", 0.0, 0.5, |o| &mut o.pregrasp_height),
    tunable("descend_time", 0.05, 10.0, |o| &mut o.descend_time),
    tunable("lookahead", 0.0, 0.5, |o| &mut o.lookahead),
    tunable("replan_threshold", 0.0, 10.0, |o| &mut o.replan_threshold),
    tunable("max_joint_jump", 0.001, 1.0, |o| &mut o.max_joint_jump),
    tunable("null_space_step", 0.0, 0.1, |o| &mut o.null_space_step),
    tunable("orientation_catch_up", 0.0, 0.5, |o| {
        &mut o.orientation_catch_up
    }),
];

impl ExpertOptions {
    /// The names [`ExpertOptions::set`] accepts, with their ranges, for error messages and docs.
    pub fn tunable_names() -> String {
        TUNABLE
            .iter()
            .map(|t| format!("{} in [{}, {}]", t.name, t.low, t.high))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Sets the numeric field `name` to `value`. Unknown names and values outside the field's range
    /// (or not finite) are an [`Error::InvalidOption`] naming the allowed ones; on error nothing
    /// changes.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        let Some(t) = TUNABLE.iter().find(|t| t.name == name) else {
            return Err(Error::InvalidOption {
                name: "expert option".into(),
                value: name.into(),
                allowed: Self::tunable_names(),
            });
        };
        if !(value.is_finite() && (t.low..=t.high).contains(&value)) {
            return Err(Error::InvalidOption {
                name: name.into(),
                value: value.to_string(),
                allowed: format!("a number in [{}, {}]", t.low, t.high),
            });
        }
        *(t.field)(self) = value;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field's value, in table order.
    fn values(o: &ExpertOptions) -> Vec<f64> {
        let mut o = o.clone();
        TUNABLE.iter().map(|t| *(t.field)(&mut o)).collect()
    }

    #[test]
    fn each_name_sets_its_own_field_and_no_other() {
        for (k, t) in TUNABLE.iter().enumerate() {
            let mut o = ExpertOptions::default();
            let v = 0.5 * (t.low + t.high);
            o.set(t.name, v).unwrap();
            let mut expected = values(&ExpertOptions::default());
            expected[k] = v;
            assert_eq!(values(&o), expected, "{}", t.name);
        }
        let mut o = ExpertOptions::default();
        o.set("orientation_catch_up", 0.01).unwrap();
        assert_eq!(o.orientation_catch_up, 0.01);
        o.set("velocity_scale", 0.3).unwrap();
        assert_eq!(o.velocity_scale, 0.3);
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
        assert_eq!(values(&o), values(&ExpertOptions::default()));
    }
}
