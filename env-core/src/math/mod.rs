//! Small math toolkit: spatial (6-D) vectors, rigid-body inertias and frame transforms in
//! Featherstone's notation, plus rotation helpers and a fast `sin_cos`.

pub mod rotation;
pub mod spatial;
pub mod trig;

pub use rotation::{rot_x, rot_z, rotation_vector, rpy_to_matrix, skew};
pub use spatial::{ArticulatedInertia, Force, Inertia, Motion, Transform};
pub use trig::{sin_cos, wrap_angle};
