//! Forward kinematics: every link frame and the tool centre point in the base frame, and the link
//! frames alone in any frame (for the planner's collision check).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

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
    let sin_cos = data.joint_sin_cos;
    link_chain(
        model,
        &sin_cos,
        &Matrix3::identity(),
        &Vector3::zeros(),
        &mut data.base_r_link,
        &mut data.base_p_link,
    );
    let last = Isometry3::from_parts(
        Translation3::from(data.base_p_link[NQ]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            data.base_r_link[NQ],
        )),
    );
    data.base_from_tool = last * model.bracelet_from_tool;
}

/// Every link frame at `q` in a frame of the caller's choice: `out_r[i]`, `out_p[i]` (`i = 0..=NQ`,
/// 0 the base link) are the rotation and origin of link `i` in the frame in which the base link has
/// rotation `r0` and origin `p0` (identity and zero: the base frame, as [`forward_kinematics`];
/// the base's world pose: the world frame). No quaternions and no dynamics buffers: for callers
/// that need many link frames fast (the planner's collision check).
pub fn link_frames_in(
    model: &ArmModel,
    q: &[f64; NQ],
    r0: &Matrix3<f64>,
    p0: &Vector3<f64>,
    out_r: &mut [Matrix3<f64>; NQ + 1],
    out_p: &mut [Vector3<f64>; NQ + 1],
) {
    let sin_cos = q.map(crate::math::sin_cos);
    link_chain(model, &sin_cos, r0, p0, out_r, out_p);
}

/// The chain of link frames from the base frame `(r0, p0)`: each joint's child frame is the
/// placement then `Rz(qᵢ)`. `R·Rz` only mixes the first two columns, so each link costs one 3 × 3
/// product.
#[inline]
fn link_chain(
    model: &ArmModel,
    sin_cos: &[(f64, f64); NQ],
    r0: &Matrix3<f64>,
    p0: &Vector3<f64>,
    out_r: &mut [Matrix3<f64>; NQ + 1],
    out_p: &mut [Vector3<f64>; NQ + 1],
) {
    out_r[0] = *r0;
    out_p[0] = *p0;
    for i in 0..NQ {
        let (s, c) = sin_cos[i];
        let parent_r = out_r[i];
        out_p[i + 1] = out_p[i] + parent_r * model.joint_placement[i].r;
        let m = parent_r * model.joint_placement_rotation[i];
        let (x, y) = (m.column(0), m.column(1));
        let mut r = m;
        r.set_column(0, &(x * c + y * s));
        r.set_column(1, &(y * c - x * s));
        out_r[i + 1] = r;
    }
}
