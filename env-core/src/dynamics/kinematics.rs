//! Forward kinematics: every link frame and the tool centre point in the base frame.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};

use crate::math::Transform;
use crate::model::{ArmModel, NQ};

use super::ArmData;

/// Computes only the parent → link transforms `data.x_parent` (all the dynamics algorithms need).
///
/// Each joint's child frame is its placement followed by `Rz(qᵢ)` (URDF: revolute about child +z),
/// so `X = (Rz(−qᵢ) E_placement, r_placement)`.
#[inline]
pub fn joint_transforms(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) {
    // Already computed for this very configuration (the transforms are a function of `q` alone).
    if data.transforms_q == *q {
        return;
    }
    for i in 0..NQ {
        let (s, c) = q[i].sin_cos();
        data.joint_sin_cos[i] = (s, c);
        let placement = &model.joint_placement[i];
        let e = &placement.e;
        // Rz(−q) · E: rows 0 and 1 mix, row 2 unchanged.
        let mut out = *e;
        for col in 0..3 {
            out[(0, col)] = c * e[(0, col)] + s * e[(1, col)];
            out[(1, col)] = -s * e[(0, col)] + c * e[(1, col)];
        }
        data.x_parent[i] = Transform {
            e: out,
            r: placement.r,
        };
    }
    data.transforms_q = *q;
}

/// Computes `data.x_parent`, `data.base_r_link`, `data.base_p_link` and `data.base_from_tool` for `q`.
pub fn forward_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) {
    joint_transforms(model, data, q);
    for i in 0..NQ {
        let (s, c) = data.joint_sin_cos[i];
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let placement = &model.joint_placement[i];
        let parent_r = data.base_r_link[i];
        data.base_p_link[i + 1] = data.base_p_link[i] + parent_r * placement.r;
        data.base_r_link[i + 1] = parent_r * model.joint_placement_rotation[i] * rz;
    }
    let last = Isometry3::from_parts(
        Translation3::from(data.base_p_link[NQ]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            data.base_r_link[NQ],
        )),
    );
    data.base_from_tool = last * model.bracelet_from_tool;
}
