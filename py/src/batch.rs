//! `srl_gym._core.BatchEnv`: N environments stepped in parallel by the calling thread and a worker pool (binds
//! `env_core::env::batch::BatchEnv`).
//!
//! One Python call per batch step: `step(actions)` checks the `(N, 16)` actions, releases the GIL and
//! steps every env in parallel, writing into NumPy arrays allocated once at construction (returned,
//! not copied: the next `step` overwrites them). Autoreset is the caller's (`srl_gym.vector`), with
//! `reset_one` and the `active` mask of `step`. Sizes, layout and configuration come from the base
//! class [`EnvSpec`].

use std::borrow::Cow;

use env_core::env::batch::BatchEnv as CoreBatch;
use env_core::env::{StepInfo, ACTION_SIZE};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn, PyArrayMethods,
    PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::env::{metrics_dict, reset_options};
use crate::errors::{self, IntoPyResult, OrBusy};
use crate::info::{info_columns, info_dict};
use crate::render::{CameraSpec, Frames};
use crate::shared::Shared;
use crate::spec::{config_from, EnvSpec};

struct Inner {
    batch: CoreBatch,
    frames: Frames,
}

/// The preallocated outputs of `step` (and the current observations).
struct Buffers {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
}

/// N environments of one configuration: `BatchEnv(task, overrides_json, num_envs, threads)`.
///
/// Env `i` is reset with seed `seed + i`; its trajectory does not depend on `num_envs` or `threads`.
#[pyclass(module = "srl_gym._core", name = "BatchEnv", extends = EnvSpec, frozen)]
pub struct BatchEnv {
    inner: Shared<Inner>,
    buffers: Buffers,
    obs_size: usize,
    num_envs: usize,
    threads: usize,
}

impl BatchEnv {
    fn check_index(&self, i: usize) -> PyResult<()> {
        if i >= self.num_envs {
            return Err(PyIndexError::new_err(format!(
                "env index {i} out of range 0..{}",
                self.num_envs
            )));
        }
        Ok(())
    }

    /// Copies every env's observation into the obs buffer and returns a copy of it.
    fn sync_obs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let obs = self.buffers.obs.bind(py);
        {
            let mut rw = obs.try_readwrite().or_busy(py, "obs buffer")?;
            let out = rw.as_slice_mut().or_busy(py, "obs buffer")?;
            self.inner
                .try_run(py, move |s| s.batch.write_observations(out))?;
        }
        Ok(obs.to_owned_array().into_pyarray(py))
    }

    /// A copy of every env's last [`StepInfo`], or `InvalidCallError` before every env was reset.
    fn step_infos(&self, py: Python<'_>) -> PyResult<Vec<StepInfo>> {
        self.inner.try_run(py, |s| {
            s.batch
                .envs()
                .iter()
                .map(|env| env.info().cloned())
                .collect::<Option<Vec<StepInfo>>>()
                .ok_or_else(|| {
                    env_core::Error::InvalidCall("info requested before every env was reset".into())
                })
        })
    }

    /// Writes env `i`'s observation `obs` into its row of the obs buffer.
    fn write_obs_row(&self, py: Python<'_>, i: usize, obs: &[f32]) -> PyResult<()> {
        let buf = self.buffers.obs.bind(py);
        let mut rw = buf.try_readwrite().or_busy(py, "obs buffer")?;
        let all = rw.as_slice_mut().or_busy(py, "obs buffer")?;
        all[i * self.obs_size..(i + 1) * self.obs_size].copy_from_slice(obs);
        Ok(())
    }
}

