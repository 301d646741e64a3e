//! `ArmData`: every buffer the algorithms write, sized once from the model (no allocation later).

use nalgebra::{Isometry3, Matrix3, SMatrix, Vector3};

use crate::math::{ArticulatedInertia, Force, Motion, Transform};
use crate::model::{ArmModel, NQ};

/// Scratch pad and results of the arm algorithms. Link index `i` in `0..NQ` is the link moved by
/// joint `i` (shoulder_link … bracelet_link); the base link has no entry except in the pose arrays.
#[derive(Debug, Clone)]
pub struct ArmData {
    /// Parent → link Plücker transform at the current q (`liXparent`).
    pub x_parent: [Transform; NQ],
    /// Rotation of each frame in the base frame, base_link first (`NQ + 1`).
    pub base_r_link: [Matrix3<f64>; NQ + 1],
    /// Origin of each frame in the base frame, base_link first (`NQ + 1`).
    pub base_p_link: [Vector3<f64>; NQ + 1],
    /// Pose of the tool centre point in the base frame.
    pub base_from_tool: Isometry3<f64>,
    /// Link spatial velocities (link coordinates).
    pub v: [Motion; NQ],
    /// Link spatial accelerations (link coordinates, gravity included via the root).
    pub a: [Motion; NQ],
    /// Link forces of RNEA (link coordinates).
    pub f: [Force; NQ],
    /// External wrench on each link (link coordinates, at the link origin); the caller sets it.
    pub f_ext: [Force; NQ],
    /// Articulated-body inertias (ABA).
    pub ia: [ArticulatedInertia; NQ],
    /// Articulated bias forces (ABA).
    pub pa: [Force; NQ],
    /// `U = Iᴬ S` (ABA).
    pub u_force: [Force; NQ],
    /// `D = Sᵀ U` (ABA, armature included).
    pub d: [f64; NQ],
    /// `u = τ − Sᵀ pᴬ` (ABA).
    pub u: [f64; NQ],
    /// Velocity-product accelerations `c = v ×ₘ S q̇` (ABA).
    pub c: [Motion; NQ],
    /// Composite inertias (CRBA).
    pub ic: [ArticulatedInertia; NQ],
    /// Joint-space mass matrix `M(q)` (CRBA), `(NQ × NQ)`.
    pub mass_matrix: SMatrix<f64, NQ, NQ>,
    /// Geometric tool Jacobian, rows linear then angular, base-frame axes, `(6 × NQ)`.
    pub jacobian: SMatrix<f64, 6, NQ>,
    /// Joint torques (RNEA output, or the torque applied by the last step).
    pub tau: [f64; NQ],
    /// Joint accelerations (ABA output).
    pub qdd: [f64; NQ],
    /// The configuration `x_parent` and `joint_sin_cos` were computed for (NaN: none yet). FK, RNEA,
    /// ABA and CRBA at the same `q` share one computation: a physics step evaluates FK, the
    /// feed-forward RNEA and ABA at one configuration. Only the kinematics functions write
    /// `x_parent`; writing it by hand requires resetting this to NaN.
    pub(crate) transforms_q: [f64; NQ],
    /// `(sin qᵢ, cos qᵢ)` of `transforms_q`.
    pub(crate) joint_sin_cos: [(f64, f64); NQ],
}

impl ArmData {
    /// Buffers for `model` (all zero).
    pub fn new(_model: &ArmModel) -> Self {
        Self {
            x_parent: [Transform::default(); NQ],
            base_r_link: [Matrix3::identity(); NQ + 1],
            base_p_link: [Vector3::zeros(); NQ + 1],
            base_from_tool: Isometry3::identity(),
            v: [Motion::zero(); NQ],
            a: [Motion::zero(); NQ],
            f: [Force::zero(); NQ],
            f_ext: [Force::zero(); NQ],
            ia: [ArticulatedInertia::default(); NQ],
            pa: [Force::zero(); NQ],
            u_force: [Force::zero(); NQ],
            d: [0.0; NQ],
            u: [0.0; NQ],
            c: [Motion::zero(); NQ],
            ic: [ArticulatedInertia::default(); NQ],
            mass_matrix: SMatrix::zeros(),
            jacobian: SMatrix::zeros(),
            tau: [0.0; NQ],
            qdd: [0.0; NQ],
            transforms_q: [f64::NAN; NQ],
            joint_sin_cos: [(0.0, 1.0); NQ],
        }
    }

    /// Sets the external wrench on the last link (bracelet) from a force `force` (N) applied at
    /// `point` and a pure moment `moment` (N·m), all in base coordinates. Needs [`forward_kinematics`]
    /// to have run for the current q.
    ///
    /// [`forward_kinematics`]: crate::dynamics::forward_kinematics
    pub fn set_bracelet_wrench(
        &mut self,
        force: &Vector3<f64>,
        point: &Vector3<f64>,
        moment: &Vector3<f64>,
    ) {
        let r = &self.base_r_link[NQ];
        let p = &self.base_p_link[NQ];
        let n_base = (point - p).cross(force) + moment;
        self.f_ext[NQ - 1] = Force {
            ang: r.tr_mul(&n_base),
            lin: r.tr_mul(force),
        };
    }

    /// Clears all external wrenches.
    pub fn clear_external(&mut self) {
        self.f_ext = [Force::zero(); NQ];
    }
}
