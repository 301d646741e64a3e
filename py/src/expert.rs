//! `srl_gym._core.Expert` and the planning functions: binds `env_core::expert` (the closed-loop
//! trajectory-based expert, dual-arm planning queries and the planner benchmark).

use env_core::env::{EnvConfig, ACTION_SIZE};
use env_core::expert::benchmark::{
    obstacles_from_json, plan_dual_arm, planner_benchmark as run_benchmark, query_scene,
    AvatarPose, DualArmPlan,
};
use env_core::expert::{Expert as CoreExpert, ExpertOptions};
use env_core::planning::{Method, PlannerOptions};
use env_core::Error;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{self, IntoPyResult};
use crate::shared::Shared;
use crate::spec::task_variant;

/// The planner named `name` (`InvalidOptionError` listing the allowed names otherwise).
fn method(py: Python<'_>, name: &str) -> PyResult<Method> {
    name.parse::<Method>().py_err(py)
}

/// The worker posture named `name` (`InvalidOptionError` listing the allowed names otherwise).
fn avatar(py: Python<'_>, name: &str) -> PyResult<AvatarPose> {
    name.parse::<AvatarPose>().py_err(py)
}

/// The trajectory-based expert for one environment (acts on observations only).
#[pyclass(module = "srl_gym._core", name = "Expert", frozen)]
pub struct Expert {
    inner: Shared<CoreExpert>,
}

#[pymethods]
impl Expert {
    /// An expert for the environment `task` built with the config overrides `overrides_json`;
    /// `options` sets numeric expert settings by name (`ExpertOptions::set`);
    /// `approach_from_observation`: the approach computed from each observation alone (a labelling
    /// mode for imitation, docs/expert.md).
    #[new]
    #[pyo3(signature = (task_name, overrides_json="{}", seed=0, method_name="gd_rrt_connect", options=None, approach_from_observation=false))]
    fn new(
        py: Python<'_>,
        task_name: &str,
        overrides_json: &str,
        seed: u64,
        method_name: &str,
        options: Option<&Bound<'_, PyDict>>,
        approach_from_observation: bool,
    ) -> PyResult<Self> {
        let variant = task_variant(py, task_name)?;
        let method = method(py, method_name)?;
        let config = EnvConfig::from_overrides(variant, overrides_json).py_err(py)?;
        let mut expert_options = ExpertOptions {
            seed,
            method,
            approach_from_observation,
            ..ExpertOptions::default()
        };
        for (key, value) in options.into_iter().flat_map(|d| d.iter()) {
            let name: String = key.extract()?;
            let number = value.extract::<f64>().map_err(|_| Error::InvalidOption {
                name: name.clone(),
                value: value.to_string(),
                allowed: "a number".into(),
            });
            number
                .and_then(|v| expert_options.set(&name, v))
                .py_err(py)?;
        }
        let options = expert_options;
        let inner = errors::detach_guarded(py, || CoreExpert::new(&config, options))?.py_err(py)?;
        Ok(Self {
            inner: Shared::new(inner),
        })
    }

    /// Forgets the episode (call when a new episode starts).
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        self.inner.run(py, CoreExpert::reset)
    }

    /// The 16 action channels (float32) for one observation.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = obs
            .as_slice()
            .map_err(|e| Error::InvalidOption {
                name: "obs".into(),
                value: e.to_string(),
                allowed: "a contiguous float32 vector".into(),
            })
            .py_err(py)?
            .to_vec();
        let action = self.inner.try_run(py, move |e| {
            if obs.len() != e.observation_size() {
                return Err(Error::WrongLength {
                    name: "obs",
                    got: obs.len(),
                    expected: e.observation_size(),
                });
            }
            if let Some(index) = obs.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite { name: "obs", index });
            }
            let mut a = [0.0f32; ACTION_SIZE];
            e.act(&obs, &mut a);
            Ok(a)
        })?;
        Ok(PyArray1::from_slice(py, &action))
    }

    /// The joint targets the expert commands, (2, 7): main arm, secondary arm (rad, unwrapped).
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = self.inner.run(py, |e| *e.targets())?;
        Ok(crate::convert::array2(py, (t.len(), t[0].len()), |i, j| {
            t[i][j]
        }))
    }

    /// Every planning query of the episode: list of dicts (stage, arm, success, time_s, iterations,
    /// nodes, waypoints, duration_s).
    #[getter]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let plans = self.inner.run(py, |e| e.plans.clone())?;
        let list = PyList::empty(py);
        for p in plans {
            let d = PyDict::new(py);
            d.set_item("stage", p.stage)?;
            d.set_item("arm", p.arm)?;
            d.set_item("success", p.success)?;
            d.set_item("time_s", p.time_s)?;
            d.set_item("iterations", p.iterations)?;
            d.set_item("nodes", p.nodes)?;
            d.set_item("waypoints", p.waypoints)?;
            d.set_item("duration_s", p.duration_s)?;
            list.append(d)?;
        }
        Ok(list)
    }
}

