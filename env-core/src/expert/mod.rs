//! The trajectory-based expert (docs/expert.md): IK, the study's planners, the hand tracer and the
//! cascade PID, acting in closed loop on observations only.
//!
//! [`policy`] holds the expert and its step; an arm's approach to the tube lives in `approach`
//! (phases) and `pregrasp` (pre-grasp search and planning), the hand tracer in `tracer`, the targets'
//! encoding into the action in `command`.

mod approach;
pub mod benchmark;
mod command;
mod mocap_filter;
pub mod observed;
pub mod policy;
mod pregrasp;
pub mod redundancy;
pub mod scene;
mod stateless_approach;
mod tracer;
mod tuning;

pub use policy::{Expert, ExpertOptions, PlanRecord};
pub use scene::PlanningScene;