#[pymethods]
impl BatchEnv {
    #[new]
    #[pyo3(signature = (task, overrides_json = "{}", num_envs = 1, threads = 1))]
    fn new(
        py: Python<'_>,
        task: &str,
        overrides_json: &str,
        num_envs: usize,
        threads: usize,
    ) -> PyResult<PyClassInitializer<Self>> {
        let config = config_from(py, task, overrides_json)?;
        let spec_config = config.clone();
        let batch = errors::detach_guarded(py, move || CoreBatch::new(config, num_envs, threads))?
            .py_err(py)?;
        let layout = batch.env(0).layout().clone();
        let obs_size = layout.size;
        let buffers = Buffers {
            obs: PyArray2::zeros(py, [num_envs, obs_size], false).unbind(),
            rewards: PyArray1::zeros(py, num_envs, false).unbind(),
            terminated: PyArray1::zeros(py, num_envs, false).unbind(),
            truncated: PyArray1::zeros(py, num_envs, false).unbind(),
        };
        let inner = Shared::new(Inner {
            batch,
            frames: Frames::default(),
        });
        let batch = Self {
            inner,
            buffers,
            obs_size,
            num_envs,
            threads,
        };
        Ok(PyClassInitializer::from(EnvSpec::new(layout, &spec_config)).add_subclass(batch))
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Worker threads.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Resets every env, env `i` with `seed + i` (and at `stage` if given), in parallel; returns the
    /// observations `(N, obs)` (a copy).
    #[pyo3(signature = (seed, stage = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        stage: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.inner.try_run(py, move |s| {
            s.batch.reset_all_with(seed, reset_options(stage))
        })?;
        self.sync_obs(py)
    }

    /// Resets env `i` with `seed` (and at `stage`); writes its row of the obs buffer and returns a copy.
    #[pyo3(signature = (i, seed, stage = None))]
    fn reset_one<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        seed: u64,
        stage: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.check_index(i)?;
        let obs = self.inner.try_run(py, move |s| {
            s.batch
                .reset_one_with(i, seed, reset_options(stage))
                .map(<[f32]>::to_vec)
        })?;
        self.write_obs_row(py, i, &obs)?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// Steps every env (or those with `active[i]`) with its row of `actions` `(N, 16)` in parallel.
    ///
    /// Returns `(obs (N, obs) float32, rewards (N,) float64, terminated (N,) bool, truncated (N,) bool)`:
    /// the preallocated buffers themselves, overwritten by the next call (copy what you keep). Rows of
    /// inactive envs are left as they were. A wrong shape, a NaN/inf or an env that needs a reset raises
    /// before anything is stepped.
    #[pyo3(signature = (actions, active = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        active: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.num_envs;
        let array: PyArrayLikeDyn<'_, f32, AllowTypeChange> = actions
            .extract()
            .map_err(|e| errors::conversion_error(py, "actions", &[n, ACTION_SIZE], e))?;
        let view = array.as_array();
        if view.shape() != [n, ACTION_SIZE] {
            return Err(errors::shape_error(
                py,
                "actions",
                &[n, ACTION_SIZE],
                view.shape(),
            ));
        }
        let flat: Cow<'_, [f32]> = match view.as_slice() {
            Some(s) => Cow::Borrowed(s),
            None => Cow::Owned(view.iter().copied().collect()),
        };
        let active: Option<Cow<'_, [bool]>> = match &active {
            None => None,
            Some(a) => {
                if a.shape() != [n] {
                    return Err(errors::shape_error(py, "active", &[n], a.shape()));
                }
                let v = a.as_array();
                Some(match v.to_slice() {
                    Some(s) => Cow::Borrowed(s),
                    None => Cow::Owned(v.iter().copied().collect()),
                })
            }
        };
        let (obs, rewards, terminated, truncated) = (
            self.buffers.obs.bind(py),
            self.buffers.rewards.bind(py),
            self.buffers.terminated.bind(py),
            self.buffers.truncated.bind(py),
        );
        {
            let mut o = obs.try_readwrite().or_busy(py, "obs buffer")?;
            let mut r = rewards.try_readwrite().or_busy(py, "reward buffer")?;
            let mut te = terminated
                .try_readwrite()
                .or_busy(py, "terminated buffer")?;
            let mut tr = truncated.try_readwrite().or_busy(py, "truncated buffer")?;
            let o = o.as_slice_mut().or_busy(py, "obs buffer")?;
            let r = r.as_slice_mut().or_busy(py, "reward buffer")?;
            let te = te.as_slice_mut().or_busy(py, "terminated buffer")?;
            let tr = tr.as_slice_mut().or_busy(py, "truncated buffer")?;
            let flat = &*flat;
            let active = active.as_deref();
            self.inner.try_run(py, move |s| match active {
                None => s.batch.step(flat, o, r, te, tr),
                Some(mask) => s.batch.step_masked(flat, mask, o, r, te, tr),
            })?;
        }
        (obs, rewards, terminated, truncated).into_pyobject(py)
    }

    /// The current observations `(N, obs)` (a copy).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, width) = (self.num_envs, self.obs_size);
        let flat = self.inner.try_run(py, move |s| {
            let mut v = vec![0.0; n * width];
            s.batch.write_observations(&mut v).map(|_| v)
        })?;
        PyArray1::from_vec(py, flat).reshape([n, width])
    }

    /// The info of every env's last `reset` or `step` as columns, one per key of `INFO_FIELDS`:
    /// `(N,)` arrays (`str` keys as object arrays), `grasp_forces` `(N, 4, 3)`, `reward_terms`
    /// `{name: (N,)}`; with `masks`, an all-`True` `_key` `(N,)` bool array beside every key (nested ones
    /// included). Raises `InvalidCallError` before every env has been reset.
    #[pyo3(signature = (masks = false))]
    fn infos<'py>(&self, py: Python<'py>, masks: bool) -> PyResult<Bound<'py, PyDict>> {
        info_columns(py, &self.step_infos(py)?, masks)
    }

    /// Every env's info of its last `reset` or `step` in the single-env format, as a list (one dict
    /// per env). Raises `InvalidCallError` before every env has been reset.
    fn info_dicts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let infos = self.step_infos(py)?;
        let dicts = infos
            .iter()
            .map(|info| info_dict(py, info))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, dicts)
    }

    /// The info of env `i`'s last `reset` or `step` in the single-env format (`None` before its
    /// first reset).
    fn info<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.check_index(i)?;
        let info = self
            .inner
            .run(py, move |s| s.batch.env(i).info().cloned())?;
        info.map(|inf| info_dict(py, &inf)).transpose()
    }

    /// `(N,)` bool: which envs need a reset before they can step.
    fn done<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let n = self.num_envs;
        let v = self.inner.run(py, move |s| {
            (0..n).map(|i| s.batch.is_done(i)).collect::<Vec<bool>>()
        })?;
        Ok(PyArray1::from_vec(py, v))
    }

    /// Whether any env needs a reset before it can step (`done().any()` without building the array:
    /// the vector env asks once per step).
    fn any_done(&self, py: Python<'_>) -> PyResult<bool> {
        let n = self.num_envs;
        self.inner
            .run(py, move |s| (0..n).any(|i| s.batch.is_done(i)))
    }

    /// Env `i`'s running measures (`None` before its first reset).
    fn metrics<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.check_index(i)?;
        let state = self
            .inner
            .run(py, move |s| s.batch.env(i).state().cloned())?;
        state.map(|st| metrics_dict(py, &st)).transpose()
    }

    /// Env `i`'s simulation state as JSON.
    fn get_state(&self, py: Python<'_>, i: usize) -> PyResult<String> {
        self.check_index(i)?;
        self.inner.try_run(py, move |s| s.batch.env(i).get_state())
    }

    /// Restores env `i` from `get_state` JSON (its obs row is updated).
    fn set_state(&self, py: Python<'_>, i: usize, state: &str) -> PyResult<()> {
        self.check_index(i)?;
        let obs = self.inner.try_run(py, move |s| {
            let env = s.batch.env_mut(i)?;
            env.set_state(state)?;
            Ok(env.observation().to_vec())
        })?;
        self.write_obs_row(py, i, &obs)
    }

    /// An RGB frame `(height, width, 3)` uint8 of env `i` (camera as `Env.render`).
    #[pyo3(signature = (i = 0, width = 480, height = 480, camera = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        width: u32,
        height: u32,
        camera: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        self.check_index(i)?;
        let spec = CameraSpec::from_py(py, camera, width, height)?;
        let rgb = self.inner.try_run(py, move |s| {
            let Inner { batch, frames } = s;
            frames.render(batch.env(i), &spec)
        })?;
        crate::render::frame_array(py, rgb, width, height)
    }

    fn __repr__(&self) -> String {
        format!(
            "<srl_gym._core.BatchEnv num_envs={} threads={} obs_size={}>",
            self.num_envs, self.threads, self.obs_size
        )
    }
}
