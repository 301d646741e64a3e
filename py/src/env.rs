//! `srl_gym._core.Env`: one SRL environment (binds `env_core::env::Env`).
//!
//! Every method: extract and check the arguments → release the GIL → run env-core → convert. The
//! Gymnasium wrapper (`srl_gym.envs`) builds on this class; use that unless you need the raw core.

use std::sync::{Mutex, PoisonError};

use env_core::env::{EnvConfig, ObservationLayout, ResetOptions, SimState, StepInfo, ACTION_SIZE};
use env_core::task::TaskVariant;
use env_core::Error;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn, PyArrayMethods,
};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString, PyTuple};

use crate::errors;
use crate::render::{CameraSpec, Frames};

/// Builds a validated configuration from a task name and a JSON object of overrides.
pub fn config_from(py: Python<'_>, task: &str, overrides_json: &str) -> PyResult<EnvConfig> {
    let variant = TaskVariant::parse(task).ok_or_else(|| {
        errors::to_py(
            py,
            Error::InvalidOption {
                name: "task".into(),
                value: format!("{task:?}"),
                allowed: "\"assembly\", \"reach\", \"trace\", \"secure\"".into(),
            },
        )
    })?;
    let text = if overrides_json.trim().is_empty() {
        "{}"
    } else {
        overrides_json
    };
    EnvConfig::from_overrides(variant, text).map_err(|e| errors::to_py(py, e))
}

/// `{name: (start, stop)}` of the observation layout.
pub fn layout_dict<'py>(
    py: Python<'py>,
    layout: &ObservationLayout,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in &layout.fields {
        d.set_item(&f.name, (f.start, f.start + f.len))?;
    }
    Ok(d)
}

/// `{name: doc}` of the observation layout.
pub fn docs_dict<'py>(py: Python<'py>, layout: &ObservationLayout) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in &layout.fields {
        d.set_item(&f.name, f.doc)?;
    }
    Ok(d)
}

/// The step's info as the dict documented in `srl_gym.envs` (`tracking_error_yz`, `failure` and
/// `error` only when defined).
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "stage"), info.stage.number())?;
    d.set_item(intern!(py, "stage_name"), info.stage.name())?;
    d.set_item(intern!(py, "is_success"), info.is_success)?;
    d.set_item(intern!(py, "cost"), info.cost)?;
    d.set_item(intern!(py, "min_human_distance"), info.min_human_distance)?;
    // Only where defined (stages 3–6, main gripper holding): NaN would break `info` equality checks.
    if info.tracking_error_yz.is_finite() {
        d.set_item(intern!(py, "tracking_error_yz"), info.tracking_error_yz)?;
    }
    d.set_item(
        intern!(py, "grasp_forces"),
        numpy::ndarray::Array2::from_shape_fn((4, 3), |(h, k)| info.grasp_forces[h][k])
            .into_pyarray(py),
    )?;
    // The term names as interned keys, built once per process from `RewardTerms::NAMES`.
    static TERM_KEYS: PyOnceLock<[Py<PyString>; 8]> = PyOnceLock::new();
    let keys = TERM_KEYS.get_or_init(py, || {
        env_core::env::RewardTerms::NAMES.map(|n| PyString::intern(py, n).unbind())
    });
    let terms = PyDict::new(py);
    for (key, value) in keys.iter().zip(info.reward_terms.values()) {
        terms.set_item(key.bind(py), value)?;
    }
    d.set_item(intern!(py, "reward_terms"), terms)?;
    if let Some(f) = &info.failure {
        d.set_item(intern!(py, "failure"), f)?;
    }
    if let Some(e) = &info.error {
        d.set_item(intern!(py, "error"), e)?;
    }
    Ok(d)
}

/// The episode's running measures as a dict.
pub fn metrics_dict<'py>(py: Python<'py>, state: &SimState) -> PyResult<Bound<'py, PyDict>> {
    let m = &state.metrics;
    let d = PyDict::new(py);
    d.set_item("time", state.time)?;
    d.set_item("steps", state.steps)?;
    d.set_item("stage", state.stage.number())?;
    d.set_item("max_tracking_error_yz", m.max_tracking_error_yz)?;
    let rms = if m.tracking_samples > 0 {
        (m.tracking_sq_sum / m.tracking_samples as f64).sqrt()
    } else {
        f64::NAN
    };
    d.set_item("rms_tracking_error_yz", rms)?;
    d.set_item("tracking_samples", m.tracking_samples)?;
    d.set_item("contact_steps", m.contact_steps)?;
    d.set_item("min_human_distance", m.min_human_distance)?;
    d.set_item("stage_start_time", m.stage_start_time.to_vec())?;
    d.set_item("is_success", state.status.success)?;
    d.set_item("failure", state.status.failure.as_deref())?;
    d.set_item("error", state.status.error.clone())?;
    Ok(d)
}

