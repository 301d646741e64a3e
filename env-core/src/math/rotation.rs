//! Rotation helpers (URDF roll-pitch-yaw, elementary rotations, skew matrices, validation).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};

/// Largest entry of `|RᵀR − I|` that [`check_rotation`] accepts (input poses are often rounded).
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// URDF roll-pitch-yaw to a rotation matrix: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy_to_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation about x by `angle` radians.
pub fn rot_x(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about z by `angle` radians.
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The cross-product matrix `[v]×`, so that `skew(v) * w == v.cross(&w)`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation vector (axis · angle, angle in [0, π]) of a unit quaternion, accurate at small angles.
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = (q.w, q.imag());
    // q and −q are the same rotation: take the one with w ≥ 0 (angle ≤ π).
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let s = v.norm();
    if s < 1e-12 {
        // atan2(s, w) / s → 1 / w as s → 0.
        v * (2.0 / w)
    } else {
        v * (2.0 * s.atan2(w) / s)
    }
}

/// `r` as a rotation, if it is one: orthonormal within [`ROTATION_TOLERANCE`] and not a reflection.
///
/// # Errors
/// [`Error::InvalidOption`] naming `name`, how far `r` is from orthonormal and its determinant.
pub fn check_rotation(name: &str, r: &Matrix3<f64>) -> Result<Rotation3<f64>> {
    let deviation = (r.transpose() * r - Matrix3::identity()).abs().max();
    let det = r.determinant();
    // Written so that a NaN (either comparison false) is rejected too.
    let is_rotation = deviation <= ROTATION_TOLERANCE && det > 0.0;
    if !is_rotation {
        return Err(Error::InvalidOption {
            name: name.into(),
            value: format!(
                "a matrix that is not a rotation (max |R^T R - I| = {deviation:.3e}, det = {det:.6})"
            ),
            allowed: "a rotation: orthonormal within 1e-6, det +1".into(),
        });
    }
    Ok(Rotation3::from_matrix_unchecked(*r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_rotation_accepts_rotations_and_rejects_the_rest() {
        let r = rpy_to_matrix([0.3, -1.1, 2.0]);
        assert_eq!(check_rotation("r", &r).unwrap().into_inner(), r);
        let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let scaled = r * 1.01;
        let nan = Matrix3::from_element(f64::NAN);
        for bad in [reflection, scaled, nan, Matrix3::zeros()] {
            let err = check_rotation("target", &bad).unwrap_err().to_string();
            assert!(
                err.contains("target") && err.contains("not a rotation"),
                "{err}"
            );
        }
    }
}
