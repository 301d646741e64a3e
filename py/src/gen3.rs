//! `srl_gym.Gen3`: the Kinova Gen3 model and its rigid-body algorithms (binds `env_core::model::arm`,
//! `env_core::model::mjcf` and `env_core::dynamics`).
//!
//! Every method: extract and check the arguments → release the GIL → run env-core on the model and
//! this object's scratch `ArmData` → convert the result to float64 NumPy arrays.

use env_core::dynamics::{
    aba, bias_forces, crba, forward_kinematics, rnea, tool_jacobian, ArmData, BaseMotion,
};
use env_core::math::rotation::check_rotation;
use env_core::model::arm::GEN3_JSON;
use env_core::model::{mjcf, ArmModel, NQ};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;

use crate::convert;
use crate::errors::{self, IntoPyResult};
use crate::shared::Shared;

/// Standard gravity in the arm base frame (m/s²), the default of the dynamics methods.
const GRAVITY: [f64; 3] = env_core::dynamics::base::STANDARD_GRAVITY;

/// The Kinova Gen3 7-DoF arm (with the Gen3-lite gripper base merged into the bracelet), fixed base.
///
/// All quantities are in the arm's base frame (`base_link`), SI units, float64. Joint position
/// limits are reported but not enforced by the kinematics and dynamics methods.
#[pyclass(module = "srl_gym", name = "Gen3", frozen)]
pub struct Gen3 {
    model: ArmModel,
    /// Scratch buffers; the lock is taken with the GIL released, so calls from several threads are safe.
    data: Shared<ArmData>,
}

impl Gen3 {
    fn from_model(model: ArmModel) -> Self {
        let data = Shared::new(ArmData::new(&model));
        Self { model, data }
    }

    /// Runs `f` on the model and the scratch data with the GIL released, panics caught.
    fn run<T, F>(&self, py: Python<'_>, f: F) -> PyResult<T>
    where
        F: FnOnce(&ArmModel, &mut ArmData) -> T + Send,
        T: Send,
    {
        let model = &self.model;
        self.data.run(py, move |data| f(model, data))
    }
}

#[pymethods]
impl Gen3 {
    /// The Gen3 from the project's embedded data file (`env-core/data/gen3.json`).
    #[new]
    fn new(py: Python<'_>) -> PyResult<Self> {
        Self::from_json(py, GEN3_JSON)
    }

    /// A Gen3-like arm from a model file's text (the schema of `env-core/data/gen3.json`).
    ///
    /// Raises `InvalidModelError` (a `ValueError`) naming the offending field.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        let model = errors::detach_guarded(py, || ArmModel::from_json(text))?.py_err(py)?;
        Ok(Self::from_model(model))
    }

    /// Number of joints (7).
    #[getter]
    fn dof(&self) -> usize {
        NQ
    }

