//! `srl_gym._core.Env`: one SRL environment (binds `env_core::env::Env`).
//!
//! Every method: extract and check the arguments → run env-core with the GIL released
//! ([`Shared`]) → convert. The Gymnasium wrapper (`srl_gym.envs`) builds on this class; use that
//! unless you need the raw core. Sizes, layout and configuration come from the base class
//! [`EnvSpec`].

use env_core::env::{ResetOptions, SimState, ACTION_SIZE};
use numpy::{AllowTypeChange, PyArray1, PyArray3, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::errors::{self, IntoPyResult};
use crate::info::info_dict;
use crate::render::{CameraSpec, Frames};
use crate::shared::Shared;
use crate::spec::{config_from, EnvSpec};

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
    d.set_item("warnings", m.warnings)?;
    d.set_item("min_human_distance", m.min_human_distance)?;
    d.set_item("stage_start_time", m.stage_start_time.to_vec())?;
    d.set_item("is_success", state.status.success)?;
    d.set_item("failure", state.status.failure.map(|f| f.as_str()))?;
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
#[pyclass(module = "srl_gym._core", name = "Env", extends = EnvSpec, frozen)]
pub struct Env {
    inner: Shared<Inner>,
    obs_size: usize,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (task, overrides_json = "{}"))]
    fn new(py: Python<'_>, task: &str, overrides_json: &str) -> PyResult<PyClassInitializer<Self>> {
        let config = config_from(py, task, overrides_json)?;
        let spec_config = config.clone();
        let env =
            errors::detach_guarded(py, move || env_core::env::Env::new(config))?.py_err(py)?;
        let spec = EnvSpec::new(env.layout().clone(), &spec_config);
        let obs_size = env.layout().size;
        let inner = Shared::new(Inner {
            env,
            frames: Frames::default(),
        });
        Ok(PyClassInitializer::from(spec).add_subclass(Self { inner, obs_size }))
    }

    /// Starts an episode from `seed` (and at `stage`, 1..8, if given); returns the observation.
    #[pyo3(signature = (seed, stage = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        stage: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self.inner.try_run(py, move |s| {
            s.env.reset(seed, reset_options(stage)).map(<[f32]>::to_vec)
        })?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// The info of the last `reset` or `step` (`None` before the first reset): the same keys at
    /// reset as at every step (`srl_gym._core.INFO_FIELDS`).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let info = self.inner.run(py, |s| s.env.info().cloned())?;
        info.map(|i| info_dict(py, &i)).transpose()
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
        let (result, obs) = self.inner.try_run(py, move |s| {
            s.env
                .step(&action)
                .map(|r| (r, s.env.observation().to_vec()))
        })?;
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
        let obs = self.inner.run(py, |s| s.env.observation().to_vec())?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// Whether the episode has ended (or was never started): `step` would raise.
    #[getter]
    fn done(&self, py: Python<'_>) -> PyResult<bool> {
        self.inner.run(py, |s| s.env.is_done())
    }

    /// The episode's running measures (`None` before the first reset).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let state = self.inner.run(py, |s| s.env.state().cloned())?;
        state.map(|st| metrics_dict(py, &st)).transpose()
    }

    /// The whole simulation state as JSON.
    fn get_state(&self, py: Python<'_>) -> PyResult<String> {
        self.inner.try_run(py, |s| s.env.get_state())
    }

    /// Restores a state from `get_state` (the episode continues bit-identically).
    fn set_state(&self, py: Python<'_>, state: &str) -> PyResult<()> {
        self.inner.try_run(py, |s| s.env.set_state(state))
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
            .inner
            .try_run(py, move |s| s.frames.render(&s.env, &spec))?;
        crate::render::frame_array(py, rgb, width, height)
    }

    fn __repr__(&self) -> String {
        format!("<srl_gym._core.Env obs_size={}>", self.obs_size)
    }
}
