//! The eight-stage installation task: stages, variants and the task-space conventions.

pub mod poses;
pub mod stage;

pub use stage::{Stage, TaskVariant};