    /// Model name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Joint names, `joint_1` … `joint_7`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names.clone()
    }

    /// Link names, `base_link` first (8 entries), in the order of `link_poses`.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.link_names.clone()
    }

    /// Lower position limits (rad), shape (7,); `-inf` for the continuous joints.
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.model.lower)
    }

    /// Upper position limits (rad), shape (7,); `+inf` for the continuous joints.
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.model.upper)
    }

    /// Velocity limits (rad/s), shape (7,).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.model.velocity_limit)
    }

    /// Torque limits (N·m), shape (7,).
    #[getter]
    fn torque_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::array1(py, &self.model.torque_limit)
    }

    /// Pose of the tool centre point in the base frame, a (4, 4) homogeneous matrix.
    #[pyo3(text_signature = "(self, q)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let x = self.run(py, |m, d| {
            forward_kinematics(m, d, &q);
            d.base_from_tool
        })?;
        Ok(convert::pose(py, &x))
    }

    /// Inverse kinematics of the tool pose `target` (4×4, base frame): damped least squares with joint
    /// limits, warm start at `q_seed` (default: Kinova's home posture) and seeded random restarts.
    ///
    /// Returns `(q, success)`; success means position error ≤ 1 mm and orientation error ≤ 0.01 rad
    /// with `q` inside the limits (continuous joints wrapped into (−π, π]).
    #[pyo3(signature = (target, q_seed=None, seed=0))]
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        target: Bound<'py, PyAny>,
        q_seed: Option<Bound<'py, PyAny>>,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool)> {
        let flat = convert::matrix::<4, 4>(py, "target", &target)?;
        let r = Matrix3::from_fn(|i, j| flat[i][j]);
        let rotation = check_rotation("target", &r).py_err(py)?;
        let seed_q =
            convert::vector_or::<NQ>(py, "q_seed", q_seed.as_ref(), env_core::ik::GEN3_HOME)?;
        let target = Isometry3::from_parts(
            Translation3::new(flat[0][3], flat[1][3], flat[2][3]),
            UnitQuaternion::from_rotation_matrix(&rotation),
        );
        let result = self.run(py, move |m, _| {
            use rand::SeedableRng;
            let mut ws = env_core::ik::IkWorkspace::new(m);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            env_core::ik::solve_ik(
                m,
                &mut ws,
                &target,
                &seed_q,
                &env_core::ik::IkOptions::default(),
                &mut rng,
            )
        })?;
        Ok((convert::array1(py, &result.q), result.success))
    }

    /// Frames of `base_link` … `bracelet_link` in the base frame, shape (8, 4, 4).
    #[pyo3(text_signature = "(self, q)")]
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let (r, p) = self.run(py, |m, d| {
            forward_kinematics(m, d, &q);
            (d.base_r_link, d.base_p_link)
        })?;
        Ok(convert::poses(py, &r, &p))
    }

    /// Geometric Jacobian of the tool centre point, shape (6, 7): rows `[v; ω]` in base axes.
    #[pyo3(text_signature = "(self, q)")]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let j = self.run(py, |m, d| {
            forward_kinematics(m, d, &q);
            tool_jacobian(m, d);
            d.jacobian
        })?;
        Ok(convert::array2(py, (6, NQ), |r, c| j[(r, c)]))
    }

    /// Joint-space mass matrix `M(q)` (CRBA, rigid-body terms only), shape (7, 7).
    #[pyo3(text_signature = "(self, q)")]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let mm = self.run(py, |m, d| {
            crba(m, d, &q);
            d.mass_matrix
        })?;
        Ok(convert::array2(py, (NQ, NQ), |r, c| mm[(r, c)]))
    }

    /// Bias forces `C(q, q̇) q̇ + g(q)` (N·m), shape (7,); `gravity` in the base frame (m/s²).
    #[pyo3(signature = (q, qd, gravity = None), text_signature = "(self, q, qd, gravity=(0.0, 0.0, -9.81))")]
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        qd: Bound<'py, PyAny>,
        gravity: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let qd = convert::vector::<NQ>(py, "qd", &qd)?;
        let g = convert::vector_or::<3>(py, "gravity", gravity.as_ref(), GRAVITY)?;
        let tau = self.run(py, |m, d| {
            *bias_forces(m, d, &q, &qd, &BaseMotion::fixed(Vector3::from(g)))
        })?;
        Ok(convert::array1(py, &tau))
    }

    /// Inverse dynamics (RNEA): `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (N·m), shape (7,).
    #[pyo3(signature = (q, qd, qdd, gravity = None), text_signature = "(self, q, qd, qdd, gravity=(0.0, 0.0, -9.81))")]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        qd: Bound<'py, PyAny>,
        qdd: Bound<'py, PyAny>,
        gravity: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let qd = convert::vector::<NQ>(py, "qd", &qd)?;
        let qdd = convert::vector::<NQ>(py, "qdd", &qdd)?;
        let g = convert::vector_or::<3>(py, "gravity", gravity.as_ref(), GRAVITY)?;
        let tau = self.run(py, |m, d| {
            *rnea(m, d, &q, &qd, &qdd, &BaseMotion::fixed(Vector3::from(g)))
        })?;
        Ok(convert::array1(py, &tau))
    }

    /// Forward dynamics (ABA): `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` (rad/s²), shape (7,).
    ///
    /// Rigid-body terms only: no armature, damping, torque saturation or joint limits.
    #[pyo3(signature = (q, qd, tau, gravity = None), text_signature = "(self, q, qd, tau, gravity=(0.0, 0.0, -9.81))")]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        qd: Bound<'py, PyAny>,
        tau: Bound<'py, PyAny>,
        gravity: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = convert::vector::<NQ>(py, "q", &q)?;
        let qd = convert::vector::<NQ>(py, "qd", &qd)?;
        let tau = convert::vector::<NQ>(py, "tau", &tau)?;
        let g = convert::vector_or::<3>(py, "gravity", gravity.as_ref(), GRAVITY)?;
        let qdd = self.run(py, |m, d| {
            *aba(
                m,
                d,
                &q,
                &qd,
                &tau,
                &[0.0; NQ],
                &BaseMotion::fixed(Vector3::from(g)),
            )
        })?;
        Ok(convert::array1(py, &qdd))
    }

    /// A standalone MuJoCo MJCF document of this arm (rigid-body terms only, non-colliding capsules,
    /// a `tool_center_point` site, one motor per joint); body frames equal the link frames.
    fn to_mjcf(&self, py: Python<'_>) -> PyResult<String> {
        self.run(py, |m, _| mjcf::arm_to_mjcf(m))
    }

    fn __repr__(&self) -> String {
        format!("Gen3(name={:?}, dof={NQ})", self.model.name)
    }
}
