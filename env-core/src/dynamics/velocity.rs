//! The velocity pass that RNEA and ABA share: link velocities `vᵢ`, velocity-product accelerations
//! `cᵢ = vᵢ ×ₘ S q̇ᵢ` and bias forces `vᵢ ×f Iᵢ vᵢ`, functions of `(q, q̇, base velocity)` alone.
//!
//! A physics step evaluates the gravity feed-forward RNEA and then ABA at the same state: the second
//! reuses the first's pass (the same operations in the same order, so the same bits).

use crate::math::{Force, Motion};
use crate::model::{ArmModel, NQ};

use super::kinematics::joint_transforms;
use super::{ArmData, BaseMotion};

/// Number of `f64`s that identify a state of the pass: the transforms' q, q̇ and the base's twist.
const KEY_LEN: usize = 2 * NQ + 6;

/// The shared pass's results and the state they belong to.
#[derive(Debug, Clone)]
pub(crate) struct VelocityPass {
    /// Bit patterns of the inputs the results were computed from: the configuration of the joint
    /// transforms (`ArmData::transforms_q`), q̇ and the base's twist `(ω, v)`; `None`: none yet.
    /// Bits, not `==`: `-0.0` and `0.0` can give different signs of zero downstream.
    key: Option<[u64; KEY_LEN]>,
    /// Link spatial velocities (link coordinates).
    pub(crate) v: [Motion; NQ],
    /// Velocity-product accelerations `vᵢ ×ₘ (e_z q̇ᵢ)`.
    pub(crate) c: [Motion; NQ],
    /// Bias forces `vᵢ ×f (Iᵢ vᵢ)` (external wrenches not included).
    pub(crate) bias: [Force; NQ],
}

impl Default for VelocityPass {
    fn default() -> Self {
        Self {
            key: None,
            v: [Motion::zero(); NQ],
            c: [Motion::zero(); NQ],
            bias: [Force::zero(); NQ],
        }
    }
}

/// The inputs' key: the bit patterns of the transforms' q, q̇ and the base's twist.
#[inline]
fn key_of(q: &[f64; NQ], qd: &[f64; NQ], base: &BaseMotion) -> [u64; KEY_LEN] {
    let mut key = [0u64; KEY_LEN];
    let twist = base
        .angular_velocity
        .iter()
        .chain(base.linear_velocity.iter());
    for (k, x) in key.iter_mut().zip(q.iter().chain(qd).chain(twist)) {
        *k = x.to_bits();
    }
    key
}

/// Computes `data.x_parent` for `q` and the velocity pass for `(q, q̇, base)`, unless the pass already
/// holds the results of these very inputs (q enters the pass only through the transforms).
#[inline]
pub(crate) fn velocity_pass(
    model: &ArmModel,
    data: &mut ArmData,
    q: &[f64; NQ],
    qd: &[f64; NQ],
    base: &BaseMotion,
) {
    joint_transforms(model, data, q);
    let key = key_of(&data.transforms_q, qd, base);
    if data.velocity.key == Some(key) {
        return;
    }
    let pass = &mut data.velocity;
    let mut v_parent = base.velocity();
    for i in 0..NQ {
        let mut v = data.x_parent[i].apply_motion(&v_parent);
        v.ang.z += qd[i];
        pass.c[i] = v.cross_joint_z(qd[i]);
        pass.bias[i] = v.cross_force(&model.link_inertia[i].mul_motion(&v));
        pass.v[i] = v;
        v_parent = v;
    }
    pass.key = Some(key);
}
