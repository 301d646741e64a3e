//! Recursive Newton–Euler algorithm (inverse dynamics), Featherstone (2008) Table 5.1.

use crate::model::{ArmModel, NQ};

use super::kinematics::joint_transforms;
use super::{ArmData, BaseMotion};

/// Joint torques `τ = M(q) q̈ + C(q, q̇) q̇ + g(q) − Jᵀ f_ext` for the moving base `base`.
/// External wrenches are read from `data.f_ext`. The result is stored in `data.tau` and returned.
///
/// Passes: forward (velocities, accelerations, link forces), backward (project and accumulate).
pub fn rnea<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64; NQ],
    qd: &[f64; NQ],
    qdd: &[f64; NQ],
    base: &BaseMotion,
) -> &'a [f64; NQ] {
    joint_transforms(model, data, q);
    // Forward pass.
    let mut v_parent = base.velocity();
    let mut a_parent = base.root_acceleration();
    for i in 0..NQ {
        let x = &data.x_parent[i];
        let mut v = x.apply_motion(&v_parent);
        v.ang.z += qd[i];
        let mut a = x.apply_motion(&a_parent).add(&v.cross_joint_z(qd[i]));
        a.ang.z += qdd[i];
        let inertia = &model.link_inertia[i];
        let h = inertia.mul_motion(&v);
        data.f[i] = inertia
            .mul_motion(&a)
            .add(&v.cross_force(&h))
            .sub(&data.f_ext[i]);
        data.v[i] = v;
        data.a[i] = a;
        v_parent = v;
        a_parent = a;
    }
    // Backward pass.
    for i in (0..NQ).rev() {
        data.tau[i] = data.f[i].ang.z;
        if i > 0 {
            let f_parent = data.x_parent[i].inv_apply_force(&data.f[i]);
            data.f[i - 1] = data.f[i - 1].add(&f_parent);
        }
    }
    &data.tau
}

/// Bias forces `C(q, q̇) q̇ + g(q) − Jᵀ f_ext` (RNEA with `q̈ = 0`), stored in `data.tau`.
pub fn bias_forces<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64; NQ],
    qd: &[f64; NQ],
    base: &BaseMotion,
) -> &'a [f64; NQ] {
    rnea(model, data, q, qd, &[0.0; NQ], base)
}
