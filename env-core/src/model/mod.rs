//! Constant model descriptions, loaded from the project's data files.

pub mod arm;
pub mod mjcf;

pub use arm::{ArmModel, NQ};
