//! Admittance control of the carrying grippers (docs/compliance.md): at physics rate, while a
//! yielding gripper holds the tube in the active stages, the force the tube exerts on it drives a
//! virtual mass–damper–spring `M ẍ + D ẋ + K x = F`, and the offset `x` (world) moves that arm's
//! PID target through one damped-least-squares step, so the joints give way to the load instead of
//! holding the position-controlled tracer's path rigidly.
//!
//! `F` is the grasp's force on the gripper (the opposite of [`crate::scene::grasp::Grasp::force`]),
//! low-passed (`force_filter_time`), minus its static bias (a slower low-pass, `bias_time`, started
//! at the force when the gripper starts yielding: the tube's weight share never makes it sag), minus
//! a dead band. Outside the active stages or without a grasp `F = 0` and the spring brings the offset
//! back to zero. The law is integrated implicitly in `D` and `K` (stable for every valid parameter
//! set) and the offset is clamped to `max_offset`, for the main gripper less as its tracing error
//! grows (`tracing_guard`). Allocation-free: fixed-size arrays only.

pub mod config;

use nalgebra::{Isometry3, Matrix6, Point3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::control::differential_ik::{ArmFrames, DAMPING};
use crate::error::{Error, Result};
use crate::model::{ArmModel, NQ};
use crate::scene::grasp::Holder;

use super::config::EnvConfig;
use super::state::SimState;
use super::tracing::carrying_hand;
pub use config::{expand_compliance, Compliance, ComplianceArms};

/// Offsets and velocities below this (m, m/s) are zero: a released gripper's offset ends exactly.
const REST: f64 = 1e-9;

/// One gripper's admittance state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Admittance {
    /// Tool centre point offset from the controller's target (world, m).
    pub offset: [f64; 3],
    /// Its rate (world, m/s).
    pub velocity: [f64; 3],
    /// The low-passed force of the tube on the gripper (world, N).
    pub force: [f64; 3],
    /// The tracked static part of that force (world, N).
    pub bias: [f64; 3],
    /// Whether the gripper was yielding at the last physics step (a new start resets the filters).
    pub yielding: bool,
}

/// The compliance state of both arms `[main, secondary]` (part of the serialised
/// [`crate::env::SimState`]; `None` without compliance).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ComplianceState {
    /// Per arm.
    pub arms: [Admittance; 2],
}

impl ComplianceState {
    /// The state at the start of an episode: at rest. `None` when `c` is off.
    pub fn start(c: &Compliance) -> Option<Self> {
        c.is_active().then(Self::default)
    }
}

/// Checks that a restored `state` carries a compliance state exactly when `c` needs one.
///
/// # Errors
/// [`Error::InvalidState`] otherwise.
pub(crate) fn check_restored(c: &Compliance, state: &SimState) -> Result<()> {
    if state.compliance.is_some() != c.is_active() {
        return Err(Error::InvalidState(
            "the state's compliance state does not match this environment's compliance".into(),
        ));
    }
    Ok(())
}

/// The measured force of the tube on arm `arm`'s gripper when it yields now (it holds the tube in an
/// active stage), else `None`.
fn yield_force(c: &Compliance, state: &SimState, arm: usize) -> Option<Vector3<f64>> {
    if !(c.arms.includes(arm) && c.in_stage(state.stage)) {
        return None;
    }
    let mask = Vector3::from(c.axes.map(|on| if on { 1.0 } else { 0.0 }));
    state
        .grasps
        .get(Holder::gripper(arm))
        .map(|g| -g.force.component_mul(&mask))
}

/// `v` shrunk by `band` toward zero (zero inside the band).
fn dead_band(v: Vector3<f64>, band: f64) -> Vector3<f64> {
    let n = v.norm();
    if n <= band {
        Vector3::zeros()
    } else {
        v * (1.0 - band / n)
    }
}

/// The main gripper's offset bound: `max_offset`, shrunk by the tracing guard as its measured y–z
/// tracing error (TCP `tool` against the carrying hand, world) grows.
fn offset_bound(c: &Compliance, state: &SimState, arm: usize, tool: &Point3<f64>) -> f64 {
    if arm != 0 || c.tracing_guard <= 0.0 || !state.stage.is_tracing() {
        return c.max_offset;
    }
    let hand = state.avatar.hand(carrying_hand(state).side());
    let error = (tool.y - hand.y).hypot(tool.z - hand.z);
    c.max_offset * (1.0 - error / c.tracing_guard).clamp(0.0, 1.0)
}

