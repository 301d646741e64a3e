//! `srl_gym._core.BatchEnv`: N environments stepped in parallel on a rayon pool (binds
//! `env_core::env::batch::BatchEnv`).
//!
//! One Python call per batch step: `step(actions)` checks the `(N, 16)` actions, releases the GIL and
//! steps every env in parallel, writing into NumPy arrays allocated once at construction (returned,
//! not copied: the next `step` overwrites them). Autoreset is the caller's (`srl_gym.vector`), with
//! `reset_one` and the `active` mask of `step`.

use std::borrow::Cow;
use std::sync::{Mutex, PoisonError};

use env_core::env::batch::BatchEnv as CoreBatch;
use env_core::env::{ObservationLayout, RewardTerms, ACTION_SIZE};
use numpy::ndarray::{Array1, Array3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn, PyArrayMethods,
    PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::env::{
    config_from, docs_dict, info_dict, layout_dict, metrics_dict, reset_options, rows,
};
use crate::errors;
use crate::render::{CameraSpec, Frames};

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
#[pyclass(module = "srl_gym._core", name = "BatchEnv", frozen)]
pub struct BatchEnv {
    inner: Mutex<Inner>,
    buffers: Buffers,
    layout: ObservationLayout,
    config_json: String,
    num_envs: usize,
    threads: usize,
}

impl BatchEnv {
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
            let mut rw = obs
                .try_readwrite()
                .map_err(|e| errors::busy(py, "obs buffer", e))?;
            let out = rw
                .as_slice_mut()
                .map_err(|e| errors::busy(py, "obs buffer", e))?;
            self.run(py, move |s| s.batch.write_observations(out))?
                .map_err(|e| errors::to_py(py, e))?;
        }
        Ok(obs.to_owned_array().into_pyarray(py))
    }

    /// Writes env `i`'s observation `obs` into its row of the obs buffer.
    fn write_obs_row(&self, py: Python<'_>, i: usize, obs: &[f32]) -> PyResult<()> {
        let buf = self.buffers.obs.bind(py);
        let mut rw = buf
            .try_readwrite()
            .map_err(|e| errors::busy(py, "obs buffer", e))?;
        let all = rw
            .as_slice_mut()
            .map_err(|e| errors::busy(py, "obs buffer", e))?;
        all[i * self.layout.size..(i + 1) * self.layout.size].copy_from_slice(obs);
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
    ) -> PyResult<Self> {
        let config = config_from(py, task, overrides_json)?;
        let config_json = config.to_json();
        let batch = errors::detach_guarded(py, move || CoreBatch::new(config, num_envs, threads))?
            .map_err(|e| errors::to_py(py, e))?;
        let layout = batch.env(0).layout().clone();
        let buffers = Buffers {
            obs: PyArray2::zeros(py, [num_envs, layout.size], false).unbind(),
            rewards: PyArray1::zeros(py, num_envs, false).unbind(),
            terminated: PyArray1::zeros(py, num_envs, false).unbind(),
            truncated: PyArray1::zeros(py, num_envs, false).unbind(),
        };
        Ok(Self {
            inner: Mutex::new(Inner {
                batch,
                frames: Frames::default(),
            }),
            buffers,
            layout,
            config_json,
            num_envs,
            threads,
        })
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

    /// Length of one observation.
    #[getter]
    fn obs_size(&self) -> usize {
        self.layout.size
    }

    /// `{field name: (start, stop)}`.
    #[getter]
    fn observation_layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        layout_dict(py, &self.layout)
    }

    /// `{field name: description with units}`.
    #[getter]
    fn observation_docs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        docs_dict(py, &self.layout)
    }

    /// The complete configuration as JSON.
    #[getter]
    fn config_json(&self) -> &str {
        &self.config_json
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
        self.run(py, move |s| {
            s.batch.reset_all_with(seed, reset_options(stage))
        })?
        .map_err(|e| errors::to_py(py, e))?;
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
        let obs = self
            .run(py, move |s| {
                s.batch
                    .reset_one_with(i, seed, reset_options(stage))
                    .map(<[f32]>::to_vec)
            })?
            .map_err(|e| errors::to_py(py, e))?;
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
            let mut o = obs
                .try_readwrite()
                .map_err(|e| errors::busy(py, "obs buffer", e))?;
            let mut r = rewards
                .try_readwrite()
                .map_err(|e| errors::busy(py, "reward buffer", e))?;
            let mut te = terminated
                .try_readwrite()
                .map_err(|e| errors::busy(py, "terminated buffer", e))?;
            let mut tr = truncated
                .try_readwrite()
                .map_err(|e| errors::busy(py, "truncated buffer", e))?;
            let o = o
                .as_slice_mut()
                .map_err(|e| errors::busy(py, "obs buffer", e))?;
            let r = r
                .as_slice_mut()
                .map_err(|e| errors::busy(py, "reward buffer", e))?;
            let te = te
                .as_slice_mut()
                .map_err(|e| errors::busy(py, "terminated buffer", e))?;
            let tr = tr
                .as_slice_mut()
                .map_err(|e| errors::busy(py, "truncated buffer", e))?;
            let flat = &*flat;
            let active = active.as_deref();
            self.run(py, move |s| match active {
                None => s.batch.step(flat, o, r, te, tr),
                Some(mask) => s.batch.step_masked(flat, mask, o, r, te, tr),
            })?
            .map_err(|e| errors::to_py(py, e))?;
        }
        (obs, rewards, terminated, truncated).into_pyobject(py)
    }

    /// The current observations `(N, obs)` (a copy).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.num_envs;
        let width = self.layout.size;
        let flat = self.run(py, |s| {
            let mut v = vec![0.0; n * width];
            s.batch.write_observations(&mut v).map(|_| v)
        })?;
        rows(py, flat.map_err(|e| errors::to_py(py, e))?, n, width)
    }

    /// The last step's info of every env as a dict of arrays: `stage` (N,) int64, `is_success` (N,)
    /// bool, `cost`, `min_human_distance`, `tracking_error_yz` (N,) float64, `grasp_forces` (N, 4, 3),
    /// `reward_terms` {name: (N,)}, `failure` and `error` (N,) object (str or None), and `valid` (N,)
    /// bool: whether env `i` has stepped since its last reset (other rows hold defaults).
    fn infos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let infos = self.run(py, |s| s.batch.infos().to_vec())?;
        let n = infos.len();
        let mut stage = Array1::<i64>::zeros(n);
        let mut success = Array1::from_elem(n, false);
        let mut valid = Array1::from_elem(n, false);
        let mut cost = Array1::<f64>::zeros(n);
        let mut dist = Array1::from_elem(n, f64::NAN);
        let mut track = Array1::from_elem(n, f64::NAN);
        let mut forces = Array3::<f64>::zeros((n, 4, 3));
        let mut terms = vec![Array1::<f64>::zeros(n); RewardTerms::NAMES.len()];
        let failure = PyList::empty(py);
        let error = PyList::empty(py);
        for (i, info) in infos.iter().enumerate() {
            match info {
                Some(info) => {
                    valid[i] = true;
                    stage[i] = info.stage.number() as i64;
                    success[i] = info.is_success;
                    cost[i] = info.cost;
                    dist[i] = info.min_human_distance;
                    track[i] = info.tracking_error_yz;
                    for h in 0..4 {
                        for c in 0..3 {
                            forces[(i, h, c)] = info.grasp_forces[h][c];
                        }
                    }
                    for (t, v) in terms.iter_mut().zip(info.reward_terms.values()) {
                        t[i] = v;
                    }
                    failure.append(info.failure)?;
                    error.append(info.error.clone())?;
                }
                None => {
                    failure.append(None::<String>)?;
                    error.append(None::<String>)?;
                }
            }
        }
        let d = PyDict::new(py);
        d.set_item("valid", valid.into_pyarray(py))?;
        d.set_item("stage", stage.into_pyarray(py))?;
        d.set_item("is_success", success.into_pyarray(py))?;
        d.set_item("cost", cost.into_pyarray(py))?;
        d.set_item("min_human_distance", dist.into_pyarray(py))?;
        d.set_item("tracking_error_yz", track.into_pyarray(py))?;
        d.set_item("grasp_forces", forces.into_pyarray(py))?;
        let rt = PyDict::new(py);
        for (name, t) in RewardTerms::NAMES.iter().zip(terms) {
            rt.set_item(*name, t.into_pyarray(py))?;
        }
        d.set_item("reward_terms", rt)?;
        d.set_item("failure", failure)?;
        d.set_item("error", error)?;
        Ok(d)
    }

    /// The last step's info of env `i` in the single-env format (`None` before its first step).
    fn info<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.check_index(i)?;
        let info = self.run(py, move |s| s.batch.info(i).cloned())?;
        info.map(|inf| info_dict(py, &inf)).transpose()
    }

    /// `(N,)` bool: which envs need a reset before they can step.
    fn done<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let n = self.num_envs;
        let v = self.run(py, move |s| {
            (0..n).map(|i| s.batch.is_done(i)).collect::<Vec<bool>>()
        })?;
        Ok(PyArray1::from_vec(py, v))
    }

    /// Env `i`'s running measures (`None` before its first reset).
    fn metrics<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.check_index(i)?;
        let state = self.run(py, move |s| s.batch.env(i).state().cloned())?;
        state.map(|st| metrics_dict(py, &st)).transpose()
    }

    /// Env `i`'s simulation state as JSON.
    fn get_state(&self, py: Python<'_>, i: usize) -> PyResult<String> {
        self.check_index(i)?;
        self.run(py, move |s| s.batch.env(i).get_state())?
            .map_err(|e| errors::to_py(py, e))
    }

    /// Restores env `i` from `get_state` JSON (its obs row is updated, its kept info cleared).
    fn set_state(&self, py: Python<'_>, i: usize, state: &str) -> PyResult<()> {
        self.check_index(i)?;
        let obs = self
            .run(py, move |s| {
                let env = s.batch.env_mut(i)?;
                env.set_state(state)?;
                Ok::<_, env_core::Error>(env.observation().to_vec())
            })?
            .map_err(|e| errors::to_py(py, e))?;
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
        let rgb = self
            .run(py, move |s| {
                let Inner { batch, frames } = s;
                frames.render(batch.env(i), &spec)
            })?
            .map_err(|e| errors::to_py(py, e))?;
        crate::render::frame_array(py, rgb, width, height)
    }

    fn __repr__(&self) -> String {
        format!(
            "<srl_gym._core.BatchEnv num_envs={} threads={} obs_size={}>",
            self.num_envs, self.threads, self.layout.size
        )
    }
}
