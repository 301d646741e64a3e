//! Rigid-body kinematics and dynamics of one arm, after Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008). Each algorithm is a free function over `(&ArmModel, &mut ArmData, …)` that
//! writes its result into the data (Pinocchio style), one file per algorithm.
//!
//! Frames: everything is expressed in the arm's **base frame** (the `base_link` frame). The base may
//! move ([`BaseMotion`]): its velocity and acceleration, and gravity, enter every algorithm through the
//! root acceleration `a₀ = a_base − g`.

pub mod aba;
pub mod base;
pub mod crba;
pub mod data;
pub mod jacobian;
pub mod kinematics;
pub mod rnea;
pub mod step;

pub use aba::aba;
pub use base::BaseMotion;
pub use crba::crba;
pub use data::ArmData;
pub use jacobian::tool_jacobian;
pub use kinematics::{forward_kinematics, link_frames_in};
pub use rnea::{bias_forces, rnea};
pub use step::{step_arm, ArmState, StepParams};
