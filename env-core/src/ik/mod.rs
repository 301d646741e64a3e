//! Inverse kinematics of one Gen3 arm: the joint angles that put the tool centre point at a pose.
//!
//! A numerical solver, [`solve_ik`], after the damped least-squares method of Wampler (1986) and
//! Nakamura & Hanafusa (1986), with the adaptive Levenberg–Marquardt damping of Sugihara (2011). The
//! arm is redundant (7 joints for a 6-D task); the redundancy keeps the limited joints J2/J4/J6 away from
//! their limits through a null-space term (Liégeois 1977). A solve starts from the caller's seed (warm
//! start) and, if that attempt fails, from random configurations (restarts) drawn from the caller's RNG.
//!
//! - [`options`]: [`IkOptions`] (iterations, damping, tolerances, restarts, null-space gain) and
//!   [`IkResult`].
//! - [`dls`]: [`IkWorkspace`] (preallocated buffers) and [`solve_ik`].
//!
//! # Example
//! ```
//! use env_core::dynamics::{forward_kinematics, ArmData};
//! use env_core::ik::{solve_ik, IkOptions, IkWorkspace, GEN3_HOME};
//! use env_core::model::ArmModel;
//! use rand::SeedableRng;
//!
//! let model = ArmModel::gen3();
//! // A reachable target: the tool pose of some configuration.
//! let mut data = ArmData::new(&model);
//! forward_kinematics(&model, &mut data, &[0.3, 0.5, -0.2, -1.6, 0.4, 1.1, -0.7]);
//! let target = data.base_from_tool;
//!
//! let mut ws = IkWorkspace::new(&model);
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//! let result = solve_ik(&model, &mut ws, &target, &GEN3_HOME, &IkOptions::default(), &mut rng);
//! assert!(result.success);
//! assert!(result.position_error <= 1e-3 && result.orientation_error <= 0.01);
//! ```
//!
//! # References
//! - C. W. Wampler, "Manipulator inverse kinematic solutions based on vector formulations and damped
//!   least-squares methods", *IEEE Trans. Systems, Man, and Cybernetics* 16(1), 1986.
//! - Y. Nakamura and H. Hanafusa, "Inverse kinematic solutions with singularity robustness for robot
//!   manipulator control", *ASME J. Dynamic Systems, Measurement, and Control* 108(3), 1986.
//! - T. Sugihara, "Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt method",
//!   *IEEE Trans. Robotics* 27(5), 2011.
//! - A. Liégeois, "Automatic supervisory control of the configuration and behavior of multibody
//!   mechanisms", *IEEE Trans. Systems, Man, and Cybernetics* 7(12), 1977.

pub mod dls;
pub mod options;

pub use dls::{solve_ik, IkWorkspace};
pub use options::{IkOptions, IkResult};

use crate::model::NQ;

/// Kinova's "Home" configuration of the Gen3 (0°, 15°, 180°, −130°, 0°, 55°, 90°): a well-conditioned
/// default seed for cold-start solves, away from singularities and limits.
pub const GEN3_HOME: [f64; NQ] = [
    0.0,
    0.261_799_387_799_149_4,
    std::f64::consts::PI,
    -2.268_928_027_592_628_5,
    0.0,
    0.959_931_088_596_881_3,
    std::f64::consts::FRAC_PI_2,
];

/// Smallest distance of a limited joint of `q` to its nearest position limit (rad); `+inf` for a
/// model without limited joints. Used to prefer IK solutions with room to move (tracing from a
/// configuration next to a limit forces large motions of the other joints).
pub fn limit_clearance(model: &crate::model::ArmModel, q: &[f64; crate::model::NQ]) -> f64 {
    (0..crate::model::NQ)
        .filter(|&j| model.is_limited(j))
        .map(|j| (q[j] - model.lower[j]).min(model.upper[j] - q[j]))
        .fold(f64::INFINITY, f64::min)
}
