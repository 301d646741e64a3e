//! Composite rigid-body algorithm (joint-space mass matrix), Featherstone (2008) Table 6.2.

use crate::model::{ArmModel, NQ};

use super::kinematics::joint_transforms;
use super::ArmData;

/// Fills `data.mass_matrix` with `M(q)` (rigid-body terms only, no armature).
///
/// Passes: forward kinematics, backward accumulation of composite inertias, then for each joint the
/// propagation of `F = Iᶜ S` toward the base.
pub fn crba(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) {
    joint_transforms(model, data, q);
    for i in 0..NQ {
        data.ic[i] = model.link_inertia[i].to_articulated();
    }
    for i in (1..NQ).rev() {
        let child = data.ic[i].transformed_to_parent(&data.x_parent[i]);
        data.ic[i - 1].add_assign(&child);
    }
    for i in 0..NQ {
        let mut f = data.ic[i].mul_joint_z();
        data.mass_matrix[(i, i)] = f.ang.z;
        let mut j = i;
        while j > 0 {
            f = data.x_parent[j].inv_apply_force(&f);
            j -= 1;
            data.mass_matrix[(i, j)] = f.ang.z;
            data.mass_matrix[(j, i)] = f.ang.z;
        }
    }
}
