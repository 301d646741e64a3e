//! The trajectory-based expert (DESIGN §5): IK, the study's planners, the hand tracer and the cascade
//! PID, acting in closed loop on observations only.

pub mod benchmark;
pub mod observed;
pub mod policy;
pub mod redundancy;
pub mod scene;

pub use policy::{Expert, ExpertOptions, PlanRecord};
pub use scene::PlanningScene;
