//! Motion of the arm's base (it rides on the worker's backpack) and gravity, in base coordinates.

use nalgebra::Vector3;

use crate::math::Motion;

/// Gravity (m/s²) in world coordinates (z up): the project's one gravity value. The world, the expert, the
/// MJCF export and the Python bindings all derive theirs from it (`scene::avatar::GRAVITY` is the same as a
/// vector).
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The base's motion and gravity, all expressed in base-frame coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseMotion {
    /// Gravity acceleration (m/s²).
    pub gravity: Vector3<f64>,
    /// Base angular velocity ω (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Linear velocity of the base origin (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Base angular acceleration (rad/s²).
    pub angular_acceleration: Vector3<f64>,
    /// Classical linear acceleration of the base origin (m/s²).
    pub linear_acceleration: Vector3<f64>,
}

impl BaseMotion {
    /// A fixed base under gravity `g` (base coordinates).
    pub fn fixed(gravity: Vector3<f64>) -> Self {
        Self {
            gravity,
            angular_velocity: Vector3::zeros(),
            linear_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
        }
    }

    /// Spatial velocity of the base.
    pub fn velocity(&self) -> Motion {
        Motion {
            ang: self.angular_velocity,
            lin: self.linear_velocity,
        }
    }

    /// Root acceleration for the recursive algorithms: the base's *spatial* acceleration
    /// (classical `a − ω × v`) minus gravity, Featherstone's trick that puts gravity on every link.
    pub fn root_acceleration(&self) -> Motion {
        Motion {
            ang: self.angular_acceleration,
            lin: self.linear_acceleration
                - self.angular_velocity.cross(&self.linear_velocity)
                - self.gravity,
        }
    }
}

impl Default for BaseMotion {
    fn default() -> Self {
        Self::fixed(Vector3::from(STANDARD_GRAVITY))
    }
}