/// One physics step of a gripper's admittance law `a` under its `measured` force (`None`: not
/// yielding now), its offset bounded by `bound`.
fn advance(
    c: &Compliance,
    a: &mut Admittance,
    measured: Option<Vector3<f64>>,
    bound: f64,
    dt: f64,
) {
    let lowpass = |time: f64| if time > 0.0 { dt / (time + dt) } else { 1.0 };
    let drive = match measured {
        Some(f) => {
            let (mut force, mut bias) = (Vector3::from(a.force), Vector3::from(a.bias));
            if !a.yielding {
                // Starting: the present load is the static one.
                (force, bias) = (f, f);
            }
            force += lowpass(c.force_filter_time) * (f - force);
            bias += lowpass(c.bias_time) * (force - bias);
            (a.force, a.bias, a.yielding) = (force.into(), bias.into(), true);
            dead_band(force - bias, c.dead_band)
        }
        None => {
            a.yielding = false;
            Vector3::zeros()
        }
    };
    let (x, v) = (Vector3::from(a.offset), Vector3::from(a.velocity));
    if !a.yielding && x.norm() < REST && v.norm() < REST {
        (a.offset, a.velocity) = ([0.0; 3], [0.0; 3]);
        return;
    }
    // Implicit in D and K: v' (1 + dt D/M + dt² K/M) = v + dt (F − K x) / M.
    let m = c.virtual_mass;
    let v_new = (v + dt * (drive - c.stiffness * x) / m)
        / (1.0 + dt * c.damping / m + dt * dt * c.stiffness / m);
    let mut x_new = x + dt * v_new;
    let mut v_new = v_new;
    let n = x_new.norm();
    if n > bound {
        // On the bound: no further outward motion.
        let out = x_new / n;
        x_new = out * bound;
        let outward = v_new.dot(&out);
        if outward > 0.0 {
            v_new -= outward * out;
        }
    }
    (a.offset, a.velocity) = (x_new.into(), v_new.into());
}

/// The joint step `Jᵀ (J Jᵀ + λ² I)⁻¹ [t; 0]` that moves the tool centre point by `t` (base frame)
/// at fixed orientation, to first order.
fn dls_position_step(frames: &ArmFrames, t: &Vector3<f64>) -> [f64; NQ] {
    let j = &frames.jacobian;
    let a = j * j.transpose() + Matrix6::identity() * (DAMPING * DAMPING);
    let mut e = Vector6::zeros();
    e.fixed_rows_mut::<3>(0).copy_from(t);
    let Some(chol) = a.cholesky() else {
        return [0.0; NQ]; // J Jᵀ + λ² I is positive definite: unreachable for finite joints
    };
    let dq = j.transpose() * chol.solve(&e);
    std::array::from_fn(|i| dq[i])
}

/// Arm `arm`'s admittance step at physics rate: advances its law on the grasp force of this step and
/// adds its offset (and offset rate) to the PID's joint `target` (and velocity feed-forward `rate`)
/// through a damped-least-squares step at the target. Does nothing without compliance.
#[allow(clippy::too_many_arguments)]
pub(crate) fn yield_target(
    arm_model: &ArmModel,
    world_from_base: &Isometry3<f64>,
    base_from_tool: &Isometry3<f64>,
    config: &EnvConfig,
    state: &mut SimState,
    arm: usize,
    target: &mut [f64; NQ],
    rate: &mut [f64; NQ],
) {
    let (c, dt) = (&config.compliance, config.dt);
    if state.compliance.is_none() {
        return;
    }
    let measured = yield_force(c, state, arm);
    let tool = world_from_base * Point3::from(base_from_tool.translation.vector);
    let bound = offset_bound(c, state, arm, &tool);
    let Some(cs) = state.compliance.as_mut() else {
        return;
    };
    let a = &mut cs.arms[arm];
    advance(c, a, measured, bound, dt);
    if a.offset == [0.0; 3] && a.velocity == [0.0; 3] {
        return;
    }
    let to_base = world_from_base.rotation.inverse();
    let frames = ArmFrames::new(arm_model, target);
    let dq = dls_position_step(&frames, &(to_base * Vector3::from(a.offset)));
    let dqd = dls_position_step(&frames, &(to_base * Vector3::from(a.velocity)));
    for j in 0..NQ {
        target[j] += dq[j];
        rate[j] += dqd[j];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.002;

    fn run(c: &Compliance, force: Vector3<f64>, steps: usize) -> Admittance {
        let mut a = Admittance::default();
        // The static load first: the bias starts there, so nothing moves.
        advance(
            c,
            &mut a,
            Some(Vector3::new(0.0, 0.0, -8.0)),
            c.max_offset,
            DT,
        );
        for _ in 0..steps {
            advance(
                c,
                &mut a,
                Some(Vector3::new(0.0, 0.0, -8.0) + force),
                c.max_offset,
                DT,
            );
        }
        a
    }

    #[test]
    fn the_static_load_moves_nothing() {
        let a = run(&Compliance::ADMITTANCE, Vector3::zeros(), 500);
        assert_eq!(a.offset, [0.0; 3]);
    }

    #[test]
    fn the_offset_follows_a_push_and_stays_bounded() {
        let c = Compliance::ADMITTANCE;
        let a = run(&c, Vector3::new(10.0, 0.0, 0.0), 50);
        assert!(a.offset[0] > 1e-3 && a.offset[1].abs() < 1e-12, "{a:?}");
        let a = run(&c, Vector3::new(0.0, -5000.0, 0.0), 100);
        assert!((Vector3::from(a.offset).norm() - c.max_offset).abs() < 1e-12);
        assert!(a.offset[1] < 0.0);
    }

    #[test]
    fn a_release_returns_the_offset_to_exactly_zero() {
        let c = Compliance::ADMITTANCE;
        let mut a = run(&c, Vector3::new(0.0, 10.0, 0.0), 50);
        for _ in 0..20_000 {
            advance(&c, &mut a, None, c.max_offset, DT);
        }
        assert_eq!(
            (a.offset, a.velocity, a.yielding),
            ([0.0; 3], [0.0; 3], false)
        );
    }
}
