//! The eight-stage installation task: stages, states, variants, and the task-space conventions.

pub mod poses;
pub mod stage;

pub use stage::{Stage, TaskState, TaskVariant};
