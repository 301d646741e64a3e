//! The eight-stage installation task: stages, states, variants and their start/end conditions.

pub mod stage;

pub use stage::{Stage, TaskState, TaskVariant};
