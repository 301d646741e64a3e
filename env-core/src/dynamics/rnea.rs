//! Recursive Newton–Euler algorithm (inverse dynamics), Featherstone (2008) Table 5.1.

use crate::model::{ArmModel, NQ};

use super::velocity::velocity_pass;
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
    // Forward pass: velocities and their bias terms shared with ABA, then accelerations and forces.
    velocity_pass(model, data, q, qd, base);
    let mut a_parent = base.root_acceleration();
    for i in 0..NQ {
        let pass = &data.velocity;
        let mut a = data.x_parent[i].apply_motion(&a_parent).add(&pass.c[i]);
        a.ang.z += qdd[i];
        data.f[i] = model.link_inertia[i]
            .mul_motion(&a)
            .add(&pass.bias[i])
            .sub(&data.f_ext[i]);
        data.v[i] = pass.v[i];
        data.a[i] = a;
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
