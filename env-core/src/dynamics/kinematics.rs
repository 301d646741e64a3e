//! Forward kinematics: every link frame and the tool centre point in the base frame.

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};

use crate::math::{rot_z, Transform};
use crate::model::{ArmModel, NQ};

use super::ArmData;

/// Computes `data.x_parent`, `data.base_r_link`, `data.base_p_link` and `data.base_from_tool` for `q`.
///
/// Each joint's child frame is its placement followed by `Rz(qᵢ)` (URDF: revolute about child +z).
pub fn forward_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64; NQ]) {
    for i in 0..NQ {
        let rz = rot_z(q[i]);
        let placement = &model.joint_placement[i];
        data.x_parent[i] = Transform { e: rz.transpose() * placement.e, r: placement.r };
        let parent_r = data.base_r_link[i];
        data.base_p_link[i + 1] = data.base_p_link[i] + parent_r * placement.r;
        data.base_r_link[i + 1] = parent_r * model.joint_placement_rotation[i] * rz;
    }
    let last = Isometry3::from_parts(
        Translation3::from(data.base_p_link[NQ]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(data.base_r_link[NQ])),
    );
    data.base_from_tool = last * model.bracelet_from_tool;
}