/// The 16 action channels from any float array-like of shape `(16,)`.
///
/// # Errors
/// `InvalidInputError` (a `ValueError`) naming `action` and the expected shape; NaN/inf are left to
/// env-core, which rejects them before changing anything.
fn action_from(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<[f32; ACTION_SIZE]> {
    let array: PyArrayLikeDyn<'_, f32, AllowTypeChange> = value
        .extract()
        .map_err(|e| errors::conversion_error(py, "action", &[ACTION_SIZE], e))?;
    let view = array.as_array();
    if view.shape() != [ACTION_SIZE] {
        return Err(errors::shape_error(
            py,
            "action",
            &[ACTION_SIZE],
            view.shape(),
        ));
    }
    let mut out = [0.0; ACTION_SIZE];
    for (o, v) in out.iter_mut().zip(view.iter()) {
        *o = *v;
    }
    Ok(out)
}

/// The `stage` reset option.
pub fn reset_options(stage: Option<usize>) -> ResetOptions {
    ResetOptions { stage }
}

struct Inner {
    env: env_core::env::Env,
    frames: Frames,
}

/// One SRL environment: `Env(task, overrides_json)`.
///
/// `task` is `"assembly"`, `"reach"`, `"trace"` or `"secure"`; `overrides_json` a JSON object of
/// `EnvConfig` fields (nested objects merge; unknown fields raise `InvalidOptionError` listing the
/// allowed ones). Observations are float32, rewards and info values float64.
#[pyclass(module = "srl_gym._core", name = "Env", frozen)]
pub struct Env {
    inner: Mutex<Inner>,
    layout: ObservationLayout,
    config_json: String,
}

impl Env {
    fn run<T, F>(&self, py: Python<'_>, f: F) -> PyResult<T>
    where
        F: FnOnce(&mut Inner) -> T + Send,
        T: Send,
    {
        let inner = &self.inner;
        errors::detach_guarded(py, move || {
            let mut inner = inner.lock().unwrap_or_else(PoisonError::into_inner);
            f(&mut inner)
        })
    }
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (task, overrides_json = "{}"))]
    fn new(py: Python<'_>, task: &str, overrides_json: &str) -> PyResult<Self> {
        let config = config_from(py, task, overrides_json)?;
        let config_json = config.to_json();
        let env = errors::detach_guarded(py, move || env_core::env::Env::new(config))?
            .map_err(|e| errors::to_py(py, e))?;
        let layout = env.layout().clone();
        Ok(Self {
            inner: Mutex::new(Inner {
                env,
                frames: Frames::default(),
            }),
            layout,
            config_json,
        })
    }

    /// Starts an episode from `seed` (and at `stage`, 1..8, if given); returns the observation.
    #[pyo3(signature = (seed, stage = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        stage: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self
            .run(py, move |s| {
                s.env.reset(seed, reset_options(stage)).map(<[f32]>::to_vec)
            })?
            .map_err(|e| errors::to_py(py, e))?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// One environment step: `(obs, reward, terminated, truncated, info)`.
    ///
    /// A wrong shape or a NaN/inf raises `InvalidInputError` (a `ValueError`) and changes nothing;
    /// stepping before `reset` or after the episode ended raises `InvalidCallError`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let action = action_from(py, action)?;
        let (result, obs) = self
            .run(py, move |s| {
                s.env
                    .step(&action)
                    .map(|r| (r, s.env.observation().to_vec()))
            })?
            .map_err(|e| errors::to_py(py, e))?;
        let info = info_dict(py, &result.info)?;
        (
            PyArray1::from_vec(py, obs),
            result.reward,
            result.terminated,
            result.truncated,
            info,
        )
            .into_pyobject(py)
    }

    /// The current observation (a copy).
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self.run(py, |s| s.env.observation().to_vec())?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// Length of the observation vector.
    #[getter]
    fn obs_size(&self) -> usize {
        self.layout.size
    }

    /// Number of action channels (16).
    #[getter]
    fn action_size(&self) -> usize {
        ACTION_SIZE
    }

    /// `{field name: (start, stop)}`: slices of the observation vector.
    #[getter]
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        layout_dict(py, &self.layout)
    }

    /// `{field name: description with units}`.
    #[getter]
    fn observation_docs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        docs_dict(py, &self.layout)
    }

    /// The complete configuration as JSON (every field, defaults included).
    #[getter]
    fn config_json(&self) -> &str {
        &self.config_json
    }

    /// Whether the episode has ended (or was never started): `step` would raise.
    #[getter]
    fn done(&self, py: Python<'_>) -> PyResult<bool> {
        self.run(py, |s| s.env.is_done())
    }

    /// The episode's running measures (`None` before the first reset).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let state = self.run(py, |s| s.env.state().cloned())?;
        state.map(|st| metrics_dict(py, &st)).transpose()
    }

    /// The whole simulation state as JSON.
    fn get_state(&self, py: Python<'_>) -> PyResult<String> {
        self.run(py, |s| s.env.get_state())?
            .map_err(|e| errors::to_py(py, e))
    }

    /// Restores a state from `get_state` (the episode continues bit-identically).
    fn set_state(&self, py: Python<'_>, state: &str) -> PyResult<()> {
        self.run(py, |s| s.env.set_state(state))?
            .map_err(|e| errors::to_py(py, e))
    }

    /// An RGB frame `(height, width, 3)` uint8 from the software renderer.
    ///
    /// `camera`: `None` (the default third-person view) or a dict with any of `distance` (m),
    /// `azimuth`, `elevation`, `fovy` (degrees) and `target` (3 values, m).
    #[pyo3(signature = (width = 480, height = 480, camera = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        camera: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let spec = CameraSpec::from_py(py, camera, width, height)?;
        let rgb = self
            .run(py, move |s| s.frames.render(&s.env, &spec))?
            .map_err(|e| errors::to_py(py, e))?;
        crate::render::frame_array(py, rgb, width, height)
    }

    fn __repr__(&self) -> String {
        format!("<srl_gym._core.Env obs_size={}>", self.layout.size)
    }
}

/// `(N, obs)` float32 array from rows (helper for batch observation copies).
pub fn rows<'py>(
    py: Python<'py>,
    flat: Vec<f32>,
    n: usize,
    width: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    PyArray1::from_vec(py, flat).reshape([n, width])
}