fn plan_dict<'py>(py: Python<'py>, p: &DualArmPlan) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", p.success)?;
    d.set_item("iterations", p.iterations)?;
    d.set_item("nodes_main", p.nodes_main)?;
    d.set_item("nodes_secondary", p.nodes_secondary)?;
    d.set_item("tree_nodes", p.tree_nodes)?;
    d.set_item("time_s", p.time_s)?;
    d.set_item("search_time_s", p.search_time_s)?;
    let path = crate::convert::array2(py, (p.path.len(), 14), |i, j| p.path[i][j]);
    d.set_item("path", path)?;
    d.set_item("failure", p.failure.clone())?;
    Ok(d)
}

/// Plans both arms (14-D) from `start` to `goal` around the worker and `obstacles_json`; returns a dict.
#[pyfunction]
#[pyo3(signature = (start, goal, obstacles_json="[]", method_name="gd_rrt_connect", seed=0, max_iterations=2000, step_size=0.04, avatar_pose="standing"))]
#[allow(clippy::too_many_arguments)]
pub fn plan<'py>(
    py: Python<'py>,
    start: Bound<'py, PyAny>,
    goal: Bound<'py, PyAny>,
    obstacles_json: &str,
    method_name: &str,
    seed: u64,
    max_iterations: usize,
    step_size: f64,
    avatar_pose: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let start = crate::convert::vector::<14>(py, "start", &start)?;
    let goal = crate::convert::vector::<14>(py, "goal", &goal)?;
    let method = method(py, method_name)?;
    let pose = avatar(py, avatar_pose)?;
    let obstacles = obstacles_from_json(obstacles_json).py_err(py)?;
    let options = PlannerOptions {
        max_iterations,
        step_size,
        ..PlannerOptions::default()
    };
    options.validate().py_err(py)?;
    let result = errors::detach_guarded(py, move || -> env_core::Result<DualArmPlan> {
        let mut scene = query_scene(&obstacles, pose)?;
        plan_dual_arm(&mut scene, method, &start, &goal, &options, seed)
    })?
    .py_err(py)?;
    plan_dict(py, &result)
}

/// Whether the dual-arm configuration `q` (14,) keeps the planner's safety margin from the worker,
/// the backpack, the other arm, the floor and `obstacles_json` (the planner's own check).
#[pyfunction]
#[pyo3(signature = (q, obstacles_json="[]", avatar_pose="standing"))]
pub fn is_valid(
    py: Python<'_>,
    q: Bound<'_, PyAny>,
    obstacles_json: &str,
    avatar_pose: &str,
) -> PyResult<bool> {
    let q = crate::convert::vector::<14>(py, "q", &q)?;
    let pose = avatar(py, avatar_pose)?;
    let obstacles = obstacles_from_json(obstacles_json).py_err(py)?;
    errors::detach_guarded(py, move || -> env_core::Result<bool> {
        let mut scene = query_scene(&obstacles, pose)?;
        Ok(scene.is_valid_within_limits(&q))
    })?
    .py_err(py)
}

/// Per-run rows, start, goal and obstacles (JSON) of [`planner_benchmark`].
type BenchmarkOut<'py> = (
    Bound<'py, PyList>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    String,
);

/// The planner benchmark (the study's Table 2 layout): `runs` seeded queries of `method` on the
/// fixed benchmark scene; returns (list of per-run dicts without paths, start (14,), goal (14,), obstacles_json).
#[pyfunction]
#[pyo3(signature = (runs, method_name, max_iterations=2000, step_size=0.04))]
pub fn planner_benchmark<'py>(
    py: Python<'py>,
    runs: usize,
    method_name: &str,
    max_iterations: usize,
    step_size: f64,
) -> PyResult<BenchmarkOut<'py>> {
    let method = method(py, method_name)?;
    let options = PlannerOptions {
        max_iterations,
        step_size,
        ..PlannerOptions::default()
    };
    let bench =
        errors::detach_guarded(py, move || run_benchmark(runs, method, &options))?.py_err(py)?;
    let list = PyList::empty(py);
    for r in &bench.runs {
        list.append(plan_dict(py, r)?)?;
    }
    let obstacles = serde_json::to_string(&bench.obstacles).map_err(|e| {
        errors::to_py(
            py,
            Error::InvalidState(format!("obstacles do not serialise: {e}")),
        )
    })?;
    Ok((
        list,
        PyArray1::from_slice(py, &bench.start),
        PyArray1::from_slice(py, &bench.goal),
        obstacles,
    ))
}
