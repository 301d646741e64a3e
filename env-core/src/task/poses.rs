//! Task-space conventions shared by the environment (mid-task starts) and the expert: grasp and
//! hold orientations of the tool, and the tracing target.
//!
//! Tool frame: z is the approach direction, the fingers close along y, so the tube axis lies along
//! the tool's x. *Grasp pose*: approaching from above (tool z down). *Hold pose*: under the tube
//! (tool z up), reached from the grasp pose by rotating about the tube axis through the outside of the
//! worker (tool z sweeps through +y for the main arm on the worker's right).

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use crate::math::rot_x;

/// Tool orientation of the grasp pose (world): x along the tube (+x), z down.
pub fn grasp_orientation() -> UnitQuaternion<f64> {
    let m = Matrix3::from_columns(&[Vector3::x(), -Vector3::y(), -Vector3::z()]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Tool orientation interpolated from the grasp pose (`s = 0`) to the hold pose (`s = 1`): the slerp
/// along the rotation about the tube axis, `R_grasp · Rx(π s)`.
pub fn tracing_orientation(s: f64) -> UnitQuaternion<f64> {
    let r = grasp_orientation().to_rotation_matrix().into_inner()
        * rot_x(std::f64::consts::PI * s.clamp(0.0, 1.0));
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// Tool orientation of the hold pose (world): x along the tube, z up.
pub fn hold_orientation() -> UnitQuaternion<f64> {
    tracing_orientation(1.0)
}

/// Tracing target: the point `offset_x` behind the carrying `hand` along world x, same y and z.
pub fn tracing_target(hand: &Point3<f64>, offset_x: f64) -> Point3<f64> {
    Point3::new(hand.x - offset_x, hand.y, hand.z)
}

/// Candidate grasp orientations for arm `arm` (0 main, 1 secondary), in order of preference: from
/// above, then tilted about the tube axis toward the arm's own side of the worker (the gripper
/// approaching from outside), each also turned by π about the approach axis (a parallel gripper
/// grasps equally well either way round).
pub fn grasp_candidates(arm: usize) -> [UnitQuaternion<f64>; 10] {
    let side = if arm == 0 { 1.0 } else { -1.0 };
    let flip = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let mut out = [UnitQuaternion::identity(); 10];
    for (k, deg) in [0.0f64, 30.0, 60.0, 90.0, -30.0].iter().enumerate() {
        let roll = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), side * deg.to_radians());
        out[2 * k] = roll * grasp_orientation();
        out[2 * k + 1] = roll * grasp_orientation() * flip;
    }
    out
}
