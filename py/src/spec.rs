//! `srl_gym._core.EnvSpec`: what `Env` and `BatchEnv` share about one configuration — the sizes, the
//! observation layout and its docs, the complete configuration — and building that configuration
//! from a task name and JSON overrides.
//!
//! Both classes extend `EnvSpec`, so `obs_size`, `action_size`, `observation_layout`,
//! `observation_docs` and `config_json` are one set of getters for both.

use env_core::env::{EnvConfig, ObservationLayout, ACTION_SIZE};
use env_core::task::TaskVariant;
use env_core::Error;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::constants::TASK_VARIANTS;
use crate::errors::IntoPyResult;

/// The task variant named `name`.
///
/// # Errors
/// `InvalidOptionError` naming `task`, the value and the allowed names.
pub fn task_variant(py: Python<'_>, name: &str) -> PyResult<TaskVariant> {
    TaskVariant::parse(name)
        .ok_or_else(|| Error::InvalidOption {
            name: "task".into(),
            value: format!("{name:?}"),
            allowed: TASK_VARIANTS.map(|t| format!("{:?}", t.name())).join(", "),
        })
        .py_err(py)
}

/// A validated configuration from a task name and a JSON object of overrides (`""` means none).
pub fn config_from(py: Python<'_>, task: &str, overrides_json: &str) -> PyResult<EnvConfig> {
    let variant = task_variant(py, task)?;
    let text = if overrides_json.trim().is_empty() {
        "{}"
    } else {
        overrides_json
    };
    EnvConfig::from_overrides(variant, text).py_err(py)
}

/// The sizes, observation layout and configuration shared by `Env` and `BatchEnv` (their base class;
/// not constructible from Python).
#[pyclass(module = "srl_gym._core", name = "EnvSpec", subclass, frozen)]
pub struct EnvSpec {
    layout: ObservationLayout,
    config_json: String,
}

impl EnvSpec {
    /// The spec of an environment built from `config`.
    pub fn new(layout: ObservationLayout, config: &EnvConfig) -> Self {
        Self {
            layout,
            config_json: config.to_json(),
        }
    }
}

#[pymethods]
impl EnvSpec {
    /// Length of the observation vector.
    #[getter]
    fn obs_size(&self) -> usize {
        self.layout.size
    }

    /// Number of action channels (16: per arm 7 joints and 1 gripper).
    #[getter]
    fn action_size(&self) -> usize {
        ACTION_SIZE
    }

    /// `{field name: (start, stop)}`: slices of the observation vector.
    #[getter]
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for f in &self.layout.fields {
            d.set_item(&f.name, (f.start, f.start + f.len))?;
        }
        Ok(d)
    }

    /// `{field name: description with units}`.
    #[getter]
    fn observation_docs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for f in &self.layout.fields {
            d.set_item(&f.name, f.doc)?;
        }
        Ok(d)
    }

    /// The complete configuration as JSON (every field, defaults included).
    #[getter]
    fn config_json(&self) -> &str {
        &self.config_json
    }
}
