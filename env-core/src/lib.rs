//! # SRL Gym core
//!
//! Pure-Rust simulation of supernumerary robotic limbs: two Kinova Gen3 7-DoF arms worn on a worker's
//! back, a kinematic human avatar, a 2.5 m tube, the eight-stage installation task, a trajectory-based
//! expert (IK, RRT planners, hand tracer, cascade PID) and a software renderer.
//!
//! Layout, one concept per module:
//! - [`model`]: constant descriptions (the Gen3 arm) loaded from project data files.
//! - [`dynamics`]: Featherstone's algorithms (FK, Jacobian, RNEA, CRBA, ABA) and the arm step.
//! - [`control`]: the study's cascade PID.
//! - [`collision`]: parry3d-based distance queries between arms, avatar, tube and floor.
//! - [`planning`]: hybrid RRT, RRT-Connect and goal-directional RRT-Connect, post-processing.
//! - [`render`]: headless software rasteriser.
//! - [`scene`], [`task`], [`env`](mod@env), [`expert`]: the SRL world, its stages, the environment and the expert.
#![warn(missing_docs)]
// Numeric code indexes several same-length arrays per joint, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod collision;
pub mod control;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod expert;
pub mod ik;
pub mod math;
pub mod model;
pub mod planning;
pub mod render;
pub mod scene;
pub mod task;

pub use error::{Error, Result};
