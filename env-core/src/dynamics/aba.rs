//! Articulated-body algorithm (forward dynamics), Featherstone (2008) Table 7.1.

use crate::model::{ArmModel, NQ};

use super::kinematics::joint_transforms;
use super::{ArmData, BaseMotion};

/// Joint accelerations `q̈ = (M + diag(armature))⁻¹ (τ − C q̇ − g + Jᵀ f_ext)` for the moving base
/// `base`, in O(n). External wrenches are read from `data.f_ext`. Pass `&[0.0; NQ]` as `armature`
/// for the pure rigid-body model. The result is stored in `data.qdd` and returned.
///
/// Passes: forward (velocities and bias terms), backward (articulated inertias), forward (accelerations).
pub fn aba<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64; NQ],
    qd: &[f64; NQ],
    tau: &[f64; NQ],
    armature: &[f64; NQ],
    base: &BaseMotion,
) -> &'a [f64; NQ] {
    joint_transforms(model, data, q);
    // Forward pass: velocities, velocity-product accelerations, isolated-body bias forces.
    let mut v_parent = base.velocity();
    for i in 0..NQ {
        let mut v = data.x_parent[i].apply_motion(&v_parent);
        v.ang.z += qd[i];
        data.c[i] = v.cross_joint_z(qd[i]);
        let inertia = &model.link_inertia[i];
        data.ia[i] = inertia.to_articulated();
        data.pa[i] = v.cross_force(&inertia.mul_motion(&v)).sub(&data.f_ext[i]);
        data.v[i] = v;
        v_parent = v;
    }
    // Backward pass: articulated-body inertias and bias forces.
    for i in (0..NQ).rev() {
        let u_force = data.ia[i].mul_joint_z();
        let d = u_force.ang.z + armature[i];
        let u = tau[i] - data.pa[i].ang.z;
        data.u_force[i] = u_force;
        data.d[i] = d;
        data.u[i] = u;
        if i > 0 {
            let inv_d = 1.0 / d;
            let mut ia = data.ia[i];
            ia.downdate(&u_force, inv_d);
            let mut pa = data.pa[i].add(&ia.mul_motion(&data.c[i]));
            pa.ang += u_force.ang * (u * inv_d);
            pa.lin += u_force.lin * (u * inv_d);
            let x = &data.x_parent[i];
            let ia_parent = ia.transformed_to_parent(x);
            data.ia[i - 1].add_assign(&ia_parent);
            data.pa[i - 1] = data.pa[i - 1].add(&x.inv_apply_force(&pa));
        }
    }
    // Forward pass: accelerations.
    let mut a_parent = base.root_acceleration();
    for i in 0..NQ {
        let mut a = data.x_parent[i].apply_motion(&a_parent).add(&data.c[i]);
        let qdd = (data.u[i] - data.u_force[i].dot(&a)) / data.d[i];
        a.ang.z += qdd;
        data.qdd[i] = qdd;
        data.a[i] = a;
        a_parent = a;
    }
    &data.qdd
}
