//! Constant model descriptions, loaded from the project's data files.

pub mod arm;

pub use arm::{ArmModel, NQ};
