//! Geometric Jacobian of the tool centre point.

use crate::model::{ArmModel, NQ};

use super::ArmData;

/// Fills `data.jacobian` (6 × NQ, rows `[v; ω]`, base-frame axes) at the tool centre point, so that
/// `[v_tcp; ω] = J q̇`. Requires [`forward_kinematics`](super::forward_kinematics) for the current q.
pub fn tool_jacobian(_model: &ArmModel, data: &mut ArmData) {
    let p_tool = data.base_from_tool.translation.vector;
    for i in 0..NQ {
        let axis = data.base_r_link[i + 1].column(2).into_owned();
        let lin = axis.cross(&(p_tool - data.base_p_link[i + 1]));
        for k in 0..3 {
            data.jacobian[(k, i)] = lin[k];
            data.jacobian[(k + 3, i)] = axis[k];
        }
    }
}
