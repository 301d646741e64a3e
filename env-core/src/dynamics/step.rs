//! One physics step of an arm: torque saturation, joint damping, armature, forward dynamics,
//! semi-implicit Euler, hard joint limits.

use serde::{Deserialize, Serialize};

use crate::model::{ArmModel, NQ};

use super::{aba, ArmData, BaseMotion};

/// Joint positions and velocities of one arm.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmState {
    /// Joint positions (rad).
    pub q: [f64; NQ],
    /// Joint velocities (rad/s).
    pub qd: [f64; NQ],
}

/// Per-step physical parameters (defaults from the model file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepParams {
    /// Rotor armature added to the mass-matrix diagonal (kg·m²).
    pub armature: [f64; NQ],
    /// Viscous joint damping (N·m·s/rad).
    pub damping: [f64; NQ],
    /// Torque limits (N·m): commands are saturated to ±limit.
    pub torque_limit: [f64; NQ],
}

impl StepParams {
    /// The model file's armature, damping and torque limits.
    pub fn from_model(model: &ArmModel) -> Self {
        Self {
            armature: model.armature,
            damping: model.damping,
            torque_limit: model.torque_limit,
        }
    }
}

/// Advances `state` by `dt` under the commanded torques `tau_cmd`.
///
/// Recipe: saturate τ at the limits → subtract damping `b q̇` → ABA with armature (external wrenches in
/// `data.f_ext`) → `q̇ += dt q̈` → `q += dt q̇` (semi-implicit Euler) → hard limits: a joint past a limit is
/// put back on it and its outward velocity removed (a perfectly inelastic stop: no penetration, no
/// energy gain). The torque actually applied is left in `data.tau`.
pub fn step_arm(
    model: &ArmModel,
    data: &mut ArmData,
    state: &mut ArmState,
    tau_cmd: &[f64; NQ],
    base: &BaseMotion,
    params: &StepParams,
    dt: f64,
) {
    let mut tau = [0.0; NQ];
    for i in 0..NQ {
        let lim = params.torque_limit[i];
        let applied = tau_cmd[i].clamp(-lim, lim);
        data.tau[i] = applied;
        tau[i] = applied - params.damping[i] * state.qd[i];
    }
    aba(
        model,
        data,
        &state.q,
        &state.qd,
        &tau,
        &params.armature,
        base,
    );
    for i in 0..NQ {
        state.qd[i] += dt * data.qdd[i];
        state.q[i] += dt * state.qd[i];
        if state.q[i] < model.lower[i] {
            state.q[i] = model.lower[i];
            state.qd[i] = state.qd[i].max(0.0);
        } else if state.q[i] > model.upper[i] {
            state.q[i] = model.upper[i];
            state.qd[i] = state.qd[i].min(0.0);
        }
    }
}
